//! Segment checking for the planners: the same samples as
//! [`waymaker::DiscreteMotionValidator`] (spacing at most the resolution,
//! both ends included), visited in bisection order as OMPL's
//! `DiscreteMotionValidator` does, so that a blocked segment is usually
//! rejected after a handful of state checks.

use std::collections::VecDeque;

use serde::{Deserialize, Serialize};
use waymaker::space::{distance, interpolate_into};
use waymaker::{MotionValidator, StateValidityChecker};

/// How a planner checks straight segments.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum MotionChecking {
    /// Sample the segment at the validator's resolution (the exact sample
    /// set of [`waymaker::DiscreteMotionValidator`]) through its state
    /// checker, in bisection order (far end first, then midpoints).
    #[default]
    Bisection,
    /// Call the problem's [`MotionValidator::check_motion`] as it is (for a
    /// validator with its own semantics, e.g. continuous collision checks).
    Validator,
}

/// Reusable scratch space for checking segments without allocating.
#[derive(Clone, Debug, Default)]
pub struct SegmentChecker {
    mode: MotionChecking,
    q: Vec<f64>,
    queue: VecDeque<(usize, usize)>,
}

impl SegmentChecker {
    /// A checker using `mode`.
    pub fn new(mode: MotionChecking) -> Self {
        Self {
            mode,
            q: Vec::new(),
            queue: VecDeque::new(),
        }
    }

    /// The checking mode.
    pub fn mode(&self) -> MotionChecking {
        self.mode
    }

    /// Whether the state `q` is valid.
    #[inline]
    pub fn state(&self, validator: &dyn MotionValidator, q: &[f64]) -> bool {
        validator.state_checker().is_valid(q)
    }

    /// Whether the segment `from -> to` is valid, `from` being known valid
    /// (it is not checked again in bisection mode).
    pub fn motion(&mut self, validator: &dyn MotionValidator, from: &[f64], to: &[f64]) -> bool {
        match self.mode {
            MotionChecking::Validator => validator.check_motion(from, to).is_valid(),
            MotionChecking::Bisection => {
                let checker = validator.state_checker();
                checker.is_valid(to) && self.interior(checker, validator.resolution(), from, to)
            }
        }
    }

    /// Whether the segment `from -> to` is valid, both ends being known
    /// valid: only the interior samples are checked in bisection mode.
    pub fn motion_between_valid(
        &mut self,
        validator: &dyn MotionValidator,
        from: &[f64],
        to: &[f64],
    ) -> bool {
        match self.mode {
            MotionChecking::Validator => validator.check_motion(from, to).is_valid(),
            MotionChecking::Bisection => {
                self.interior(validator.state_checker(), validator.resolution(), from, to)
            }
        }
    }

    /// Whether the interior of `from -> to` is valid when sampled at
    /// spacing at most `resolution` (a coarser filter than the validator's
    /// own resolution; used for deferred, lazy checking). Always uses the
    /// state checker in bisection order.
    pub fn interior_at(
        &mut self,
        validator: &dyn MotionValidator,
        from: &[f64],
        to: &[f64],
        resolution: f64,
    ) -> bool {
        self.interior(validator.state_checker(), resolution, from, to)
    }

    /// Checks the interior samples `k / n`, `0 < k < n`, `n = ceil(d / resolution)`,
    /// in bisection order.
    fn interior(
        &mut self,
        checker: &dyn StateValidityChecker,
        resolution: f64,
        from: &[f64],
        to: &[f64],
    ) -> bool {
        let n = (distance(from, to) / resolution).ceil() as usize;
        if n < 2 {
            return true;
        }
        self.q.resize(from.len(), 0.0);
        self.queue.clear();
        self.queue.push_back((0, n));
        let nf = n as f64;
        while let Some((lo, hi)) = self.queue.pop_front() {
            let mid = (lo + hi) / 2;
            // Same arithmetic as DiscreteMotionValidator, so the states are
            // bit-identical to the ones it checks.
            interpolate_into(from, to, mid as f64 / nf, &mut self.q);
            if !checker.is_valid(&self.q) {
                return false;
            }
            if mid - lo > 1 {
                self.queue.push_back((lo, mid));
            }
            if hi - mid > 1 {
                self.queue.push_back((mid, hi));
            }
        }
        true
    }
}

#[cfg(test)]
mod tests {
    use std::sync::Arc;

    use waymaker::testing::BoxWorld;
    use waymaker::DiscreteMotionValidator;

    use super::*;

    #[test]
    fn bisection_agrees_with_the_discrete_validator() {
        let world = Arc::new(BoxWorld::default());
        let mv = DiscreteMotionValidator::new(world, 0.01);
        let mut seg = SegmentChecker::new(MotionChecking::Bisection);
        let cases = [
            ([-0.8, -0.8], [-0.8, 0.8]),
            ([-0.8, 0.0], [0.8, 0.0]),
            ([-0.8, 0.6], [0.8, 0.6]),
            ([-0.8, 0.55], [0.8, 0.45]),
            ([-0.5, 0.0], [-0.5, 0.0]),
        ];
        for (a, b) in cases {
            assert_eq!(
                seg.motion(&mv, &a, &b),
                mv.check_motion(&a, &b).is_valid(),
                "{a:?} -> {b:?}"
            );
        }
    }
}
