//! Small, fast parts for tests, examples and tutorials: a point robot among
//! boxes, a scripted planner and a fixed-step parameterizer. They exercise
//! every path of [`AugmentedEnv`](crate::AugmentedEnv) in microseconds.
//!
//! Behind the `testing` feature (`waymaker = { features = ["testing"] }` in
//! a crate's `[dev-dependencies]`), so that production binaries do not
//! register their config names (`point-robot`, `straight_line`,
//! `fixed_step`).

use std::sync::{Arc, Mutex};

use rand::{Rng, SeedableRng};

use crate::space::distance;
use crate::{
    DiscreteMotionValidator, JointLimits, JointPath, MotionLimits, MotionValidator, Planner,
    PlannerOutcome, PlannerStats, PlannerStatus, PlanningBudget, PlanningProblem, Result,
    SeededRng, Simulator, StateValidityChecker, StepInfo, StepOutcome, TimeParameterizer,
    Trajectory,
};

/// An axis-aligned box `[min, max]` in the plane.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Aabb {
    /// Lower corner.
    pub min: [f64; 2],
    /// Upper corner.
    pub max: [f64; 2],
}

impl Aabb {
    /// Whether the point lies inside or on the boundary.
    pub fn contains(&self, p: &[f64]) -> bool {
        p[0] >= self.min[0] && p[0] <= self.max[0] && p[1] >= self.min[1] && p[1] <= self.max[1]
    }
}

/// A point robot in `[-1, 1]^2` among boxes: a 2-joint "robot" whose
/// configuration is its position.
#[derive(Clone, Debug)]
pub struct BoxWorld {
    limits: JointLimits,
    /// The static obstacles.
    pub boxes: Vec<Aabb>,
}

impl Default for BoxWorld {
    /// One wall `[-0.2, 0.2] x [-0.5, 0.5]` in the middle.
    fn default() -> Self {
        Self::new(vec![Aabb {
            min: [-0.2, -0.5],
            max: [0.2, 0.5],
        }])
    }
}

impl BoxWorld {
    /// A world with the given boxes.
    pub fn new(boxes: Vec<Aabb>) -> Self {
        Self {
            limits: JointLimits::new(vec![(-1.0, 1.0), (-1.0, 1.0)]).expect("constant limits"),
            boxes,
        }
    }
}

impl StateValidityChecker for BoxWorld {
    fn joint_limits(&self) -> &JointLimits {
        &self.limits
    }
    fn is_valid(&self, q: &[f64]) -> bool {
        self.limits.contains(q) && !self.boxes.iter().any(|b| b.contains(q))
    }
}

/// A point robot that moves toward a position target by at most `max_step`
/// per control step and stops at the first obstacle on its way. Reward:
/// `-||q - goal||`; success (terminal) within `goal_tolerance`.
pub struct PointRobotSim {
    world: Arc<BoxWorld>,
    contact_world: Option<Arc<BoxWorld>>,
    validator: DiscreteMotionValidator,
    start: [f64; 2],
    goal: [f64; 2],
    random_goal: bool,
    start_noise: f64,
    max_step: f64,
    goal_tolerance: f64,
    horizon: usize,
    q: Vec<f64>,
    episode_goal: [f64; 2],
    t: usize,
}

/// Builder of [`PointRobotSim`].
pub struct PointRobotSimBuilder {
    boxes: Option<Vec<Aabb>>,
    penetration: f64,
    start: [f64; 2],
    goal: [f64; 2],
    random_goal: bool,
    start_noise: f64,
    max_step: f64,
    goal_tolerance: f64,
    horizon: usize,
}

