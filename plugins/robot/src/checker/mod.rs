//! The fast exact validity checker of a planar capsule-link arm among
//! rectangle obstacles — the check a sampling planner calls millions of times.
//!
//! Per state it checks the joint limits, then runs the forward kinematics
//! [`LANES`] links at a time, one link per lane of a vector register
//! (`LinkSegments`): `sin_cos` of four cumulative angles at once
//! ([`sin_cos_x4`](crate::geometry::sin_cos_x4)), the link vectors summed
//! along the chain within the register, and each link's bounding box. Then
//! it runs its steps, returning at the first contact:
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
//!
//! The parts live in submodules: `kinematics` (the links' segments, their
//! bounding boxes and the scratch that holds them), `obstacle_steps` and
//! `pair_steps` (the two kinds of step, and how the builder makes them),
//! `ordering` (the steps and the order they run in), `batch` (several
//! states at once) and `tool` (capsules fixed to the last link, such as a
//! gripper, checked after the links, state by state).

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
mod kinematics;
mod obstacle_steps;
mod ordering;
mod pair_steps;
mod tool;

use waymaker::{Error, JointLimits, Result, StateValidityChecker};

use wide::f64x4;

use crate::planar_tool::ToolCapsule;
use crate::scene::{PlanarArm, PlanningScene, RectObstacle};
use kinematics::{groups_of, LinkSegments};
use obstacle_steps::obstacle_blocks;
use ordering::Step;
use pair_steps::pair_steps;
use tool::ToolCheck;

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
    tool: Vec<ToolCapsule>,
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

    /// Adds capsules fixed to the last link (a tool such as a gripper, see
    /// [`crate::planar_tool`]), checked against the obstacles and against
    /// the links not jointed to the last one.
    pub fn tool(mut self, capsules: impl IntoIterator<Item = ToolCapsule>) -> Self {
        self.tool.extend(capsules);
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
        for (k, c) in self.tool.iter().enumerate() {
            let finite = c.a.iter().chain(&c.b).all(|v| v.is_finite());
            if !(finite && c.radius.is_finite() && c.radius >= 0.0 && c.radius + self.margin >= 0.0)
            {
                return Err(Error::InvalidInput(format!(
                    "tool capsule {k}: ends {:?} {:?} and radius {} (with safety margin {}) must be finite, the radius >= 0",
                    c.a, c.b, c.radius, self.margin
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

        let lengths: Vec<f64> = self.links.iter().map(|l| l.length).collect();
        let groups = groups_of(n);
        let mut group_lengths = vec![f64x4::ZERO; groups];
        for (i, &length) in lengths.iter().enumerate() {
            group_lengths[i / LANES].as_array_mut()[i % LANES] = length;
        }
        let pair_steps = pair_steps(
            &self.links,
            &self.allowed_pairs,
            self.margin,
            self.self_collision,
        );
        let obstacle_blocks = obstacle_blocks(self.base, &self.links, &self.obstacles, self.margin);
        let order = obstacle_blocks
            .into_iter()
            .map(Step::Obstacles)
            .chain(pair_steps.into_iter().map(Step::Pairs))
            .collect();
        let tool = (!self.tool.is_empty()).then(|| {
            ToolCheck::new(
                self.base,
                &self.links,
                self.tool,
                &self.obstacles,
                self.margin,
                &self.allowed_pairs,
                self.self_collision,
            )
        });
        let mut checker = PlanarArmChecker {
            base: self.base,
            limits,
            lengths,
            group_lengths,
            margin: self.margin,
            order,
            tool,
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
    /// The check of the capsules fixed to the last link, if any.
    tool: Option<ToolCheck>,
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
            tool: Vec::new(),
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

    /// Joint positions `p_0 … p_n`, allocating.
    pub fn joint_positions(&self, q: &[f64]) -> Vec<[f64; 2]> {
        let mut out = vec![[0.0; 2]; self.lengths.len() + 1];
        self.joint_positions_into(q, &mut out);
        out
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
        self.limits.contains(q) && self.collision_free_one(q) && self.tool_free(q)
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
    /// Whether the tool (if any) is free at `q`.
    #[inline(always)]
    fn tool_free(&self, q: &[f64]) -> bool {
        self.tool.as_ref().is_none_or(|t| !t.touches(q))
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

    #[inline(never)]
    fn collision_free_long(&self, q: &[f64]) -> bool {
        self.with_scratch(|groups| self.collision_free(q, groups))
    }

    /// The collision test of one state already inside the limits.
    #[inline(always)]
    fn collision_free_one(&self, q: &[f64]) -> bool {
        unrolled_by_links!(self.lengths.len(), K => {
            let mut groups = [LinkSegments::ZERO; groups_of(K)];
            self.collision_free(&q[..K], &mut groups)
        }, _ => self.collision_free_long(q))
    }
}
