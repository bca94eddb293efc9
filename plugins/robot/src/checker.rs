//! The fast exact validity checker of a planar capsule-link arm among
//! rectangle obstacles — the check a sampling planner calls millions of times.
//!
//! Per state it checks the joint limits, computes every joint position with
//! one branch-free `sin_cos` per joint on the cumulative angle, then tests
//! each link against the earlier non-adjacent links and against the
//! obstacles that can reach it, returning at the first contact.
//! Each pair goes through a bounding-circle rejection, then the rectangle
//! grown by the radius, then the exact segment distance. Obstacles that no
//! configuration of a link can touch are pruned once, when the checker is
//! built. No allocation per check (up to [`MAX_STACK_LINKS`] links).

use std::cell::RefCell;

use waymaker::{Error, JointLimits, Result, StateValidityChecker};

use crate::geometry::{capsule_touches_rect, segment_segment_dist2, sin_cos};
use crate::scene::{PlanarArm, PlanningScene, RectObstacle};

/// Arms up to this many links keep their scratch poses on the stack; longer
/// ones use a reused thread-local buffer (still no allocation per check).
pub const MAX_STACK_LINKS: usize = 32;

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
    /// Bounding-circle radius of the grown capsule.
    bound: f64,
    obstacles: (u32, u32),
    pairs: (u32, u32),
}

#[derive(Clone, Copy, Debug)]
struct ObstacleData {
    center: [f64; 2],
    cos: f64,
    sin: f64,
    half: [f64; 2],
    /// Circumradius of the rectangle.
    bound: f64,
}

#[derive(Clone, Copy, Debug)]
struct PairData {
    other: u32,
    /// `(r_i + r_j + margin)^2`.
    contact2: f64,
    /// Squared bounding distance of the two grown capsules' centres, times
    /// 4 (the check compares doubled midpoints).
    bound2_x4: f64,
}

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

        let mut links = Vec::with_capacity(n);
        let mut obstacles = Vec::new();
        let mut pairs = Vec::new();
        let mut reach_from_base = 0.0;
        for (i, l) in self.links.iter().enumerate() {
            reach_from_base += l.length;
            let reach = l.radius + self.margin;
            let start = obstacles.len() as u32;
            for ob in &self.obstacles {
                let data = ObstacleData::new(ob);
                // The whole link lies within `reach_from_base` of the base:
                // an obstacle farther than that (plus the radius) is out of
                // its reach in every configuration.
                // (conservative, exact rejection)
                let base_local = data.local(self.base);
                let d2 = crate::geometry::point_rect_dist2(base_local, data.half);
                let limit = reach_from_base + reach;
                if d2 <= limit * limit {
                    obstacles.push(data);
                }
            }
            let pair_start = pairs.len() as u32;
            if self.self_collision {
                for j in 0..i.saturating_sub(1) {
                    if self.allowed_pairs.contains(&(j, i)) {
                        continue;
                    }
                    let o = &self.links[j];
                    let contact = l.radius + o.radius + self.margin;
                    let bound = 0.5 * (l.length + o.length) + contact;
                    pairs.push(PairData {
                        other: j as u32,
                        contact2: contact * contact,
                        bound2_x4: 4.0 * bound * bound,
                    });
                }
            }
            links.push(LinkData {
                length: l.length,
                reach,
                bound: 0.5 * l.length + reach,
                obstacles: (start, obstacles.len() as u32),
                pairs: (pair_start, pairs.len() as u32),
            });
        }
        Ok(PlanarArmChecker {
            base: self.base,
            limits,
            links,
            obstacles,
            pairs,
            margin: self.margin,
        })
    }
}

impl ObstacleData {
    fn new(ob: &RectObstacle) -> Self {
        let (sin, cos) = ob.angle.sin_cos();
        let half = ob.half_extents;
        Self {
            center: ob.center,
            cos,
            sin,
            half,
            bound: (half[0] * half[0] + half[1] * half[1]).sqrt(),
        }
    }

    #[inline(always)]
    fn local(&self, p: [f64; 2]) -> [f64; 2] {
        let (dx, dy) = (p[0] - self.center[0], p[1] - self.center[1]);
        [
            self.cos * dx + self.sin * dy,
            -self.sin * dx + self.cos * dy,
        ]
    }
}

