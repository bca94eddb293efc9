//! Task configurations, selectable in TOML by `type = "reacher-4obs"`,
//! `"pusher-2obs"` or `"pusher-4obs"`. Every field has the task's default;
//! `obstacles` and `target_region` left out mean the task's own layout.
//!
//! ```
//! use waymaker::TaskConfig;
//! // Link this crate so that its typetag registrations are present.
//! use waymaker_rapier as _;
//! let cfg: Box<dyn TaskConfig> =
//!     waymaker::config::from_toml_str("type = \"pusher-4obs\"\nhorizon = 200", "task.toml").unwrap();
//! let sim = cfg.build().unwrap();
//! assert_eq!(sim.name(), "pusher-4obs");
//! assert_eq!(sim.observation_dim(), 20);
//! ```

use std::path::PathBuf;

use serde::{Deserialize, Serialize};
use waymaker::error::require_positive;
use waymaker::{Error, Result, Simulator, TaskConfig};

use crate::geometry::{Region, MAX_JOINTS};
use crate::task::{Objective, PlanarTask, PushReward, TaskSpec};
use crate::world::PhysicsSettings;
use waymaker_robot::PlanarRobot;
use waymaker_robot::RectObstacle;

/// An arm shipped with waymaker, chosen by name (`arm = "…"`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ShippedArm {
    /// `planar_arm4.urdf`: four capsule links of 0.1 m, nothing on the last.
    PlanarArm4,
    /// `planar_arm4_gripper.urdf`: the same arm with MoPA-RL's U-shaped
    /// gripper on its last link, the end effector at the palm's centre.
    PlanarArm4Gripper,
}

impl ShippedArm {
    /// The robot.
    pub fn robot(self) -> PlanarRobot {
        match self {
            ShippedArm::PlanarArm4 => PlanarRobot::planar_arm4(),
            ShippedArm::PlanarArm4Gripper => PlanarRobot::planar_arm4_gripper(),
        }
    }
}

/// The two boxes that form the corridor in front of the arm (2-obstacle
/// layout): the arm must reach through it or around them.
pub fn two_obstacle_layout() -> Vec<RectObstacle> {
    vec![
        RectObstacle::axis_aligned([0.13, 0.11], [0.03, 0.03]),
        RectObstacle::axis_aligned([0.13, -0.11], [0.03, 0.03]),
    ]
}

/// The 4-obstacle layout: the corridor boxes and two boxes beside the arm
/// that block a stretched arm sweeping from its start (pointing back-down)
/// to the front.
pub fn four_obstacle_layout() -> Vec<RectObstacle> {
    let mut v = two_obstacle_layout();
    v.push(RectObstacle::axis_aligned([0.02, 0.25], [0.04, 0.04]));
    v.push(RectObstacle::axis_aligned([0.02, -0.25], [0.04, 0.04]));
    v
}

/// The target region in front of the arm, behind the corridor.
pub fn default_target_region() -> Region {
    Region {
        min: [0.19, -0.07],
        max: [0.31, 0.07],
    }
}

/// The parameters every task has, written once: [`CommonTaskConfig`] and
/// each task's config struct (whose fields must be inline for
/// `deny_unknown_fields` to work) are generated from this list by the
/// macro `$callback`, which receives `$own` (the task's own fields) and the
/// list.
macro_rules! with_common_task_fields {
    ($callback:ident! $own:tt) => {
        $callback! { $own {
            /// A shipped arm by name: `planar_arm4` (the default) or
            /// `planar_arm4_gripper`.
            arm: Option<ShippedArm> = None,
            /// URDF of the arm, instead of a shipped one: a planar serial
            /// chain of capsule links; capsules fixed past its last joint
            /// are its tool.
            arm_urdf: Option<PathBuf> = None,
            /// Static obstacles (default: the task's layout).
            obstacles: Option<Vec<RectObstacle>> = None,
            /// Region the goal (and object) are sampled in (default: in
            /// front of the arm, behind the corridor).
            target_region: Option<Region> = None,
            /// Nominal initial joint positions (default `[-2.4, 0, 0, 0]`,
            /// pointing back-down).
            initial_qpos: Option<Vec<f64>> = None,
            /// Uniform noise on each initial joint (rad).
            initial_noise: f64 = 0.1,
            /// Clearance of the initial arm from obstacles and object (m).
            initial_clearance: f64 = 0.005,
            /// Episode length in env steps.
            horizon: usize = 400,
            /// End the episode on success.
            terminate_on_success: bool = true,
            /// Velocity limit of planned motions (rad/s).
            max_velocity: f64 = 2.5,
            /// Acceleration limit of planned motions (rad/s²).
            max_acceleration: f64 = 40.0,
            /// Clearance demanded by the planner's checker (m; negative
            /// tolerates penetration).
            planner_safety_margin: f64 = -0.002,
            /// Penetration (m) the physics can leave the arm in, against an
            /// obstacle or itself, while it is pressed there by its motors:
            /// a planner action from such a state first escapes it (the
            /// contact-tolerant checker allows this much).
            contact_tolerance: f64 = 0.01,
            /// Physics settings.
            physics: PhysicsSettings = PhysicsSettings::default(),
        } }
    };
}

