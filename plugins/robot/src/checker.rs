//! The fast exact validity checker of a planar capsule-link arm among
//! rectangle obstacles — the check a sampling planner calls millions of times.
//!
//! Per state it checks the joint limits, then computes every joint position
//! with a branch-free `sin_cos` evaluated [`LANES`] cumulative angles at a
//! time ([`sin_cos_x4`], one vector register). Each link is then tested
//! against the obstacles that can reach it and against the earlier
//! non-adjacent links, returning at the first contact:
//!
//! * **Obstacles, [`LANES`] at a time.** The link's end points are moved into
//!   each obstacle's frame and the capsule's bounding box there is compared
//!   with the rectangle: one separating-axis test on the rectangle's own axes,
//!   branch-free across the lanes. Only the obstacles it cannot separate
//!   (usually none) go through the exact capsule–rectangle test.
//! * **Self-collision.** The pair's bounding boxes (grown by the contact
//!   distance) first, the exact segment distance only when they overlap.
//!
//! Obstacles that no configuration of a link can touch are pruned once, when
//! the checker is built, so the cost grows with the obstacles near each link
//! rather than with all of them. No allocation per check (up to
//! [`MAX_STACK_LINKS`] links), and no branch on data except the early exits.

mod batch;

use std::cell::RefCell;

use waymaker::{Error, JointLimits, Result, StateValidityChecker};

use wide::{f64x4, CmpGe, CmpLe};

use crate::geometry::{capsule_touches_rect, capsules_touch, sin_cos_x4};
use crate::scene::{PlanarArm, PlanningScene, RectObstacle};

/// Arms up to this many links keep their scratch poses on the stack; longer
/// ones use a reused thread-local buffer (still no allocation per check).
pub const MAX_STACK_LINKS: usize = 32;

/// Obstacles (and angles) handled together by the check: four `f64` fill
/// one 256-bit vector register.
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

#[derive(Clone, Copy, Debug)]
struct LinkData {
    length: f64,
    /// `radius + margin`: the capsule–rectangle contact distance.
    reach: f64,
    /// Range of this link's blocks in `PlanarArmChecker::obstacles`.
    obstacles: (u32, u32),
    /// Range of this link's pairs in `PlanarArmChecker::pairs`.
    pairs: (u32, u32),
}

/// [`LANES`] obstacles one link can reach, structure of arrays. Unused lanes
/// hold an obstacle that every box test separates (`grown = -inf`).
#[derive(Clone, Copy, Debug)]
struct ObstacleLanes {
    center_x: f64x4,
    center_y: f64x4,
    cos: f64x4,
    sin: f64x4,
    /// Half extents grown by the link's reach: the bounds of the box test.
    grown_x: f64x4,
    grown_y: f64x4,
    half: [[f64; 2]; LANES],
}

impl ObstacleLanes {
    fn empty() -> Self {
        Self {
            center_x: f64x4::ZERO,
            center_y: f64x4::ZERO,
            cos: f64x4::ONE,
            sin: f64x4::ZERO,
            grown_x: f64x4::splat(f64::NEG_INFINITY),
            grown_y: f64x4::splat(f64::NEG_INFINITY),
            half: [[0.0; 2]; LANES],
        }
    }

    fn set(&mut self, lane: usize, ob: &RectObstacle, reach: f64) {
        let (sin, cos) = ob.angle.sin_cos();
        let [hx, hy] = ob.half_extents;
        self.center_x.as_array_mut()[lane] = ob.center[0];
        self.center_y.as_array_mut()[lane] = ob.center[1];
        self.cos.as_array_mut()[lane] = cos;
        self.sin.as_array_mut()[lane] = sin;
        self.grown_x.as_array_mut()[lane] = hx + reach;
        self.grown_y.as_array_mut()[lane] = hy + reach;
        self.half[lane] = [hx, hy];
    }

