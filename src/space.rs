//! Joint space: limits, distance and interpolation.

use serde::{Deserialize, Serialize};

use crate::{Error, Result};

/// Inclusive per-joint position limits `[lower, upper]`.
///
/// ```
/// let limits = waymaker::JointLimits::new(vec![(-1.0, 1.0), (-2.0, 2.0)]).unwrap();
/// assert!(limits.contains(&[1.0, -2.0]));
/// assert_eq!(limits.clamp(&[3.0, 0.5]), vec![1.0, 0.5]);
/// ```
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct JointLimits {
    bounds: Vec<(f64, f64)>,
}

impl JointLimits {
    /// Limits from `(lower, upper)` pairs; each pair must be finite with
    /// `lower <= upper`.
    pub fn new(bounds: Vec<(f64, f64)>) -> Result<Self> {
        for (i, &(lo, hi)) in bounds.iter().enumerate() {
            if !lo.is_finite() || !hi.is_finite() || lo > hi {
                return Err(Error::InvalidInput(format!(
                    "joint {i}: limits [{lo}, {hi}] must be finite with lower <= upper"
                )));
            }
        }
        Ok(Self { bounds })
    }

    /// Number of joints.
    pub fn dof(&self) -> usize {
        self.bounds.len()
    }

    /// The `(lower, upper)` pairs.
    pub fn bounds(&self) -> &[(f64, f64)] {
        &self.bounds
    }

    /// Lower limit of each joint.
    pub fn lower(&self) -> Vec<f64> {
        self.bounds.iter().map(|b| b.0).collect()
    }

    /// Upper limit of each joint.
    pub fn upper(&self) -> Vec<f64> {
        self.bounds.iter().map(|b| b.1).collect()
    }

    /// Whether every joint of `q` is inside its limits (inclusive).
    #[inline]
    pub fn contains(&self, q: &[f64]) -> bool {
        q.len() == self.bounds.len()
            && q.iter()
                .zip(&self.bounds)
                .all(|(&x, &(lo, hi))| x >= lo && x <= hi)
    }

    /// `q` clamped into the limits.
    pub fn clamp(&self, q: &[f64]) -> Vec<f64> {
        q.iter()
            .zip(&self.bounds)
            .map(|(&x, &(lo, hi))| x.clamp(lo, hi))
            .collect()
    }

    /// The longest distance between two states inside the limits (the
    /// diagonal of the box), as OMPL's `getMaximumExtent`.
    pub fn maximum_extent(&self) -> f64 {
        self.bounds
            .iter()
            .map(|&(lo, hi)| (hi - lo) * (hi - lo))
            .sum::<f64>()
            .sqrt()
    }
}

/// Euclidean distance between two joint states.
///
/// ```
/// assert_eq!(waymaker::space::distance(&[0.0, 0.0], &[3.0, 4.0]), 5.0);
/// ```
pub fn distance(a: &[f64], b: &[f64]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y) * (x - y))
        .sum::<f64>()
        .sqrt()
}

/// Linear interpolation `a + t (b - a)` written into `out`.
pub fn interpolate_into(a: &[f64], b: &[f64], t: f64, out: &mut [f64]) {
    for ((o, x), y) in out.iter_mut().zip(a).zip(b) {
        *o = x + t * (y - x);
    }
}

/// Linear interpolation `a + t (b - a)`.
///
/// ```
/// assert_eq!(waymaker::space::interpolate(&[0.0], &[2.0], 0.25), vec![0.5]);
/// ```
pub fn interpolate(a: &[f64], b: &[f64], t: f64) -> Vec<f64> {
    let mut out = vec![0.0; a.len()];
    interpolate_into(a, b, t, &mut out);
    out
}

/// L-infinity norm, the paper's `||a||_inf`.
///
/// ```
/// assert_eq!(waymaker::space::linf_norm(&[0.1, -0.4, 0.2]), 0.4);
/// ```
pub fn linf_norm(a: &[f64]) -> f64 {
    a.iter().fold(0.0, |m, x| m.max(x.abs()))
}
