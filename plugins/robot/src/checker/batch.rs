//! Checking several states at once, one per vector lane.
//!
//! A planner checks a segment by checking many states along it, and a valid
//! segment needs every one of them; so [`StateValidityChecker::all_valid`]
//! runs [`LANES`] states through each step together: the forward kinematics
//! of four states in the lanes of one register, then every link against
//! every obstacle and every pair of links with the box tests across the
//! lanes, and the exact tests only on the (state, pair) lanes the box tests
//! cannot separate. The arithmetic of each lane is that of
//! [`PlanarArmChecker::is_valid`], operation for operation, so both give
//! the same answer on every state.
//!
//! [`StateValidityChecker::all_valid`]: waymaker::StateValidityChecker::all_valid

use wide::{f64x4, CmpGe, CmpLe};

use super::{LinkData, PlanarArmChecker, LANES};
use crate::geometry::{capsule_touches_rect_x4, capsules_touch_x4, sin_cos_x4};

/// One obstacle as the batched check reads it, with the first link that
/// can reach it.
#[derive(Clone, Copy, Debug)]
pub(super) struct BatchObstacle {
    pub center: [f64; 2],
    pub cos: f64,
    pub sin: f64,
    pub half: [f64; 2],
    pub first_link: u32,
}

/// All four lanes.
const ALL_LANES: i32 = (1 << LANES) - 1;

/// Runs `lanes_free` on an arm of exactly `$k` links with stack scratch of
/// the needed size; longer arms check state by state.
macro_rules! dispatch_batch_by_links {
    ($self:ident, $qs:ident, $alive:ident, $stop:ident, $n:ident, $($k:literal)*) => {
        match $n {
            $($k => {
                let mut x = [f64x4::ZERO; $k + 1];
                let mut y = [f64x4::ZERO; $k + 1];
                $self.lanes_free($qs, $alive, $stop, &$self.links[..$k], &mut x, &mut y)
            })*
            _ => {
                let mut free = 0;
                for (l, q) in $qs.iter().enumerate() {
                    if $alive & (1 << l) != 0 && $self.collision_free_one(q) {
                        free |= 1 << l;
                    }
                }
                free
            }
        }
    };
}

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
        let n = self.links.len();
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
            let free =
                dispatch_batch_by_links!(self, qs, alive, stop, n, 1 2 3 4 5 6 7 8 9 10 11 12);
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
    /// those in `alive` (states inside the limits), for the arm's `links`;
    /// `x` and `y` hold `n + 1` joint positions of scratch. With `stop`,
    /// returns as soon as one alive lane collides.
    #[inline(always)]
    fn lanes_free(
        &self,
        qs: [&[f64]; LANES],
        mut alive: i32,
        stop: bool,
        links: &[LinkData],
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
        for (g, group) in links.chunks(LANES).enumerate() {
            let first = g * LANES;
            let mut d = [zero; LANES];
            for (l, link) in group.iter().enumerate() {
                let i = first + l;
                theta += f64x4::from([qs[0][i], qs[1][i], qs[2][i], qs[3][i]]);
                let (s, c) = sin_cos_x4(theta);
                let length = f64x4::splat(link.length);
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
        // Links against obstacles: each joint is moved into the obstacle's
        // frame once and serves the two links that meet there; the exact
        // test runs, on all lanes at once, only where a lane's box test
        // cannot separate.
        for ob in &self.batch_obstacles {
            let (cx, cy) = (f64x4::splat(ob.center[0]), f64x4::splat(ob.center[1]));
            let (cos, sin) = (f64x4::splat(ob.cos), f64x4::splat(ob.sin));
            let local = |px: f64x4, py: f64x4| {
                let (dx, dy) = (px - cx, py - cy);
                (cos * dx + sin * dy, cos * dy - sin * dx)
            };
            let first = ob.first_link as usize;
            let mut a = local(x[first], y[first]);
            for (i, link) in links.iter().enumerate().skip(first) {
                let b = local(x[i + 1], y[i + 1]);
                let gx = f64x4::splat(ob.half[0] + link.reach);
                let gy = f64x4::splat(ob.half[1] + link.reach);
                let hit = a.0.fast_min(b.0).cmp_le(gx)
                    & a.0.fast_max(b.0).cmp_ge(-gx)
                    & a.1.fast_min(b.1).cmp_le(gy)
                    & a.1.fast_max(b.1).cmp_ge(-gy);
                if hit.move_mask() & alive != 0 {
                    alive &= !capsule_touches_rect_x4(a, b, ob.half, link.reach);
                    if done(alive) {
                        return alive;
                    }
                }
                a = b;
            }
        }
        // Self-collision: bounding boxes grown by the contact distance,
        // then the exact test where they overlap.
        for (i, link) in links.iter().enumerate() {
            let (s0, s1) = link.pairs;
            if s0 == s1 {
                continue;
            }
            let (ax0, ax1) = (x[i].fast_min(x[i + 1]), x[i].fast_max(x[i + 1]));
            let (ay0, ay1) = (y[i].fast_min(y[i + 1]), y[i].fast_max(y[i + 1]));
            for pair in &self.pairs[s0 as usize..s1 as usize] {
                let j = pair.other as usize;
                let e = f64x4::splat(pair.contact);
                let overlap = x[j].fast_min(x[j + 1]).cmp_le(ax1 + e)
                    & x[j].fast_max(x[j + 1]).cmp_ge(ax0 - e)
                    & y[j].fast_min(y[j + 1]).cmp_le(ay1 + e)
                    & y[j].fast_max(y[j + 1]).cmp_ge(ay0 - e);
                if overlap.move_mask() & alive != 0 {
                    let touch = capsules_touch_x4(
                        (x[j], y[j]),
                        (x[j + 1], y[j + 1]),
                        (x[i], y[i]),
                        (x[i + 1], y[i + 1]),
                        pair.contact2,
                    );
                    alive &= !touch;
                    if done(alive) {
                        return alive;
                    }
                }
            }
        }
        alive
    }
}
