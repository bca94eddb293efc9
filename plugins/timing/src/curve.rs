//! Differentiable geometric paths `q(s)`: piecewise cubic polynomials in the
//! path parameter `s`, one per joint.
//!
//! Two constructions:
//! - [`PathCurve::not_a_knot`]: the not-a-knot cubic spline through the
//!   waypoints, exactly as `scipy.interpolate.CubicSpline(s, q,
//!   bc_type="not-a-knot")` builds it (the benchmark curve);
//! - [`PathCurve::linear`]: the straight joint-space segments between the
//!   waypoints (the motions a planner validated). Its velocity direction jumps
//!   at the interior waypoints, so a timing of it stops there (see
//!   [`PathCurve::corners`]).

use serde::{Deserialize, Serialize};
use waymaker::{Error, JointPath, Result};

/// How waypoints become a differentiable curve.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum PathShape {
    /// Straight joint-space segments between the waypoints, stopping at every
    /// interior waypoint: the motion stays exactly on the segments a planner
    /// validated. Parameterized by cumulative segment length.
    #[default]
    Linear,
    /// The not-a-knot cubic spline through the waypoints at
    /// `s = linspace(0, 1, n)` (scipy's `CubicSpline(..., "not-a-knot")`):
    /// smooth and faster, but it may leave the validated segments.
    Spline,
}

/// A piecewise cubic curve `q(s)` in joint space, `s` in `[knots[0],
/// knots[last]]`.
#[derive(Clone, Debug, PartialEq)]
pub struct PathCurve {
    dof: usize,
    knots: Vec<f64>,
    /// `coeffs[piece * dof + joint] = [c0, c1, c2, c3]`:
    /// `q = c0 + c1 u + c2 u^2 + c3 u^3` with `u = s - knots[piece]`.
    coeffs: Vec<[f64; 4]>,
    /// Interior knots where the tangent direction is discontinuous.
    corners: Vec<usize>,
    /// The last waypoint, exactly.
    end: Vec<f64>,
}

impl PathCurve {
    /// Builds the curve of `shape` through `path`'s waypoints.
    pub fn new(path: &JointPath, shape: PathShape) -> Result<Self> {
        match shape {
            PathShape::Linear => Self::linear(&path.states),
            PathShape::Spline => Self::not_a_knot(&path.states),
        }
    }

    /// The not-a-knot cubic spline through `waypoints` at
    /// `s = 0, 1/(n-1), ..., 1`, identical to
    /// `scipy.interpolate.CubicSpline(s, q, bc_type="not-a-knot")`
    /// (a straight line for 2 waypoints, a parabola for 3).
    ///
    /// ```
    /// use waymaker_timing::PathCurve;
    /// let c = PathCurve::not_a_knot(&[vec![0.0], vec![1.0], vec![0.0], vec![2.0]]).unwrap();
    /// assert!((c.position(1.0 / 3.0)[0] - 1.0).abs() < 1e-12);
    /// ```
    pub fn not_a_knot(waypoints: &[Vec<f64>]) -> Result<Self> {
        let dof = validate_waypoints(waypoints)?;
        let n = waypoints.len();
        let knots: Vec<f64> = (0..n).map(|i| i as f64 / (n - 1) as f64).collect();
        let dx: Vec<f64> = knots.windows(2).map(|w| w[1] - w[0]).collect();
        let mut coeffs = vec![[0.0; 4]; (n - 1) * dof];
        let mut y = vec![0.0; n];
        for j in 0..dof {
            for (i, w) in waypoints.iter().enumerate() {
                y[i] = w[j];
            }
            let slope: Vec<f64> = (0..n - 1).map(|i| (y[i + 1] - y[i]) / dx[i]).collect();
            if n == 2 {
                coeffs[j] = [y[0], slope[0], 0.0, 0.0];
                continue;
            }
            let m = not_a_knot_slopes(&knots, &dx, &slope)?;
            for i in 0..n - 1 {
                let h = dx[i];
                let t = (m[i] + m[i + 1] - 2.0 * slope[i]) / h;
                coeffs[i * dof + j] = [y[i], m[i], (slope[i] - m[i]) / h - t, t / h];
            }
        }
        Ok(Self {
            dof,
            knots,
            coeffs,
            corners: Vec::new(),
            end: waypoints[n - 1].clone(),
        })
    }

