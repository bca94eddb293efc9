//! State validity checking and motion validation, as separate, swappable
//! parts (OMPL's `StateValidityChecker` and `MotionValidator`).

use std::sync::Arc;

use crate::space::{distance, interpolate_into};
use crate::JointLimits;

/// Decides whether one joint state is valid: inside the joint limits and free
/// of collision with the *static* scene (manipulable objects are ignored, as
/// the paper requires).
pub trait StateValidityChecker: Send + Sync {
    /// Number of joints.
    fn dof(&self) -> usize {
        self.joint_limits().dof()
    }
    /// Joint limits of the state space.
    fn joint_limits(&self) -> &JointLimits;
    /// Whether `q` is a valid state.
    fn is_valid(&self, q: &[f64]) -> bool;
    /// Whether every one of `states` (consecutive runs of [`Self::dof`]
    /// values) is valid; `false` when the length is not a whole number of
    /// states. A checker may test them in any order, several at once (one
    /// per vector lane, as the planar arm checker does), and stop at the
    /// first invalid one. The default tests them one by one with
    /// [`Self::is_valid`].
    ///
    /// ```
    /// use waymaker::StateValidityChecker;
    /// let world = waymaker::testing::BoxWorld::default();
    /// assert!(world.all_valid(&[-0.9, -0.9, 0.9, 0.9]));
    /// assert!(!world.all_valid(&[-0.9, -0.9, 0.0, 0.0]));
    /// assert!(!world.all_valid(&[-0.9, -0.9, 0.9]));
    /// ```
    fn all_valid(&self, states: &[f64]) -> bool {
        let dof = self.dof();
        if dof == 0 || states.len() % dof != 0 {
            return false;
        }
        states.chunks_exact(dof).all(|q| self.is_valid(q))
    }
    /// The validity of each of `states` (consecutive runs of [`Self::dof`]
    /// values) written to `valid`, one entry per state; all `false` when the
    /// lengths do not match. A checker may test several at once. The
    /// default calls [`Self::is_valid`] on each.
    ///
    /// ```
    /// use waymaker::StateValidityChecker;
    /// let world = waymaker::testing::BoxWorld::default();
    /// let mut valid = [true; 2];
    /// world.validity_of_each(&[-0.9, -0.9, 0.0, 0.0], &mut valid);
    /// assert_eq!(valid, [true, false]);
    /// ```
    fn validity_of_each(&self, states: &[f64], valid: &mut [bool]) {
        let dof = self.dof();
        if dof == 0 || states.len() % dof != 0 || valid.len() != states.len() / dof {
            valid.fill(false);
            return;
        }
        for (q, v) in states.chunks_exact(dof).zip(valid.iter_mut()) {
            *v = self.is_valid(q);
        }
    }
}

/// Result of checking a straight joint-space segment.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum MotionCheck {
    /// Every sampled state is valid.
    Valid,
    /// A sampled state is invalid; `last_valid` is the largest fraction
    /// `t in [0, 1)` of the segment known to be valid (0 when the start
    /// itself is invalid).
    Invalid {
        /// The last valid fraction along the segment.
        last_valid: f64,
    },
}

impl MotionCheck {
    /// Whether the motion is valid.
    pub fn is_valid(&self) -> bool {
        matches!(self, MotionCheck::Valid)
    }
}

/// Decides whether the straight joint-space segment between two states is
/// valid.
pub trait MotionValidator: Send + Sync {
    /// The state checker behind this validator.
    fn state_checker(&self) -> &dyn StateValidityChecker;
    /// Euclidean joint-space spacing at which segments are sampled.
    fn resolution(&self) -> f64;
    /// Checks the segment `from -> to`, both ends included, stopping at the
    /// first invalid state.
    fn check_motion(&self, from: &[f64], to: &[f64]) -> MotionCheck;
}

/// Checks a segment by sampling it at spacing at most `resolution`
/// (Euclidean, both ends included) and stopping at the first invalid state.
/// Samples are visited in order, so `last_valid` is exact at the resolution.
///
/// ```
/// use std::sync::Arc;
/// use waymaker::testing::BoxWorld;
/// use waymaker::{DiscreteMotionValidator, MotionValidator};
/// let world = Arc::new(BoxWorld::default());
/// let mv = DiscreteMotionValidator::new(world, 0.01);
/// assert!(mv.check_motion(&[-0.8, -0.8], &[-0.8, 0.8]).is_valid());
/// assert!(!mv.check_motion(&[-0.8, 0.0], &[0.8, 0.0]).is_valid());
/// ```
#[derive(Clone)]
pub struct DiscreteMotionValidator {
    checker: Arc<dyn StateValidityChecker>,
    resolution: f64,
}

impl DiscreteMotionValidator {
    /// A validator over `checker` sampling at `resolution` (> 0).
    pub fn new(checker: Arc<dyn StateValidityChecker>, resolution: f64) -> Self {
        assert!(
            resolution > 0.0 && resolution.is_finite(),
            "motion resolution must be positive"
        );
        Self {
            checker,
            resolution,
        }
    }

    /// The shared state checker.
    pub fn checker(&self) -> &Arc<dyn StateValidityChecker> {
        &self.checker
    }
}

impl MotionValidator for DiscreteMotionValidator {
    fn state_checker(&self) -> &dyn StateValidityChecker {
        self.checker.as_ref()
    }

    fn resolution(&self) -> f64 {
        self.resolution
    }

    fn check_motion(&self, from: &[f64], to: &[f64]) -> MotionCheck {
        if !self.checker.is_valid(from) {
            return MotionCheck::Invalid { last_valid: 0.0 };
        }
        let d = distance(from, to);
        let n = (d / self.resolution).ceil() as usize;
        let mut q = vec![0.0; from.len()];
        for k in 1..=n {
            let t = k as f64 / n as f64;
            if k == n {
                q.copy_from_slice(to);
            } else {
                interpolate_into(from, to, t, &mut q);
            }
            if !self.checker.is_valid(&q) {
                return MotionCheck::Invalid {
                    last_valid: (k - 1) as f64 / n as f64,
                };
            }
        }
        MotionCheck::Valid
    }
}
