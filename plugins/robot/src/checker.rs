//! The fast exact validity checker of a planar capsule-link arm among
//! rectangle obstacles — the check a sampling planner calls millions of times.
//!
//! Per state it checks the joint limits, then runs the forward kinematics
//! [`LANES`] links at a time, one link per lane of a vector register
//! (`LinkSegments`): `sin_cos` of four cumulative angles at once
//! ([`sin_cos_x4`]), the link vectors summed along the chain within the
//! register, and each link's bounding box. Then it runs its steps, returning
//! at the first contact:
//!
//! * **A link against [`LANES`] obstacles it can reach**, one per lane: the
//!   link's bounding box against the rectangles' world bounds grown by the
//!   link's reach (four comparisons, no arithmetic). Only where that cannot
//!   separate (usually nowhere) does the exact capsule–rectangle test run,
//!   in each obstacle's frame, on all lanes at once.
//! * **A link against the earlier links of one group** that it must not
//!   touch (non-adjacent, not allowed), the link broadcast to every lane:
//!   the bounding boxes grown by the contact distance first, the exact
//!   segment distance only when one overlaps.
//!
//! The steps run in the order that rejects colliding states soonest,
//! measured when the checker is built. Obstacles that no configuration of
//! a link can touch are pruned then too, so the cost grows with the
//! obstacles near each link rather than with all of them. No allocation per
//! check (up to [`MAX_STACK_LINKS`] links), and no branch on data except the
//! early exits.
//!
//! The batched check ([`StateValidityChecker::all_valid`], module `batch`)
//! runs the same arithmetic with one *state* per lane, so both answer the
//! same on every state.

/// `$body` with the constant `$k` set to the arm's link count `$n` when it
/// is one of the sizes the check unrolls (1 to 12 links), so that every loop
/// and scratch array in it has a size known at compile time; `$long`
/// otherwise.
macro_rules! unrolled_by_links {
    ($n:expr, $k:ident => $body:expr, _ => $long:expr) => {
        unrolled_by_links!(@sizes $n, $k, $body, $long, 1 2 3 4 5 6 7 8 9 10 11 12)
    };
    (@sizes $n:expr, $k:ident, $body:expr, $long:expr, $($size:literal)*) => {
        match $n {
            $($size => {
                const $k: usize = $size;
                $body
            })*
            _ => $long,
        }
    };
}

mod batch;

use std::cell::RefCell;

use waymaker::{Error, JointLimits, Result, StateValidityChecker};

use wide::{f64x4, CmpGe, CmpLe};

use crate::geometry::{capsule_touches_rect_lanes, capsules_touch_lanes, sin_cos_x4};
use crate::scene::{PlanarArm, PlanningScene, RectObstacle};

/// Arms up to this many links keep their scratch on the stack; longer ones
/// use a reused thread-local buffer (still no allocation per check).
pub const MAX_STACK_LINKS: usize = 32;

/// Links (and angles) handled together by the check: four `f64` fill one
/// 256-bit vector register.
pub const LANES: usize = 4;

/// One link of a planar chain: a capsule of `radius` around the segment from
/// its joint to the next joint, `length` along the link's x axis.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PlanarLink {
    /// Distance from this joint to the next.
    pub length: f64,
    /// Capsule radius.
    pub radius: f64,
    /// Inclusive joint limits `(lower, upper)`.
    pub limits: (f64, f64),
}

/// The segments of [`LANES`] consecutive links, one per lane: link `l`
/// runs from `(ax, ay)` to `(bx, by)`. Lanes past the last link hold
/// finite values that every step masks out.
#[derive(Clone, Copy, Debug)]
struct LinkSegments {
    ax: f64x4,
    ay: f64x4,
    bx: f64x4,
    by: f64x4,
    /// Each link's bounding box.
    bounds: Boxes,
}