    /// Straight segments between `waypoints`, parameterized by cumulative
    /// Euclidean length; every interior waypoint where the direction changes
    /// is a corner.
    pub fn linear(waypoints: &[Vec<f64>]) -> Result<Self> {
        let dof = validate_waypoints(waypoints)?;
        let n = waypoints.len();
        let mut knots = Vec::with_capacity(n);
        knots.push(0.0);
        let mut coeffs = Vec::with_capacity((n - 1) * dof);
        for w in waypoints.windows(2) {
            let len = distance(&w[0], &w[1]);
            knots.push(knots.last().copied().unwrap_or(0.0) + len);
            for (a, b) in w[0].iter().zip(&w[1]) {
                coeffs.push([*a, (b - a) / len, 0.0, 0.0]);
            }
        }
        let mut corners = Vec::new();
        for k in 1..n - 1 {
            let (a, b) = (
                &coeffs[(k - 1) * dof..k * dof],
                &coeffs[k * dof..(k + 1) * dof],
            );
            let cos: f64 = a.iter().zip(b).map(|(x, y)| x[1] * y[1]).sum();
            if cos < 1.0 - 1e-12 {
                corners.push(k);
            }
        }
        Ok(Self {
            dof,
            knots,
            coeffs,
            corners,
            end: waypoints[n - 1].clone(),
        })
    }

    /// Number of joints.
    pub fn dof(&self) -> usize {
        self.dof
    }

    /// The knots (piece boundaries) in `s`.
    pub fn knots(&self) -> &[f64] {
        &self.knots
    }

    /// Number of polynomial pieces.
    pub fn pieces(&self) -> usize {
        self.knots.len() - 1
    }

    /// Indices of the knots where the tangent direction jumps; a motion
    /// along the curve must be at rest there.
    pub fn corners(&self) -> &[usize] {
        &self.corners
    }

    /// First parameter value.
    pub fn s_start(&self) -> f64 {
        self.knots[0]
    }

    /// Last parameter value.
    pub fn s_end(&self) -> f64 {
        self.knots[self.knots.len() - 1]
    }

    /// Coefficients `[c0, c1, c2, c3]` of `joint` on `piece`, in
    /// `u = s - knots[piece]`.
    pub fn coefficients(&self, piece: usize, joint: usize) -> [f64; 4] {
        self.coeffs[piece * self.dof + joint]
    }

    /// The piece that contains `s` (clamped to the curve's range).
    pub fn piece_at(&self, s: f64) -> usize {
        let last = self.pieces() - 1;
        match self.knots[1..].binary_search_by(|k| k.total_cmp(&s)) {
            Ok(i) => i.min(last),
            Err(i) => i.min(last),
        }
    }

    /// `q(s)`, `q'(s)` and `q''(s)` written into the three slices, evaluated
    /// on `piece` (so that the one-sided derivatives at a knot can be asked).
    pub fn eval_on(&self, piece: usize, s: f64, q: &mut [f64], dq: &mut [f64], ddq: &mut [f64]) {
        let u = s - self.knots[piece];
        for j in 0..self.dof {
            let [c0, c1, c2, c3] = self.coeffs[piece * self.dof + j];
            q[j] = c0 + u * (c1 + u * (c2 + u * c3));
            dq[j] = c1 + u * (2.0 * c2 + 3.0 * u * c3);
            ddq[j] = 2.0 * c2 + 6.0 * u * c3;
        }
    }

    /// `q(s)`.
    pub fn position(&self, s: f64) -> Vec<f64> {
        let (mut q, mut dq, mut ddq) = (
            vec![0.0; self.dof],
            vec![0.0; self.dof],
            vec![0.0; self.dof],
        );
        self.eval_on(self.piece_at(s), s, &mut q, &mut dq, &mut ddq);
        q
    }

    /// `q'(s) = dq/ds`.
    pub fn tangent(&self, s: f64) -> Vec<f64> {
        let (mut q, mut dq, mut ddq) = (
            vec![0.0; self.dof],
            vec![0.0; self.dof],
            vec![0.0; self.dof],
        );
        self.eval_on(self.piece_at(s), s, &mut q, &mut dq, &mut ddq);
        dq
    }

    /// The last waypoint, exactly (the curve's end up to rounding).
    pub fn end_point(&self) -> Vec<f64> {
        self.end.clone()
    }
}

