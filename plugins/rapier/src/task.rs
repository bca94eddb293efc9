//! The paper's planar tasks (section IV) as [`Simulator`]s: the 4-obstacle
//! Reacher and the 2- and 4-obstacle Pusher.
//!
//! # Observation
//! - Reacher (16): `cos q` (4), `sin q` (4), `qdot` (4), goal xy, end-effector xy.
//! - Pusher (20): the same, then object xy and object velocity xy (the
//!   content of MoPA-RL's 20-D observation).
//!
//! # Rewards and success
//! - Reacher: `R = -1[||p_eef - p_goal|| >= success_threshold]` (0.04);
//!   success (terminal) when the end effector is within the threshold.
//! - Pusher, [`PushReward::Paper`]: `R = -goal_weight ||p_eef - p_goal|| -
//!   object_weight ||p_eef - p_obj|| + success_bonus 1[success]` with the
//!   paper's 0.3, 0.9 and 150, as printed;
//!   [`PushReward::MopaDense`]: `R = -goal_weight ||p_obj - p_goal|| -
//!   object_weight ||p_eef - p_obj|| + success_bonus 1[success]` with
//!   MoPA-RL's 0.9, 0.3 and 150; [`PushReward::MopaGated`]: `R =
//!   object_weight g(||p_eef - p_obj||) + goal_weight g(||p_obj - p_goal||) +
//!   success_bonus 1[success]` with `g(d) = (1 - tanh(5 d)) 1[d < 0.1]` and
//!   MoPA-RL's current 0.1, 0.3 and 150; [`PushReward::GatedReach`]: `R =
//!   object_weight g(||p_eef - p_obj||) - goal_weight ||p_obj - p_goal|| +
//!   success_bonus 1[success]` with 0.1, 0.9 and 150 (the gated reach term
//!   with the dense push term). Success (terminal) when the object centre is within
//!   `success_threshold` = 0.05 of the goal, MoPA-RL's value for its 2-D
//!   pusher.
//!
//! # Reset
//! The arm starts at `initial_qpos` plus uniform noise, clear of obstacles;
//! goal and object are drawn in `target_region`, at least
//! `min_object_goal_distance` apart and, with `goal_beyond_object`, the goal
//! no nearer to the base than the object along the axis from the base to the
//! region's centre ([`TaskSpec::along_push_axis`]).
//!
//! An episode is truncated after `horizon` (400) steps; every call of
//! [`Simulator::step`] is one env step, so each executed planner sample
//! counts.

use std::sync::Arc;

use rand::{Rng, SeedableRng};
use serde::{Deserialize, Serialize};
use waymaker::{
    Error, JointLimits, MotionLimits, Result, SeededRng, Simulator, StateValidityChecker, StepInfo,
    StepOutcome,
};
use waymaker_robot::checker::PlanarArmChecker;
use waymaker_robot::scene::PlanningScene;

use crate::geometry::{dist, point_segment_distance, Region, MAX_JOINTS};
use crate::world::{ArmWorld, ObjectSpec, PhysicsSettings};
use waymaker_robot::planar_tool::LastLinkPose;
use waymaker_robot::PlanarArm;
use waymaker_robot::PlanarRobot;
use waymaker_robot::PlanarTool;
use waymaker_robot::RectObstacle;

/// Which reward the pusher uses.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum PushReward {
    /// The paper's `-0.3 ||p_eef - p_goal|| - 0.9 ||p_eef - p_obj|| + 150 1[success]`.
    #[default]
    Paper,
    /// MoPA-RL's dense variant `-0.3 ||p_eef - p_obj|| - 0.9 ||p_obj - p_goal|| +
    /// 150 1[success]`: it rewards moving the object, which the paper's
    /// formula does not (its goal term measures the end effector).
    #[serde(alias = "object_to_goal")]
    MopaDense,
    /// MoPA-RL's current 2-D pusher reward: each term is paid only within
    /// [`PushReward::GATE_RADIUS`] and is bounded,
    /// `object_weight (1 - tanh(5 d(eef, obj))) 1[d(eef, obj) < 0.1] +
    /// goal_weight (1 - tanh(5 d(obj, goal))) 1[d(obj, goal) < 0.1] +
    /// 150 1[success]`. Far from the object it is zero, so a pose that
    /// presses against an obstacle as close to the object as it gets earns
    /// nothing over any other: unlike a distance penalty, it has no local
    /// optimum at the obstacle.
    MopaGated,
    /// MoPA-RL's gated reach term with its dense push term,
    /// `object_weight (1 - tanh(5 d(eef, obj))) 1[d(eef, obj) < 0.1] -
    /// goal_weight d(obj, goal) + 150 1[success]`: far from the object
    /// nothing pulls the arm toward a pose pressed against an obstacle (the
    /// gated reach), and once the object moves every push is paid by how
    /// much nearer the goal it ends (the dense goal term), where
    /// [`PushReward::MopaGated`] pays nothing until the object is within
    /// 0.1 m of the goal.
    GatedReach,
}

