//! The task of tutorial 2: reach a goal among posts with the three-link arm,
//! as a `Simulator`, and its `[task]` table, registered as
//! `type = "three-link-reacher"`.

use std::path::PathBuf;
use std::sync::Arc;

use rand::{Rng, SeedableRng};
use serde::{Deserialize, Serialize};
use waymaker::error::{is_positive, require_positive};
use waymaker::{
    Error, JointLimits, MotionLimits, Result, SeededRng, Simulator, StateValidityChecker, StepInfo,
    StepOutcome, TaskConfig,
};

use crate::arm::{Arm, ArmChecker, Post};

/// Simulated seconds per control step.
const CONTROL_PERIOD: f64 = 0.05;
/// Joint speed of the servo (rad/s), and the planner's limits.
const MAX_VELOCITY: f64 = 2.0;
const MAX_ACCELERATION: f64 = 20.0;
/// Sub-steps per control step at which contact with a post is checked.
const SUBSTEPS: usize = 5;

/// The arm, kinematically simulated: each control step moves every joint
/// toward its target at up to `MAX_VELOCITY`, and stops at the last
/// sub-step that touches nothing (a post is rigid).
pub struct ThreeLinkReacher {
    checker: Arc<ArmChecker>,
    horizon: usize,
    success_distance: f64,
    q: Vec<f64>,
    goal: [f64; 2],
    t: usize,
}

impl ThreeLinkReacher {
    fn distance_to_goal(&self) -> f64 {
        let e = self.checker.arm.end_effector(&self.q);
        (e[0] - self.goal[0]).hypot(e[1] - self.goal[1])
    }

    /// A uniformly drawn valid configuration.
    fn sample_valid(&self, rng: &mut SeededRng) -> Vec<f64> {
        loop {
            let q: Vec<f64> = self
                .checker
                .arm
                .limits
                .bounds()
                .iter()
                .map(|&(lo, hi)| rng.random_range(lo..hi))
                .collect();
            if self.checker.is_valid(&q) {
                return q;
            }
        }
    }
}

impl Simulator for ThreeLinkReacher {
    fn name(&self) -> &str {
        "three-link-reacher"
    }

    /// cos q, sin q, the end effector and the goal.
    fn observation_dim(&self) -> usize {
        2 * self.q.len() + 4
    }

    fn joint_limits(&self) -> &JointLimits {
        &self.checker.arm.limits
    }

    fn control_period(&self) -> f64 {
        CONTROL_PERIOD
    }

    fn motion_limits(&self) -> MotionLimits {
        MotionLimits::uniform(self.q.len(), MAX_VELOCITY, MAX_ACCELERATION)
    }

    /// Starts near the stretched arm; the goal is the end effector of a
    /// random valid configuration, so it is always reachable.
    fn reset(&mut self, seed: u64) -> Vec<f64> {
        let mut rng = SeededRng::seed_from_u64(seed);
        let start = loop {
            let q: Vec<f64> = (0..self.q.len())
                .map(|_| rng.random_range(-0.1..0.1))
                .collect();
            if self.checker.is_valid(&q) {
                break q;
            }
        };
        let goal_q = self.sample_valid(&mut rng);
        self.goal = self.checker.arm.end_effector(&goal_q);
        self.q = start;
        self.t = 0;
        self.observation()
    }

    fn observation(&self) -> Vec<f64> {
        let e = self.checker.arm.end_effector(&self.q);
        let mut obs: Vec<f64> = self.q.iter().map(|a| a.cos()).collect();
        obs.extend(self.q.iter().map(|a| a.sin()));
        obs.extend([e[0], e[1], self.goal[0], self.goal[1]]);
        obs
    }

    fn joint_positions(&self) -> Vec<f64> {
        self.q.clone()
    }

    /// Reward: minus the end effector's distance to the goal, and 10 on
    /// reaching it (which ends the episode).
    fn step(&mut self, target: &[f64]) -> Result<StepOutcome> {
        Error::check_dim("three-link-reacher target", self.q.len(), target.len())?;
        let target = self.checker.arm.limits.clamp(target);
        let max_move = MAX_VELOCITY * CONTROL_PERIOD / SUBSTEPS as f64;
        for _ in 0..SUBSTEPS {
            let next: Vec<f64> = self
                .q
                .iter()
                .zip(&target)
                .map(|(q, t)| q + (t - q).clamp(-max_move, max_move))
                .collect();
            if !self.checker.is_valid(&next) {
                break;
            }
            self.q = next;
        }
        self.t += 1;
        let distance = self.distance_to_goal();
        let success = distance < self.success_distance;
        Ok(StepOutcome {
            reward: -distance + if success { 10.0 } else { 0.0 },
            terminated: success,
            truncated: !success && self.t >= self.horizon,
            info: StepInfo {
                success,
                end_effector: self.end_effector(),
            },
        })
    }

    fn static_validity_checker(&self) -> Arc<dyn StateValidityChecker> {
        self.checker.clone()
    }

    fn end_effector(&self) -> Option<Vec<f64>> {
        Some(self.checker.arm.end_effector(&self.q).to_vec())
    }

    fn task_metrics(&self) -> Vec<(&'static str, f64)> {
        vec![("goal_distance", self.distance_to_goal())]
    }
}

/// The `[task]` table of the three-link reacher.
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ThreeLinkReacherConfig {
    /// The arm's URDF (relative to the working directory).
    pub urdf: PathBuf,
    /// Round posts as `[x, y, radius]`.
    pub posts: Vec<[f64; 3]>,
    /// Control steps per episode.
    #[serde(default = "default_horizon")]
    pub horizon: usize,
    /// End effector to goal distance that counts as reached (m).
    #[serde(default = "default_success_distance")]
    pub success_distance: f64,
}

fn default_horizon() -> usize {
    100
}

fn default_success_distance() -> f64 {
    0.05
}

#[typetag::serde(name = "three-link-reacher")]
impl TaskConfig for ThreeLinkReacherConfig {
    fn build(&self) -> Result<Box<dyn Simulator>> {
        self.validate()?;
        let arm = Arm::from_urdf(&self.urdf)?;
        let posts = self
            .posts
            .iter()
            .map(|&[x, y, radius]| Post {
                centre: [x, y],
                radius,
            })
            .collect();
        let dof = arm.lengths.len();
        Ok(Box::new(ThreeLinkReacher {
            checker: Arc::new(ArmChecker { arm, posts }),
            horizon: self.horizon,
            success_distance: self.success_distance,
            q: vec![0.0; dof],
            goal: [0.0; 2],
            t: 0,
        }))
    }

    /// Called when the experiment file is read: errors name the field
    /// (the reader adds the file and the table).
    fn validate(&self) -> Result<()> {
        let bad =
            |field: &str, expected: &str| Err(Error::config("<task config>", field, expected));
        if self.horizon == 0 {
            return bad("horizon", "expected >= 1");
        }
        require_positive("<task config>", "success_distance", self.success_distance)?;
        if let Some(i) = self.posts.iter().position(|p| !is_positive(p[2])) {
            return bad(&format!("posts[{i}]"), "expected [x, y, radius > 0]");
        }
        Ok(())
    }
}
