//! The motion limits on one grid interval as half-planes in the plane of its
//! two end variables `(x_k, x_{k+1})`, `x = b / σ`: bounds on the Bernstein
//! coefficients of each joint's acceleration and squared velocity, which
//! hold on the whole continuous motion.

use waymaker::MotionLimits;

use crate::curve::PathCurve;

/// The half-planes of every interval of a grid, stored flat in interval
/// order.
pub(super) struct GridHalfPlanes {
    planes: Vec<[f64; 2]>,
    offsets: Vec<usize>,
}

impl GridHalfPlanes {
    /// The half-planes of every interval `[grid[k], grid[k + 1]]` (on curve
    /// piece `piece_of[k]`), in `x = b / sigma`.
    pub(super) fn new(
        curve: &PathCurve,
        limits: &MotionLimits,
        sigma: f64,
        grid: &[f64],
        piece_of: &[usize],
    ) -> Self {
        let m = grid.len() - 1;
        let dof = curve.dof();
        let mut scratch = EvalScratch::new(dof);
        let mut planes = Vec::with_capacity(9 * dof * m);
        let mut offsets = Vec::with_capacity(m + 1);
        offsets.push(0);
        for k in 0..m {
            interval_half_planes(
                curve,
                piece_of[k],
                grid[k],
                grid[k + 1],
                limits,
                sigma,
                1,
                &mut scratch,
                &mut planes,
            );
            offsets.push(planes.len());
        }
        Self { planes, offsets }
    }

    /// Number of grid intervals.
    pub(super) fn intervals(&self) -> usize {
        self.offsets.len() - 1
    }

    /// Number of half-planes over all intervals.
    pub(super) fn len(&self) -> usize {
        self.planes.len()
    }

    /// The half-planes of interval `k`.
    pub(super) fn of_interval(&self, k: usize) -> &[[f64; 2]] {
        &self.planes[self.offsets[k]..self.offsets[k + 1]]
    }

    /// The largest `n · (x_k, x_{k+1})` over every half-plane: at most 1
    /// exactly when `x` meets every limit.
    pub(super) fn largest_load(&self, x: &[f64]) -> f64 {
        let mut worst = 0.0_f64;
        for k in 0..self.intervals() {
            for n in self.of_interval(k) {
                worst = worst.max(n[0] * x[k] + n[1] * x[k + 1]);
            }
        }
        worst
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