/// The exact, allocation-free validity checker of a planar capsule arm among
/// rectangles (see the module docs). `Send + Sync`; share it with `Arc`.
#[derive(Clone, Debug)]
pub struct PlanarArmChecker {
    base: [f64; 2],
    limits: JointLimits,
    links: Vec<LinkData>,
    obstacles: Vec<ObstacleData>,
    pairs: Vec<PairData>,
    margin: f64,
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
        let mut p = self.base;
        let mut theta = 0.0;
        out[0] = p;
        for (i, link) in self.links.iter().enumerate() {
            theta += q[i];
            let (s, c) = sin_cos(theta);
            p = [p[0] + link.length * c, p[1] + link.length * s];
            out[i + 1] = p;
        }
    }

    /// Joint positions `p_0 … p_n`, allocating.
    pub fn joint_positions(&self, q: &[f64]) -> Vec<[f64; 2]> {
        let mut out = vec![[0.0; 2]; self.links.len() + 1];
        self.joint_positions_into(q, &mut out);
        out
    }

    /// Collision test of a state already inside the limits. `starts` holds
    /// at least `n + 1` points of scratch.
    #[inline(always)]
    fn collision_free(&self, q: &[f64], starts: &mut [[f64; 2]]) -> bool {
        let links = &self.links;
        let n = links.len();
        // Forward kinematics first, branch-free so the sin/cos of all links
        // overlap in the pipeline.
        let mut p = self.base;
        let mut theta = 0.0;
        starts[0] = p;
        for i in 0..n {
            theta += q[i];
            let (s, c) = sin_cos(theta);
            p = [p[0] + links[i].length * c, p[1] + links[i].length * s];
            starts[i + 1] = p;
        }
        for (i, link) in links.iter().enumerate() {
            let (a, b) = (starts[i], starts[i + 1]);
            let mid = [0.5 * (a[0] + b[0]), 0.5 * (a[1] + b[1])];
            // Self-collision with earlier non-adjacent links: cheapest first.
            let (s0, s1) = link.pairs;
            for pair in &self.pairs[s0 as usize..s1 as usize] {
                let j = pair.other as usize;
                let (c, d) = (starts[j], starts[j + 1]);
                let (ex, ey) = (2.0 * mid[0] - c[0] - d[0], 2.0 * mid[1] - c[1] - d[1]);
                if ex * ex + ey * ey > pair.bound2_x4 {
                    continue;
                }
                if segment_segment_dist2(c, d, a, b) <= pair.contact2 {
                    return false;
                }
            }
            let (o0, o1) = link.obstacles;
            for ob in &self.obstacles[o0 as usize..o1 as usize] {
                let (ex, ey) = (mid[0] - ob.center[0], mid[1] - ob.center[1]);
                let bound = link.bound + ob.bound;
                if ex * ex + ey * ey > bound * bound {
                    continue;
                }
                if capsule_touches_rect(ob.local(a), ob.local(b), ob.half, link.reach) {
                    return false;
                }
            }
        }
        true
    }
}

/// Runs `collision_free` with exactly-sized stack scratch, so that small arms
/// neither zero a large buffer nor loop over unknown lengths.
macro_rules! dispatch_by_links {
    ($self:ident, $q:ident, $n:ident, $($k:literal)*) => {
        match $n {
            $($k => {
                let mut starts = [[0.0; 2]; $k + 1];
                $self.collision_free($q, &mut starts)
            })*
            _ => $self.collision_free_long($q),
        }
    };
}

impl PlanarArmChecker {
    #[inline(never)]
    fn collision_free_long(&self, q: &[f64]) -> bool {
        let n = self.links.len();
        if n < MAX_STACK_LINKS {
            let mut starts = [[0.0; 2]; MAX_STACK_LINKS + 1];
            return self.collision_free(q, &mut starts);
        }
        LONG_ARM_SCRATCH.with(|buf| {
            let mut buf = buf.borrow_mut();
            buf.resize(n + 1, [0.0; 2]);
            self.collision_free(q, &mut buf)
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
        let n = self.links.len();
        if q.len() != n {
            return false;
        }
        for (&x, &(lo, hi)) in q.iter().zip(self.limits.bounds()) {
            if !(x >= lo && x <= hi) {
                return false;
            }
        }
        dispatch_by_links!(self, q, n, 1 2 3 4 5 6 7 8 9 10 11 12)
    }
}
