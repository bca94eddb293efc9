//! State validity checking and motion validation, as separate, swappable
//! parts (OMPL's `StateValidityChecker` and `MotionValidator`).

use std::collections::VecDeque;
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
    /// Whether the segment `from -> to` is valid, when the last valid
    /// fraction is not needed: the same answer as
    /// [`check_motion`](MotionValidator::check_motion), which it calls by
    /// default; a validator may check its samples in any order (OMPL's
    /// `DiscreteMotionValidator` bisects, so that a blocked segment is
    /// found after fewer checks on average).
    fn is_motion_valid(&self, from: &[f64], to: &[f64]) -> bool {
        self.check_motion(from, to).is_valid()
    }
}

/// Checks a segment by sampling it at spacing at most `resolution`
/// (Euclidean, both ends included) and stopping at the first invalid state.
/// [`check_motion`](MotionValidator::check_motion) visits the samples in
/// order, so `last_valid` is exact at the resolution;
/// [`is_motion_valid`](MotionValidator::is_motion_valid) checks the same
/// samples in bisection order (the end, then the midpoints of ever finer
/// halves), as OMPL's validator of this name does.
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

    fn is_motion_valid(&self, from: &[f64], to: &[f64]) -> bool {
        if !self.checker.is_valid(from) {
            return false;
        }
        let n = (distance(from, to) / self.resolution).ceil() as usize;
        if n == 0 {
            return true;
        }
        if !self.checker.is_valid(to) {
            return false;
        }
        // Sample k of n sits at t = k / n, as in `check_motion`; each of
        // 1..n-1 is the midpoint of exactly one half.
        let mut q = vec![0.0; from.len()];
        let mut halves = VecDeque::from([(0, n)]);
        while let Some((lo, hi)) = halves.pop_front() {
            if hi - lo < 2 {
                continue;
            }
            let mid = lo + (hi - lo) / 2;
            interpolate_into(from, to, mid as f64 / n as f64, &mut q);
            if !self.checker.is_valid(&q) {
                return false;
            }
            halves.push_back((lo, mid));
            halves.push_back((mid, hi));
        }
        true
    }
}

#[cfg(test)]
mod tests {
    use std::sync::atomic::{AtomicUsize, Ordering};

    use proptest::prelude::*;

    use super::*;
    use crate::testing::{Aabb, BoxWorld};

    /// Counts the states it checks.
    struct Counting {
        inner: BoxWorld,
        checks: AtomicUsize,
    }

    impl StateValidityChecker for Counting {
        fn dof(&self) -> usize {
            self.inner.dof()
        }
        fn joint_limits(&self) -> &JointLimits {
            self.inner.joint_limits()
        }
        fn is_valid(&self, q: &[f64]) -> bool {
            self.checks.fetch_add(1, Ordering::Relaxed);
            self.inner.is_valid(q)
        }
    }

    proptest! {
        /// Bisection checks the same samples as the in-order check: the
        /// same answer, and on a valid segment every sample once.
        #[test]
        fn bisection_gives_the_in_order_answer(
            from in prop::array::uniform2(-0.95f64..0.95),
            to in prop::array::uniform2(-0.95f64..0.95),
            wall in prop::array::uniform2(-0.6f64..0.6),
        ) {
            let world = BoxWorld::new(vec![Aabb {
                min: [wall[0] - 0.1, wall[1] - 0.3],
                max: [wall[0] + 0.1, wall[1] + 0.3],
            }]);
            let checker = Arc::new(Counting { inner: world, checks: AtomicUsize::new(0) });
            let mv = DiscreteMotionValidator::new(checker.clone(), 0.01);
            let in_order = mv.check_motion(&from, &to).is_valid();
            let in_order_checks = checker.checks.swap(0, Ordering::Relaxed);
            prop_assert_eq!(mv.is_motion_valid(&from, &to), in_order);
            let bisection_checks = checker.checks.load(Ordering::Relaxed);
            if in_order {
                prop_assert_eq!(bisection_checks, in_order_checks);
            }
        }
    }
}