    /// Whether the capsule `a b` of radius `reach` touches one of the
    /// obstacles: the box test on every lane at once, then the exact test
    /// on the lanes it cannot separate.
    #[inline(always)]
    fn touched_by(&self, a: [f64; 2], b: [f64; 2], reach: f64) -> bool {
        let (c, s) = (self.cos, self.sin);
        let (ax, ay) = (
            f64x4::splat(a[0]) - self.center_x,
            f64x4::splat(a[1]) - self.center_y,
        );
        let (bx, by) = (
            f64x4::splat(b[0]) - self.center_x,
            f64x4::splat(b[1]) - self.center_y,
        );
        let (lax, lay) = (c * ax + s * ay, c * ay - s * ax);
        let (lbx, lby) = (c * bx + s * by, c * by - s * bx);
        let (gx, gy) = (self.grown_x, self.grown_y);
        let hit = lax.fast_min(lbx).cmp_le(gx)
            & lax.fast_max(lbx).cmp_ge(-gx)
            & lay.fast_min(lby).cmp_le(gy)
            & lay.fast_max(lby).cmp_ge(-gy);
        let mut mask = hit.move_mask();
        if mask == 0 {
            return false;
        }
        let (lax, lay, lbx, lby) = (
            lax.to_array(),
            lay.to_array(),
            lbx.to_array(),
            lby.to_array(),
        );
        while mask != 0 {
            let l = mask.trailing_zeros() as usize;
            mask &= mask - 1;
            if capsule_touches_rect([lax[l], lay[l]], [lbx[l], lby[l]], self.half[l], reach) {
                return true;
            }
        }
        false
    }
}

#[derive(Clone, Copy, Debug)]
struct PairData {
    other: u32,
    /// `r_i + r_j + margin`.
    contact: f64,
    /// Its square.
    contact2: f64,
}

/// One step of the check: a link against one block of obstacles, or a link
/// against the earlier links it may touch.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Step {
    Obstacles { link: u32, block: u32 },
    Pairs { link: u32 },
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

        let mut links = Vec::with_capacity(n);
        let mut obstacles: Vec<ObstacleLanes> = Vec::new();
        let mut pairs = Vec::new();
        for (i, l) in self.links.iter().enumerate() {
            let reach = l.radius + self.margin;
            let start = obstacles.len() as u32;
            let mut lane = LANES;
            for (k, ob) in self.obstacles.iter().enumerate() {
                if !reaches(i, k) {
                    continue;
                }
                if lane == LANES {
                    obstacles.push(ObstacleLanes::empty());
                    lane = 0;
                }
                obstacles.last_mut().expect("pushed").set(lane, ob, reach);
                lane += 1;
            }
            let pair_start = pairs.len() as u32;
            if self.self_collision {
                for j in 0..i.saturating_sub(1) {
                    if self.allowed_pairs.contains(&(j, i)) {
                        continue;
                    }
                    let contact = l.radius + self.links[j].radius + self.margin;
                    pairs.push(PairData {
                        other: j as u32,
                        contact,
                        contact2: contact * contact,
                    });
                }
            }
            links.push(LinkData {
                length: l.length,
                reach,
                obstacles: (start, obstacles.len() as u32),
                pairs: (pair_start, pairs.len() as u32),
            });
        }
        let mut order = Vec::new();
        for (i, link) in links.iter().enumerate() {
            for block in link.obstacles.0..link.obstacles.1 {
                order.push(Step::Obstacles {
                    link: i as u32,
                    block,
                });
            }
            if link.pairs.0 < link.pairs.1 {
                order.push(Step::Pairs { link: i as u32 });
            }
        }
        // The batched check takes each obstacle from the first link that
        // can reach it to the tip.
        let mut batch_obstacles = Vec::new();
        for (k, ob) in self.obstacles.iter().enumerate() {
            if let Some(first) = (0..n).position(|i| reaches(i, k)) {
                let (sin, cos) = ob.angle.sin_cos();
                batch_obstacles.push(batch::BatchObstacle {
                    center: ob.center,
                    cos,
                    sin,
                    half: ob.half_extents,
                    first_link: first as u32,
                });
            }
        }
        let mut checker = PlanarArmChecker {
            base: self.base,
            limits,
            links,
            obstacles,
            pairs,
            margin: self.margin,
            order,
            batch_obstacles,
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
    links: Vec<LinkData>,
    obstacles: Vec<ObstacleLanes>,
    pairs: Vec<PairData>,
    margin: f64,
    /// The steps of the check, the ones that reject most often first.
    order: Vec<Step>,
    /// The obstacles one by one, for the batched check.
    batch_obstacles: Vec<batch::BatchObstacle>,
}

