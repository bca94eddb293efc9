//! From a robot model to the fast planar checker and to the bench scene
//! format, and the split of a task's scene into static obstacles (planned
//! around) and manipulable objects (registered, ignored by the planner's
//! check, as the paper requires).

use nalgebra::{Isometry3, Point3, Vector3};
use waymaker::{Error, Result};

use crate::checker::{PlanarArmChecker, PlanarArmCheckerBuilder, PlanarLink};
use crate::model::{Collision, JointKind, RobotModel, Shape};
use crate::planar_tool::{PlanarTool, ToolCapsule};
use crate::scene::{PlanarArm, PlanningScene, Query, RectObstacle};

const TOL: f64 = 1e-9;

/// The shipped URDF of the planar 4-link arm of the 2-D tasks
/// (`assets/planar_arm4.urdf`, after MoPA-RL's 2-D pusher).
pub const PLANAR_ARM4_URDF: &str = include_str!("../assets/planar_arm4.urdf");

/// The shipped URDF of the same arm with MoPA-RL's U-shaped gripper on its
/// last link (`assets/planar_arm4_gripper.urdf`).
pub const PLANAR_ARM4_GRIPPER_URDF: &str = include_str!("../assets/planar_arm4_gripper.urdf");

/// A robot model read as a planar serial arm of capsule links.
#[derive(Clone, Debug, PartialEq)]
pub struct PlanarChain {
    /// Position of the first joint.
    pub base: [f64; 2],
    /// One entry per actuated joint.
    pub links: Vec<PlanarLink>,
    /// The model's names of those links.
    pub link_names: Vec<String>,
    /// What is fixed to the last link: the capsules of the links fixed
    /// past it, and the end effector.
    pub tool: PlanarTool,
}

