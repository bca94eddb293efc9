//! Time-optimal path parameterization as a second-order cone program
//! (Verscheure, Demeulenaere, Swevers, De Schutter, Diehl, *Time-optimal path
//! tracking for robots: a convex optimization approach*, IEEE TAC 2009),
//! solved with clarabel.
//!
//! Along a curve `q(s)` the joint velocity and acceleration are
//! `q̇ = q'(s) ṡ` and `q̈ = q'(s) s̈ + q''(s) ṡ²`. With `b = ṡ²` and `a = s̈`
//! they are linear in `(a, b)`, and `db/ds = 2a`. On a grid `s_0 < ... < s_M`
//! we keep `a` constant on each interval, so `b` is linear in `s` there and
//! `a_k = (b_{k+1} - b_k) / (2 Δs_k)`: the variables are the `b_k` alone and
//! the interval's travel time is exactly `2 Δs_k / (√b_k + √b_{k+1})`.
//! The program
//!
//! ```text
//! minimise   Σ_k 2 Δs_k d_k
//! subject to c_k² ≤ b_k                        (c_k = √b_k at the optimum)
//!            d_k (c_k + c_{k+1}) ≥ 1           (d_k = 1 / (c_k + c_{k+1}))
//!            velocity and acceleration limits, linear in (b_k, b_{k+1})
//!            b_0 = b_M = 0 (rest), b = 0 at corners of the path
//! ```
//!
//! writes both hyperbolic constraints `x y ≥ z²` in the standard 3-D second-order
//! cone `‖(2z, x − y)‖ ≤ x + y` (clarabel has no rotated cone).
//!
//! **Limits between grid points.** Enforcing the limits only at the grid
//! points (as TOPP-RA does) lets the motion exceed them in between. Here
//! every limit holds on the whole continuous motion: on an interval, with
//! `λ = (s − s_k)/Δs_k`, `q̈_i(λ)` is a quadratic and `q̇_i(λ)² = q'_i(λ)² b(λ)`
//! a quintic in `λ` whose Bernstein coefficients are linear in
//! `(b_k, b_{k+1})`. A polynomial lies within the range of its Bernstein
//! coefficients on `[0, 1]`, so bounding those coefficients bounds the motion
//! everywhere; the conservatism shrinks as `O(Δs²)`.
//!
//! **Pre-simplification.** All the constraints of an interval live in the
//! plane `(b_k, b_{k+1})`. Clipping that plane by each of them gives the
//! feasible polygon; only the constraints that make one of its edges are
//! passed to the solver (a chain of nearly collinear edges becomes its chord,
//! which cuts off at most 0.1 % of `b`), so the cone program stays small:
//! `3M` variables, about `6M` linear rows and `2M` 3-D cones, sparse (CSC
//! built directly). Iterative refinement and equilibration are off (they
//! cost ~45 % of the time here and change neither the iterations nor the
//! result); whatever the tolerance leaves is removed by scaling `b` so that
//! every constraint (kept or not) holds exactly.
//!
//! **Grid.** Each path piece gets points in proportion to its joint-space
//! length, and next to every rest point (ends, corners) the grid is graded
//! geometrically down to the length of the acceleration phase from rest,
//! where one long interval with linear `b` would lose `O(Δs)`.
//!
//! **Refinement** ([`ToppSettings::refine_factor`] `= F > 1`). The program is
//! solved on `N` points; then every interval is split into `F` parts (the
//! linear interpolation of the solution is feasible there: the Bernstein
//! coefficients of a part are convex combinations of the whole interval's)
//! and forward-and-backward sweeps of exact coordinate ascent raise `b` at
//! each point of the finer grid to the largest value that the constraints of
//! its two intervals allow with its neighbours held, until a sweep raises no
//! point by more than a relative `1e-5` (at most
//! [`ToppSettings::refine_sweeps`] sweeps; a point whose neighbours did not
//! change is not re-evaluated). `b` only ever rises, so the timing is never
//! slower than the program's, and every limit (all of them, not only those
//! that bound the polygon) still holds on the continuous motion: the sweep
//! tests each constraint `n · (x_k, x_{k+1}) ≤ 1` with `n_k > 0` in the form
//! `x_k ≤ 1/n_k − (n_{k+1}/n_k) x_{k+1}` (one with `n_k ≤ 0` only loosens as
//! `x_k` rises), and a final check of every constraint removes rounding by a
//! uniform scaling. `F = 1` returns the program's solution unchanged.
//!
//! `docs/results.md` (time parameterization) has the measured trade-off
//! between the program's size `N` and the refinement factor `F` behind the
//! defaults (`N = 40`, `F = 12`): what each part contributes and how close
//! each choice comes to a 2000-point program.

use clarabel::algebra::CscMatrix;
use clarabel::solver::{DefaultSettings, DefaultSolver, IPSolver, SolverStatus, SupportedConeT};
use serde::{Deserialize, Serialize};
use waymaker::error::require_positive_input;
use waymaker::{Error, MotionLimits, Result};