impl PushReward {
    /// Default `(goal_weight, object_weight)`: the weight of the term that
    /// measures the distance to the goal, and of the end-effector-to-object
    /// term.
    pub fn default_weights(self) -> (f64, f64) {
        match self {
            PushReward::Paper => (0.3, 0.9),
            PushReward::MopaDense => (0.9, 0.3),
            PushReward::MopaGated => (0.3, 0.1),
            PushReward::GatedReach => (0.9, 0.1),
        }
    }

    /// Distance (m) within which a [`PushReward::MopaGated`] term pays.
    pub const GATE_RADIUS: f64 = 0.1;
    /// Slope of the `tanh` of a [`PushReward::MopaGated`] term (1/m).
    pub const GATE_SLOPE: f64 = 5.0;

    /// A [`PushReward::MopaGated`] term for distance `d`: `1 - tanh(5 d)`
    /// within the gate, 0 outside.
    ///
    /// ```
    /// use waymaker_rapier::PushReward;
    /// assert_eq!(PushReward::gated(0.0), 1.0);
    /// assert!((PushReward::gated(0.05) - (1.0 - 0.25f64.tanh())).abs() < 1e-12);
    /// assert_eq!(PushReward::gated(0.1), 0.0);
    /// ```
    pub fn gated(d: f64) -> f64 {
        if d < Self::GATE_RADIUS {
            1.0 - (Self::GATE_SLOPE * d).tanh()
        } else {
            0.0
        }
    }
}

/// What a task is about.
#[derive(Clone, Debug, PartialEq)]
pub enum Objective {
    /// Reach the goal with the end effector.
    Reach,
    /// Push the object into the goal.
    Push {
        /// Object (disc) radius (m).
        object_radius: f64,
        /// Smallest object-to-goal distance at reset (m).
        min_object_goal_distance: f64,
        /// The goal lies no nearer to the base than the object along the
        /// axis from the base to the target region's centre.
        goal_beyond_object: bool,
        /// Reward variant.
        reward: PushReward,
        /// Weight of the goal-distance term (0.3).
        goal_weight: f64,
        /// Weight of the end-effector-to-object term (0.9).
        object_weight: f64,
        /// Bonus on success (150).
        success_bonus: f64,
    },
}

/// Everything a planar task is made of, already validated.
#[derive(Clone, Debug)]
pub struct TaskSpec {
    /// Task name (`"pusher-4obs"`).
    pub name: String,
    /// The arm.
    pub arm: PlanarArm,
    /// What is fixed to its last link (a gripper), and the end effector.
    pub tool: PlanarTool,
    /// Static obstacles.
    pub obstacles: Vec<RectObstacle>,
    /// Region the goal (and the object) are sampled in.
    pub target_region: Region,
    /// Nominal initial joint positions.
    pub initial_qpos: Vec<f64>,
    /// Uniform noise added to each initial joint position (rad).
    pub initial_noise: f64,
    /// Clearance the initial arm keeps from obstacles and object (m).
    pub initial_clearance: f64,
    /// Success distance (m).
    pub success_threshold: f64,
    /// Episode length in env steps.
    pub horizon: usize,
    /// End the episode on success.
    pub terminate_on_success: bool,
    /// Velocity limit of planned motions (rad/s).
    pub max_velocity: f64,
    /// Acceleration limit of planned motions (rad/s²).
    pub max_acceleration: f64,
    /// Clearance the planner's checker demands (negative tolerates that
    /// much penetration, as MoPA-RL's −0.0015).
    pub planner_safety_margin: f64,
    /// Penetration (m) the physics can leave a pressed arm in; the
    /// contact-tolerant checker allows it (see
    /// [`Simulator::contact_tolerant_checker`]).
    pub contact_tolerance: f64,
    /// Physics.
    pub physics: PhysicsSettings,
    /// Reach or push.
    pub objective: Objective,
}

