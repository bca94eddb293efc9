//! The second-order cone program over the simplified rows, solved with
//! clarabel.

use clarabel::algebra::CscMatrix;
use clarabel::solver::{DefaultSettings, DefaultSolver, IPSolver, SolverStatus, SupportedConeT};
use waymaker::{Error, Result};

use super::ToppSettings;

/// One linear constraint `n0 x_k + n1 x_{k+1} ≤ 1` on an interval.
#[derive(Clone, Copy, Debug)]
pub(super) struct Row {
    /// The interval.
    pub(super) k: usize,
    /// The coefficients `(n0, n1)`.
    pub(super) n: [f64; 2],
}
/// Solves the cone program of the module docs over `rows` (the simplified
/// linear constraints of every interval) on `grid`, with `b = 0` where
/// `fixed`; `total_s` normalises the objective. Returns `x = b / σ` at every
/// grid point and the interior-point iterations.
pub(super) fn solve_program(
    rows: &[Row],
    fixed: &[bool],
    grid: &[f64],
    total_s: f64,
    settings: &ToppSettings,
) -> Result<(Vec<f64>, u32)> {
    let m = grid.len() - 1;
    // Variables: x_k and y_k for free grid points, z_k per interval.
    let mut ix = vec![usize::MAX; m + 1];
    let mut nv = 0;
    for k in 0..=m {
        if !fixed[k] {
            ix[k] = nv;
            nv += 1;
        }
    }
    let nfree = nv;
    let iy = |k: usize| {
        if ix[k] == usize::MAX {
            usize::MAX
        } else {
            nfree + ix[k]
        }
    };
    let iz = |k: usize| 2 * nfree + k;
    let n = 2 * nfree + m;

    // Rows: linear (nonnegative cone), then the 3-D second-order cones.
    let mut entries: Vec<(usize, usize, f64)> = Vec::with_capacity(2 * rows.len() + 10 * m);
    let mut rhs = Vec::with_capacity(rows.len() + 6 * m);
    let mut r = 0;
    for row in rows {
        for (off, &c) in row.n.iter().enumerate() {
            let col = ix[row.k + off];
            if col != usize::MAX && c != 0.0 {
                entries.push((col, r, c));
            }
        }
        rhs.push(1.0);
        r += 1;
    }
    let n_lin = r;
    for k in 0..=m {
        if fixed[k] {
            continue;
        }
        // ‖(2 y, x − 1)‖ ≤ x + 1  ⇔  y² ≤ x
        entries.push((ix[k], r, -1.0));
        entries.push((iy(k), r + 1, -2.0));
        entries.push((ix[k], r + 2, -1.0));
        rhs.extend_from_slice(&[1.0, 0.0, -1.0]);
        r += 3;
    }
    for k in 0..m {
        // ‖(2, z − Y)‖ ≤ z + Y  ⇔  z Y ≥ 1, Y = y_k + y_{k+1}
        entries.push((iz(k), r, -1.0));
        entries.push((iz(k), r + 2, -1.0));
        for kk in [k, k + 1] {
            let c = iy(kk);
            if c != usize::MAX {
                entries.push((c, r, -1.0));
                entries.push((c, r + 2, 1.0));
            }
        }
        rhs.extend_from_slice(&[0.0, 2.0, 0.0]);
        r += 3;
    }
    let a = csc_from_entries(r, n, &entries);
    let pmat = CscMatrix::new(n, n, vec![0; n + 1], Vec::new(), Vec::new());
    let mut q = vec![0.0; n];
    for k in 0..m {
        q[iz(k)] = 2.0 * (grid[k + 1] - grid[k]) / total_s;
    }
    let n_soc = (r - n_lin) / 3;
    let mut cones = Vec::with_capacity(1 + n_soc);
    if n_lin > 0 {
        cones.push(SupportedConeT::NonnegativeConeT(n_lin));
    }
    cones.extend(std::iter::repeat_n(
        SupportedConeT::SecondOrderConeT(3),
        n_soc,
    ));

    let solver_settings = DefaultSettings::<f64> {
        verbose: false,
        tol_gap_abs: settings.tolerance,
        tol_gap_rel: settings.tolerance,
        // Residual violations are removed by the rescaling below.
        tol_feas: 0.1 * settings.tolerance,
        max_iter: settings.max_iterations,
        presolve_enable: false,
        // Measured on the benchmark paths: refinement and Ruiz
        // equilibration cost ~45 % of the time and change neither the
        // iteration count nor the duration (the program is well scaled by
        // σ, and the rescaling below removes what the tolerance leaves).
        iterative_refinement_enable: false,
        equilibrate_enable: false,
        ..DefaultSettings::default()
    };
    let mut solver = DefaultSolver::new(&pmat, &q, &a, &rhs, &cones, solver_settings)
        .map_err(|e| Error::Solver(format!("clarabel setup: {e:?}")))?;
    solver.solve();
    let status = solver.solution.status;
    if !matches!(status, SolverStatus::Solved | SolverStatus::AlmostSolved) {
        return Err(Error::Solver(format!(
            "time-optimal parameterization: clarabel stopped with status {status:?}"
        )));
    }
    let xs = &solver.solution.x;
    let mut x = vec![0.0; m + 1];
    for k in 0..=m {
        if !fixed[k] {
            x[k] = xs[ix[k]].max(0.0);
        }
    }
    Ok((x, solver.solution.iterations))
}

/// A CSC matrix from `(col, row, value)` entries given in increasing row
/// order (a stable counting sort by column keeps rows sorted).
fn csc_from_entries(m: usize, n: usize, entries: &[(usize, usize, f64)]) -> CscMatrix<f64> {
    let mut colptr = vec![0usize; n + 1];
    for &(c, _, _) in entries {
        colptr[c + 1] += 1;
    }
    for c in 0..n {
        colptr[c + 1] += colptr[c];
    }
    let mut next = colptr.clone();
    let mut rowval = vec![0usize; entries.len()];
    let mut nzval = vec![0.0; entries.len()];
    for &(c, r, v) in entries {
        rowval[next[c]] = r;
        nzval[next[c]] = v;
        next[c] += 1;
    }
    CscMatrix::new(m, n, colptr, rowval, nzval)
}