impl LinkSegments {
    const ZERO: Self = Self {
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
    fn lane(&self, l: usize) -> ((f64x4, f64x4), (f64x4, f64x4)) {
        let b = |v: &f64x4| broadcast(v, l);
        ((b(&self.ax), b(&self.ay)), (b(&self.bx), b(&self.by)))
    }
}

/// Four closed axis-aligned boxes `[x0, x1] × [y0, y1]`, one per lane: the
/// bounding-box tests of the single and the batched check.
#[derive(Clone, Copy, Debug)]
struct Boxes {
    x0: f64x4,
    x1: f64x4,
    y0: f64x4,
    y1: f64x4,
}

impl Boxes {
    /// The bounding boxes of the segments `a b`, lane by lane.
    #[inline(always)]
    fn of_segments(a: (f64x4, f64x4), b: (f64x4, f64x4)) -> Self {
        Self {
            x0: a.0.fast_min(b.0),
            x1: a.0.fast_max(b.0),
            y0: a.1.fast_min(b.1),
            y1: a.1.fast_max(b.1),
        }
    }

    /// Lane `l`'s box in every lane.
    #[inline(always)]
    fn lane(&self, l: usize) -> Self {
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
    fn grown(&self, e: f64x4) -> Self {
        Self {
            x0: self.x0 - e,
            x1: self.x1 + e,
            y0: self.y0 - e,
            y1: self.y1 + e,
        }
    }

    /// Bit `l`: the lane-`l` boxes overlap or touch.
    #[inline(always)]
    fn overlap(&self, other: &Self) -> i32 {
        (self.x0.cmp_le(other.x1)
            & self.x1.cmp_ge(other.x0)
            & self.y0.cmp_le(other.y1)
            & self.y1.cmp_ge(other.y0))
        .move_mask()
    }
}

/// Four rectangles, one per lane: centre, rotation and half extents.
#[derive(Clone, Copy, Debug)]
struct RectFrames {
    center: (f64x4, f64x4),
    cos: f64x4,
    sin: f64x4,
    half: (f64x4, f64x4),
}

impl RectFrames {
    /// Lane `l`'s rectangle in every lane.
    #[inline(always)]
    fn lane(&self, l: usize) -> Self {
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
    fn touched_by(&self, a: (f64x4, f64x4), b: (f64x4, f64x4), reach: f64x4) -> i32 {
        let (c, s) = (self.cos, self.sin);
        let local = |p: (f64x4, f64x4)| {
            let (dx, dy) = (p.0 - self.center.0, p.1 - self.center.1);
            (c * dx + s * dy, c * dy - s * dx)
        };
        capsule_touches_rect_lanes(local(a), local(b), self.half, reach)
    }
}

/// Per lane, `p + (v_l + v_{l-1} + v_{l-2} + v_{l-3})` summed as
/// `p + ((v_l + v_{l-1}) + (v_{l-2} + v_{l-3}))` (terms before lane 0 are
/// 0): the end points of a chain of link vectors `v` starting at `p`, in
/// two shifts and adds. [`batch`] sums across registers in the same order.
#[inline(always)]
fn chain_sum(v: f64x4, p: f64) -> f64x4 {
    let [v0, v1, v2, _] = v.to_array();
    let pairs = v + f64x4::from([0.0, v0, v1, v2]);
    let [s0, s1, _, _] = pairs.to_array();
    (pairs + f64x4::from([0.0, 0.0, s0, s1])) + f64x4::splat(p)
}

/// Lane `lane` of `v` in every lane.
#[inline(always)]
fn broadcast(v: &f64x4, lane: usize) -> f64x4 {
    f64x4::splat(v.as_array_ref()[lane])
}

/// `[p, v_0, v_1, v_2]`: the start points of the links whose end points
/// are `v`, the first starting at `p`.
#[inline(always)]
fn starts(v: f64x4, p: f64) -> f64x4 {
    let [v0, v1, v2, _] = v.to_array();
    f64x4::from([p, v0, v1, v2])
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
struct ObstacleBlock {
    /// The link (group `link / LANES`, lane `link % LANES`).
    link: u32,
    /// The number of obstacles in the block (the lanes in use).
    len: u32,
    reach: f64,
    /// Each rectangle's [`WorldBounds`] for this link.
    world: Boxes,
    rects: RectFrames,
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
    fn touched(&self, groups: &[LinkSegments]) -> bool {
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

/// One link against the earlier links of one [`LinkSegments`] group that
/// it must not touch (the lanes in `lanes`).
#[derive(Clone, Copy, Debug)]
struct PairStep {
    /// The later link (group `link / LANES`, lane `link % LANES`).
    link: u32,
    /// The group of the earlier links.
    group: u32,
    /// Bit `l`: lane `l` of `group` is tested.
    lanes: i32,
    /// `r_i + r_j + margin` per lane.
    contact: f64x4,
    /// Its square.
    contact2: f64x4,
}

impl PairStep {
    /// Whether the link touches one of the lanes' links: bounding boxes
    /// grown by the contact distance on every lane at once, then the exact
    /// segment distance where they overlap.
    #[inline(always)]
    fn touched(&self, groups: &[LinkSegments]) -> bool {
        let (one, l) = (
            &groups[self.link as usize / LANES],
            self.link as usize % LANES,
        );
        let other = &groups[self.group as usize];
        let grown = one.bounds.lane(l).grown(self.contact);
        let overlap = other.bounds.overlap(&grown) & self.lanes;
        if overlap == 0 {
            return false;
        }
        let (a, b) = one.lane(l);
        let (c, d) = ((other.ax, other.ay), (other.bx, other.by));
        overlap & capsules_touch_lanes(c, d, a, b, self.contact2) != 0
    }
}

/// One step of the check. The steps are stored by value, in order, so that
/// the check reads them front to back without an indirection.
#[derive(Clone, Copy, Debug)]
#[allow(clippy::large_enum_variant)]
enum Step {
    Obstacles(ObstacleBlock),
    Pairs(PairStep),
}

impl Step {
    /// Whether the step finds a contact, given the links.
    #[inline(always)]
    fn touches(&self, groups: &[LinkSegments]) -> bool {
        match self {
            Step::Obstacles(block) => block.touched(groups),
            Step::Pairs(pairs) => pairs.touched(groups),
        }
    }
}

/// Random states the builder draws to order the check's steps.
const ORDER_SAMPLES: usize = 2048;

/// Builds a [`PlanarArmChecker`] from links, obstacles and options.
///
/// ```
/// use waymaker::StateValidityChecker;
/// use waymaker_robot::checker::{PlanarArmChecker, PlanarLink};
/// use waymaker_robot::scene::RectObstacle;
/// let link = PlanarLink { length: 0.1, radius: 0.01, limits: (-3.0, 3.0) };
/// let checker = PlanarArmChecker::builder([0.0, 0.0], vec![link; 3])
///     .obstacle(RectObstacle::axis_aligned([0.25, 0.0], [0.02, 0.02]))
///     .safety_margin(0.005)
///     .build()
///     .unwrap();
/// assert!(!checker.is_valid(&[0.0, 0.0, 0.0]));
/// assert!(checker.is_valid(&[1.5, 0.0, 0.0]));
/// ```
#[derive(Clone, Debug)]
pub struct PlanarArmCheckerBuilder {
    base: [f64; 2],
    links: Vec<PlanarLink>,
    obstacles: Vec<RectObstacle>,
    margin: f64,
    allowed_pairs: Vec<(usize, usize)>,
    self_collision: bool,
}

impl PlanarArmCheckerBuilder {
    /// Adds a static obstacle.
    pub fn obstacle(mut self, obstacle: RectObstacle) -> Self {
        self.obstacles.push(obstacle);
        self
    }

    /// Adds static obstacles.
    pub fn obstacles(mut self, obstacles: impl IntoIterator<Item = RectObstacle>) -> Self {
        self.obstacles.extend(obstacles);
        self
    }

    /// Clearance below which a state counts as colliding (default 0: only
    /// touching or overlapping collides). Negative values tolerate that much
    /// penetration, as MoPA-RL's 2-D check does (−0.0015).
    pub fn safety_margin(mut self, margin: f64) -> Self {
        self.margin = margin;
        self
    }

    /// Lets links `i` and `j` touch (e.g. links that share a gripper mount).
    pub fn allow_pair(mut self, i: usize, j: usize) -> Self {
        self.allowed_pairs.push((i.min(j), i.max(j)));
        self
    }

    /// Turns the self-collision check on (default) or off.
    pub fn self_collision(mut self, enabled: bool) -> Self {
        self.self_collision = enabled;
        self
    }

    /// Validates the numbers and precomputes the checker.
    pub fn build(self) -> Result<PlanarArmChecker> {
        let n = self.links.len();
        if n == 0 {
            return Err(Error::InvalidInput(
                "a planar arm needs at least one link".into(),
            ));
        }
        if !self.margin.is_finite() {
            return Err(Error::InvalidInput(format!(
                "safety margin must be finite, got {}",
                self.margin
            )));
        }
        for (i, l) in self.links.iter().enumerate() {
            if !(l.length.is_finite() && l.length > 0.0) {
                return Err(Error::InvalidInput(format!(
                    "link {i}: length must be finite and > 0, got {}",
                    l.length
                )));
            }
            if !(l.radius.is_finite() && l.radius >= 0.0 && l.radius + self.margin >= 0.0) {
                return Err(Error::InvalidInput(format!(
                    "link {i}: radius {} (with safety margin {}) must be finite and >= 0",
                    l.radius, self.margin
                )));
            }
        }
        for &(i, j) in &self.allowed_pairs {
            if j >= n {
                return Err(Error::InvalidInput(format!(
                    "allowed pair ({i}, {j}): the arm has {n} links"
                )));
            }
        }
        for (k, ob) in self.obstacles.iter().enumerate() {
            ob.validate("<checker>", &format!("obstacles[{k}]"))?;
        }
        let limits = JointLimits::new(self.links.iter().map(|l| l.limits).collect())?;

        // The whole of link i lies within the sum of the lengths up to it
        // from the base: an obstacle farther than that plus the link's
        // reach is out of its reach in every configuration (a conservative,
        // exact rejection).
        let mut reach_from_base = 0.0;
        let reach_limits: Vec<f64> = self
            .links
            .iter()
            .map(|l| {
                reach_from_base += l.length;
                reach_from_base + (l.radius + self.margin)
            })
            .collect();
        let base_dist2: Vec<f64> = self
            .obstacles
            .iter()
            .map(|ob| ob.point_dist2(self.base))
            .collect();
        let reaches =
            |link: usize, ob: usize| base_dist2[ob] <= reach_limits[link] * reach_limits[link];

        let lengths: Vec<f64> = self.links.iter().map(|l| l.length).collect();
        let groups = groups_of(n);
        let mut group_lengths = vec![f64x4::ZERO; groups];
        for (i, &length) in lengths.iter().enumerate() {
            group_lengths[i / LANES].as_array_mut()[i % LANES] = length;
        }
        // One step per link and group of earlier links it must not touch:
        // the non-adjacent ones (`j + 2 <= i`) that are not allowed.
        let mut pair_steps = Vec::new();
        for (i, link) in self
            .links
            .iter()
            .enumerate()
            .filter(|_| self.self_collision)
        {
            for group in 0..groups {
                let mut step = PairStep {
                    link: i as u32,
                    group: group as u32,
                    lanes: 0,
                    contact: f64x4::ZERO,
                    contact2: f64x4::ZERO,
                };
                let earlier = group * LANES..((group + 1) * LANES).min(i.saturating_sub(1));
                for j in earlier.filter(|&j| !self.allowed_pairs.contains(&(j, i))) {
                    let contact = link.radius + self.links[j].radius + self.margin;
                    step.lanes |= 1 << (j % LANES);
                    step.contact.as_array_mut()[j % LANES] = contact;
                    step.contact2.as_array_mut()[j % LANES] = contact * contact;
                }
                if step.lanes != 0 {
                    pair_steps.push(step);
                }
            }
        }
        let mut obstacle_blocks = Vec::new();
        for (i, link) in self.links.iter().enumerate() {
            let reach = link.radius + self.margin;
            let mut lane = LANES;
            for (k, ob) in self.obstacles.iter().enumerate() {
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
        let order = obstacle_blocks
            .into_iter()
            .map(Step::Obstacles)
            .chain(pair_steps.into_iter().map(Step::Pairs))
            .collect();
        let mut checker = PlanarArmChecker {
            base: self.base,
            limits,
            lengths,
            group_lengths,
            margin: self.margin,
            order,
        };
        checker.order_steps_by_rejections();
        Ok(checker)
    }
}

/// The exact, allocation-free validity checker of a planar capsule arm among
/// rectangles (see the module docs). `Send + Sync`; share it with `Arc`.
#[derive(Clone, Debug)]
pub struct PlanarArmChecker {
    base: [f64; 2],
    limits: JointLimits,
    /// The link lengths, one by one (the batched check).
    lengths: Vec<f64>,
    /// The same, [`LANES`] per group (0 past the last link).
    group_lengths: Vec<f64x4>,
    margin: f64,
    /// The steps of the check, the ones that reject most often first.
    order: Vec<Step>,
}

thread_local! {
    static LONG_ARM_SCRATCH: RefCell<Vec<LinkSegments>> = const { RefCell::new(Vec::new()) };
}

/// The groups of [`LinkSegments`] that hold `n` links.
const fn groups_of(n: usize) -> usize {
    n.div_ceil(LANES)
}

impl PlanarArmChecker {
    /// A builder for an arm with joint 0 at `base`.
    pub fn builder(base: [f64; 2], links: Vec<PlanarLink>) -> PlanarArmCheckerBuilder {
        PlanarArmCheckerBuilder {
            base,
            links,
            obstacles: Vec::new(),
            margin: 0.0,
            allowed_pairs: Vec::new(),
            self_collision: true,
        }
    }

    /// A builder for a bench-format arm.
    pub fn builder_for_arm(arm: &PlanarArm) -> PlanarArmCheckerBuilder {
        let links = arm
            .link_lengths
            .iter()
            .zip(&arm.joint_limits)
            .map(|(&length, b)| PlanarLink {
                length,
                radius: arm.link_radius,
                limits: (b[0], b[1]),
            })
            .collect();
        Self::builder(arm.base, links)
    }

    /// The checker of a scene, with the format's exact semantics (no margin,
    /// every non-adjacent pair checked). The scene must be valid, which
    /// [`PlanningScene::from_json_file`] guarantees.
    pub fn from_scene(scene: &PlanningScene) -> PlanarArmChecker {
        Self::try_from_scene(scene).expect("a validated scene builds a checker")
    }

    /// As [`Self::from_scene`], returning an error for an invalid scene.
    pub fn try_from_scene(scene: &PlanningScene) -> Result<PlanarArmChecker> {
        scene.arm.validate(&scene.name)?;
        Self::builder_for_arm(&scene.arm)
            .obstacles(scene.obstacles.iter().copied())
            .build()
    }

    /// Number of links.
    pub fn num_links(&self) -> usize {
        self.lengths.len()
    }

    /// The safety margin in use.
    pub fn safety_margin(&self) -> f64 {
        self.margin
    }

    /// Joint positions `p_0 … p_n` (`p_n` is the tip) written into `out`
    /// (length `n + 1`); the same kinematics the check uses.
    pub fn joint_positions_into(&self, q: &[f64], out: &mut [[f64; 2]]) {
        let n = self.lengths.len();
        assert_eq!(q.len(), n, "state has the wrong dimension");
        assert_eq!(out.len(), n + 1, "output needs n + 1 points");
        self.with_scratch(|groups| {
            self.forward_kinematics(q, groups);
            out[0] = self.base;
            for (i, p) in out[1..].iter_mut().enumerate() {
                let g = &groups[i / LANES];
                *p = [
                    g.bx.as_array_ref()[i % LANES],
                    g.by.as_array_ref()[i % LANES],
                ];
            }
        });
    }

    /// Runs `f` with scratch for the arm's link groups: on the stack up to
    /// [`MAX_STACK_LINKS`] links (a small buffer for short arms), a reused
    /// thread-local buffer beyond.
    fn with_scratch<R>(&self, f: impl FnOnce(&mut [LinkSegments]) -> R) -> R {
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
    fn forward_kinematics(&self, q: &[f64], groups: &mut [LinkSegments]) {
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

    /// Joint positions `p_0 … p_n`, allocating.
    pub fn joint_positions(&self, q: &[f64]) -> Vec<[f64; 2]> {
        let mut out = vec![[0.0; 2]; self.lengths.len() + 1];
        self.joint_positions_into(q, &mut out);
        out
    }

    /// Collision test of a state already inside the limits; `groups` is
    /// scratch for exactly the arm's link groups (of known length, so that
    /// the loops unroll).
    #[inline(always)]
    fn collision_free(&self, q: &[f64], groups: &mut [LinkSegments]) -> bool {
        self.forward_kinematics(q, groups);
        for step in &self.order {
            if step.touches(groups) {
                return false;
            }
        }
        true
    }

    /// Orders the steps so that a colliding state is rejected as early as
    /// possible: greedily, the next step is the one that finds a contact
    /// in the most sample states no earlier step has rejected (the check
    /// stops at the first contact). The samples are [`ORDER_SAMPLES`]
    /// uniform random states within the joint limits, the distribution
    /// sampling planners draw from, with a fixed seed (the same scene always
    /// gives the same order). Which steps run on a valid state never
    /// depends on the order, only how soon a colliding one is rejected.
    fn order_steps_by_rejections(&mut self) {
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

impl PlanarArmChecker {
    #[inline(never)]
    fn collision_free_long(&self, q: &[f64]) -> bool {
        self.with_scratch(|groups| self.collision_free(q, groups))
    }
}

impl StateValidityChecker for PlanarArmChecker {
    fn joint_limits(&self) -> &JointLimits {
        &self.limits
    }

    /// Exact semantics of the scene format; a state of the wrong dimension
    /// or with a NaN is invalid.
    #[inline]
    fn is_valid(&self, q: &[f64]) -> bool {
        self.limits.contains(q) && self.collision_free_one(q)
    }

    /// Checks several states at once, one per vector lane: the forward
    /// kinematics and box tests of four states together, exact tests only
    /// where the box tests cannot separate. Each lane computes what
    /// [`Self::is_valid`] computes, so the answer is the same.
    fn all_valid(&self, states: &[f64]) -> bool {
        let mut valid = [false; 64];
        states
            .chunks(64 * self.lengths.len())
            .all(|part| self.validity_batched(part, &mut valid, true))
    }

    /// Checks several states at once as [`Self::all_valid`] does, and
    /// reports each one.
    fn validity_of_each(&self, states: &[f64], valid: &mut [bool]) {
        let n = self.lengths.len();
        if states.len() % n != 0 || valid.len() != states.len() / n {
            valid.fill(false);
            return;
        }
        self.validity_batched(states, valid, false);
    }
}

impl PlanarArmChecker {
    /// The collision test of one state already inside the limits.
    #[inline(always)]
    fn collision_free_one(&self, q: &[f64]) -> bool {
        unrolled_by_links!(self.lengths.len(), K => {
            let mut groups = [LinkSegments::ZERO; groups_of(K)];
            self.collision_free(&q[..K], &mut groups)
        }, _ => self.collision_free_long(q))
    }
}
