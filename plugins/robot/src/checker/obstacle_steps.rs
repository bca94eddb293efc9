//! The obstacle steps of the check: one link against up to [`LANES`] of the
//! rectangles it can reach, one per lane (`ObstacleBlock`). The link's
//! bounding box is tested against the rectangles' world bounds grown by the
//! link's reach (`WorldBounds`) first; only where that cannot separate does
//! the exact capsule–rectangle test run, in each obstacle's frame
//! (`RectFrames`). The blocks are built here too, leaving out the obstacles
//! that no configuration of a link can reach.

use wide::f64x4;

use super::kinematics::{broadcast, Boxes, LinkSegments};
use super::{PlanarLink, LANES};
use crate::geometry::capsule_touches_rect_lanes;
use crate::scene::RectObstacle;

/// Four rectangles, one per lane: centre, rotation and half extents.
#[derive(Clone, Copy, Debug)]
pub(super) struct RectFrames {
    center: (f64x4, f64x4),
    cos: f64x4,
    sin: f64x4,
    half: (f64x4, f64x4),
}

impl RectFrames {
    /// Lane `l`'s rectangle in every lane.
    #[inline(always)]
    pub(super) fn lane(&self, l: usize) -> Self {
        let b = |v: &f64x4| broadcast(v, l);
        Self {
            center: (b(&self.center.0), b(&self.center.1)),
            cos: b(&self.cos),
            sin: b(&self.sin),
            half: (b(&self.half.0), b(&self.half.1)),
        }
    }

    /// Bit `l`: the capsule of segment `a_l b_l` and radius `reach_l`
    /// touches rectangle `l` (the exact test, in the rectangle's frame).
    #[inline(always)]
    pub(super) fn touched_by(&self, a: (f64x4, f64x4), b: (f64x4, f64x4), reach: f64x4) -> i32 {
        let (c, s) = (self.cos, self.sin);
        let local = |p: (f64x4, f64x4)| {
            let (dx, dy) = (p.0 - self.center.0, p.1 - self.center.1);
            (c * dx + s * dy, c * dy - s * dx)
        };
        capsule_touches_rect_lanes(local(a), local(b), self.half, reach)
    }
}

/// The world-frame bounds of a rectangle grown by a link's reach, padded by
/// a few rounding errors: a link whose bounding box misses them is farther
/// than its reach from the rectangle, so the exact test (computed in the
/// obstacle's frame) cannot find a contact either.
#[derive(Clone, Copy, Debug)]
struct WorldBounds {
    lo: [f64; 2],
    hi: [f64; 2],
}

impl WorldBounds {
    fn of(ob: &RectObstacle, reach: f64) -> Self {
        let (sin, cos) = ob.angle.sin_cos();
        let [hx, hy] = ob.half_extents;
        let [cx, cy] = ob.center;
        // The rotated rectangle's world half extents, grown and padded.
        let wx = cos.abs() * hx + sin.abs() * hy + reach;
        let wy = sin.abs() * hx + cos.abs() * hy + reach;
        let pad = |c: f64, w: f64| 1e-12 * (1.0 + c.abs() + w);
        let (px, py) = (pad(cx, wx), pad(cy, wy));
        Self {
            lo: [cx - wx - px, cy - wy - py],
            hi: [cx + wx + px, cy + wy + py],
        }
    }
}

/// One link against [`LANES`] of the obstacles it can reach, one per lane,
/// structure of arrays. Unused lanes hold bounds that every box test
/// separates (`lo = +inf`, `hi = -inf`).
#[derive(Clone, Copy, Debug)]
pub(super) struct ObstacleBlock {
    /// The link (group `link / LANES`, lane `link % LANES`).
    pub(super) link: u32,
    /// The number of obstacles in the block (the lanes in use).
    pub(super) len: u32,
    pub(super) reach: f64,
    /// Each rectangle's [`WorldBounds`] for this link.
    pub(super) world: Boxes,
    pub(super) rects: RectFrames,
}