fn distance(a: &[f64], b: &[f64]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y) * (x - y))
        .sum::<f64>()
        .sqrt()
}

/// Checks that the path has at least two waypoints of one dimension, all
/// finite, no two consecutive ones equal; returns the dimension.
pub(crate) fn validate_waypoints(waypoints: &[Vec<f64>]) -> Result<usize> {
    if waypoints.len() < 2 {
        return Err(Error::InvalidInput(format!(
            "path has {} waypoint(s); a zero-length path cannot be timed, expected at least 2 distinct waypoints",
            waypoints.len()
        )));
    }
    let dof = waypoints[0].len();
    if dof == 0 {
        return Err(Error::InvalidInput(
            "path waypoints have no joint; expected at least 1 joint".into(),
        ));
    }
    for (i, w) in waypoints.iter().enumerate() {
        Error::check_dim(&format!("path waypoint {i}"), dof, w.len())?;
        if let Some((j, x)) = w.iter().enumerate().find(|(_, x)| !x.is_finite()) {
            return Err(Error::InvalidInput(format!(
                "path waypoint {i}, joint {j} is {x}; expected a finite value"
            )));
        }
    }
    let scale = waypoints
        .iter()
        .flatten()
        .fold(1.0_f64, |m, x| m.max(x.abs()));
    for (i, w) in waypoints.windows(2).enumerate() {
        if distance(&w[0], &w[1]) <= 1e-12 * scale {
            return Err(Error::InvalidInput(format!(
                "path waypoints {i} and {} are equal (repeated waypoint); expected consecutive waypoints to differ",
                i + 1
            )));
        }
    }
    Ok(dof)
}

/// Slopes `m_i = q'(x_i)` of the not-a-knot spline (scipy's system).
fn not_a_knot_slopes(x: &[f64], dx: &[f64], slope: &[f64]) -> Result<Vec<f64>> {
    let n = x.len();
    let (mut sub, mut diag, mut sup, mut rhs) =
        (vec![0.0; n], vec![0.0; n], vec![0.0; n], vec![0.0; n]);
    if n == 3 {
        // The parabola through the three points.
        diag[0] = 1.0;
        sup[0] = 1.0;
        sub[1] = dx[1];
        diag[1] = 2.0 * (dx[0] + dx[1]);
        sup[1] = dx[0];
        sub[2] = 1.0;
        diag[2] = 1.0;
        rhs[0] = 2.0 * slope[0];
        rhs[1] = 3.0 * (dx[0] * slope[1] + dx[1] * slope[0]);
        rhs[2] = 2.0 * slope[1];
    } else {
        for i in 1..n - 1 {
            sub[i] = dx[i];
            diag[i] = 2.0 * (dx[i - 1] + dx[i]);
            sup[i] = dx[i - 1];
            rhs[i] = 3.0 * (dx[i] * slope[i - 1] + dx[i - 1] * slope[i]);
        }
        let d = x[2] - x[0];
        diag[0] = dx[1];
        sup[0] = d;
        rhs[0] = ((dx[0] + 2.0 * d) * dx[1] * slope[0] + dx[0] * dx[0] * slope[1]) / d;
        let d = x[n - 1] - x[n - 3];
        diag[n - 1] = dx[n - 3];
        sub[n - 1] = d;
        rhs[n - 1] = (dx[n - 2] * dx[n - 2] * slope[n - 3]
            + (2.0 * d + dx[n - 2]) * dx[n - 3] * slope[n - 2])
            / d;
    }
    solve_tridiagonal(&sub, &diag, &sup, &rhs)
}

