//! Checking several states at once, one per vector lane.
//!
//! A planner checks a segment by checking many states along it, and a valid
//! segment needs every one of them; so [`StateValidityChecker::all_valid`]
//! runs [`LANES`] states through each step together: the forward kinematics
//! of four states in the lanes of one register, then the single check's
//! steps in its order, each (link, obstacle) and (link, link) pair of a
//! step with the bounding-box test across the lanes and the exact test only
//! on the lanes that test cannot separate. Both checks build their tests
//! from the same pieces (`Boxes`, `RectFrames`, the geometry's lane tests)
//! and sum the chain in the same order, so each lane computes what
//! [`PlanarArmChecker::is_valid`] computes, and both give the same answer
//! on every state.
//!
//! [`StateValidityChecker::all_valid`]: waymaker::StateValidityChecker::all_valid
//! [`PlanarArmChecker::is_valid`]: waymaker::StateValidityChecker::is_valid

use wide::f64x4;

use super::kinematics::{broadcast, Boxes};
use super::ordering::Step;
use super::{PlanarArmChecker, LANES};
use crate::geometry::{capsules_touch_lanes, sin_cos_x4};

/// All four lanes.
const ALL_LANES: i32 = (1 << LANES) - 1;

impl PlanarArmChecker {
    /// The validity of each of `states` (`n` values each) written to
    /// `valid`, [`LANES`] states at a time (a last partial group repeats its
    /// last state). With `stop_at_invalid`, stops at the first group with
    /// an invalid state and returns `false` (the rest of `valid` is then
    /// unspecified); otherwise returns whether all are valid.
    pub(super) fn validity_batched(
        &self,
        states: &[f64],
        valid: &mut [bool],
        stop_at_invalid: bool,
    ) -> bool {
        let n = self.lengths.len();
        if states.len() % n != 0 || valid.len() < states.len() / n {
            return false;
        }
        let mut all = true;
        for (group, out) in states.chunks(LANES * n).zip(valid.chunks_mut(LANES)) {
            let k = group.len() / n;
            let state = |l: usize| &group[l.min(k - 1) * n..][..n];
            let qs = [state(0), state(1), state(2), state(3)];
            let mut alive = 0;
            for (l, q) in qs.iter().enumerate() {
                alive |= i32::from(self.limits.contains(q)) << l;
            }
            let wanted = ALL_LANES >> (LANES - k);
            if stop_at_invalid && alive & wanted != wanted {
                return false;
            }
            let stop = stop_at_invalid;
            let free = unrolled_by_links!(n, K => {
                let mut x = [f64x4::ZERO; K + 1];
                let mut y = [f64x4::ZERO; K + 1];
                self.lanes_free(qs, alive, stop, &self.lengths[..K], &mut x, &mut y)
            }, _ => {
                // Longer arms: state by state.
                let mut free = 0;
                for (l, q) in qs.iter().enumerate() {
                    if alive & (1 << l) != 0 && self.collision_free_one(q) {
                        free |= 1 << l;
                    }
                }
                free
            });
            let mut free = free;
            for (l, q) in qs.iter().enumerate().take(k) {
                if free & (1 << l) != 0 && !self.tool_free(q) {
                    free &= !(1 << l);
                }
            }
            for (l, v) in out.iter_mut().enumerate().take(k) {
                *v = free & (1 << l) != 0;
            }
            if free & wanted != wanted {
                if stop_at_invalid {
                    return false;
                }
                all = false;
            }
        }
        all
    }

    /// The lanes (bit mask) of the four states whose arm is free, among
    /// those in `alive` (states inside the limits), for the arm's link `lengths`;
    /// `x` and `y` hold `n + 1` joint positions of scratch. With `stop`,
    /// returns as soon as one alive lane collides.
    #[inline(always)]
    fn lanes_free(
        &self,
        qs: [&[f64]; LANES],
        mut alive: i32,
        stop: bool,
        lengths: &[f64],
        x: &mut [f64x4],
        y: &mut [f64x4],
    ) -> i32 {
        let start = alive;
        let done = |alive: i32| alive == 0 || (stop && alive != start);
        // Forward kinematics, one state per lane, summing each group's link
        // vectors in the order of the single check's `chain_sum`.
        let mut theta = f64x4::ZERO;
        (x[0], y[0]) = (f64x4::splat(self.base[0]), f64x4::splat(self.base[1]));
        let zero = (f64x4::ZERO, f64x4::ZERO);
        for (g, group) in lengths.chunks(LANES).enumerate() {
            let first = g * LANES;
            let mut d = [zero; LANES];
            for (l, &length) in group.iter().enumerate() {
                let i = first + l;
                theta += f64x4::from([qs[0][i], qs[1][i], qs[2][i], qs[3][i]]);
                let (s, c) = sin_cos_x4(theta);
                let length = f64x4::splat(length);
                d[l] = (length * c, length * s);
            }
            let pair = |l: usize| {
                let before = if l >= 1 { d[l - 1] } else { zero };
                (d[l].0 + before.0, d[l].1 + before.1)
            };
            for l in 0..group.len() {
                let (now, before) = (pair(l), if l >= 2 { pair(l - 2) } else { zero });
                x[first + l + 1] = (now.0 + before.0) + x[first];
                y[first + l + 1] = (now.1 + before.1) + y[first];
            }
        }
        // The single check's steps in its order, each (link, obstacle) or
        // (link, link) pair of a step on the four states at once: the
        // bounding-box test first, the exact test only where it cannot
        // separate an alive lane.
        for step in &self.order {
            match step {
                Step::Obstacles(block) => {
                    let i = block.link as usize;
                    let (a, b) = ((x[i], y[i]), (x[i + 1], y[i + 1]));
                    let link = Boxes::of_segments(a, b);
                    for l in 0..block.len as usize {
                        let near = link.overlap(&block.world.lane(l)) & alive;
                        if near == 0 {
                            continue;
                        }
                        let reach = f64x4::splat(block.reach);
                        alive &= !(near & block.rects.lane(l).touched_by(a, b, reach));
                        if done(alive) {
                            return alive;
                        }
                    }
                }
                Step::Pairs(pairs) => {
                    let i = pairs.link as usize;
                    let link = Boxes::of_segments((x[i], y[i]), (x[i + 1], y[i + 1]));
                    let mut lanes = pairs.lanes;
                    while lanes != 0 {
                        let l = lanes.trailing_zeros() as usize;
                        lanes &= lanes - 1;
                        let j = pairs.group as usize * LANES + l;
                        let grown = link.grown(broadcast(&pairs.contact, l));
                        let other = Boxes::of_segments((x[j], y[j]), (x[j + 1], y[j + 1]));
                        let overlap = other.overlap(&grown) & alive;
                        if overlap == 0 {
                            continue;
                        }
                        let touch = capsules_touch_lanes(
                            (x[j], y[j]),
                            (x[j + 1], y[j + 1]),
                            (x[i], y[i]),
                            (x[i + 1], y[i + 1]),
                            broadcast(&pairs.contact2, l),
                        );
                        alive &= !(overlap & touch);
                        if done(alive) {
                            return alive;
                        }
                    }
                }
            }
        }
        alive
    }
}
