//! Segment checking for the planners: the same samples as
//! [`waymaker::DiscreteMotionValidator`] (spacing at most the resolution,
//! both ends included), visited in bisection order as OMPL's
//! `DiscreteMotionValidator` does, so that a blocked segment is usually
//! rejected after a handful of state checks. After the first few, samples
//! go to the checker in batches ([`StateValidityChecker::all_valid`]), which
//! a vectorized checker tests several at a time.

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

/// The two passes of [`SegmentChecker::interior_strided`].
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum StridePass {
    /// The samples whose index is a multiple of the stride.
    Multiples,
    /// All the other samples.
    Others,
}

/// Reusable scratch space for checking segments without allocating.
#[derive(Clone, Debug, Default)]
pub struct SegmentChecker {
    mode: MotionChecking,
    q: Vec<f64>,
    batch: Vec<f64>,
    queue: VecDeque<(usize, usize)>,
}

/// States a segment check hands to the checker at once after the first
/// [`FIRST_ALONE`]: one group of the planar arm checker's four vector
/// lanes. (On the bench scenes 4 and 8 measure the same; 4 wastes less on
/// a blocked segment.)
pub const BATCH: usize = 4;

/// The first samples of a segment check are checked one by one (a blocked
/// segment is usually rejected by one of its coarsest samples, and a single
/// state is cheapest alone); the rest go [`BATCH`] at a time.
pub const FIRST_ALONE: usize = 3;

impl SegmentChecker {
    /// A checker using `mode`.
    pub fn new(mode: MotionChecking) -> Self {
        Self {
            mode,
            q: Vec::new(),
            batch: Vec::new(),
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
            MotionChecking::Validator => validator.is_motion_valid(from, to),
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
            MotionChecking::Validator => validator.is_motion_valid(from, to),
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

    /// Checks a subset of the interior samples of the full-resolution check
    /// of `from -> to` (the samples `k / n`, `0 < k < n`, `n = ceil(d /
    /// resolution)` at the validator's resolution), in bisection order: the
    /// samples whose index is a multiple of `stride` (a coarse check at
    /// spacing at most `stride` × the resolution), or all the others. The
    /// two passes together check exactly the full-resolution samples, bit
    /// for bit, so a segment that passed the coarse pass needs only the
    /// other one to be verified. Always uses the state checker.
    pub fn interior_strided(
        &mut self,
        validator: &dyn MotionValidator,
        from: &[f64],
        to: &[f64],
        stride: usize,
        pass: StridePass,
    ) -> bool {
        let checker = validator.state_checker();
        let n = (distance(from, to) / validator.resolution()).ceil() as usize;
        let stride = stride.max(1);
        match pass {
            // Bisection over the coarse indices 1..=m, sample k·stride.
            StridePass::Multiples => {
                let m = n.saturating_sub(1) / stride;
                self.bisection(checker, from, to, n, m + 1, |k| Some(k * stride))
            }
            StridePass::Others => {
                self.bisection(checker, from, to, n, n, |k| (k % stride != 0).then_some(k))
            }
        }
    }

    /// Visits the indices `1..range` in bisection order (midpoint first,
    /// then the midpoints of the halves, level by level) and checks the
    /// samples `sample(k) / n` of `from -> to` that `sample` names: the
    /// first [`FIRST_ALONE`] one by one, then [`BATCH`] at a time with
    /// [`StateValidityChecker::all_valid`], so that a checker can test them
    /// together. Stops at the first invalid state or batch.
    fn bisection(
        &mut self,
        checker: &dyn StateValidityChecker,
        from: &[f64],
        to: &[f64],
        n: usize,
        range: usize,
        sample: impl Fn(usize) -> Option<usize>,
    ) -> bool {
        if range < 2 {
            return true;
        }
        let dof = from.len();
        self.q.resize(dof, 0.0);
        self.batch.clear();
        self.queue.clear();
        self.queue.push_back((0, range));
        let nf = n as f64;
        let mut checked = 0;
        while let Some((lo, hi)) = self.queue.pop_front() {
            let mid = (lo + hi) / 2;
            if let Some(k) = sample(mid) {
                // Same arithmetic as DiscreteMotionValidator, so the states
                // are bit-identical to the ones it checks.
                interpolate_into(from, to, k as f64 / nf, &mut self.q);
                checked += 1;
                if checked <= FIRST_ALONE {
                    if !checker.is_valid(&self.q) {
                        return false;
                    }
                } else {
                    self.batch.extend_from_slice(&self.q);
                }
                if self.batch.len() == BATCH * dof {
                    if !checker.all_valid(&self.batch) {
                        return false;
                    }
                    self.batch.clear();
                }
            }
            if mid - lo > 1 {
                self.queue.push_back((lo, mid));
            }
            if hi - mid > 1 {
                self.queue.push_back((mid, hi));
            }
        }
        self.batch.is_empty() || checker.all_valid(&self.batch)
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
        self.bisection(checker, from, to, n, n, Some)
    }
}

#[cfg(test)]
mod tests {
    use std::sync::Arc;

    use waymaker::testing::BoxWorld;
    use waymaker::DiscreteMotionValidator;

    use super::*;

    /// The coarse pass and the rest check exactly the validator's samples:
    /// together they agree with it, and a blocked sample is found by
    /// exactly one of them.
    #[test]
    fn strided_passes_split_the_validator_samples() {
        // A wall thinner than the coarse spacing (8 x 0.01) but thicker
        // than the full resolution: some crossings only the rest catches.
        let wall = waymaker::testing::Aabb {
            min: [-0.015, -0.5],
            max: [0.015, 0.5],
        };
        let world = Arc::new(BoxWorld::new(vec![wall]));
        let mv = DiscreteMotionValidator::new(world, 0.01);
        let mut seg = SegmentChecker::new(MotionChecking::Bisection);
        let mut blocked_by = [0usize; 2];
        for k in 0..200 {
            let y = -0.9 + 0.009 * k as f64;
            let (a, b) = ([-0.8 + 0.0037 * k as f64, y], [0.8, 0.9 - 0.009 * k as f64]);
            for stride in [1, 3, 8, 1000] {
                let coarse = seg.interior_strided(&mv, &a, &b, stride, StridePass::Multiples);
                let rest = seg.interior_strided(&mv, &a, &b, stride, StridePass::Others);
                assert_eq!(
                    coarse && rest,
                    mv.check_motion(&a, &b).is_valid(),
                    "{a:?} -> {b:?}"
                );
                if stride == 8 && !(coarse && rest) {
                    blocked_by[usize::from(coarse)] += 1;
                }
            }
        }
        assert!(blocked_by[0] > 0 && blocked_by[1] > 0, "{blocked_by:?}");
    }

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
