//! The forward kinematics of the check, [`LANES`] links at a time: the
//! segments of one group of links in the lanes of vector registers
//! (`LinkSegments`), their bounding boxes (`Boxes`), the chain sum that
//! turns link vectors into joint positions, and the per-check scratch that
//! holds the groups (the stack up to [`MAX_STACK_LINKS`] links, a reused
//! thread-local buffer beyond).

use std::cell::RefCell;

use wide::{f64x4, CmpGe, CmpLe};

use super::{PlanarArmChecker, LANES, MAX_STACK_LINKS};
use crate::geometry::sin_cos_x4;

/// The segments of [`LANES`] consecutive links, one per lane: link `l`
/// runs from `(ax, ay)` to `(bx, by)`. Lanes past the last link hold
/// finite values that every step masks out.
#[derive(Clone, Copy, Debug)]
pub(super) struct LinkSegments {
    pub(super) ax: f64x4,
    pub(super) ay: f64x4,
    pub(super) bx: f64x4,
    pub(super) by: f64x4,
    /// Each link's bounding box.
    pub(super) bounds: Boxes,
}

impl LinkSegments {
    pub(super) const ZERO: Self = Self {
        ax: f64x4::ZERO,
        ay: f64x4::ZERO,
        bx: f64x4::ZERO,
        by: f64x4::ZERO,
        bounds: Boxes {
            x0: f64x4::ZERO,
            x1: f64x4::ZERO,
            y0: f64x4::ZERO,
            y1: f64x4::ZERO,
        },
    };

    /// Lane `l`'s link end points in every lane.
    #[inline(always)]
    pub(super) fn lane(&self, l: usize) -> ((f64x4, f64x4), (f64x4, f64x4)) {
        let b = |v: &f64x4| broadcast(v, l);
        ((b(&self.ax), b(&self.ay)), (b(&self.bx), b(&self.by)))
    }
}

/// Four closed axis-aligned boxes `[x0, x1] × [y0, y1]`, one per lane: the
/// bounding-box tests of the single and the batched check.
#[derive(Clone, Copy, Debug)]
pub(super) struct Boxes {
    pub(super) x0: f64x4,
    pub(super) x1: f64x4,
    pub(super) y0: f64x4,
    pub(super) y1: f64x4,
}

impl Boxes {
    /// The bounding boxes of the segments `a b`, lane by lane.
    #[inline(always)]
    pub(super) fn of_segments(a: (f64x4, f64x4), b: (f64x4, f64x4)) -> Self {
        Self {
            x0: a.0.fast_min(b.0),
            x1: a.0.fast_max(b.0),
            y0: a.1.fast_min(b.1),
            y1: a.1.fast_max(b.1),
        }
    }

    /// Lane `l`'s box in every lane.
    #[inline(always)]
    pub(super) fn lane(&self, l: usize) -> Self {
        let b = |v: &f64x4| broadcast(v, l);
        Self {
            x0: b(&self.x0),
            x1: b(&self.x1),
            y0: b(&self.y0),
            y1: b(&self.y1),
        }
    }

    /// The boxes grown by `e` (per lane) on every side.
    #[inline(always)]
    pub(super) fn grown(&self, e: f64x4) -> Self {
        Self {
            x0: self.x0 - e,
            x1: self.x1 + e,
            y0: self.y0 - e,
            y1: self.y1 + e,
        }
    }

    /// Bit `l`: the lane-`l` boxes overlap or touch.
    #[inline(always)]
    pub(super) fn overlap(&self, other: &Self) -> i32 {
        (self.x0.cmp_le(other.x1)
            & self.x1.cmp_ge(other.x0)
            & self.y0.cmp_le(other.y1)
            & self.y1.cmp_ge(other.y0))
        .move_mask()
    }
}

/// Per lane, `p + (v_l + v_{l-1} + v_{l-2} + v_{l-3})` summed as
/// `p + ((v_l + v_{l-1}) + (v_{l-2} + v_{l-3}))` (terms before lane 0 are
/// 0): the end points of a chain of link vectors `v` starting at `p`, in
/// two shifts and adds. [`batch`](super::batch) sums across registers in the same order.
#[inline(always)]
fn chain_sum(v: f64x4, p: f64) -> f64x4 {
    let [v0, v1, v2, _] = v.to_array();
    let pairs = v + f64x4::from([0.0, v0, v1, v2]);
    let [s0, s1, _, _] = pairs.to_array();
    (pairs + f64x4::from([0.0, 0.0, s0, s1])) + f64x4::splat(p)
}

/// Lane `lane` of `v` in every lane.
#[inline(always)]
pub(super) fn broadcast(v: &f64x4, lane: usize) -> f64x4 {
    f64x4::splat(v.as_array_ref()[lane])
}

/// `[p, v_0, v_1, v_2]`: the start points of the links whose end points
/// are `v`, the first starting at `p`.
#[inline(always)]
fn starts(v: f64x4, p: f64) -> f64x4 {
    let [v0, v1, v2, _] = v.to_array();
    f64x4::from([p, v0, v1, v2])
}

thread_local! {
    static LONG_ARM_SCRATCH: RefCell<Vec<LinkSegments>> = const { RefCell::new(Vec::new()) };
}

/// The groups of [`LinkSegments`] that hold `n` links.
pub(super) const fn groups_of(n: usize) -> usize {
    n.div_ceil(LANES)
}

impl PlanarArmChecker {
    /// Runs `f` with scratch for the arm's link groups: on the stack up to
    /// [`MAX_STACK_LINKS`] links (a small buffer for short arms), a reused
    /// thread-local buffer beyond.
    pub(super) fn with_scratch<R>(&self, f: impl FnOnce(&mut [LinkSegments]) -> R) -> R {
        let groups = groups_of(self.lengths.len());
        if groups <= 2 {
            let mut scratch = [LinkSegments::ZERO; 2];
            return f(&mut scratch[..groups]);
        }
        if groups <= groups_of(MAX_STACK_LINKS) {
            let mut scratch = [LinkSegments::ZERO; groups_of(MAX_STACK_LINKS)];
            return f(&mut scratch[..groups]);
        }
        LONG_ARM_SCRATCH.with(|buf| {
            let mut buf = buf.borrow_mut();
            buf.resize(groups, LinkSegments::ZERO);
            f(&mut buf)
        })
    }

    /// Forward kinematics into `groups` (one per [`LANES`] links; a slice
    /// of known length lets the loops unroll): the cumulative angles, their
    /// sines and cosines [`LANES`] at a time, the link vectors and their
    /// chain sums ([`chain_sum`]).
    #[inline(always)]
    pub(super) fn forward_kinematics(&self, q: &[f64], groups: &mut [LinkSegments]) {
        let mut theta = 0.0;
        let mut p = self.base;
        for (g, out) in groups.iter_mut().enumerate() {
            let first = g * LANES;
            let mut angles = [0.0; LANES];
            for (angle, &qi) in angles.iter_mut().zip(&q[first..q.len().min(first + LANES)]) {
                theta += qi;
                *angle = theta;
            }
            let (s, c) = sin_cos_x4(f64x4::from(angles));
            let length = self.group_lengths[g];
            let (bx, by) = (chain_sum(length * c, p[0]), chain_sum(length * s, p[1]));
            let (ax, ay) = (starts(bx, p[0]), starts(by, p[1]));
            *out = LinkSegments {
                ax,
                ay,
                bx,
                by,
                bounds: Boxes::of_segments((ax, ay), (bx, by)),
            };
            p = [bx.as_array_ref()[LANES - 1], by.as_array_ref()[LANES - 1]];
        }
    }
}