impl RobotModel {
    /// Reads the model as a planar capsule arm: a serial chain of revolute
    /// joints about +z, the first with no rotation offset, each next joint
    /// at `(L, 0)` of the previous link, and each moving link carrying one
    /// capsule from its joint to the next (length `L`). Fixed joints may
    /// follow the last link: their links' capsules and spheres, with axes in
    /// the plane, become the [`PlanarTool`], and the end-effector link, when
    /// it is one of them, its end-effector point (otherwise the end of the
    /// last link). Anything else is an error naming the joint or link; such
    /// robots use [`crate::parry_checker::ParryChecker`].
    pub fn planar_chain(&self) -> Result<PlanarChain> {
        let err = |what: String| Err(Error::InvalidInput(format!("robot {}: {what}", self.name)));
        if !self.links[0].collisions.is_empty() {
            return err(format!(
                "root link {} has collision geometry; give static parts as obstacles",
                self.links[0].name
            ));
        }
        let mut base = None;
        let mut links: Vec<PlanarLink> = Vec::new();
        let mut names = Vec::new();
        let mut current = 0usize;
        // Pose of the current frame relative to the previous moving link.
        let mut offset = Isometry3::identity();
        // Capsules of links fixed past the previous moving link, and where
        // the end-effector link is among them.
        let mut fixed_capsules: Vec<ToolCapsule> = Vec::new();
        let mut fixed_end_effector = None;
        loop {
            let out: Vec<_> = self.joints.iter().filter(|j| j.parent == current).collect();
            let j = match out.len() {
                0 => break,
                1 => out[0],
                _ => {
                    return err(format!(
                        "link {} has {} child joints; a planar arm is a serial chain",
                        self.links[current].name,
                        out.len()
                    ))
                }
            };
            let child = &self.links[j.child];
            offset *= j.origin;
            match j.kind {
                JointKind::Prismatic => {
                    return err(format!(
                        "joint {}: prismatic joints are not in the planar capsule arm",
                        j.name
                    ))
                }
                JointKind::Fixed => {
                    for col in &child.collisions {
                        fixed_capsules.push(tool_capsule(offset, col).map_err(|what| {
                            Error::InvalidInput(format!(
                                "robot {}: link {}: {what}",
                                self.name, child.name
                            ))
                        })?);
                    }
                    if j.child == self.end_effector {
                        let t = offset.translation.vector;
                        fixed_end_effector = Some([t.x, t.y]);
                    }
                }
                JointKind::Revolute => {
                    if !fixed_capsules.is_empty() {
                        return err(format!(
                            "joint {}: a link fixed before it has collision geometry; a planar capsule arm carries fixed geometry only past its last joint",
                            j.name
                        ));
                    }
                    fixed_end_effector = None;
                    if (j.axis.into_inner() - Vector3::z()).norm() > TOL {
                        return err(format!("joint {}: axis must be +z", j.name));
                    }
                    if offset.rotation.angle() > TOL {
                        return err(format!(
                            "joint {}: origin must not rotate the joint frame",
                            j.name
                        ));
                    }
                    let t = offset.translation.vector;
                    match links.last() {
                        None => base = Some([t.x, t.y]),
                        Some(prev) => {
                            if (t.x - prev.length).abs() > TOL || t.y.abs() > TOL {
                                return err(format!(
                                    "joint {}: must sit at ({}, 0) of the previous link, the end of its capsule",
                                    j.name, prev.length
                                ));
                            }
                        }
                    }
                    let [col] = child.collisions.as_slice() else {
                        return err(format!(
                            "link {}: needs exactly one capsule (cylinder)",
                            child.name
                        ));
                    };
                    let Shape::Capsule { length, radius } = col.shape else {
                        return err(format!("link {}: needs a capsule or cylinder", child.name));
                    };
                    let a = col.origin * Point3::new(0.0, 0.0, -0.5 * length);
                    let b = col.origin * Point3::new(0.0, 0.0, 0.5 * length);
                    let (a, b) = if a.x <= b.x { (a, b) } else { (b, a) };
                    if a.coords.xy().norm() > TOL || (b.x - length).abs() > TOL || b.y.abs() > TOL {
                        return err(format!(
                            "link {}: its capsule must run along x from the joint to ({length}, 0)",
                            child.name
                        ));
                    }
                    links.push(PlanarLink {
                        length,
                        radius,
                        limits: j.limits.expect("actuated joints have limits"),
                    });
                    names.push(child.name.clone());
                    offset = Isometry3::identity();
                }
            }
            current = j.child;
        }
        let Some(base) = base else {
            return err("no revolute joint".into());
        };
        let last_length = links.last().expect("a revolute joint adds a link").length;
        Ok(PlanarChain {
            base,
            links,
            link_names: names,
            tool: PlanarTool {
                capsules: fixed_capsules,
                end_effector: fixed_end_effector.unwrap_or([last_length, 0.0]),
            },
        })
    }
}

/// A collision shape of a link fixed past the last moving link, as a tool
/// capsule in that link's frame; `offset` is the fixed link's pose there.
/// The error says what is wrong with the shape.
fn tool_capsule(
    offset: Isometry3<f64>,
    col: &Collision,
) -> std::result::Result<ToolCapsule, String> {
    let pose = offset * col.origin;
    let (half, radius) = match col.shape {
        Shape::Capsule { length, radius } => (0.5 * length, radius),
        Shape::Sphere { radius } => (0.0, radius),
        Shape::Box { .. } => {
            return Err("a tool's collision geometry must be capsules, cylinders or spheres".into())
        }
    };
    let a = pose * Point3::new(0.0, 0.0, -half);
    let b = pose * Point3::new(0.0, 0.0, half);
    if (a.z - b.z).abs() > TOL {
        return Err("a tool capsule's axis must lie in the x-y plane".into());
    }
    Ok(ToolCapsule {
        a: [a.x, a.y],
        b: [b.x, b.y],
        radius,
    })
}

/// A planar capsule arm and the tool on its last link: the robot of the
/// planar tasks.
#[derive(Clone, Debug, PartialEq)]
pub struct PlanarRobot {
    /// The arm.
    pub arm: PlanarArm,
    /// Its tool ([`PlanarTool::bare`] when nothing is fixed to the arm).
    pub tool: PlanarTool,
}