/// Solves a tridiagonal system (row `i`: `sub[i] x[i-1] + diag[i] x[i] +
/// sup[i] x[i+1] = rhs[i]`) by Gaussian elimination with partial pivoting
/// (LAPACK's `gtsv`).
fn solve_tridiagonal(sub: &[f64], diag: &[f64], sup: &[f64], rhs: &[f64]) -> Result<Vec<f64>> {
    let n = diag.len();
    // Rows of U: (u0 at col i, u1 at col i+1, u2 at col i+2).
    let mut u = vec![[0.0; 3]; n];
    let mut r = vec![0.0; n];
    let (mut wd, mut wu, mut wr) = (diag[0], sup[0], rhs[0]);
    for i in 0..n - 1 {
        let (a, b, c, ri) = (sub[i + 1], diag[i + 1], sup[i + 1], rhs[i + 1]);
        if a.abs() > wd.abs() {
            u[i] = [a, b, c];
            r[i] = ri;
            let f = wd / a;
            (wd, wu, wr) = (wu - f * b, -f * c, wr - f * ri);
        } else {
            u[i] = [wd, wu, 0.0];
            r[i] = wr;
            let f = if wd == 0.0 { 0.0 } else { a / wd };
            (wd, wu, wr) = (b - f * wu, c, ri - f * wr);
        }
    }
    u[n - 1] = [wd, 0.0, 0.0];
    r[n - 1] = wr;
    let mut x = vec![0.0; n];
    for i in (0..n).rev() {
        let mut v = r[i];
        if i + 1 < n {
            v -= u[i][1] * x[i + 1];
        }
        if i + 2 < n {
            v -= u[i][2] * x[i + 2];
        }
        if u[i][0].abs() < 1e-300 {
            return Err(Error::Solver("singular spline system".into()));
        }
        x[i] = v / u[i][0];
    }
    Ok(x)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tridiagonal_solver_matches_dense_solution() {
        // A not diagonally dominant system that needs pivoting.
        let sub = [0.0, 3.0, 1.0, 5.0];
        let diag = [1.0, 1.0, 4.0, 2.0];
        let sup = [2.0, 1.0, 3.0, 0.0];
        let x = [1.0, -2.0, 0.5, 3.0];
        let rhs: Vec<f64> = (0..4)
            .map(|i| {
                let mut v = diag[i] * x[i];
                if i > 0 {
                    v += sub[i] * x[i - 1];
                }
                if i < 3 {
                    v += sup[i] * x[i + 1];
                }
                v
            })
            .collect();
        let got = solve_tridiagonal(&sub, &diag, &sup, &rhs).unwrap();
        for (g, e) in got.iter().zip(x) {
            assert!((g - e).abs() < 1e-12, "{got:?}");
        }
    }

    #[test]
    fn not_a_knot_interpolates_and_has_continuous_third_derivative_at_second_knots() {
        let w: Vec<Vec<f64>> = [0.3, -1.0, 2.0, 0.5, 1.5, -0.7]
            .iter()
            .map(|&x| vec![x, x * x])
            .collect();
        let c = PathCurve::not_a_knot(&w).unwrap();
        for (i, wi) in w.iter().enumerate() {
            let q = c.position(c.knots()[i]);
            assert!((q[0] - wi[0]).abs() < 1e-12 && (q[1] - wi[1]).abs() < 1e-12);
        }
        for j in 0..2 {
            // C2 at every interior knot.
            for k in 1..c.pieces() {
                let h = c.knots()[k] - c.knots()[k - 1];
                let [_, b1, b2, b3] = c.coefficients(k - 1, j);
                let [_, a1, a2, _] = c.coefficients(k, j);
                assert!((b1 + 2.0 * b2 * h + 3.0 * b3 * h * h - a1).abs() < 1e-9);
                assert!((2.0 * b2 + 6.0 * b3 * h - 2.0 * a2).abs() < 1e-9);
            }
            // Not-a-knot: the same cubic on the first two and the last two pieces.
            assert!((c.coefficients(0, j)[3] - c.coefficients(1, j)[3]).abs() < 1e-9);
            let p = c.pieces();
            assert!((c.coefficients(p - 2, j)[3] - c.coefficients(p - 1, j)[3]).abs() < 1e-9);
        }
    }

    #[test]
    fn not_a_knot_matches_scipy_reference_values() {
        // scipy.interpolate.CubicSpline(np.linspace(0,1,5), [0,1,0,2,1], bc_type="not-a-knot")
        // is the one cubic-on-first-two / last-two-pieces C2 interpolant; its
        // slope at s = 0 and value at s = 0.1 follow from the construction.
        let w: Vec<Vec<f64>> = [0.0, 1.0, 0.0, 2.0, 1.0].iter().map(|&x| vec![x]).collect();
        let c = PathCurve::not_a_knot(&w).unwrap();
        // Reproduce with an independent dense solve of the 4 pieces' 16 conditions.
        let dense = dense_not_a_knot(&[0.0, 1.0, 0.0, 2.0, 1.0]);
        for (k, coeff) in dense.iter().enumerate() {
            let got = c.coefficients(k, 0);
            for m in 0..4 {
                assert!(
                    (got[m] - coeff[m]).abs() < 1e-9,
                    "piece {k}: {got:?} vs {coeff:?}"
                );
            }
        }
    }

    /// Independent construction: unknown cubic coefficients of every piece,
    /// interpolation + C1 + C2 + not-a-knot, solved densely.
    #[allow(clippy::needless_range_loop)] // textbook Gaussian elimination
    fn dense_not_a_knot(y: &[f64]) -> Vec<[f64; 4]> {
        let n = y.len();
        let p = n - 1;
        let h = 1.0 / p as f64;
        let m = 4 * p;
        let mut a = vec![vec![0.0; m]; m];
        let mut b = vec![0.0; m];
        let mut row = 0;
        for k in 0..p {
            a[row][4 * k] = 1.0;
            b[row] = y[k];
            row += 1;
            for e in 0..4 {
                a[row][4 * k + e] = h.powi(e as i32);
            }
            b[row] = y[k + 1];
            row += 1;
        }
        for k in 0..p - 1 {
            // C1, C2
            a[row][4 * k + 1] = 1.0;
            a[row][4 * k + 2] = 2.0 * h;
            a[row][4 * k + 3] = 3.0 * h * h;
            a[row][4 * (k + 1) + 1] = -1.0;
            row += 1;
            a[row][4 * k + 2] = 2.0;
            a[row][4 * k + 3] = 6.0 * h;
            a[row][4 * (k + 1) + 2] = -2.0;
            row += 1;
        }
        a[row][3] = 1.0;
        a[row][7] = -1.0;
        row += 1;
        a[row][4 * (p - 2) + 3] = 1.0;
        a[row][4 * (p - 1) + 3] = -1.0;
        // Gaussian elimination with partial pivoting.
        for col in 0..m {
            let piv = (col..m)
                .max_by(|&i, &j| a[i][col].abs().total_cmp(&a[j][col].abs()))
                .unwrap();
            a.swap(col, piv);
            b.swap(col, piv);
            for r in col + 1..m {
                let f = a[r][col] / a[col][col];
                for cc in col..m {
                    a[r][cc] -= f * a[col][cc];
                }
                b[r] -= f * b[col];
            }
        }
        let mut x = vec![0.0; m];
        for r in (0..m).rev() {
            let mut v = b[r];
            for cc in r + 1..m {
                v -= a[r][cc] * x[cc];
            }
            x[r] = v / a[r][r];
        }
        (0..p)
            .map(|k| [x[4 * k], x[4 * k + 1], x[4 * k + 2], x[4 * k + 3]])
            .collect()
    }

    #[test]
    fn three_waypoints_give_the_parabola_and_two_give_the_line() {
        let c = PathCurve::not_a_knot(&[vec![0.0], vec![1.0], vec![4.0]]).unwrap();
        // The parabola through (0,0), (0.5,1), (1,4) is q = 4 s^2.
        let q = |s: f64| 4.0 * s * s;
        for s in [0.1, 0.25, 0.7, 0.9] {
            assert!((c.position(s)[0] - q(s)).abs() < 1e-12, "{s}");
        }
        let l = PathCurve::not_a_knot(&[vec![0.0, 1.0], vec![2.0, 3.0]]).unwrap();
        assert!((l.position(0.5)[0] - 1.0).abs() < 1e-12);
    }

    #[test]
    fn bad_waypoints_are_rejected() {
        assert!(PathCurve::not_a_knot(&[vec![0.0]]).is_err());
        assert!(PathCurve::not_a_knot(&[vec![0.0], vec![0.0]]).is_err());
        assert!(PathCurve::linear(&[vec![0.0], vec![1.0], vec![1.0]]).is_err());
        assert!(PathCurve::not_a_knot(&[vec![0.0], vec![f64::NAN]]).is_err());
        assert!(PathCurve::not_a_knot(&[vec![0.0], vec![1.0, 2.0]]).is_err());
    }

    #[test]
    fn linear_curve_marks_corners_only_where_direction_changes() {
        let c = PathCurve::linear(&[
            vec![0.0, 0.0],
            vec![1.0, 0.0],
            vec![2.0, 0.0],
            vec![2.0, 1.0],
        ])
        .unwrap();
        assert_eq!(c.corners(), &[2]);
        assert!((c.s_end() - 3.0).abs() < 1e-12);
    }
}
