//! The simulator interface: a robot whose joints are position-controlled one
//! control step at a time.

use std::sync::Arc;

use serde::{Deserialize, Serialize};

use crate::{EpisodeRenderer, JointLimits, MotionLimits, Result, StateValidityChecker};

/// Extra facts about one simulator step.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct StepInfo {
    /// Whether the task is solved in the state reached.
    pub success: bool,
    /// End-effector position, when the simulator has one (for exploration
    /// plots and renders).
    pub end_effector: Option<Vec<f64>>,
}

/// What one simulator step returns (Gymnasium's `step`, less the
/// observation, which [`Simulator::observation`] gives).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct StepOutcome {
    /// Reward of this step.
    pub reward: f64,
    /// The episode ended in a terminal state (e.g. success).
    pub terminated: bool,
    /// The episode was cut by the horizon.
    pub truncated: bool,
    /// Extra facts.
    pub info: StepInfo,
}

/// A simulated robot task with joint-position control.
///
/// Implement this for your own robot: waymaker needs the joint state, its
/// limits, one control step toward a joint target, and a validity checker over
/// the *static* geometry only (objects the robot may push are left out).
pub trait Simulator: Send {
    /// Short task name, e.g. `"pusher-4obs"`.
    fn name(&self) -> &str;
    /// Length of the observation vector.
    fn observation_dim(&self) -> usize;
    /// Number of controlled joints.
    fn dof(&self) -> usize {
        self.joint_limits().dof()
    }
    /// Joint position limits.
    fn joint_limits(&self) -> &JointLimits;
    /// Simulated seconds per control step.
    fn control_period(&self) -> f64;
    /// Velocity/acceleration limits that planned motions must respect.
    fn motion_limits(&self) -> MotionLimits;
    /// Starts a new episode from a seeded initial state; returns the
    /// observation.
    fn reset(&mut self, seed: u64) -> Vec<f64>;
    /// The current observation.
    fn observation(&self) -> Vec<f64>;
    /// The current joint positions `q`.
    fn joint_positions(&self) -> Vec<f64>;
    /// Advances one control step toward the joint-position `target`.
    fn step(&mut self, target: &[f64]) -> Result<StepOutcome>;
    /// Validity checker over the static scene (manipulable objects excluded).
    fn static_validity_checker(&self) -> Arc<dyn StateValidityChecker>;
    /// A looser checker that accepts the contacts the physics can leave the
    /// robot in: a position-controlled arm pressed against an obstacle or
    /// folded onto itself rests a few millimetres inside it. A planner
    /// action that starts in such a state escapes it along a motion valid
    /// under this checker before planning (see
    /// [`AugmentedEnvSettings::start_escape_distance`](crate::AugmentedEnvSettings)).
    /// `None` (the default): such starts fail as `invalid_start`.
    fn contact_tolerant_checker(&self) -> Option<Arc<dyn StateValidityChecker>> {
        None
    }
    /// Euclidean joint-space resolution at which planned motions are checked.
    fn motion_resolution(&self) -> f64 {
        0.01
    }
    /// End-effector position, when there is one.
    fn end_effector(&self) -> Option<Vec<f64>> {
        None
    }
    /// Named measurements of the current state that say how far the task
    /// is from solved (e.g. `("object_goal_distance", 0.12)`), the same
    /// names every call. Training and evaluation record them at the start
    /// and the end of every episode, so a run that does not succeed still
    /// shows where its episodes end. Empty by default.
    fn task_metrics(&self) -> Vec<(&'static str, f64)> {
        Vec::new()
    }
    /// A renderer for episodes of this task, set up for its current scene
    /// (`waymaker render` feeds it every executed state); `None`, the
    /// default, when the task cannot draw itself.
    fn episode_renderer(&self) -> Option<Box<dyn EpisodeRenderer>> {
        None
    }
}

/// A task's configuration, selectable in TOML by `type = "pusher-4obs"` etc.
#[typetag::serde(tag = "type")]
pub trait TaskConfig: std::fmt::Debug + Send + Sync {
    /// Builds the simulator.
    fn build(&self) -> Result<Box<dyn Simulator>>;
    /// Checks the parameters without building the simulator; errors name
    /// the field within `[task]` (e.g. `horizon`). Experiment configs call
    /// it when they read a file, so that the error names the file too. The
    /// default checks nothing (`build`'s own errors still apply).
    fn validate(&self) -> Result<()> {
        Ok(())
    }
}