impl PointRobotSimBuilder {
    /// Obstacles (default: the wall of [`BoxWorld::default`]).
    pub fn boxes(mut self, boxes: Vec<Aabb>) -> Self {
        self.boxes = Some(boxes);
        self
    }
    /// Nominal start (default `(-0.8, 0)`).
    pub fn start(mut self, start: [f64; 2]) -> Self {
        self.start = start;
        self
    }
    /// Lets the robot sink up to `depth` into a box it is driven against,
    /// as a position-controlled arm pressed onto an obstacle does; the
    /// boxes shrunk by `depth` are then its contact-tolerant checker.
    pub fn penetration(mut self, depth: f64) -> Self {
        self.penetration = depth;
        self
    }
    /// Goal (default `(0.8, 0)`).
    pub fn goal(mut self, goal: [f64; 2]) -> Self {
        self.goal = goal;
        self
    }
    /// Sample the goal uniformly in `[-0.9, 0.9]^2` (collision-free) at reset.
    pub fn random_goal(mut self, on: bool) -> Self {
        self.random_goal = on;
        self
    }
    /// Uniform start noise half-width (default 0.05).
    pub fn start_noise(mut self, noise: f64) -> Self {
        self.start_noise = noise;
        self
    }
    /// Largest move per step (default 0.1).
    pub fn max_step(mut self, step: f64) -> Self {
        self.max_step = step;
        self
    }
    /// Success radius (default 0.05).
    pub fn goal_tolerance(mut self, tol: f64) -> Self {
        self.goal_tolerance = tol;
        self
    }
    /// Episode length in env steps (default 100).
    pub fn horizon(mut self, horizon: usize) -> Self {
        self.horizon = horizon;
        self
    }
    /// Builds the simulator.
    pub fn build(self) -> PointRobotSim {
        let world = Arc::new(match self.boxes {
            Some(b) => BoxWorld::new(b),
            None => BoxWorld::default(),
        });
        let contact_world = (self.penetration > 0.0).then(|| {
            let d = self.penetration;
            Arc::new(BoxWorld::new(
                world
                    .boxes
                    .iter()
                    .map(|b| Aabb {
                        min: [b.min[0] + d, b.min[1] + d],
                        max: [b.max[0] - d, b.max[1] - d],
                    })
                    .collect(),
            ))
        });
        let physical: Arc<dyn StateValidityChecker> = match &contact_world {
            Some(c) => c.clone(),
            None => world.clone(),
        };
        let validator = DiscreteMotionValidator::new(physical, 0.005);
        PointRobotSim {
            world,
            contact_world,
            validator,
            start: self.start,
            goal: self.goal,
            random_goal: self.random_goal,
            start_noise: self.start_noise,
            max_step: self.max_step,
            goal_tolerance: self.goal_tolerance,
            horizon: self.horizon,
            q: self.start.to_vec(),
            episode_goal: self.goal,
            t: 0,
        }
    }
}

impl PointRobotSim {
    /// A builder with the defaults listed on its methods.
    pub fn builder() -> PointRobotSimBuilder {
        PointRobotSimBuilder {
            boxes: None,
            penetration: 0.0,
            start: [-0.8, 0.0],
            goal: [0.8, 0.0],
            random_goal: false,
            start_noise: 0.05,
            max_step: 0.1,
            goal_tolerance: 0.05,
            horizon: 100,
        }
    }

    /// The goal of the current episode.
    pub fn episode_goal(&self) -> [f64; 2] {
        self.episode_goal
    }

    /// Env steps taken in the current episode.
    pub fn elapsed_steps(&self) -> usize {
        self.t
    }
}

