//! A kinematic robot model (links, joints, collision shapes) and its forward
//! kinematics with nalgebra. Built from URDF by [`crate::urdf`] or from a
//! bench-format arm by [`RobotModel::from_planar_arm`].

use nalgebra::{Isometry3, Translation3, Unit, UnitQuaternion, Vector3};
use waymaker::{Error, JointLimits, Result};

use crate::scene::PlanarArm;

/// The motion a joint allows.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum JointKind {
    /// Rotation about the joint axis, with limits.
    Revolute,
    /// Translation along the joint axis, with limits.
    Prismatic,
    /// No motion.
    Fixed,
}

/// A joint between a parent and a child link.
#[derive(Clone, Debug, PartialEq)]
pub struct Joint {
    /// The joint's name.
    pub name: String,
    /// Its kind.
    pub kind: JointKind,
    /// Index of the parent link in [`RobotModel::links`].
    pub parent: usize,
    /// Index of the child link.
    pub child: usize,
    /// Pose of the joint frame in the parent link frame.
    pub origin: Isometry3<f64>,
    /// Unit axis in the joint frame (unused for fixed joints).
    pub axis: Unit<Vector3<f64>>,
    /// Inclusive `(lower, upper)` limits of a revolute or prismatic joint.
    pub limits: Option<(f64, f64)>,
}

/// A collision shape in its link's frame.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Shape {
    /// A box of the given half extents.
    Box {
        /// Half extents along the shape frame's x, y, z.
        half_extents: Vector3<f64>,
    },
    /// A capsule: the segment of `length` along the shape frame's z axis,
    /// centred at its origin, swept by a ball of `radius`. URDF `<capsule>`
    /// maps to it, and so does `<cylinder>` (see [`crate::urdf`]).
    Capsule {
        /// Length of the core segment (the flat-to-flat length of the
        /// cylinder it came from).
        length: f64,
        /// Radius.
        radius: f64,
    },
    /// A ball.
    Sphere {
        /// Radius.
        radius: f64,
    },
}

/// One collision shape and its pose in the link frame.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Collision {
    /// Pose of the shape frame in the link frame.
    pub origin: Isometry3<f64>,
    /// The shape.
    pub shape: Shape,
}

/// A rigid link.
#[derive(Clone, Debug, PartialEq)]
pub struct Link {
    /// The link's name.
    pub name: String,
    /// Its collision geometry (possibly none).
    pub collisions: Vec<Collision>,
}

/// A tree of links and joints with the actuated joints in a fixed order.
///
/// ```
/// use waymaker_robot::model::RobotModel;
/// let path = concat!(env!("CARGO_MANIFEST_DIR"), "/assets/planar_arm4.urdf");
/// let robot = RobotModel::from_urdf_file(path.as_ref()).unwrap();
/// assert_eq!(robot.dof(), 4);
/// let tip = robot.end_effector_pose(&[0.0; 4]).unwrap();
/// assert!((tip.translation.x - 0.4).abs() < 1e-12);
/// ```
#[derive(Clone, Debug, PartialEq)]
pub struct RobotModel {
    /// The robot's name.
    pub name: String,
    /// Links; index 0 is the root.
    pub links: Vec<Link>,
    /// Joints in traversal order from the root (a parent's joint comes
    /// before its children's).
    pub joints: Vec<Joint>,
    /// Indices into `joints` of the actuated (revolute, prismatic) joints,
    /// in state order.
    pub actuated: Vec<usize>,
    /// Index of the end-effector link (by default the last link of the
    /// deepest chain).
    pub end_effector: usize,
}

impl RobotModel {
    /// Assembles a model and checks its structure: a tree rooted at link 0,
    /// joints ordered parent-first, limits on every actuated joint.
    pub fn new(
        name: impl Into<String>,
        links: Vec<Link>,
        joints: Vec<Joint>,
        end_effector: usize,
    ) -> Result<Self> {
        let name = name.into();
        let mut placed = vec![false; links.len()];
        if links.is_empty() {
            return Err(Error::InvalidInput(format!("robot {name}: no link")));
        }
        placed[0] = true;
        let mut actuated = Vec::new();
        for (k, j) in joints.iter().enumerate() {
            if j.parent >= links.len() || j.child >= links.len() || !placed[j.parent] {
                return Err(Error::InvalidInput(format!(
                    "robot {name}: joint {}: parent must be placed before its child",
                    j.name
                )));
            }
            if placed[j.child] {
                return Err(Error::InvalidInput(format!(
                    "robot {name}: joint {}: child link {} already has a parent",
                    j.name, links[j.child].name
                )));
            }
            placed[j.child] = true;
            if j.kind != JointKind::Fixed {
                match j.limits {
                    Some((lo, hi)) if lo.is_finite() && hi.is_finite() && lo <= hi => {}
                    _ => {
                        return Err(Error::InvalidInput(format!(
                            "robot {name}: joint {}: needs finite limits lower <= upper",
                            j.name
                        )))
                    }
                }
                actuated.push(k);
            }
        }
        if let Some(k) = placed.iter().position(|p| !p) {
            return Err(Error::InvalidInput(format!(
                "robot {name}: link {} is not connected to the root {}",
                links[k].name, links[0].name
            )));
        }
        if end_effector >= links.len() {
            return Err(Error::InvalidInput(format!(
                "robot {name}: end-effector index {end_effector} out of range"
            )));
        }
        Ok(Self {
            name,
            links,
            joints,
            actuated,
            end_effector,
        })
    }