impl PlanarRobot {
    /// The robot of a model that is a planar capsule arm
    /// ([`RobotModel::planar_chain`]) whose links share one radius; `file`
    /// names the source in errors.
    pub fn from_robot_model(model: &RobotModel, file: &str) -> Result<Self> {
        let chain = model.planar_chain().map_err(|e| match e {
            Error::InvalidInput(message) => Error::model(file, "<robot>", message),
            other => other,
        })?;
        let radius = chain.links[0].radius;
        if let Some(k) = chain
            .links
            .iter()
            .position(|l| (l.radius - radius).abs() > TOL)
        {
            return Err(Error::model(
                file,
                format!("link {} collision", chain.link_names[k]),
                format!(
                    "capsule radius {} differs from the first link's {radius}; expected one radius for all links",
                    chain.links[k].radius
                ),
            ));
        }
        let arm = PlanarArm {
            base: chain.base,
            link_lengths: chain.links.iter().map(|l| l.length).collect(),
            link_radius: radius,
            joint_limits: chain
                .links
                .iter()
                .map(|l| [l.limits.0, l.limits.1])
                .collect(),
        };
        arm.validate(file)?;
        Ok(Self {
            arm,
            tool: chain.tool,
        })
    }

    /// Reads the robot from URDF text; `file` names it in errors.
    pub fn from_urdf_str(text: &str, file: &str) -> Result<Self> {
        Self::from_robot_model(&RobotModel::from_urdf_str(text, file)?, file)
    }

    /// Reads the robot from a URDF file.
    pub fn from_urdf_file(path: &std::path::Path) -> Result<Self> {
        Self::from_robot_model(
            &RobotModel::from_urdf_file(path)?,
            &path.display().to_string(),
        )
    }

    /// The arm alone, for the bench scene format, whose arm has no tool: a
    /// robot with tool capsules is an error naming `file`.
    pub fn into_bare_arm(self, file: &str) -> Result<PlanarArm> {
        if !self.tool.capsules.is_empty() {
            return Err(Error::model(
                file,
                "<robot>",
                "links fixed past the last joint carry collision geometry (a tool); \
                 the bench format's arm has none: read it as a PlanarRobot",
            ));
        }
        Ok(self.arm)
    }

    /// The shipped planar 4-link arm, bare ([`PLANAR_ARM4_URDF`]).
    pub fn planar_arm4() -> Self {
        Self::from_urdf_str(PLANAR_ARM4_URDF, "planar_arm4.urdf")
            .expect("the shipped URDF is a planar arm")
    }

    /// The shipped planar 4-link arm with MoPA-RL's U-shaped gripper
    /// ([`PLANAR_ARM4_GRIPPER_URDF`]): a palm across the arm 0.11 m past
    /// the last joint and two fingers pointing forward from its ends.
    ///
    /// ```
    /// let robot = waymaker_robot::planar::PlanarRobot::planar_arm4_gripper();
    /// assert_eq!(robot.tool.capsules.len(), 3);
    /// assert_eq!(robot.tool.end_effector, [0.11, 0.0]);
    /// ```
    pub fn planar_arm4_gripper() -> Self {
        Self::from_urdf_str(PLANAR_ARM4_GRIPPER_URDF, "planar_arm4_gripper.urdf")
            .expect("the shipped URDF is a planar arm with a tool")
    }
}

impl PlanarArm {
    /// The arm of a robot model that is a planar capsule arm
    /// ([`RobotModel::planar_chain`]) whose links share one radius (the
    /// scene format's single `link_radius`); `file` names the source in
    /// errors.
    pub fn from_robot_model(model: &RobotModel, file: &str) -> Result<Self> {
        PlanarRobot::from_robot_model(model, file)?.into_bare_arm(file)
    }

    /// Reads a planar arm from URDF text; `file` names it in errors.
    pub fn from_urdf_str(text: &str, file: &str) -> Result<Self> {
        PlanarRobot::from_urdf_str(text, file)?.into_bare_arm(file)
    }

    /// Reads a planar arm from a URDF file.
    pub fn from_urdf_file(path: &std::path::Path) -> Result<Self> {
        PlanarRobot::from_urdf_file(path)?.into_bare_arm(&path.display().to_string())
    }