use crate::curve::PathCurve;
use crate::timed::TimedPath;

/// Settings of the time-optimal parameterization.
///
/// The defaults (`N = 40` program points, refined on a grid `F = 12` times
/// finer, gap tolerance `1e-3`) were chosen on the trade-off table in the
/// [module docs](self).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ToppSettings {
    /// Number of grid points `N` of the cone program along the path (`N − 1`
    /// intervals; raised to at least two intervals per path piece). Default
    /// [`DEFAULT_GRID_POINTS`].
    pub grid_points: usize,
    /// Relative (and absolute, on the normalised objective) duality-gap
    /// tolerance of the interior-point solver (default `1e-3`). With the
    /// refinement the duration hardly depends on it: `1e-4`, `1e-3` and
    /// `1e-2` give the same benchmark durations within 0.002 % in 10, 9 and
    /// 8 iterations (median).
    pub tolerance: f64,
    /// Iteration limit of the interior-point solver.
    pub max_iterations: u32,
    /// Each interval of the program's solution is split into this many
    /// parts `F` and the path speed at the new grid raised by exact
    /// coordinate ascent (see the module docs); 1 returns the program's
    /// solution itself. Default [`DEFAULT_REFINE_FACTOR`].
    pub refine_factor: usize,
    /// Most forward-and-backward sweeps of the refinement; it stops earlier
    /// once a sweep raises no point's `b` by more than a relative `1e-5`
    /// (with the defaults after 6 sweeps in the median, 24 at most on the
    /// benchmark and random paths of the module docs). Default
    /// [`DEFAULT_REFINE_SWEEPS`].
    pub refine_sweeps: usize,
}

impl Default for ToppSettings {
    fn default() -> Self {
        Self {
            grid_points: DEFAULT_GRID_POINTS,
            tolerance: 1e-3,
            max_iterations: 100,
            refine_factor: DEFAULT_REFINE_FACTOR,
            refine_sweeps: DEFAULT_REFINE_SWEEPS,
        }
    }
}

/// Default grid size `N` of the program. With [`DEFAULT_REFINE_FACTOR`] it
/// keeps every duration on `shared/bench/topp_paths.json` and on 200 random
/// paths of the same kind within 0.09 % of the 2000-point program, at a
/// median 1.05 ms per path (see the trade-off table in the module docs).
pub const DEFAULT_GRID_POINTS: usize = 40;

/// Default refinement `F`: every interval of the program split in 12 (a
/// finer grid of `12 (N − 1) + 1 = 469` points).
pub const DEFAULT_REFINE_FACTOR: usize = 12;

/// Default most refinement sweeps (the refinement converges earlier: after
/// 4 sweeps in the median).
pub const DEFAULT_REFINE_SWEEPS: usize = 50;

/// Figures of one solve.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct ToppStats {
    /// Grid points of the returned timing (after the refinement).
    pub grid_points: usize,
    /// Grid points of the cone program.
    pub solver_grid_points: usize,
    /// Linear constraints kept after the per-interval simplification.
    pub linear_rows: usize,
    /// Linear constraints before it.
    pub linear_rows_before: usize,
    /// Interior-point iterations.
    pub iterations: u32,
    /// Sweeps the refinement made before it converged (0 without it).
    pub refine_sweeps: usize,
    /// Factor the solution was scaled by to remove residual violations
    /// (1 when the solver met every constraint).
    pub rescale: f64,
}

/// One linear constraint `n0 x_k + n1 x_{k+1} ≤ 1` on an interval.
#[derive(Clone, Copy, Debug)]
struct Row {
    k: usize,
    n: [f64; 2],
}