impl TaskSpec {
    /// The static planning scene (the object is manipulable and left out).
    /// The scene format's arm has no tool, so an arm with one is an error.
    pub fn planning_scene(&self) -> Result<PlanningScene> {
        let robot = PlanarRobot {
            arm: self.arm.clone(),
            tool: self.tool.clone(),
        };
        Ok(PlanningScene {
            name: self.name.clone(),
            arm: robot.into_bare_arm(&self.name)?,
            obstacles: self.obstacles.clone(),
            motion_resolution: 0.01,
            time_limit_s: 1.0,
            queries: Vec::new(),
        })
    }

    /// How far `p` lies along the push axis, the direction from the arm's
    /// base to the target region's centre (in metres from the base).
    pub fn along_push_axis(&self, p: [f64; 2]) -> f64 {
        let base = self.arm.base;
        let c = self.target_region.centre();
        let axis = [c[0] - base[0], c[1] - base[1]];
        let len = axis[0].hypot(axis[1]);
        ((p[0] - base[0]) * axis[0] + (p[1] - base[1]) * axis[1]) / len
    }

    fn checker(&self, margin: f64) -> Result<PlanarArmChecker> {
        PlanarArmChecker::builder_for_arm(&self.arm)
            .tool(self.tool.capsules.iter().copied())
            .obstacles(self.obstacles.iter().copied())
            .safety_margin(margin)
            .build()
    }
}

/// A planar task simulated in rapier2d.
pub struct PlanarTask {
    spec: TaskSpec,
    world: ArmWorld,
    planner_checker: Arc<PlanarArmChecker>,
    contact_tolerant_checker: Arc<PlanarArmChecker>,
    initial_checker: PlanarArmChecker,
    limits: JointLimits,
    goal: [f64; 2],
    t: usize,
    done: bool,
    q: [f64; MAX_JOINTS],
    qd: [f64; MAX_JOINTS],
}

const MAX_RESET_TRIES: usize = 100_000;

impl PlanarTask {
    /// Builds the task and checks that a valid initial state can be drawn.
    pub fn new(spec: TaskSpec) -> Result<Self> {
        spec.arm.validate(&spec.name)?;
        let planner_checker = Arc::new(spec.checker(spec.planner_safety_margin)?);
        let contact_tolerant_checker = Arc::new(spec.checker(-spec.contact_tolerance)?);
        let initial_checker = spec.checker(spec.initial_clearance)?;
        let limits = spec.arm.limits();
        let object = match spec.objective {
            Objective::Push { object_radius, .. } => Some((
                ObjectSpec {
                    radius: object_radius,
                },
                spec.target_region.lerp(0.5, 0.5),
            )),
            Objective::Reach => None,
        };
        let world = ArmWorld::new(
            &spec.arm,
            &spec.tool,
            &spec.obstacles,
            object,
            &spec.physics,
            &spec.initial_qpos,
        )?;
        let mut task = Self {
            spec,
            world,
            planner_checker,
            contact_tolerant_checker,
            initial_checker,
            limits,
            goal: [0.0; 2],
            t: 0,
            done: false,
            q: [0.0; MAX_JOINTS],
            qd: [0.0; MAX_JOINTS],
        };
        task.try_reset(0)?;
        Ok(task)
    }

    /// The task's description.
    pub fn spec(&self) -> &TaskSpec {
        &self.spec
    }

    /// The rapier world.
    pub fn world(&self) -> &ArmWorld {
        &self.world
    }

    /// The goal position of this episode.
    pub fn goal(&self) -> [f64; 2] {
        self.goal
    }

    /// The object position, for pushers.
    pub fn object_position(&self) -> Option<[f64; 2]> {
        self.world.object_position()
    }

    /// Env steps taken in this episode.
    pub fn elapsed_steps(&self) -> usize {
        self.t
    }

    /// Writes the joint positions into `out` (no allocation).
    pub fn joint_positions_into(&self, out: &mut [f64]) {
        out.copy_from_slice(&self.q[..self.spec.arm.dof()]);
    }

    /// End-effector position.
    pub fn end_effector_xy(&self) -> [f64; 2] {
        let q = &self.q[..self.spec.arm.dof()];
        self.spec.tool.end_effector_at(&self.spec.arm, q)
    }