    /// The shipped planar 4-link arm ([`PLANAR_ARM4_URDF`]: links of 0.1 m,
    /// capsule radius 0.01).
    ///
    /// ```
    /// let arm = waymaker_robot::PlanarArm::planar_arm4();
    /// assert_eq!(arm.dof(), 4);
    /// assert_eq!(arm.link_radius, 0.01);
    /// assert_eq!(arm.joint_limits[1], [-3.0, 3.0]);
    /// ```
    pub fn planar_arm4() -> Self {
        PlanarRobot::planar_arm4().arm
    }
}

impl PlanarArmChecker {
    /// A builder of the fast checker for a robot model that is a planar
    /// capsule arm ([`RobotModel::planar_chain`]); add obstacles, margin and
    /// allowed pairs, then `build()`.
    pub fn builder_for_robot(model: &RobotModel) -> Result<PlanarArmCheckerBuilder> {
        let chain = model.planar_chain()?;
        Ok(PlanarArmChecker::builder(chain.base, chain.links).tool(chain.tool.capsules))
    }
}

/// A manipulable object: part of the task, never of the planner's check.
#[derive(Clone, Debug, PartialEq)]
pub struct ManipulableObject {
    /// The object's name.
    pub name: String,
    /// Its footprint's half extents.
    pub half_extents: [f64; 2],
}

/// A task's scene: the robot, the static obstacles the planner avoids and
/// the manipulable objects it ignores.
#[derive(Clone, Debug)]
pub struct TaskScene {
    /// The robot.
    pub robot: RobotModel,
    /// Static obstacles.
    pub static_obstacles: Vec<RectObstacle>,
    /// Objects the agent moves; registered for bookkeeping, ignored by
    /// [`Self::planning_checker`].
    pub manipulable: Vec<ManipulableObject>,
}

impl TaskScene {
    /// A scene with no obstacle and no object.
    pub fn new(robot: RobotModel) -> Self {
        Self {
            robot,
            static_obstacles: Vec::new(),
            manipulable: Vec::new(),
        }
    }

    /// Adds a static obstacle.
    pub fn with_obstacle(mut self, obstacle: RectObstacle) -> Self {
        self.static_obstacles.push(obstacle);
        self
    }

    /// Registers a manipulable object.
    pub fn with_object(mut self, object: ManipulableObject) -> Self {
        self.manipulable.push(object);
        self
    }

    /// The planner's fast checker: robot vs static obstacles and itself,
    /// with clearance `margin`; manipulable objects are ignored.
    pub fn planning_checker(&self, margin: f64) -> Result<PlanarArmChecker> {
        PlanarArmChecker::builder_for_robot(&self.robot)?
            .obstacles(self.static_obstacles.iter().copied())
            .safety_margin(margin)
            .build()
    }

    /// Exports the static scene to the bench format, so that other planners
    /// solve the same problem. The arm's links must share one radius.
    pub fn export(
        &self,
        name: &str,
        motion_resolution: f64,
        time_limit_s: f64,
        queries: Vec<Query>,
    ) -> Result<PlanningScene> {
        let scene = PlanningScene {
            name: name.to_string(),
            arm: PlanarArm::from_robot_model(&self.robot, &self.robot.name)?,
            obstacles: self.static_obstacles.clone(),
            motion_resolution,
            time_limit_s,
            queries,
        };
        scene.validate(name)?;
        Ok(scene)
    }
}

#[cfg(test)]
mod planar_arm_tests {
    use super::*;

    #[test]
    fn a_urdf_that_is_not_a_planar_arm_is_refused_naming_the_file() {
        let err = PlanarArm::from_urdf_str("<robot name='x'><link name='a'/></robot>", "bad.urdf")
            .unwrap_err()
            .to_string();
        assert!(err.contains("bad.urdf"), "{err}");
    }

    #[test]
    fn links_of_different_radii_are_refused() {
        // Link 1's capsule (its visual and collision cylinders) made thicker.
        let (head, tail) = PLANAR_ARM4_URDF
            .split_once("<link name=\"link1\">")
            .unwrap();
        let text = format!(
            "{head}<link name=\"link1\">{}",
            tail.replacen("radius=\"0.01\"", "radius=\"0.02\"", 2)
        );
        let err = PlanarArm::from_urdf_str(&text, "two_radii.urdf")
            .unwrap_err()
            .to_string();
        assert!(err.contains("expected one radius for all links"), "{err}");
    }
}