/// Computes the time-optimal timing of `curve` under `limits`.
pub fn solve(
    curve: &PathCurve,
    limits: &MotionLimits,
    settings: &ToppSettings,
) -> Result<(TimedPath, ToppStats)> {
    let dof = curve.dof();
    limits.validate(dof)?;
    require_positive_input("topp tolerance", settings.tolerance)?;
    if settings.refine_factor == 0 {
        return Err(Error::InvalidInput(
            "topp refine_factor is 0; expected at least 1 (1: no refinement)".into(),
        ));
    }
    if settings.grid_points < 3 {
        return Err(Error::InvalidInput(format!(
            "topp grid_points is {}; expected at least 3",
            settings.grid_points
        )));
    }
    let (grid, piece_of) = build_grid(curve, limits, settings.grid_points);
    let m = grid.len() - 1;

    // Grid points where b is fixed to 0: the ends and the corners.
    let mut fixed = vec![false; m + 1];
    fixed[0] = true;
    fixed[m] = true;
    for &c in curve.corners() {
        let s = curve.knots()[c];
        if let Ok(k) = grid.binary_search_by(|x| x.total_cmp(&s)) {
            fixed[k] = true;
        }
    }

    // Velocity cap at grid points (for scaling).
    let (mut qv, mut d1, mut d2) = (vec![0.0; dof], vec![0.0; dof], vec![0.0; dof]);
    let mut caps = Vec::with_capacity(m + 1);
    for k in 0..m {
        curve.eval_on(piece_of[k], grid[k], &mut qv, &mut d1, &mut d2);
        let cap = (0..dof)
            .map(|j| limits.velocity[j] * limits.velocity[j] / (d1[j] * d1[j]))
            .fold(f64::INFINITY, f64::min);
        caps.push(cap);
    }
    let mut finite: Vec<f64> = caps.iter().copied().filter(|c| c.is_finite()).collect();
    finite.sort_by(f64::total_cmp);
    let sigma = if finite.is_empty() {
        1.0
    } else {
        finite[finite.len() / 2]
    };

    // Constraints in x = b / σ, simplified per interval.
    let mut rows: Vec<Row> = Vec::with_capacity(4 * m);
    let mut half_planes: Vec<[f64; 2]> = Vec::with_capacity(9 * dof);
    let mut before = 0;
    let mut polygon = Polygon::default();
    let mut merged: Vec<[f64; 2]> = Vec::with_capacity(8);
    let mut all_planes: Vec<[f64; 2]> = Vec::with_capacity(9 * dof * m);
    let mut all_offsets: Vec<usize> = Vec::with_capacity(m + 1);
    all_offsets.push(0);
    let mut scratch = EvalScratch::new(dof);
    for k in 0..m {
        half_planes.clear();
        interval_half_planes(
            curve,
            piece_of[k],
            grid[k],
            grid[k + 1],
            limits,
            sigma,
            1,
            &mut scratch,
            &mut half_planes,
        );
        before += half_planes.len();
        let (f0, f1) = (fixed[k], fixed[k + 1]);
        match (f0, f1) {
            (true, true) => {
                return Err(Error::InvalidInput(format!(
                "grid interval {k} starts and ends at rest (corner or end); the grid is too coarse"
            )))
            }
            (true, false) | (false, true) => {
                // One free variable: the tightest upper bound is the only row.
                let idx = usize::from(f0);
                let best = half_planes.iter().map(|n| n[idx]).fold(0.0_f64, f64::max);
                if best > 0.0 {
                    let mut n = [0.0; 2];
                    n[idx] = best;
                    rows.push(Row { k, n });
                }
            }
            (false, false) => {
                polygon.reset(BOX);
                for (label, n) in half_planes.iter().enumerate() {
                    polygon.clip(*n, label as i32);
                }
                merged.clear();
                polygon.supporting_rows(&half_planes, CHORD_TOLERANCE, &mut merged);
                rows.extend(merged.iter().map(|&n| Row { k, n }));
            }
        }
        all_planes.extend_from_slice(&half_planes);
        all_offsets.push(all_planes.len());
    }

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
    for row in &rows {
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
    let total_s: f64 = curve.s_end() - curve.s_start();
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
    // Remove what the solver's tolerance left: scale b so that every kept
    // constraint holds exactly (uniform time scaling keeps feasibility).
    // Checked against every constraint, not only the kept ones.
    let mut worst = 0.0_f64;
    for k in 0..m {
        for n in &all_planes[all_offsets[k]..all_offsets[k + 1]] {
            worst = worst.max(n[0] * x[k] + n[1] * x[k + 1]);
        }
    }
    let rescale = if worst > 1.0 { 1.0 / worst } else { 1.0 };
    for v in x.iter_mut() {
        *v *= rescale;
    }
    let solver_grid_points = grid.len();
    let factor = settings.refine_factor;
    let (grid, x, sweeps_done) = if factor > 1 {
        refine(
            curve,
            limits,
            sigma,
            &grid,
            &piece_of,
            &x,
            &fixed,
            factor,
            settings.refine_sweeps,
        )
    } else {
        (grid, x, 0)
    };
    let b: Vec<f64> = x.iter().map(|v| v * sigma).collect();
    if b.iter().any(|v| !v.is_finite()) {
        return Err(Error::Solver(
            "time-optimal parameterization produced a non-finite path speed".into(),
        ));
    }
    let stats = ToppStats {
        grid_points: grid.len(),
        solver_grid_points,
        linear_rows: rows.len(),
        linear_rows_before: before,
        iterations: solver.solution.iterations,
        refine_sweeps: sweeps_done,
        rescale,
    };
    let timed = TimedPath::new(curve.clone(), grid, b)?;
    Ok((timed, stats))
}

/// Splits every interval into `factor` parts and raises the path speed at
/// the grid points by coordinate ascent: each sweep sets every free point to
/// the largest `x` that the exact constraints of its two intervals allow with
/// its neighbours held (forward, then backward), until a sweep raises no
/// point by more than [`REFINE_CONVERGED`] or `sweeps` sweeps are done.
/// Starts from the linear interpolation of `x`, which is feasible on the
/// finer grid (the Bernstein coefficients of a part are convex combinations
/// of the whole interval's), and only ever raises `x`, so the timing only
/// gets faster and stays within the limits. Returns the grid, `x` on it and
/// the sweeps made.
#[allow(clippy::too_many_arguments)]
fn refine(
    curve: &PathCurve,
    limits: &MotionLimits,
    sigma: f64,
    grid: &[f64],
    piece_of: &[usize],
    x: &[f64],
    fixed: &[bool],
    factor: usize,
    sweeps: usize,
) -> (Vec<f64>, Vec<f64>, usize) {
    let m = grid.len() - 1;
    let mf = m * factor;
    let mut fg = Vec::with_capacity(mf + 1);
    let mut fx = Vec::with_capacity(mf + 1);
    let mut ffixed = Vec::with_capacity(mf + 1);
    let mut fpiece = Vec::with_capacity(mf);
    for k in 0..m {
        for i in 0..factor {
            let l = i as f64 / factor as f64;
            fg.push(if i == 0 {
                grid[k]
            } else {
                grid[k] + l * (grid[k + 1] - grid[k])
            });
            fx.push(if i == 0 {
                x[k]
            } else {
                (1.0 - l) * x[k] + l * x[k + 1]
            });
            ffixed.push(i == 0 && fixed[k]);
            fpiece.push(piece_of[k]);
        }
    }
    fg.push(grid[m]);
    fx.push(x[m]);
    ffixed.push(fixed[m]);
    let dof = curve.dof();
    let mut w = EvalScratch::new(dof);
    let mut planes = Vec::with_capacity(9 * dof * mf);
    let mut off = Vec::with_capacity(mf + 1);
    off.push(0);
    for k in 0..mf {
        interval_half_planes(
            curve,
            fpiece[k],
            fg[k],
            fg[k + 1],
            limits,
            sigma,
            1,
            &mut w,
            &mut planes,
        );
        off.push(planes.len());
    }
    // Each constraint n · (x_k, x_{k+1}) ≤ 1 of interval k, written as an
    // upper bound on one end given the other: x_k ≤ a − c x_{k+1} where
    // n_0 > 0 (`to_left`), x_{k+1} ≤ a − c x_k where n_1 > 0 (`to_right`).
    // A constraint with a coefficient ≤ 0 only loosens as that end rises,
    // so it never limits the ascent (the start is feasible).
    let mut to_left = Bounds::with_capacity(mf, 6 * dof * mf);
    let mut to_right = Bounds::with_capacity(mf, 6 * dof * mf);
    for k in 0..mf {
        for n in &planes[off[k]..off[k + 1]] {
            if n[0] > 0.0 {
                let r = 1.0 / n[0];
                to_left.push(r, n[1] * r);
            }
            if n[1] > 0.0 {
                let r = 1.0 / n[1];
                to_right.push(r, n[0] * r);
            }
        }
        to_left.close();
        to_right.close();
    }
    // Largest x_k that the constraints of its two intervals allow with the
    // neighbours held (never below the current, feasible, value).
    let raise = |k: usize, fx: &[f64]| -> f64 {
        let mut hi = f64::INFINITY;
        if k > 0 {
            hi = hi.min(to_right.min_at(k - 1, fx[k - 1]));
        }
        if k < mf {
            hi = hi.min(to_left.min_at(k, fx[k + 1]));
        }
        if hi.is_finite() && hi > fx[k] {
            hi
        } else {
            fx[k]
        }
    };
    let free: Vec<usize> = (1..mf).filter(|&k| !ffixed[k]).collect();
    // A point's largest value depends only on its neighbours: one whose
    // neighbours did not change since its last raise is skipped (the same
    // result, fewer evaluations).
    let mut stale = vec![true; mf + 1];
    let mut done = 0;
    while done < sweeps {
        done += 1;
        // Largest relative rise of this sweep: stop once it is negligible.
        let mut rise = 0.0_f64;
        for &k in free.iter().chain(free.iter().rev()) {
            if !stale[k] {
                continue;
            }
            stale[k] = false;
            let v = raise(k, &fx);
            if v > fx[k] {
                rise = rise.max((v - fx[k]) / v);
                fx[k] = v;
                stale[k - 1] = true;
                stale[k + 1] = true;
            }
        }
        if rise <= REFINE_CONVERGED {
            break;
        }
    }
    // Remove rounding: every constraint holds exactly after this scaling.
    let mut worst = 0.0_f64;
    for k in 0..mf {
        for n in &planes[off[k]..off[k + 1]] {
            worst = worst.max(n[0] * fx[k] + n[1] * fx[k + 1]);
        }
    }
    if worst > 1.0 {
        for v in fx.iter_mut() {
            *v /= worst;
        }
    }
    (fg, fx, done)
}

/// Per interval, a list of linear upper bounds `a − c t` on one end of the
/// interval as a function `t` of the other, stored flat and padded to whole
/// lanes so that [`Bounds::min_at`] vectorizes.
struct Bounds {
    a: Vec<f64>,
    c: Vec<f64>,
    offsets: Vec<usize>,
}

/// Lane width of [`Bounds`].
const LANES: usize = 4;

impl Bounds {
    fn with_capacity(intervals: usize, bounds: usize) -> Self {
        let mut offsets = Vec::with_capacity(intervals + 1);
        offsets.push(0);
        Self {
            a: Vec::with_capacity(bounds + LANES * intervals),
            c: Vec::with_capacity(bounds + LANES * intervals),
            offsets,
        }
    }

    fn push(&mut self, a: f64, c: f64) {
        self.a.push(a);
        self.c.push(c);
    }

    /// Ends the current interval's list (padded with bounds that never bind).
    fn close(&mut self) {
        while self.a.len() % LANES != 0 {
            self.push(f64::INFINITY, 0.0);
        }
        self.offsets.push(self.a.len());
    }

    /// The tightest bound of interval `k` at `t` (∞ if it has none).
    fn min_at(&self, k: usize, t: f64) -> f64 {
        let r = self.offsets[k]..self.offsets[k + 1];
        let mut lanes = [f64::INFINITY; LANES];
        for (a, c) in self.a[r.clone()]
            .chunks_exact(LANES)
            .zip(self.c[r].chunks_exact(LANES))
        {
            for l in 0..LANES {
                lanes[l] = lanes[l].min(a[l] - c[l] * t);
            }
        }
        lanes.iter().copied().fold(f64::INFINITY, f64::min)
    }
}

/// Scratch buffers for curve evaluation.
struct EvalScratch {
    q: Vec<f64>,
    d1a: Vec<f64>,
    d2a: Vec<f64>,
    d1b: Vec<f64>,
    d2b: Vec<f64>,
}

impl EvalScratch {
    fn new(dof: usize) -> Self {
        Self {
            q: vec![0.0; dof],
            d1a: vec![0.0; dof],
            d2a: vec![0.0; dof],
            d1b: vec![0.0; dof],
            d2b: vec![0.0; dof],
        }
    }
}

/// Appends the half-planes `n · (x_k, x_{k+1}) ≤ 1` (in `x = b / σ`) that
/// bound the Bernstein coefficients of every joint's acceleration and squared
/// velocity on grid interval `[s0, s1]`, split into `subdiv` equal parts (the
/// coefficients of each part bound the motion on it).
#[allow(clippy::too_many_arguments)]
fn interval_half_planes(
    curve: &PathCurve,
    piece: usize,
    s0: f64,
    s1: f64,
    limits: &MotionLimits,
    sigma: f64,
    subdiv: usize,
    w: &mut EvalScratch,
    out: &mut Vec<[f64; 2]>,
) {
    let dof = curve.dof();
    let h = s1 - s0;
    let g = 0.5 / h;
    let parts = subdiv.max(1);
    curve.eval_on(piece, s0, &mut w.q, &mut w.d1b, &mut w.d2b);
    for part in 0..parts {
        let la = part as f64 / parts as f64;
        let lb = (part + 1) as f64 / parts as f64;
        std::mem::swap(&mut w.d1a, &mut w.d1b);
        std::mem::swap(&mut w.d2a, &mut w.d2b);
        let sb = if part + 1 == parts { s1 } else { s0 + lb * h };
        curve.eval_on(piece, sb, &mut w.q, &mut w.d1b, &mut w.d2b);
        let hs = (lb - la) * h;
        // b at the ends of the part, as linear forms in (x_k, x_{k+1}).
        let ba = [1.0 - la, la];
        let bb = [1.0 - lb, lb];
        for j in 0..dof {
            // q'(μ) = d1 + d2 hs μ + 3 c3 hs² μ² on the part, μ ∈ [0, 1].
            let c3 = curve.coefficients(piece, j)[3];
            let f0 = w.d1a[j];
            let f1 = w.d2a[j] * hs;
            let f2 = 3.0 * c3 * hs * hs;
            let (p0, p1, p2) = (f0, f0 + 0.5 * f1, f0 + f1 + f2);
            let (q0, q1) = (w.d2a[j], w.d2b[j]);
            let ia = sigma / limits.acceleration[j];
            // q̈ = q' a + q'' b, a = (x_{k+1} − x_k) / (2h): degree 2.
            for n in [
                [-p0 * g + q0 * ba[0], p0 * g + q0 * ba[1]],
                [
                    -p1 * g + 0.5 * (q0 * bb[0] + q1 * ba[0]),
                    p1 * g + 0.5 * (q0 * bb[1] + q1 * ba[1]),
                ],
                [-p2 * g + q1 * bb[0], p2 * g + q1 * bb[1]],
            ] {
                out.push([n[0] * ia, n[1] * ia]);
                out.push([-n[0] * ia, -n[1] * ia]);
            }
            // q̇² = q'² b: degree 5.
            let f = [
                p0 * p0,
                p0 * p1,
                (p0 * p2 + 2.0 * p1 * p1) / 3.0,
                p1 * p2,
                p2 * p2,
            ];
            let iv = sigma / (limits.velocity[j] * limits.velocity[j]);
            for i in 0..6 {
                let wa = if i < 5 {
                    (5 - i) as f64 / 5.0 * f[i]
                } else {
                    0.0
                };
                let wb = if i > 0 {
                    i as f64 / 5.0 * f[i - 1]
                } else {
                    0.0
                };
                out.push([
                    (wa * ba[0] + wb * bb[0]) * iv,
                    (wa * ba[1] + wb * bb[1]) * iv,
                ]);
            }
        }
    }
}

/// Grid of `grid_points` points that contains every knot. Each piece gets
/// intervals in proportion to its joint-space length (at least two), and
/// next to every rest point (the ends and the corners) the first interval is
/// split geometrically down to the length of the acceleration phase from
/// rest (see [`rest_scale`]): there the optimal `b` rises from 0 to the
/// velocity limit within a short distance, which one long interval with
/// linear `b` (constant `s̈`) can follow only poorly — an `O(Δs)` loss per
/// rest point instead of the `O(Δs²)` elsewhere.
fn build_grid(
    curve: &PathCurve,
    limits: &MotionLimits,
    grid_points: usize,
) -> (Vec<f64>, Vec<usize>) {
    let pieces = curve.pieces();
    let knots = curve.knots();
    let lengths = piece_lengths(curve);
    let intervals = (grid_points - 1).max(2 * pieces);
    let rest_knot = |k: usize| k == 0 || k == pieces || curve.corners().contains(&k);
    // Acceleration-phase length at the start and end of each piece (0 where
    // the piece does not touch a rest point).
    let mut scale = vec![[0.0_f64; 2]; pieces];
    for (p, sc) in scale.iter_mut().enumerate() {
        if rest_knot(p) {
            sc[0] = rest_scale(curve, limits, p, knots[p]);
        }
        if rest_knot(p + 1) {
            sc[1] = rest_scale(curve, limits, p, knots[p + 1]);
        }
    }
    // Graded points next to a rest point whose first interval is `h` long:
    // one at the end of the acceleration phase, `ell`, then a geometric
    // progression (ratio ≤ 2) up to `h`; where `ell` falls beyond the first
    // interval, one point at `ell` unless a uniform point is already close.
    let graded = |ell: f64, h: f64| -> usize {
        if ell <= 0.0 {
            0
        } else if h > 1.05 * ell {
            ((h / ell).log2().ceil() as usize).clamp(1, MAX_GRADED_POINTS)
        } else {
            let frac = ell / h - (ell / h).floor();
            usize::from(frac > 0.25 && frac < 0.75)
        }
    };
    // First pass: how many graded points each end gets.
    let count = allocate(&lengths, intervals);
    let mut extra = vec![[0usize; 2]; pieces];
    let mut total_extra = 0;
    for p in 0..pieces {
        let h = (knots[p + 1] - knots[p]) / count[p] as f64;
        for side in 0..2 {
            extra[p][side] = graded(scale[p][side], h);
            total_extra += extra[p][side];
        }
    }
    while total_extra > 0 && intervals < 2 * pieces + total_extra {
        // Too few points to grade every end: drop graded points, largest first.
        let (p, side) = (0..pieces)
            .flat_map(|p| [(p, 0), (p, 1)])
            .max_by_key(|&(p, side)| extra[p][side])
            .expect("at least one piece");
        extra[p][side] -= 1;
        total_extra -= 1;
    }
    let count = allocate(&lengths, intervals - total_extra);
    let mut grid = Vec::with_capacity(intervals + 1);
    let mut piece_of = Vec::with_capacity(intervals);
    let mut inner = Vec::new();
    grid.push(knots[0]);
    for p in 0..pieces {
        let (s0, s1) = (knots[p], knots[p + 1]);
        let c = count[p];
        let h = (s1 - s0) / c as f64;
        inner.clear();
        inner.extend((1..c).map(|i| s0 + (s1 - s0) * i as f64 / c as f64));
        for side in 0..2 {
            let e = extra[p][side];
            if e == 0 {
                continue;
            }
            let ell = scale[p][side];
            if ell < h {
                let ratio = (h / ell).powf(1.0 / e as f64);
                for i in 0..e {
                    let d = ell * ratio.powi(i as i32);
                    inner.push(if side == 0 { s0 + d } else { s1 - d });
                }
            } else if ell < 0.5 * (s1 - s0) {
                inner.push(if side == 0 { s0 + ell } else { s1 - ell });
            } else {
                // No room: a uniform-looking point keeps the count.
                inner.push(if side == 0 {
                    s0 + 0.5 * h
                } else {
                    s1 - 0.5 * h
                });
            }
        }
        inner.sort_by(f64::total_cmp);
        for &x in &inner {
            grid.push(x);
            piece_of.push(p);
        }
        grid.push(s1);
        piece_of.push(p);
    }
    (grid, piece_of)
}

/// Most graded points next to one rest point.
const MAX_GRADED_POINTS: usize = 8;

/// Length in `s` of the acceleration phase from rest at `s` on `piece`: the
/// path speed squared that the limits allow there, `b_max`, over twice the
/// path acceleration from rest, `b_max / (2 s̈_max)` (0 where the tangent
/// vanishes).
fn rest_scale(curve: &PathCurve, limits: &MotionLimits, piece: usize, s: f64) -> f64 {
    let dof = curve.dof();
    let (mut q, mut d1, mut d2) = (vec![0.0; dof], vec![0.0; dof], vec![0.0; dof]);
    curve.eval_on(piece, s, &mut q, &mut d1, &mut d2);
    let mut b_max = f64::INFINITY;
    let mut sdd_max = f64::INFINITY;
    for j in 0..dof {
        let (v, a) = (limits.velocity[j], limits.acceleration[j]);
        if d1[j] != 0.0 {
            b_max = b_max.min(v * v / (d1[j] * d1[j]));
            sdd_max = sdd_max.min(a / d1[j].abs());
        }
        if d2[j] != 0.0 {
            b_max = b_max.min(a / d2[j].abs());
        }
    }
    let ell = b_max / (2.0 * sdd_max);
    if ell.is_finite() && ell > 0.0 {
        ell
    } else {
        0.0
    }
}

/// Joint-space length of each piece (3-point Gauss-Legendre on `|q'|`).
fn piece_lengths(curve: &PathCurve) -> Vec<f64> {
    let knots = curve.knots();
    let dof = curve.dof();
    let gl = [
        (0.5 - 0.5 * (0.6f64).sqrt(), 5.0 / 18.0),
        (0.5, 8.0 / 18.0),
        (0.5 + 0.5 * (0.6f64).sqrt(), 5.0 / 18.0),
    ];
    let (mut q, mut d1, mut d2) = (vec![0.0; dof], vec![0.0; dof], vec![0.0; dof]);
    (0..curve.pieces())
        .map(|p| {
            let h = knots[p + 1] - knots[p];
            gl.iter()
                .map(|&(x, w)| {
                    curve.eval_on(p, knots[p] + x * h, &mut q, &mut d1, &mut d2);
                    w * h * d1.iter().map(|v| v * v).sum::<f64>().sqrt()
                })
                .sum::<f64>()
                .max(1e-300)
        })
        .collect()
}

/// Splits `intervals` among pieces in proportion to `lengths`, at least two
/// each (largest-remainder rounding).
fn allocate(lengths: &[f64], intervals: usize) -> Vec<usize> {
    let pieces = lengths.len();
    let total: f64 = lengths.iter().sum();
    let spare = intervals - 2 * pieces;
    let ideal: Vec<f64> = lengths.iter().map(|l| l / total * spare as f64).collect();
    let mut count: Vec<usize> = ideal.iter().map(|x| 2 + x.floor() as usize).collect();
    let mut left = intervals - count.iter().sum::<usize>();
    let mut order: Vec<usize> = (0..pieces).collect();
    order.sort_by(|&a, &b| (ideal[b] - ideal[b].floor()).total_cmp(&(ideal[a] - ideal[a].floor())));
    for &p in order.iter().cycle() {
        if left == 0 {
            break;
        }
        count[p] += 1;
        left -= 1;
    }
    count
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

/// The refinement stops once a sweep raises no grid point's `b` by more than
/// this fraction (well below the duration's discretisation error).
const REFINE_CONVERGED: f64 = 1e-5;

/// Relative slack up to which a chain of polygon edges is replaced by its
/// chord ([`Polygon::supporting_rows`]): at most 0.1 % of `b` at the cut-off
/// vertices, measured 0.007 % of the duration on the benchmark paths.
const CHORD_TOLERANCE: f64 = 1e-3;

const BOX: f64 = 1e6;
const BOX_UPPER_0: i32 = -1;
const BOX_UPPER_1: i32 = -2;
const BOX_LOWER: i32 = -3;

/// A convex polygon in the plane `(x_k, x_{k+1})`, edges labelled with the
/// constraint that made them.
#[derive(Default)]
struct Polygon {
    vertices: Vec<[f64; 2]>,
    /// `labels[i]` is the edge from `vertices[i]` to `vertices[i + 1]`.
    labels: Vec<i32>,
    scratch_v: Vec<[f64; 2]>,
    scratch_l: Vec<i32>,
}

impl Polygon {
    fn reset(&mut self, size: f64) {
        self.vertices.clear();
        self.labels.clear();
        self.vertices
            .extend_from_slice(&[[0.0, 0.0], [size, 0.0], [size, size], [0.0, size]]);
        self.labels
            .extend_from_slice(&[BOX_LOWER, BOX_UPPER_0, BOX_UPPER_1, BOX_LOWER]);
    }

    /// The rows that describe the polygon's upper boundary: each edge's own
    /// constraint, except that a chain of edges whose inner vertices stick
    /// out of the chord between its ends by at most `eps` (relative: `n ·
    /// v ≤ 1 + eps` for the chord `n · x ≤ 1`) is replaced by that chord. The
    /// chord cuts off only a sliver, so the result is a subset of the polygon.
    /// Edges on the axes (`x ≥ 0`) give no row (the cones imply them).
    fn supporting_rows(&self, planes: &[[f64; 2]], eps: f64, out: &mut Vec<[f64; 2]>) {
        let nv = self.vertices.len();
        let Some(start) = self.labels.iter().position(|&l| l == BOX_LOWER) else {
            return;
        };
        let plane = |label: i32| -> Option<[f64; 2]> {
            match label {
                BOX_UPPER_0 => Some([1.0 / BOX, 0.0]),
                BOX_UPPER_1 => Some([0.0, 1.0 / BOX]),
                l if l >= 0 => Some(planes[l as usize]),
                _ => None,
            }
        };
        // Edges in boundary order, starting after an axis edge.
        let edge = |i: usize| (start + 1 + i) % nv;
        let mut i = 0;
        while i < nv {
            let e = edge(i);
            let Some(n) = plane(self.labels[e]) else {
                i += 1;
                continue;
            };
            let a = self.vertices[e];
            // Extend the chord from vertex `a` over as many edges as allowed.
            let mut best = (i, n);
            let mut j = i + 1;
            while j < nv && plane(self.labels[edge(j)]).is_some() {
                let b = self.vertices[(edge(j) + 1) % nv];
                let det = a[0] * b[1] - a[1] * b[0];
                if det.abs() < 1e-12 * (a[0].abs() + a[1].abs()) * (b[0].abs() + b[1].abs()) {
                    break;
                }
                let c = [(b[1] - a[1]) / det, (a[0] - b[0]) / det];
                let ok = (i + 1..=j).all(|t| {
                    let v = self.vertices[edge(t)];
                    c[0] * v[0] + c[1] * v[1] <= 1.0 + eps
                });
                if !ok {
                    break;
                }
                best = (j, c);
                j += 1;
            }
            out.push(best.1);
            i = best.0 + 1;
        }
    }

    /// Intersects with `n · x ≤ 1` (Sutherland–Hodgman), labelling the new
    /// edge `label`.
    fn clip(&mut self, n: [f64; 2], label: i32) {
        let nv = self.vertices.len();
        if nv == 0 {
            return;
        }
        let f = |p: [f64; 2]| n[0] * p[0] + n[1] * p[1] - 1.0;
        if self.vertices.iter().all(|&p| f(p) <= 0.0) {
            return;
        }
        self.scratch_v.clear();
        self.scratch_l.clear();
        for i in 0..nv {
            let p = self.vertices[i];
            let qv = self.vertices[(i + 1) % nv];
            let lab = self.labels[i];
            let (fp, fq) = (f(p), f(qv));
            let cut = |t: f64| [p[0] + t * (qv[0] - p[0]), p[1] + t * (qv[1] - p[1])];
            if fp <= 0.0 {
                self.scratch_v.push(p);
                self.scratch_l.push(lab);
                if fq > 0.0 {
                    self.scratch_v.push(cut(fp / (fp - fq)));
                    self.scratch_l.push(label);
                }
            } else if fq <= 0.0 {
                self.scratch_v.push(cut(fp / (fp - fq)));
                self.scratch_l.push(lab);
            }
        }
        std::mem::swap(&mut self.vertices, &mut self.scratch_v);
        std::mem::swap(&mut self.labels, &mut self.scratch_l);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn polygon_keeps_only_supporting_constraints() {
        let mut p = Polygon::default();
        p.reset(10.0);
        p.clip([1.0, 0.0], 0); // x0 ≤ 1
        p.clip([0.5, 0.0], 1); // x0 ≤ 2: redundant
        p.clip([0.0, 1.0], 2); // x1 ≤ 1
        p.clip([0.6, 0.6], 3); // x0 + x1 ≤ 1.67: cuts the corner
        p.clip([0.1, 0.1], 4); // redundant
        let mut used = p.labels.clone();
        used.sort_unstable();
        used.dedup();
        assert_eq!(used, vec![BOX_LOWER, 0, 2, 3]);
    }

    #[test]
    fn grid_contains_every_knot_and_two_intervals_per_piece() {
        let w: Vec<Vec<f64>> = (0..6).map(|i| vec![i as f64, (i * i) as f64]).collect();
        let c = PathCurve::not_a_knot(&w).unwrap();
        let (g, pieces) = build_grid(&c, &MotionLimits::uniform(2, 1.0, 2.0), 4);
        assert_eq!(g.len(), 11);
        for k in c.knots() {
            assert!(g.iter().any(|x| (x - k).abs() < 1e-15));
        }
        for (i, &p) in pieces.iter().enumerate() {
            assert!(g[i] >= c.knots()[p] - 1e-15 && g[i + 1] <= c.knots()[p + 1] + 1e-15);
        }
        let (g, _) = build_grid(&c, &MotionLimits::uniform(2, 1.0, 2.0), 101);
        assert_eq!(g.len(), 101);
    }
}
