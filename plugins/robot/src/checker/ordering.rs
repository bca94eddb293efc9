//! The steps of the check and their order: `Step`, one obstacle block or
//! link-pair step, and the order the builder puts them in, the one that
//! rejects colliding states soonest on seeded random states within the
//! joint limits (the check stops at the first contact).

use super::kinematics::{groups_of, LinkSegments};
use super::obstacle_steps::ObstacleBlock;
use super::pair_steps::PairStep;
use super::PlanarArmChecker;

/// One step of the check. The steps are stored by value, in order, so that
/// the check reads them front to back without an indirection.
#[derive(Clone, Copy, Debug)]
#[allow(clippy::large_enum_variant)]
pub(super) enum Step {
    Obstacles(ObstacleBlock),
    Pairs(PairStep),
}

impl Step {
    /// Whether the step finds a contact, given the links.
    #[inline(always)]
    pub(super) fn touches(&self, groups: &[LinkSegments]) -> bool {
        match self {
            Step::Obstacles(block) => block.touched(groups),
            Step::Pairs(pairs) => pairs.touched(groups),
        }
    }
}

/// Random states the builder draws to order the check's steps.
const ORDER_SAMPLES: usize = 2048;

impl PlanarArmChecker {
    /// Orders the steps so that a colliding state is rejected as early as
    /// possible: greedily, the next step is the one that finds a contact
    /// in the most sample states no earlier step has rejected (the check
    /// stops at the first contact). The samples are [`ORDER_SAMPLES`]
    /// uniform random states within the joint limits, the distribution
    /// sampling planners draw from, with a fixed seed (the same scene always
    /// gives the same order). Which steps run on a valid state never
    /// depends on the order, only how soon a colliding one is rejected.
    pub(super) fn order_steps_by_rejections(&mut self) {
        use rand::{Rng, SeedableRng};
        let n = self.lengths.len();
        let steps = self.order.len();
        let samples = ORDER_SAMPLES.min(4_000_000 / steps.max(1)).max(64);
        let mut rng = waymaker::SeededRng::seed_from_u64(0x5eed_0bde);
        let mut q = vec![0.0; n];
        let mut groups = vec![LinkSegments::ZERO; groups_of(n)];
        // hits[sample * steps + k]: step k finds a contact in the sample.
        let mut hits = vec![false; samples * steps];
        for row in hits.chunks_exact_mut(steps.max(1)) {
            for (x, &(lo, hi)) in q.iter_mut().zip(self.limits.bounds()) {
                *x = rng.random_range(lo..=hi);
            }
            self.forward_kinematics(&q, &mut groups);
            for (h, step) in row.iter_mut().zip(&self.order) {
                *h = step.touches(&groups);
            }
        }
        let mut alive = vec![true; samples];
        let mut left: Vec<usize> = (0..steps).collect();
        let mut order = Vec::with_capacity(steps);
        while !left.is_empty() {
            let count = |k: usize| {
                (0..samples)
                    .filter(|&s| alive[s] && hits[s * steps + k])
                    .count()
            };
            // The most rejections among the states still alive; ties (and
            // steps that reject none) keep the link order.
            let (pos, _) = left.iter().enumerate().fold((0, 0), |best, (pos, &k)| {
                let c = count(k);
                if c > best.1 {
                    (pos, c)
                } else {
                    best
                }
            });
            let k = left.remove(pos);
            for (s, a) in alive.iter_mut().enumerate() {
                *a &= !hits[s * steps + k];
            }
            order.push(self.order[k]);
        }
        self.order = order;
    }
}
