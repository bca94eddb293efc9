//! Refinement of the program's solution on a finer grid by exact coordinate
//! ascent: every grid point's path speed is raised to the largest value the
//! constraints of its two intervals allow, in forward and backward sweeps.

use waymaker::MotionLimits;

use super::half_planes::GridHalfPlanes;
use crate::curve::PathCurve;

/// The refinement stops once a sweep raises no grid point's `b` by more than
/// this fraction (well below the duration's discretisation error).
const REFINE_CONVERGED: f64 = 1e-5;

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
pub(super) fn refine(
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
    let planes = GridHalfPlanes::new(curve, limits, sigma, &fg, &fpiece);
    // Each constraint n · (x_k, x_{k+1}) ≤ 1 of interval k, written as an
    // upper bound on one end given the other: x_k ≤ a − c x_{k+1} where
    // n_0 > 0 (`to_left`), x_{k+1} ≤ a − c x_k where n_1 > 0 (`to_right`).
    // A constraint with a coefficient ≤ 0 only loosens as that end rises,
    // so it never limits the ascent (the start is feasible).
    let mut to_left = Bounds::with_capacity(mf, 6 * dof * mf);
    let mut to_right = Bounds::with_capacity(mf, 6 * dof * mf);
    for k in 0..mf {
        for n in planes.of_interval(k) {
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
    let worst = planes.largest_load(&fx);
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