    fn refresh_state(&mut self) {
        let n = self.spec.arm.dof();
        self.world.joint_positions_into(&mut self.q[..n]);
        self.world.joint_velocities_into(&mut self.qd[..n]);
    }

    /// As [`Simulator::reset`], with an error when no valid initial state is
    /// found.
    pub fn try_reset(&mut self, seed: u64) -> Result<Vec<f64>> {
        let mut rng = SeededRng::seed_from_u64(seed);
        let spec = &self.spec;
        let n = spec.arm.dof();
        let region = spec.target_region;
        let sample_point = |rng: &mut SeededRng, clearance: f64| -> Option<[f64; 2]> {
            for _ in 0..1000 {
                let p = region.lerp(rng.random::<f64>(), rng.random::<f64>());
                if spec
                    .obstacles
                    .iter()
                    .all(|o| o.signed_distance(p) > clearance)
                {
                    return Some(p);
                }
            }
            None
        };
        let mut q = vec![0.0; n];
        for _ in 0..MAX_RESET_TRIES {
            for (i, qi) in q.iter_mut().enumerate() {
                let noise = rng.random_range(-1.0..=1.0) * spec.initial_noise;
                let [lo, hi] = spec.arm.joint_limits[i];
                *qi = (spec.initial_qpos[i] + noise).clamp(lo, hi);
            }
            if !self.initial_checker.is_valid(&q) {
                continue;
            }
            let ee = spec.tool.end_effector_at(&spec.arm, &q);
            let (goal, object) = match spec.objective {
                Objective::Reach => {
                    let Some(goal) = sample_point(&mut rng, 0.0) else {
                        continue;
                    };
                    if dist(ee, goal) < spec.success_threshold {
                        continue;
                    }
                    (goal, None)
                }
                Objective::Push {
                    object_radius,
                    min_object_goal_distance,
                    goal_beyond_object,
                    ..
                } => {
                    let (Some(goal), Some(object)) = (
                        sample_point(&mut rng, 0.0),
                        sample_point(&mut rng, object_radius + spec.initial_clearance),
                    ) else {
                        continue;
                    };
                    if dist(goal, object) < min_object_goal_distance {
                        continue;
                    }
                    if goal_beyond_object
                        && spec.along_push_axis(goal) < spec.along_push_axis(object)
                    {
                        continue;
                    }
                    let points = spec.arm.joint_points(&q);
                    let links = points
                        .windows(2)
                        .map(|w| (w[0], w[1], spec.arm.link_radius));
                    let pose = LastLinkPose::of(&spec.arm, &q);
                    let clear = links.chain(spec.tool.capsules_at(&pose)).all(|(a, b, r)| {
                        point_segment_distance(object, a, b)
                            > object_radius + r + spec.initial_clearance
                    });
                    if !clear {
                        continue;
                    }
                    (
                        goal,
                        Some((
                            ObjectSpec {
                                radius: object_radius,
                            },
                            object,
                        )),
                    )
                }
            };
            self.world = ArmWorld::new(
                &spec.arm,
                &spec.tool,
                &spec.obstacles,
                object,
                &spec.physics,
                &q,
            )?;
            self.goal = goal;
            self.t = 0;
            self.done = false;
            self.refresh_state();
            return Ok(self.observation());
        }
        Err(Error::Simulation(format!(
            "{}: no valid initial state in {MAX_RESET_TRIES} tries; check initial_qpos, \
             initial_noise, obstacles and target_region",
            spec.name
        )))
    }

    fn reward_and_success(&self) -> (f64, bool) {
        let ee = self.end_effector_xy();
        match self.spec.objective {
            Objective::Reach => {
                let d = dist(ee, self.goal);
                let success = d < self.spec.success_threshold;
                (if success { 0.0 } else { -1.0 }, success)
            }
            Objective::Push {
                reward,
                goal_weight,
                object_weight,
                success_bonus,
                ..
            } => {
                let obj = self
                    .world
                    .object_position()
                    .expect("a pusher has an object");
                let success = dist(obj, self.goal) < self.spec.success_threshold;
                let shaping = match reward {
                    PushReward::Paper => {
                        -goal_weight * dist(ee, self.goal) - object_weight * dist(ee, obj)
                    }
                    PushReward::MopaDense => {
                        -goal_weight * dist(obj, self.goal) - object_weight * dist(ee, obj)
                    }
                    PushReward::MopaGated => {
                        goal_weight * PushReward::gated(dist(obj, self.goal))
                            + object_weight * PushReward::gated(dist(ee, obj))
                    }
                    PushReward::GatedReach => {
                        -goal_weight * dist(obj, self.goal)
                            + object_weight * PushReward::gated(dist(ee, obj))
                    }
                };
                let r = shaping + if success { success_bonus } else { 0.0 };
                (r, success)
            }
        }
    }
}

