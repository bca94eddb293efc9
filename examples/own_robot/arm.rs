//! The arm of tutorial 2: its kinematics, read from a URDF, and a validity
//! checker of its own (the links' capsules against round posts and against
//! each other).

use std::path::Path;

use waymaker::{JointLimits, Result, StateValidityChecker};
use waymaker_robot::geometry::segment_segment_dist2;
use waymaker_robot::model::RobotModel;

/// A planar serial arm: where it is based and each link's length and radius.
#[derive(Clone, Debug)]
pub struct Arm {
    pub base: [f64; 2],
    pub lengths: Vec<f64>,
    pub radii: Vec<f64>,
    pub limits: JointLimits,
}

impl Arm {
    /// Reads the arm from a URDF file. `waymaker-robot` parses the file
    /// (errors name the file and the element) and reads it as a planar
    /// capsule chain (errors name the joint or link that is not one).
    pub fn from_urdf(path: &Path) -> Result<Self> {
        let model = RobotModel::from_urdf_file(path)?;
        let chain = model.planar_chain()?;
        Ok(Self {
            base: chain.base,
            lengths: chain.links.iter().map(|l| l.length).collect(),
            radii: chain.links.iter().map(|l| l.radius).collect(),
            limits: model.joint_limits(),
        })
    }

    /// The joints' positions and the end effector's, base first: link `i`
    /// runs from point `i` to point `i + 1`.
    pub fn points(&self, q: &[f64]) -> Vec<[f64; 2]> {
        let mut points = vec![self.base];
        let (mut angle, mut at) = (0.0, self.base);
        for (qi, length) in q.iter().zip(&self.lengths) {
            angle += qi;
            at = [at[0] + length * angle.cos(), at[1] + length * angle.sin()];
            points.push(at);
        }
        points
    }

    /// The end effector's position.
    pub fn end_effector(&self, q: &[f64]) -> [f64; 2] {
        *self.points(q).last().expect("the base is a point")
    }
}

/// A round post the arm must not touch.
#[derive(Clone, Copy, Debug)]
pub struct Post {
    pub centre: [f64; 2],
    pub radius: f64,
}

/// The checker the planner asks: within the joint limits, no link closer to
/// a post than its capsule radius, and no two links that do not share a
/// joint touching each other.
#[derive(Clone, Debug)]
pub struct ArmChecker {
    pub arm: Arm,
    pub posts: Vec<Post>,
}

impl StateValidityChecker for ArmChecker {
    fn joint_limits(&self) -> &JointLimits {
        &self.arm.limits
    }

    fn is_valid(&self, q: &[f64]) -> bool {
        if !self.arm.limits.contains(q) {
            return false;
        }
        let p = self.arm.points(q);
        let clear_of_posts = (0..q.len()).all(|i| {
            self.posts.iter().all(|post| {
                let reach = post.radius + self.arm.radii[i];
                segment_segment_dist2(p[i], p[i + 1], post.centre, post.centre) > reach * reach
            })
        });
        let clear_of_itself = (0..q.len()).all(|i| {
            (i + 2..q.len()).all(|j| {
                let reach = self.arm.radii[i] + self.arm.radii[j];
                segment_segment_dist2(p[i], p[i + 1], p[j], p[j + 1]) > reach * reach
            })
        });
        clear_of_posts && clear_of_itself
    }
}
