//! Trapezoidal (bang-coast-bang) timing of straight segments, stopping at
//! every waypoint: the closed-form optimum for each segment, in microseconds.

use waymaker::{MotionLimits, Result};

use crate::curve::PathCurve;
use crate::timed::TimedPath;

/// Path-parameter limits of a straight segment with unit direction `dir`:
/// `(ṡ_max, s̈_max)` such that every joint stays within `limits`.
pub fn segment_limits(dir: &[f64], limits: &MotionLimits) -> (f64, f64) {
    let mut v = f64::INFINITY;
    let mut a = f64::INFINITY;
    for (j, d) in dir.iter().enumerate() {
        if d.abs() > 0.0 {
            v = v.min(limits.velocity[j] / d.abs());
            a = a.min(limits.acceleration[j] / d.abs());
        }
    }
    (v, a)
}

/// Closed-form duration of a rest-to-rest move of length `length` with path
/// speed limit `v` and path acceleration limit `a`: bang-coast-bang when the
/// speed limit is reached, bang-bang otherwise.
///
/// ```
/// // 1 m at 1 m/s, 2 m/s²: accelerate 0.5 s, coast 0.5 s, brake 0.5 s.
/// assert!((waymaker_timing::trapezoidal::rest_to_rest_duration(1.0, 1.0, 2.0) - 1.5).abs() < 1e-12);
/// ```
pub fn rest_to_rest_duration(length: f64, v: f64, a: f64) -> f64 {
    if length * a >= v * v {
        length / v + v / a
    } else {
        2.0 * (length / a).sqrt()
    }
}

/// Times the straight segments of `curve` (a [`PathCurve::linear`]) with a
/// trapezoidal profile each, at rest at every waypoint.
pub fn time_linear(curve: &PathCurve, limits: &MotionLimits) -> Result<TimedPath> {
    limits.validate(curve.dof())?;
    let knots = curve.knots();
    let mut grid = vec![knots[0]];
    let mut b = vec![0.0];
    let dir: Vec<Vec<f64>> = (0..curve.pieces())
        .map(|p| {
            (0..curve.dof())
                .map(|j| curve.coefficients(p, j)[1])
                .collect()
        })
        .collect();
    for p in 0..curve.pieces() {
        let (s0, s1) = (knots[p], knots[p + 1]);
        let len = s1 - s0;
        let (v, a) = segment_limits(&dir[p], limits);
        let ramp = v * v / (2.0 * a);
        if 2.0 * ramp < len {
            grid.extend_from_slice(&[s0 + ramp, s1 - ramp, s1]);
            b.extend_from_slice(&[v * v, v * v, 0.0]);
        } else {
            grid.extend_from_slice(&[0.5 * (s0 + s1), s1]);
            b.extend_from_slice(&[a * len, 0.0]);
        }
    }
    TimedPath::new(curve.clone(), grid, b)
}

/// Samples at `dt` of the rest-to-rest trapezoid along the straight segment
/// `from -> to`: the time-optimal motion of one segment under per-joint
/// velocity and acceleration limits, so TOPP's answer too.
pub fn straight_line_samples(
    from: &[f64],
    to: &[f64],
    limits: &MotionLimits,
    dt: f64,
) -> Result<usize> {
    limits.validate(from.len())?;
    waymaker::Error::check_dim("straight_line_samples to", from.len(), to.len())?;
    let length = waymaker::space::distance(from, to);
    if length == 0.0 {
        return Ok(1);
    }
    let dir: Vec<f64> = to.iter().zip(from).map(|(b, a)| (b - a) / length).collect();
    let (v, a) = segment_limits(&dir, limits);
    Ok(crate::timed::sample_count(
        rest_to_rest_duration(length, v, a),
        dt,
    ))
}