impl Simulator for PointRobotSim {
    fn name(&self) -> &str {
        "point-robot"
    }
    fn observation_dim(&self) -> usize {
        4
    }
    fn joint_limits(&self) -> &JointLimits {
        self.world.joint_limits()
    }
    fn control_period(&self) -> f64 {
        0.1
    }
    fn motion_limits(&self) -> MotionLimits {
        MotionLimits::uniform(2, self.max_step / self.control_period(), 4.0)
    }
    fn reset(&mut self, seed: u64) -> Vec<f64> {
        let mut rng = SeededRng::seed_from_u64(seed);
        loop {
            let n = self.start_noise;
            let q = [
                self.start[0] + rng.random_range(-n..=n),
                self.start[1] + rng.random_range(-n..=n),
            ];
            if self.world.is_valid(&q) {
                self.q = q.to_vec();
                break;
            }
        }
        self.episode_goal = self.goal;
        while self.random_goal {
            let g = [rng.random_range(-0.9..0.9), rng.random_range(-0.9..0.9)];
            if self.world.is_valid(&g) && distance(&g, &self.q) > 2.0 * self.goal_tolerance {
                self.episode_goal = g;
                break;
            }
        }
        self.t = 0;
        self.observation()
    }
    fn observation(&self) -> Vec<f64> {
        vec![
            self.q[0],
            self.q[1],
            self.episode_goal[0],
            self.episode_goal[1],
        ]
    }
    fn joint_positions(&self) -> Vec<f64> {
        self.q.clone()
    }
    fn step(&mut self, target: &[f64]) -> Result<StepOutcome> {
        crate::Error::check_dim("PointRobotSim::step target", 2, target.len())?;
        let target = self.world.joint_limits().clamp(target);
        let d = distance(&self.q, &target);
        let scale = if d > self.max_step {
            self.max_step / d
        } else {
            1.0
        };
        let next: Vec<f64> = self
            .q
            .iter()
            .zip(&target)
            .map(|(a, b)| a + scale * (b - a))
            .collect();
        self.q = match self.validator.check_motion(&self.q, &next) {
            crate::MotionCheck::Valid => next,
            crate::MotionCheck::Invalid { last_valid } => {
                crate::space::interpolate(&self.q, &next, last_valid)
            }
        };
        self.t += 1;
        let dist = distance(&self.q, &self.episode_goal);
        let success = dist <= self.goal_tolerance;
        Ok(StepOutcome {
            reward: -dist,
            terminated: success,
            truncated: !success && self.t >= self.horizon,
            info: StepInfo {
                success,
                end_effector: Some(self.q.clone()),
            },
        })
    }
    fn static_validity_checker(&self) -> Arc<dyn StateValidityChecker> {
        self.world.clone()
    }
    fn contact_tolerant_checker(&self) -> Option<Arc<dyn StateValidityChecker>> {
        self.contact_world
            .clone()
            .map(|c| c as Arc<dyn StateValidityChecker>)
    }
    fn end_effector(&self) -> Option<Vec<f64>> {
        Some(self.q.clone())
    }
    fn task_metrics(&self) -> Vec<(&'static str, f64)> {
        vec![("goal_distance", distance(&self.q, &self.episode_goal))]
    }
}

/// Returns the straight line when it is valid, `NoSolution` otherwise.
#[derive(Clone, Copy, Debug, Default)]
pub struct StraightLinePlanner;

impl Planner for StraightLinePlanner {
    fn name(&self) -> &str {
        "straight_line"
    }
    fn plan(
        &mut self,
        problem: &PlanningProblem<'_>,
        _budget: &PlanningBudget,
        _rng: &mut SeededRng,
    ) -> PlannerOutcome {
        let stats = PlannerStats {
            straight_line: true,
            ..PlannerStats::default()
        };
        match crate::planner::straight_line_if_valid(problem) {
            Some(path) => PlannerOutcome::solved(path, stats),
            None => PlannerOutcome::failure(PlannerStatus::NoSolution, stats),
        }
    }
}

/// A planner that returns a fixed outcome: a path through given via-points
/// (start and goal added), or a failure status. It counts its calls.
#[derive(Clone, Debug)]
pub struct ScriptedPlanner {
    /// Via-points between start and goal, or the failure status to report.
    pub script: std::result::Result<Vec<Vec<f64>>, PlannerStatus>,
    /// Number of calls so far (shared, so a test can read it after boxing).
    pub calls: Arc<Mutex<usize>>,
}

impl ScriptedPlanner {
    /// A planner that goes through `via` points.
    pub fn via(via: Vec<Vec<f64>>) -> Self {
        Self {
            script: Ok(via),
            calls: Arc::default(),
        }
    }
    /// A planner that always fails with `status`.
    pub fn failing(status: PlannerStatus) -> Self {
        Self {
            script: Err(status),
            calls: Arc::default(),
        }
    }
}