impl Simulator for PlanarTask {
    fn name(&self) -> &str {
        &self.spec.name
    }

    fn episode_renderer(&self) -> Option<Box<dyn waymaker::EpisodeRenderer>> {
        Some(Box::new(crate::render::EpisodeRecorder::new(&self.spec)))
    }

    fn observation_dim(&self) -> usize {
        let n = self.spec.arm.dof();
        match self.spec.objective {
            Objective::Reach => 3 * n + 4,
            Objective::Push { .. } => 3 * n + 8,
        }
    }

    fn joint_limits(&self) -> &JointLimits {
        &self.limits
    }

    fn control_period(&self) -> f64 {
        self.spec.physics.control_period_s
    }

    fn motion_limits(&self) -> MotionLimits {
        MotionLimits::uniform(
            self.spec.arm.dof(),
            self.spec.max_velocity,
            self.spec.max_acceleration,
        )
    }

    fn reset(&mut self, seed: u64) -> Vec<f64> {
        match self.try_reset(seed) {
            Ok(obs) => obs,
            // `new` drew seed 0 successfully, so the sampler is feasible;
            // another seed failing 100k tries means a broken config.
            Err(e) => panic!("{e}"),
        }
    }

    fn observation(&self) -> Vec<f64> {
        let n = self.spec.arm.dof();
        let mut obs = Vec::with_capacity(self.observation_dim());
        obs.extend(self.q[..n].iter().map(|x| x.cos()));
        obs.extend(self.q[..n].iter().map(|x| x.sin()));
        obs.extend_from_slice(&self.qd[..n]);
        obs.extend_from_slice(&self.goal);
        obs.extend_from_slice(&self.end_effector_xy());
        if let (Some(p), Some(v)) = (self.world.object_position(), self.world.object_velocity()) {
            obs.extend_from_slice(&p);
            obs.extend_from_slice(&v);
        }
        obs
    }

    fn joint_positions(&self) -> Vec<f64> {
        self.q[..self.spec.arm.dof()].to_vec()
    }

    fn step(&mut self, target: &[f64]) -> Result<StepOutcome> {
        let n = self.spec.arm.dof();
        Error::check_dim("PlanarTask::step target", n, target.len())?;
        if target.iter().any(|x| !x.is_finite()) {
            return Err(Error::InvalidInput(format!(
                "joint target {target:?} has a non-finite component"
            )));
        }
        if self.done {
            return Err(Error::Simulation(format!(
                "{}: the episode is over (terminated or truncated); call reset",
                self.spec.name
            )));
        }
        self.world.control_step(target);
        self.refresh_state();
        self.t += 1;
        let (reward, success) = self.reward_and_success();
        let terminated = success && self.spec.terminate_on_success;
        let truncated = !terminated && self.t >= self.spec.horizon;
        self.done = terminated || truncated;
        Ok(StepOutcome {
            reward,
            terminated,
            truncated,
            info: StepInfo {
                success,
                end_effector: Some(self.end_effector_xy().to_vec()),
            },
        })
    }

    fn static_validity_checker(&self) -> Arc<dyn StateValidityChecker> {
        self.planner_checker.clone()
    }

    fn contact_tolerant_checker(&self) -> Option<Arc<dyn StateValidityChecker>> {
        Some(self.contact_tolerant_checker.clone())
    }

    fn end_effector(&self) -> Option<Vec<f64>> {
        Some(self.end_effector_xy().to_vec())
    }

    /// Reacher: `end_effector_goal_distance`. Pusher: also
    /// `end_effector_object_distance` and `object_goal_distance` (success is
    /// `object_goal_distance < success_threshold`).
    fn task_metrics(&self) -> Vec<(&'static str, f64)> {
        let ee = self.end_effector_xy();
        let mut metrics = vec![("end_effector_goal_distance", dist(ee, self.goal))];
        if let Some(obj) = self.world.object_position() {
            metrics.push(("end_effector_object_distance", dist(ee, obj)));
            metrics.push(("object_goal_distance", dist(obj, self.goal)));
        }
        metrics
    }
}