thread_local! {
    static LONG_ARM_SCRATCH: RefCell<Vec<[f64; 2]>> = const { RefCell::new(Vec::new()) };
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
        self.links.len()
    }

    /// The safety margin in use.
    pub fn safety_margin(&self) -> f64 {
        self.margin
    }

    /// Joint positions `p_0 … p_n` (`p_n` is the tip) written into `out`
    /// (length `n + 1`); the same kinematics the check uses.
    pub fn joint_positions_into(&self, q: &[f64], out: &mut [[f64; 2]]) {
        assert_eq!(q.len(), self.links.len(), "state has the wrong dimension");
        assert_eq!(out.len(), self.links.len() + 1, "output needs n + 1 points");
        self.forward_kinematics(q, &self.links, out);
    }

    /// Forward kinematics of `links` (the whole arm; a slice of known length
    /// lets the loops unroll): the cumulative angles, their sines and
    /// cosines [`LANES`] at a time, and the joint positions into `points`
    /// (`n + 1` of them).
    #[inline(always)]
    fn forward_kinematics(&self, q: &[f64], links: &[LinkData], points: &mut [[f64; 2]]) {
        let mut theta = 0.0;
        let mut p = self.base;
        points[0] = p;
        for (chunk, group) in links.chunks(LANES).enumerate() {
            let first = chunk * LANES;
            let mut angles = [0.0; LANES];
            for (angle, &qi) in angles.iter_mut().zip(&q[first..first + group.len()]) {
                theta += qi;
                *angle = theta;
            }
            let (s, c) = sin_cos_x4(f64x4::from(angles));
            let (s, c) = (s.to_array(), c.to_array());
            for (l, link) in group.iter().enumerate() {
                p = [p[0] + link.length * c[l], p[1] + link.length * s[l]];
                points[first + l + 1] = p;
            }
        }
    }

    /// Joint positions `p_0 … p_n`, allocating.
    pub fn joint_positions(&self, q: &[f64]) -> Vec<[f64; 2]> {
        let mut out = vec![[0.0; 2]; self.links.len() + 1];
        self.joint_positions_into(q, &mut out);
        out
    }

    /// Collision test of a state already inside the limits, for the arm's
    /// `links` (the whole arm; passed as a slice of known length so that the
    /// loops unroll). `points` holds at least `n + 1` points of scratch.
    #[inline(always)]
    fn collision_free(&self, q: &[f64], links: &[LinkData], points: &mut [[f64; 2]]) -> bool {
        let n = links.len();
        self.forward_kinematics(q, links, points);
        for &step in &self.order {
            if self.step_touches(step, &links[..n], &points[..=n]) {
                return false;
            }
        }
        true
    }

    /// Whether a step of the check finds a contact, given the joint
    /// positions.
    #[inline(always)]
    fn step_touches(&self, step: Step, links: &[LinkData], points: &[[f64; 2]]) -> bool {
        match step {
            Step::Obstacles { link, block } => {
                let i = link as usize;
                self.obstacles[block as usize].touched_by(points[i], points[i + 1], links[i].reach)
            }
            Step::Pairs { link } => self.pairs_touch(&links[link as usize], link as usize, points),
        }
    }

    /// Whether link `i` touches one of the earlier links it is checked
    /// against: bounding boxes grown by the contact distance first, for all
    /// the pairs without a branch, then the exact test on the rest.
    #[inline(always)]
    fn pairs_touch(&self, link: &LinkData, i: usize, points: &[[f64; 2]]) -> bool {
        let (a, b) = (points[i], points[i + 1]);
        let (ax0, ax1) = if a[0] < b[0] {
            (a[0], b[0])
        } else {
            (b[0], a[0])
        };
        let (ay0, ay1) = if a[1] < b[1] {
            (a[1], b[1])
        } else {
            (b[1], a[1])
        };
        let (s0, s1) = link.pairs;
        for chunk in self.pairs[s0 as usize..s1 as usize].chunks(64) {
            let mut mask = 0u64;
            for (k, pair) in chunk.iter().enumerate() {
                let j = pair.other as usize;
                let (c, d) = (points[j], points[j + 1]);
                let e = pair.contact;
                let apart = (c[0].min(d[0]) > ax1 + e)
                    | (c[0].max(d[0]) < ax0 - e)
                    | (c[1].min(d[1]) > ay1 + e)
                    | (c[1].max(d[1]) < ay0 - e);
                mask |= u64::from(!apart) << k;
            }
            while mask != 0 {
                let pair = &chunk[mask.trailing_zeros() as usize];
                mask &= mask - 1;
                let j = pair.other as usize;
                if capsules_touch(points[j], points[j + 1], a, b, pair.contact2) {
                    return true;
                }
            }
        }
        false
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
        let n = self.links.len();
        let steps = self.order.len();
        let samples = ORDER_SAMPLES.min(4_000_000 / steps.max(1)).max(64);
        let mut rng = waymaker::SeededRng::seed_from_u64(0x5eed_0bde);
        let mut q = vec![0.0; n];
        let mut points = vec![[0.0; 2]; n + 1];
        // hits[sample * steps + k]: step k finds a contact in the sample.
        let mut hits = vec![false; samples * steps];
        for row in hits.chunks_exact_mut(steps.max(1)) {
            for (x, &(lo, hi)) in q.iter_mut().zip(self.limits.bounds()) {
                *x = rng.random_range(lo..=hi);
            }
            self.joint_positions_into(&q, &mut points);
            for (h, &step) in row.iter_mut().zip(&self.order) {
                *h = self.step_touches(step, &self.links, &points);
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

/// Runs `collision_free` on an arm of exactly `$k` links with stack scratch
/// of exactly the needed size, so that every loop has a constant trip count.
macro_rules! dispatch_by_links {
    ($self:ident, $q:ident, $n:ident, $($k:literal)*) => {
        match $n {
            $($k => {
                let mut points = [[0.0; 2]; $k + 1];
                $self.collision_free(&$q[..$k], &$self.links[..$k], &mut points)
            })*
            _ => $self.collision_free_long($q),
        }
    };
}

impl PlanarArmChecker {
    #[inline(never)]
    fn collision_free_long(&self, q: &[f64]) -> bool {
        let n = self.links.len();
        if n <= MAX_STACK_LINKS {
            let mut points = [[0.0; 2]; MAX_STACK_LINKS + 1];
            return self.collision_free(q, &self.links, &mut points);
        }
        LONG_ARM_SCRATCH.with(|buf| {
            let mut buf = buf.borrow_mut();
            buf.resize(n + 1, [0.0; 2]);
            self.collision_free(q, &self.links, &mut buf)
        })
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
            .chunks(64 * self.links.len())
            .all(|part| self.validity_batched(part, &mut valid, true))
    }

    /// Checks several states at once as [`Self::all_valid`] does, and
    /// reports each one.
    fn validity_of_each(&self, states: &[f64], valid: &mut [bool]) {
        let n = self.links.len();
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
        let n = self.links.len();
        dispatch_by_links!(self, q, n, 1 2 3 4 5 6 7 8 9 10 11 12)
    }
}