impl Planner for ScriptedPlanner {
    fn name(&self) -> &str {
        "scripted"
    }
    fn plan(
        &mut self,
        problem: &PlanningProblem<'_>,
        _budget: &PlanningBudget,
        _rng: &mut SeededRng,
    ) -> PlannerOutcome {
        *self.calls.lock().expect("calls lock") += 1;
        match &self.script {
            Ok(via) => {
                let mut states = vec![problem.start.to_vec()];
                states.extend(via.iter().cloned());
                states.push(problem.goal.to_vec());
                PlannerOutcome::solved(JointPath::new(states), PlannerStats::default())
            }
            Err(status) => PlannerOutcome::failure(*status, PlannerStats::default()),
        }
    }
}

/// Samples a path every `max_step` of joint-space distance, one sample per
/// control step; ignores the motion limits (a test double, not a time
/// parameterizer for real robots).
#[derive(Clone, Copy, Debug)]
pub struct FixedStepParameterizer {
    /// Joint-space distance between consecutive samples.
    pub max_step: f64,
}

impl FixedStepParameterizer {
    /// A parameterizer with the given spacing.
    pub fn new(max_step: f64) -> Self {
        Self { max_step }
    }
}

impl TimeParameterizer for FixedStepParameterizer {
    fn name(&self) -> &str {
        "fixed_step"
    }
    fn parameterize(&mut self, path: &JointPath, _: &MotionLimits, dt: f64) -> Result<Trajectory> {
        let dense = path.densified(self.max_step);
        let positions: Vec<Vec<f64>> = dense.states.into_iter().skip(1).collect();
        let n = positions.len();
        let zeros = vec![vec![0.0; path.states.first().map_or(0, |s| s.len())]; n];
        Ok(Trajectory {
            dt,
            duration: n as f64 * dt,
            positions,
            velocities: zeros.clone(),
            accelerations: zeros,
        })
    }
}

/// Configuration of [`PointRobotSim`] (`type = "point-robot"`): a tutorial
/// and test task that needs no physics engine.
#[derive(Clone, Debug, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct PointRobotTask {
    /// Use the default wall (`true`) or an empty world.
    pub wall: bool,
    /// Sample a random goal at each reset.
    pub random_goal: bool,
    /// Episode length in env steps.
    pub horizon: usize,
    /// Largest move per step.
    pub max_step: f64,
}

impl Default for PointRobotTask {
    fn default() -> Self {
        Self {
            wall: true,
            random_goal: false,
            horizon: 100,
            max_step: 0.1,
        }
    }
}

#[typetag::serde(name = "point-robot")]
impl crate::TaskConfig for PointRobotTask {
    fn build(&self) -> Result<Box<dyn Simulator>> {
        if self.horizon == 0 || !crate::error::is_positive(self.max_step) {
            return Err(crate::Error::config(
                "<config>",
                "task",
                "point-robot needs horizon > 0 and max_step > 0",
            ));
        }
        let mut b = PointRobotSim::builder()
            .random_goal(self.random_goal)
            .horizon(self.horizon)
            .max_step(self.max_step);
        if !self.wall {
            b = b.boxes(vec![]);
        }
        Ok(Box::new(b.build()))
    }
}

/// Configuration of [`StraightLinePlanner`] (`type = "straight_line"`).
#[derive(Clone, Debug, Default, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StraightLinePlannerConfig {}

#[typetag::serde(name = "straight_line")]
impl crate::PlannerConfig for StraightLinePlannerConfig {
    fn build(&self) -> Result<Box<dyn Planner>> {
        Ok(Box::new(StraightLinePlanner))
    }
}

/// Configuration of [`FixedStepParameterizer`] (`type = "fixed_step"`).
#[derive(Clone, Debug, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FixedStepParameterizerConfig {
    /// Joint-space distance between samples.
    pub max_step: f64,
}

#[typetag::serde(name = "fixed_step")]
impl crate::TimeParameterizerConfig for FixedStepParameterizerConfig {
    fn build(&self) -> Result<Box<dyn TimeParameterizer>> {
        crate::error::require_positive("<config>", "time_parameterizer.max_step", self.max_step)?;
        Ok(Box::new(FixedStepParameterizer::new(self.max_step)))
    }
}