    /// The model of a bench-format planar arm: links `link0 …` with one
    /// capsule each along their x axis, joints `joint0 …` about z, and a
    /// collision-free `tip` link at the end of the last link.
    pub fn from_planar_arm(arm: &PlanarArm) -> Result<Self> {
        arm.validate("<arm>")?;
        let mut links = vec![Link {
            name: "base".into(),
            collisions: Vec::new(),
        }];
        let mut joints = Vec::new();
        let z = Vector3::z_axis();
        // Rotates the shape frame's z axis onto the link's x axis.
        let along_x = UnitQuaternion::from_euler_angles(0.0, std::f64::consts::FRAC_PI_2, 0.0);
        let mut offset = Vector3::new(arm.base[0], arm.base[1], 0.0);
        for (i, (&length, b)) in arm.link_lengths.iter().zip(&arm.joint_limits).enumerate() {
            links.push(Link {
                name: format!("link{i}"),
                collisions: vec![Collision {
                    origin: Isometry3::from_parts(
                        Translation3::new(0.5 * length, 0.0, 0.0),
                        along_x,
                    ),
                    shape: Shape::Capsule {
                        length,
                        radius: arm.link_radius,
                    },
                }],
            });
            joints.push(Joint {
                name: format!("joint{i}"),
                kind: JointKind::Revolute,
                parent: i,
                child: i + 1,
                origin: Isometry3::translation(offset.x, offset.y, offset.z),
                axis: z,
                limits: Some((b[0], b[1])),
            });
            offset = Vector3::new(length, 0.0, 0.0);
        }
        let n = links.len();
        links.push(Link {
            name: "tip".into(),
            collisions: Vec::new(),
        });
        joints.push(Joint {
            name: "tip_joint".into(),
            kind: JointKind::Fixed,
            parent: n - 1,
            child: n,
            origin: Isometry3::translation(offset.x, offset.y, offset.z),
            axis: z,
            limits: None,
        });
        Self::new("planar_arm", links, joints, n)
    }

    /// Number of actuated joints.
    pub fn dof(&self) -> usize {
        self.actuated.len()
    }

    /// Limits of the actuated joints, in state order.
    pub fn joint_limits(&self) -> JointLimits {
        JointLimits::new(
            self.actuated
                .iter()
                .map(|&k| self.joints[k].limits.expect("checked in new"))
                .collect(),
        )
        .expect("checked in new")
    }

    /// Index of the link called `name`.
    pub fn link_index(&self, name: &str) -> Option<usize> {
        self.links.iter().position(|l| l.name == name)
    }

    /// Sets the end-effector link by name.
    pub fn set_end_effector(&mut self, name: &str) -> Result<()> {
        self.end_effector = self.link_index(name).ok_or_else(|| {
            Error::InvalidInput(format!("robot {}: no link named {name}", self.name))
        })?;
        Ok(())
    }

    /// World pose of every link for state `q`, written into `out`
    /// (`out.len() == links.len()`); each pose is computed once from its
    /// parent's.
    pub fn link_poses_into(&self, q: &[f64], out: &mut [Isometry3<f64>]) -> Result<()> {
        Error::check_dim("forward kinematics state", self.dof(), q.len())?;
        Error::check_dim("forward kinematics output", self.links.len(), out.len())?;
        out[0] = Isometry3::identity();
        let mut next_q = 0;
        for j in &self.joints {
            let motion = match j.kind {
                JointKind::Fixed => Isometry3::identity(),
                JointKind::Revolute => {
                    let v = q[next_q];
                    next_q += 1;
                    Isometry3::from_parts(
                        Translation3::identity(),
                        UnitQuaternion::from_axis_angle(&j.axis, v),
                    )
                }
                JointKind::Prismatic => {
                    let v = q[next_q];
                    next_q += 1;
                    Isometry3::from_parts(
                        Translation3::from(j.axis.into_inner() * v),
                        UnitQuaternion::identity(),
                    )
                }
            };
            out[j.child] = out[j.parent] * j.origin * motion;
        }
        Ok(())
    }

    /// World pose of every link for state `q`.
    pub fn link_poses(&self, q: &[f64]) -> Result<Vec<Isometry3<f64>>> {
        let mut out = vec![Isometry3::identity(); self.links.len()];
        self.link_poses_into(q, &mut out)?;
        Ok(out)
    }

    /// World pose of the end-effector link.
    pub fn end_effector_pose(&self, q: &[f64]) -> Result<Isometry3<f64>> {
        Ok(self.link_poses(q)?[self.end_effector])
    }

    /// Whether links `a` and `b` are joined by a joint.
    pub fn adjacent(&self, a: usize, b: usize) -> bool {
        self.joints
            .iter()
            .any(|j| (j.parent == a && j.child == b) || (j.parent == b && j.child == a))
    }
}
