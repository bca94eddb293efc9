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

mod grid;
mod half_planes;
mod polygon;
mod program;
mod refine;

use serde::{Deserialize, Serialize};
use waymaker::error::require_positive_input;
use waymaker::{Error, MotionLimits, Result};

use crate::curve::PathCurve;
use crate::timed::TimedPath;
use grid::build_grid;
use half_planes::GridHalfPlanes;
use polygon::simplified_rows;
use program::solve_program;
use refine::refine;

/// Settings of the time-optimal parameterization.
///
/// The defaults (`N = 40` program points, refined on a grid `F = 12` times
/// finer, gap tolerance `1e-3`) were chosen on the measured trade-off
/// between `N` and `F` in `docs/results.md` (time parameterization).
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
    /// benchmark and random paths of `docs/results.md`). Default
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
/// keeps every duration on the benchmark paths and on 200 random paths of
/// the same kind within 0.09 % of the 2000-point program (the trade-off
/// table in `docs/results.md`).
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
    let fixed = rest_points(curve, &grid);
    let sigma = speed_scale(curve, limits, &grid, &piece_of);

    // The limits in x = b / σ, simplified per interval, and the program.
    let planes = GridHalfPlanes::new(curve, limits, sigma, &grid, &piece_of);
    let rows = simplified_rows(&planes, &fixed)?;
    let total_s: f64 = curve.s_end() - curve.s_start();
    let (mut x, iterations) = solve_program(&rows, &fixed, &grid, total_s, settings)?;

    // Remove what the solver's tolerance left: scale b so that every kept
    // constraint holds exactly (uniform time scaling keeps feasibility).
    // Checked against every constraint, not only the kept ones.
    let worst = planes.largest_load(&x);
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
        linear_rows_before: planes.len(),
        iterations,
        refine_sweeps: sweeps_done,
        rescale,
    };
    let timed = TimedPath::new(curve.clone(), grid, b)?;
    Ok((timed, stats))
}

/// The grid points where `b` is fixed to 0: the ends and the corners.
fn rest_points(curve: &PathCurve, grid: &[f64]) -> Vec<bool> {
    let m = grid.len() - 1;
    let mut fixed = vec![false; m + 1];
    fixed[0] = true;
    fixed[m] = true;
    for &c in curve.corners() {
        let s = curve.knots()[c];
        if let Ok(k) = grid.binary_search_by(|x| x.total_cmp(&s)) {
            fixed[k] = true;
        }
    }
    fixed
}

/// The scale `σ` of the program's variables `x = b / σ`: the median over
/// the grid points of the largest `b` the velocity limits allow there, so
/// that the program is well scaled.
fn speed_scale(curve: &PathCurve, limits: &MotionLimits, grid: &[f64], piece_of: &[usize]) -> f64 {
    let dof = curve.dof();
    let m = grid.len() - 1;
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
    if finite.is_empty() {
        1.0
    } else {
        finite[finite.len() / 2]
    }
}
