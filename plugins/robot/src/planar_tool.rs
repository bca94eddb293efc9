//! The tool a planar arm carries on its last link: rigid capsules (a
//! gripper's palm and fingers, as on MoPA-RL's 2-D pusher) and the
//! end-effector point, both in the last link's frame, and where they are in
//! the world for a joint state.

use crate::scene::PlanarArm;

/// A capsule fixed to the last link: the segment `a b` (in the last link's
/// frame: origin at its joint, x along the link) swept by `radius`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ToolCapsule {
    /// One end of the core segment.
    pub a: [f64; 2],
    /// The other end.
    pub b: [f64; 2],
    /// Radius.
    pub radius: f64,
}

/// What is fixed to a planar arm's last link.
///
/// ```
/// use waymaker_robot::planar_tool::PlanarTool;
/// use waymaker_robot::PlanarArm;
/// let arm = PlanarArm::planar_arm4();
/// let bare = PlanarTool::bare(&arm);
/// assert!(bare.capsules.is_empty());
/// // Without a tool the end effector is the end of the last link.
/// assert_eq!(bare.end_effector_at(&arm, &[0.0; 4]), arm.end_effector(&[0.0; 4]));
/// ```
#[derive(Clone, Debug, PartialEq)]
pub struct PlanarTool {
    /// The tool's collision capsules (none for a bare arm).
    pub capsules: Vec<ToolCapsule>,
    /// The end-effector point in the last link's frame: the point the
    /// tasks' rewards and observations measure.
    pub end_effector: [f64; 2],
}

/// The pose of a planar arm's last link: its joint's position and the
/// link's direction `(cos, sin)`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LastLinkPose {
    /// The last joint's position.
    pub joint: [f64; 2],
    /// Unit direction of the last link.
    pub direction: [f64; 2],
}

impl LastLinkPose {
    /// The pose of `arm`'s last link at joint state `q`.
    pub fn of(arm: &PlanarArm, q: &[f64]) -> Self {
        let mut p = arm.base;
        let mut theta = 0.0;
        let n = arm.dof();
        for (&qi, &len) in q[..n - 1].iter().zip(&arm.link_lengths) {
            theta += qi;
            p = [p[0] + len * theta.cos(), p[1] + len * theta.sin()];
        }
        theta += q[n - 1];
        Self {
            joint: p,
            direction: [theta.cos(), theta.sin()],
        }
    }

    /// A point of the last link's frame in world coordinates.
    #[inline]
    pub fn place(&self, p: [f64; 2]) -> [f64; 2] {
        let [c, s] = self.direction;
        [
            self.joint[0] + c * p[0] - s * p[1],
            self.joint[1] + s * p[0] + c * p[1],
        ]
    }
}

impl PlanarTool {
    /// No tool: no capsule, the end effector at the end of the last link.
    pub fn bare(arm: &PlanarArm) -> Self {
        Self {
            capsules: Vec::new(),
            end_effector: [*arm.link_lengths.last().expect("an arm has a link"), 0.0],
        }
    }

    /// The end-effector position of `arm` with this tool at joint state `q`.
    pub fn end_effector_at(&self, arm: &PlanarArm, q: &[f64]) -> [f64; 2] {
        LastLinkPose::of(arm, q).place(self.end_effector)
    }

    /// The tool's capsules in world coordinates, `(a, b, radius)`, for the
    /// last link at `pose`.
    pub fn capsules_at(
        &self,
        pose: &LastLinkPose,
    ) -> impl Iterator<Item = ([f64; 2], [f64; 2], f64)> + '_ {
        let pose = *pose;
        self.capsules
            .iter()
            .map(move |c| (pose.place(c.a), pose.place(c.b), c.radius))
    }
}