/// Generates [`CommonTaskConfig`] from the list.
macro_rules! common_task_config {
    ({} { $($(#[$meta:meta])* $field:ident : $ty:ty = $default:expr,)* }) => {
        /// Parameters shared by every task.
        #[derive(Clone, Debug, PartialEq)]
        pub struct CommonTaskConfig {
            $($(#[$meta])* pub $field: $ty,)*
        }

        impl Default for CommonTaskConfig {
            fn default() -> Self {
                Self { $($field: $default,)* }
            }
        }
    };
}

with_common_task_fields!(common_task_config! {});

const CONFIG_FILE: &str = "<task config>";

impl CommonTaskConfig {
    fn spec(
        &self,
        name: &str,
        default_obstacles: fn() -> Vec<RectObstacle>,
        success_threshold: f64,
        objective: Objective,
    ) -> Result<TaskSpec> {
        let PlanarRobot { arm, tool } = match (&self.arm_urdf, self.arm) {
            (Some(_), Some(_)) => {
                return Err(Error::config(
                    CONFIG_FILE,
                    "arm",
                    "is given with arm_urdf; expected one of the two",
                ))
            }
            (Some(p), None) => PlanarRobot::from_urdf_file(p)?,
            (None, shipped) => shipped.unwrap_or(ShippedArm::PlanarArm4).robot(),
        };
        if arm.dof() > MAX_JOINTS {
            return Err(Error::config(
                CONFIG_FILE,
                "arm_urdf",
                format!(
                    "the arm has {} joints; the simulator supports at most {MAX_JOINTS}",
                    arm.dof()
                ),
            ));
        }
        let obstacles = self.obstacles.clone().unwrap_or_else(default_obstacles);
        for (k, o) in obstacles.iter().enumerate() {
            let field = format!("obstacles[{k}]");
            o.validate(CONFIG_FILE, &field)?;
            // A scene may hold a degenerate rectangle; a physics body needs a size.
            if o.half_extents.iter().any(|h| *h <= 0.0) {
                return Err(Error::config(
                    CONFIG_FILE,
                    format!("{field}.half_extents"),
                    format!("is {:?}; expected two values > 0", o.half_extents),
                ));
            }
        }
        let target_region = self.target_region.unwrap_or_else(default_target_region);
        target_region.validate(CONFIG_FILE, "target_region")?;
        let mut initial_qpos = self
            .initial_qpos
            .clone()
            .unwrap_or_else(|| vec![-2.4, 0.0, 0.0, 0.0]);
        if self.initial_qpos.is_none() {
            initial_qpos.resize(arm.dof(), 0.0);
        }
        if initial_qpos.len() != arm.dof() || initial_qpos.iter().any(|x| !x.is_finite()) {
            return Err(Error::config(
                CONFIG_FILE,
                "initial_qpos",
                format!(
                    "is {initial_qpos:?}; expected {} finite joint positions",
                    arm.dof()
                ),
            ));
        }
        let checks = [
            ("initial_noise", self.initial_noise, true),
            ("initial_clearance", self.initial_clearance, true),
            ("contact_tolerance", self.contact_tolerance, true),
            ("max_velocity", self.max_velocity, false),
            ("max_acceleration", self.max_acceleration, false),
        ];
        for (field, v, zero_ok) in checks {
            if !(v.is_finite() && (v > 0.0 || (zero_ok && v == 0.0))) {
                return Err(Error::config(
                    CONFIG_FILE,
                    field,
                    format!(
                        "is {v}; expected a finite value {}",
                        if zero_ok { ">= 0" } else { "> 0" }
                    ),
                ));
            }
        }
        if !self.planner_safety_margin.is_finite() {
            return Err(Error::config(
                CONFIG_FILE,
                "planner_safety_margin",
                "expected a finite number",
            ));
        }
        if self.horizon == 0 {
            return Err(Error::config(CONFIG_FILE, "horizon", "expected >= 1"));
        }
        let thinnest = tool
            .capsules
            .iter()
            .map(|c| c.radius)
            .fold(arm.link_radius, f64::min);
        if self.contact_tolerance > thinnest {
            return Err(Error::config(
                CONFIG_FILE,
                "contact_tolerance",
                format!(
                    "is {}; expected at most the radius of the arm's thinnest capsule ({thinnest}): \
                     deeper, its centre line would be inside the obstacle",
                    self.contact_tolerance
                ),
            ));
        }
        self.physics.validate(CONFIG_FILE)?;
        if matches!(
            objective,
            Objective::Push {
                goal_beyond_object: true,
                ..
            }
        ) && target_region.centre() == arm.base
        {
            return Err(Error::config(
                CONFIG_FILE,
                "goal_beyond_object",
                format!(
                    "needs a target_region whose centre is away from the arm's base {:?}: \
                     the push axis runs from the base to that centre",
                    arm.base
                ),
            ));
        }
        if self.max_velocity >= self.physics.reference_velocity_limit {
            return Err(Error::config(
                CONFIG_FILE,
                "max_velocity",
                format!(
                    "is {}; expected below physics.reference_velocity_limit ({}) so that \
                     planned motions can be tracked",
                    self.max_velocity, self.physics.reference_velocity_limit
                ),
            ));
        }
        Ok(TaskSpec {
            name: name.to_string(),
            arm,
            tool,
            obstacles,
            target_region,
            initial_qpos,
            initial_noise: self.initial_noise,
            initial_clearance: self.initial_clearance,
            success_threshold,
            horizon: self.horizon,
            terminate_on_success: self.terminate_on_success,
            max_velocity: self.max_velocity,
            max_acceleration: self.max_acceleration,
            planner_safety_margin: self.planner_safety_margin,
            contact_tolerance: self.contact_tolerance,
            physics: self.physics.clone(),
            objective,
        })
    }
}

/// Defines a task config struct: its own fields, then every field of
/// [`CommonTaskConfig`] inline (so that `deny_unknown_fields` works).
macro_rules! task_config {
    ({ $(#[$meta:meta])* $name:ident { $($(#[$ometa:meta])* $own:ident : $oty:ty = $odefault:expr,)* } }
     { $($(#[$cmeta:meta])* $common:ident : $cty:ty = $cdefault:expr,)* }) => {
        $(#[$meta])*
        #[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
        #[serde(default, deny_unknown_fields)]
        pub struct $name {
            $($(#[$ometa])* pub $own: $oty,)*
            $($(#[$cmeta])* pub $common: $cty,)*
        }

        impl Default for $name {
            fn default() -> Self {
                Self {
                    $($own: $odefault,)*
                    $($common: $cdefault,)*
                }
            }
        }

        impl $name {
            /// The shared parameters.
            pub fn common(&self) -> CommonTaskConfig {
                CommonTaskConfig { $($common: self.$common.clone(),)* }
            }
        }
    };
}

with_common_task_fields!(task_config! {
    /// Configuration of the 4-obstacle Reacher.
    ReacherConfig {
        /// Success distance of the end effector to the goal (m; paper: 0.04).
        success_threshold: f64 = 0.04,
    }
});

with_common_task_fields!(task_config! {
    /// Configuration of a Pusher.
    PusherConfig {
        /// Success distance of the object to the goal (m; MoPA-RL: 0.05).
        success_threshold: f64 = 0.05,
        /// Radius of the object disc (m).
        object_radius: f64 = 0.02,
        /// Smallest object-to-goal distance at reset (m; MoPA-RL: 0.1).
        min_object_goal_distance: f64 = 0.1,
        /// Sample the goal no nearer to the arm's base than the object,
        /// measured along the axis from the base to the target region's
        /// centre, so that the arm pushes the object away from itself
        /// (MoPA-RL's reset: `goal.x <= box.x`, its region lying on the −x
        /// side of the base). `false` samples the two independently, and
        /// then about half of the goals lie between the base and the object:
        /// the arm, reaching through the corridor, would have to pull it back.
        goal_beyond_object: bool = true,
        /// Reward variant: `paper` (the formula the paper prints),
        /// `mopa_dense` (MoPA-RL's dense variant; `object_to_goal` is
        /// accepted for it), `mopa_gated` (MoPA-RL's current reward,
        /// paid only within 0.1 m) or `gated_reach` (`mopa_gated`'s reach
        /// term with `mopa_dense`'s goal term).
        reward: PushReward = PushReward::Paper,
        /// Weight of the goal-distance term (default: the variant's, 0.3 in
        /// `paper`, 0.9 in `mopa_dense`, 0.3 in `mopa_gated`, 0.9 in
        /// `gated_reach`).
        goal_weight: Option<f64> = None,
        /// Weight of the end-effector-to-object term (default: the
        /// variant's, 0.9 in `paper`, 0.3 in `mopa_dense`, 0.1 in
        /// `mopa_gated` and `gated_reach`).
        object_weight: Option<f64> = None,
        /// Success bonus (paper: 150).
        success_bonus: f64 = 150.0,
    }
});

impl PusherConfig {
    /// The goal-term weight in force (set, or the variant's default).
    pub fn goal_weight(&self) -> f64 {
        self.goal_weight
            .unwrap_or_else(|| self.reward.default_weights().0)
    }

    /// The object-term weight in force (set, or the variant's default).
    pub fn object_weight(&self) -> f64 {
        self.object_weight
            .unwrap_or_else(|| self.reward.default_weights().1)
    }

    fn objective(&self) -> Result<Objective> {
        for (field, v) in [
            ("success_threshold", self.success_threshold),
            ("object_radius", self.object_radius),
        ] {
            require_positive(CONFIG_FILE, field, v)?;
        }
        for (field, v) in [
            ("min_object_goal_distance", self.min_object_goal_distance),
            ("goal_weight", self.goal_weight()),
            ("object_weight", self.object_weight()),
            ("success_bonus", self.success_bonus),
        ] {
            if !v.is_finite() {
                return Err(Error::config(
                    CONFIG_FILE,
                    field,
                    "expected a finite number",
                ));
            }
        }
        Ok(Objective::Push {
            object_radius: self.object_radius,
            min_object_goal_distance: self.min_object_goal_distance,
            goal_beyond_object: self.goal_beyond_object,
            reward: self.reward,
            goal_weight: self.goal_weight(),
            object_weight: self.object_weight(),
            success_bonus: self.success_bonus,
        })
    }
}

fn check_threshold(v: f64) -> Result<()> {
    require_positive(CONFIG_FILE, "success_threshold", v)
}

/// `type = "reacher-4obs"`: reach a goal behind four obstacles.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(transparent)]
pub struct Reacher4Obs(pub ReacherConfig);

/// `type = "pusher-2obs"`: push the object to the goal among two obstacles.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(transparent)]
pub struct Pusher2Obs(pub PusherConfig);

/// `type = "pusher-4obs"`: push the object to the goal among four obstacles.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(transparent)]
pub struct Pusher4Obs(pub PusherConfig);

impl Reacher4Obs {
    /// The validated task description.
    pub fn spec(&self) -> Result<TaskSpec> {
        check_threshold(self.0.success_threshold)?;
        self.0.common().spec(
            "reacher-4obs",
            four_obstacle_layout,
            self.0.success_threshold,
            Objective::Reach,
        )
    }
}

impl Pusher2Obs {
    /// The validated task description.
    pub fn spec(&self) -> Result<TaskSpec> {
        let objective = self.0.objective()?;
        self.0.common().spec(
            "pusher-2obs",
            two_obstacle_layout,
            self.0.success_threshold,
            objective,
        )
    }
}

impl Pusher4Obs {
    /// The validated task description.
    pub fn spec(&self) -> Result<TaskSpec> {
        let objective = self.0.objective()?;
        self.0.common().spec(
            "pusher-4obs",
            four_obstacle_layout,
            self.0.success_threshold,
            objective,
        )
    }
}

#[typetag::serde(name = "reacher-4obs")]
impl TaskConfig for Reacher4Obs {
    fn build(&self) -> Result<Box<dyn Simulator>> {
        Ok(Box::new(PlanarTask::new(self.spec()?)?))
    }
    fn validate(&self) -> Result<()> {
        self.spec().map(drop)
    }
}

#[typetag::serde(name = "pusher-2obs")]
impl TaskConfig for Pusher2Obs {
    fn build(&self) -> Result<Box<dyn Simulator>> {
        Ok(Box::new(PlanarTask::new(self.spec()?)?))
    }
    fn validate(&self) -> Result<()> {
        self.spec().map(drop)
    }
}

#[typetag::serde(name = "pusher-4obs")]
impl TaskConfig for Pusher4Obs {
    fn build(&self) -> Result<Box<dyn Simulator>> {
        Ok(Box::new(PlanarTask::new(self.spec()?)?))
    }
    fn validate(&self) -> Result<()> {
        self.spec().map(drop)
    }
}

/// The names of the tasks this crate provides.
pub const TASK_NAMES: [&str; 3] = ["reacher-4obs", "pusher-2obs", "pusher-4obs"];

/// The task description of a named task with default parameters.
pub fn default_spec(name: &str) -> Result<TaskSpec> {
    match name {
        "reacher-4obs" => Reacher4Obs::default().spec(),
        "pusher-2obs" => Pusher2Obs::default().spec(),
        "pusher-4obs" => Pusher4Obs::default().spec(),
        other => Err(Error::config(
            "<command line>",
            "--task",
            format!("unknown task {other:?}; expected one of {TASK_NAMES:?}"),
        )),
    }
}

/// The named task with default parameters.
pub fn make_task(name: &str) -> Result<PlanarTask> {
    PlanarTask::new(default_spec(name)?)
}