impl ObstacleBlock {
    fn empty(link: usize, reach: f64) -> Self {
        Self {
            link: link as u32,
            len: 0,
            reach,
            world: Boxes {
                x0: f64x4::splat(f64::INFINITY),
                x1: f64x4::splat(f64::NEG_INFINITY),
                y0: f64x4::splat(f64::INFINITY),
                y1: f64x4::splat(f64::NEG_INFINITY),
            },
            rects: RectFrames {
                center: (f64x4::ZERO, f64x4::ZERO),
                cos: f64x4::ONE,
                sin: f64x4::ZERO,
                half: (f64x4::ZERO, f64x4::ZERO),
            },
        }
    }

    fn set(&mut self, lane: usize, ob: &RectObstacle) {
        let (sin, cos) = ob.angle.sin_cos();
        let [hx, hy] = ob.half_extents;
        let [cx, cy] = ob.center;
        let bounds = WorldBounds::of(ob, self.reach);
        let set = |v: &mut f64x4, x: f64| v.as_array_mut()[lane] = x;
        set(&mut self.world.x0, bounds.lo[0]);
        set(&mut self.world.x1, bounds.hi[0]);
        set(&mut self.world.y0, bounds.lo[1]);
        set(&mut self.world.y1, bounds.hi[1]);
        let rects = &mut self.rects;
        set(&mut rects.center.0, cx);
        set(&mut rects.center.1, cy);
        set(&mut rects.cos, cos);
        set(&mut rects.sin, sin);
        set(&mut rects.half.0, hx);
        set(&mut rects.half.1, hy);
        self.len = self.len.max(lane as u32 + 1);
    }

    /// Whether the link touches one of the obstacles: its bounding box
    /// against the grown rectangles' on every lane at once, then, where
    /// that cannot separate, the exact test in each obstacle's frame (the
    /// batched check's test, operation for operation).
    #[inline(always)]
    pub(super) fn touched(&self, groups: &[LinkSegments]) -> bool {
        let (one, l) = (
            &groups[self.link as usize / LANES],
            self.link as usize % LANES,
        );
        let hit = one.bounds.lane(l).overlap(&self.world);
        if hit == 0 {
            return false;
        }
        let (a, b) = one.lane(l);
        hit & self.rects.touched_by(a, b, f64x4::splat(self.reach)) != 0
    }
}

/// The obstacle steps of an arm with joint 0 at `base`: for each link in
/// turn, its reachable obstacles in the order given, [`LANES`] per block.
pub(super) fn obstacle_blocks(
    base: [f64; 2],
    links: &[PlanarLink],
    obstacles: &[RectObstacle],
    margin: f64,
) -> Vec<ObstacleBlock> {
    // The whole of link i lies within the sum of the lengths up to it
    // from the base: an obstacle farther than that plus the link's
    // reach is out of its reach in every configuration (a conservative,
    // exact rejection).
    let mut reach_from_base = 0.0;
    let reach_limits: Vec<f64> = links
        .iter()
        .map(|l| {
            reach_from_base += l.length;
            reach_from_base + (l.radius + margin)
        })
        .collect();
    let base_dist2: Vec<f64> = obstacles.iter().map(|ob| ob.point_dist2(base)).collect();
    let reaches =
        |link: usize, ob: usize| base_dist2[ob] <= reach_limits[link] * reach_limits[link];
    let mut obstacle_blocks = Vec::new();
    for (i, link) in links.iter().enumerate() {
        let reach = link.radius + margin;
        let mut lane = LANES;
        for (k, ob) in obstacles.iter().enumerate() {
            if !reaches(i, k) {
                continue;
            }
            if lane == LANES {
                obstacle_blocks.push(ObstacleBlock::empty(i, reach));
                lane = 0;
            }
            obstacle_blocks.last_mut().expect("pushed").set(lane, ob);
            lane += 1;
        }
    }
    obstacle_blocks
}
