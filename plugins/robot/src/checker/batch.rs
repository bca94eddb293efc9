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
use crate::geometry::{capsule_touches_rect, capsules_touch, sin_cos_x4};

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

/// The lanes `l` of `mask` (bit `l` set), lowest first.
#[inline(always)]
fn lanes_of(mut mask: i32) -> impl Iterator<Item = usize> {
    std::iter::from_fn(move || {
        (mask != 0).then(|| {
            let l = mask.trailing_zeros() as usize;
            mask &= mask - 1;
            l
        })
    })
}

/// Runs `collision_free_x4` on an arm of exactly `$k` links with stack
/// scratch of the needed size; longer arms check state by state.
macro_rules! dispatch_batch_by_links {
    ($self:ident, $qs:ident, $n:ident, $($k:literal)*) => {
        match $n {
            $($k => {
                let mut x = [f64x4::ZERO; $k + 1];
                let mut y = [f64x4::ZERO; $k + 1];
                $self.collision_free_x4($qs, &$self.links[..$k], &mut x, &mut y)
            })*
            _ => $qs.iter().all(|q| $self.collision_free_one(q)),
        }
    };
}

impl PlanarArmChecker {
    /// [`StateValidityChecker::all_valid`] of the planar arm: the joint
    /// limits of every state first, then the collision tests of
    /// [`LANES`] states at a time (a last partial group repeats its last
    /// state), stopping at the first group with an invalid state.
    ///
    /// [`StateValidityChecker::all_valid`]: waymaker::StateValidityChecker::all_valid
    pub(super) fn all_valid_batched(&self, states: &[f64]) -> bool {
        let n = self.links.len();
        if states.len() % n != 0 {
            return false;
        }
        for q in states.chunks_exact(n) {
            for (&v, &(lo, hi)) in q.iter().zip(self.limits.bounds()) {
                if !(v >= lo && v <= hi) {
                    return false;
                }
            }
        }
        for group in states.chunks(LANES * n) {
            let k = group.len() / n;
            let state = |l: usize| &group[l.min(k - 1) * n..][..n];
            let qs = [state(0), state(1), state(2), state(3)];
            if !dispatch_batch_by_links!(self, qs, n, 1 2 3 4 5 6 7 8 9 10 11 12) {
                return false;
            }
        }
        true
    }

    /// Whether all four states (already inside the limits) are free, for
    /// the arm's `links`; `x` and `y` hold `n + 1` joint positions of
    /// scratch.
    #[inline(always)]
    fn collision_free_x4(
        &self,
        qs: [&[f64]; LANES],
        links: &[LinkData],
        x: &mut [f64x4],
        y: &mut [f64x4],
    ) -> bool {
        // Forward kinematics, one state per lane.
        let mut theta = f64x4::ZERO;
        (x[0], y[0]) = (f64x4::splat(self.base[0]), f64x4::splat(self.base[1]));
        for (i, link) in links.iter().enumerate() {
            theta += f64x4::from([qs[0][i], qs[1][i], qs[2][i], qs[3][i]]);
            let (s, c) = sin_cos_x4(theta);
            let length = f64x4::splat(link.length);
            x[i + 1] = x[i] + length * c;
            y[i + 1] = y[i] + length * s;
        }
        // Links against obstacles: each joint is moved into the obstacle's
        // frame once and serves the two links that meet there.
        for ob in &self.batch_obstacles {
            let (cx, cy) = (f64x4::splat(ob.center[0]), f64x4::splat(ob.center[1]));
            let (cos, sin) = (f64x4::splat(ob.cos), f64x4::splat(ob.sin));
            let local = |px: f64x4, py: f64x4| {
                let (dx, dy) = (px - cx, py - cy);
                (cos * dx + sin * dy, cos * dy - sin * dx)
            };
            let first = ob.first_link as usize;
            let (mut ax, mut ay) = local(x[first], y[first]);
            for (i, link) in links.iter().enumerate().skip(first) {
                let (bx, by) = local(x[i + 1], y[i + 1]);
                let gx = f64x4::splat(ob.half[0] + link.reach);
                let gy = f64x4::splat(ob.half[1] + link.reach);
                let hit = ax.fast_min(bx).cmp_le(gx)
                    & ax.fast_max(bx).cmp_ge(-gx)
                    & ay.fast_min(by).cmp_le(gy)
                    & ay.fast_max(by).cmp_ge(-gy);
                let mask = hit.move_mask();
                if mask != 0 {
                    let (lax, lay) = (ax.to_array(), ay.to_array());
                    let (lbx, lby) = (bx.to_array(), by.to_array());
                    for l in lanes_of(mask) {
                        let (a, b) = ([lax[l], lay[l]], [lbx[l], lby[l]]);
                        if capsule_touches_rect(a, b, ob.half, link.reach) {
                            return false;
                        }
                    }
                }
                (ax, ay) = (bx, by);
            }
        }
        // Self-collision: bounding boxes grown by the contact distance,
        // then the exact test on the lanes they cannot separate.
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
                let mask = overlap.move_mask();
                if mask == 0 {
                    continue;
                }
                let point = |v: &[f64x4], w: &[f64x4], k: usize, l: usize| {
                    [v[k].as_array_ref()[l], w[k].as_array_ref()[l]]
                };
                for l in lanes_of(mask) {
                    let (c, d) = (point(x, y, j, l), point(x, y, j + 1, l));
                    let (a, b) = (point(x, y, i, l), point(x, y, i + 1, l));
                    if capsules_touch(c, d, a, b, pair.contact2) {
                        return false;
                    }
                }
            }
        }
        true
    }
}
