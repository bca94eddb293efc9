//! Geometric paths in joint space.

use serde::{Deserialize, Serialize};

use crate::space::distance;

/// Sum of the Euclidean lengths of the segments between consecutive
/// `states` (what [`JointPath::length`] measures, without owning a path).
///
/// ```
/// assert_eq!(waymaker::path::polyline_length(&[vec![0.0, 0.0], vec![3.0, 4.0]]), 5.0);
/// ```
pub fn polyline_length(states: &[Vec<f64>]) -> f64 {
    states.windows(2).map(|w| distance(&w[0], &w[1])).sum()
}

/// A sequence of joint states; consecutive pairs are straight joint-space
/// segments.
///
/// ```
/// let p = waymaker::JointPath::new(vec![vec![0.0, 0.0], vec![3.0, 4.0], vec![3.0, 5.0]]);
/// assert_eq!(p.length(), 6.0);
/// ```
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct JointPath {
    /// The waypoints, start first.
    pub states: Vec<Vec<f64>>,
}

impl JointPath {
    /// A path through `states`.
    pub fn new(states: Vec<Vec<f64>>) -> Self {
        Self { states }
    }

    /// Number of waypoints.
    pub fn len(&self) -> usize {
        self.states.len()
    }

    /// Whether the path has no waypoint.
    pub fn is_empty(&self) -> bool {
        self.states.is_empty()
    }

    /// Sum of Euclidean segment lengths.
    pub fn length(&self) -> f64 {
        polyline_length(&self.states)
    }

    /// First waypoint.
    pub fn start(&self) -> Option<&[f64]> {
        self.states.first().map(|s| s.as_slice())
    }

    /// Last waypoint.
    pub fn goal(&self) -> Option<&[f64]> {
        self.states.last().map(|s| s.as_slice())
    }

    /// Inserts states so that no segment is longer than `max_step`
    /// (Euclidean); the original waypoints are kept.
    ///
    /// ```
    /// let p = waymaker::JointPath::new(vec![vec![0.0], vec![1.0]]).densified(0.3);
    /// assert_eq!(p.len(), 5);
    /// ```
    pub fn densified(&self, max_step: f64) -> JointPath {
        let mut out = Vec::with_capacity(self.states.len());
        if let Some(first) = self.states.first() {
            out.push(first.clone());
        }
        for w in self.states.windows(2) {
            let d = distance(&w[0], &w[1]);
            let n = if max_step > 0.0 {
                (d / max_step).ceil().max(1.0) as usize
            } else {
                1
            };
            for k in 1..=n {
                out.push(crate::space::interpolate(&w[0], &w[1], k as f64 / n as f64));
            }
        }
        JointPath::new(out)
    }
}
