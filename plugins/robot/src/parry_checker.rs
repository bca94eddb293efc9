//! The general validity checker: any [`RobotModel`] moving in the x-y plane
//! (revolute joints about z, prismatic joints in the plane) with box,
//! capsule and sphere links, checked with parry2d's exact distance queries.
//! Slower than [`crate::checker::PlanarArmChecker`], independent of it (its
//! own nalgebra kinematics and parry's geometry), so it also serves as the
//! reference the fast checker is tested against.
//!
//! Shapes are projected to the plane: a capsule by its axis endpoints, a
//! sphere by its centre, a box by its x-y footprint (its z axis stays
//! vertical in a planar robot, which construction checks).

use nalgebra::{Isometry3, Point3, Vector3};
use parry2d_f64::math::{Pose, Vector};
use parry2d_f64::query;
use parry2d_f64::shape::{Ball, Capsule, Cuboid, Shape as ParryShape};
use waymaker::{Error, JointLimits, Result, StateValidityChecker};

use crate::model::{JointKind, RobotModel, Shape};
use crate::scene::{PlanningScene, RectObstacle};

/// Exact planar collision checking of a robot model with parry2d.
pub struct ParryChecker {
    model: RobotModel,
    limits: JointLimits,
    obstacles: Vec<(Pose, Cuboid)>,
    /// `(link, collision index)` of every shape.
    shapes: Vec<(usize, usize)>,
    /// Index pairs into `shapes` checked for self-collision.
    self_pairs: Vec<(usize, usize)>,
    margin: f64,
}

impl std::fmt::Debug for ParryChecker {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("ParryChecker")
            .field("robot", &self.model.name)
            .field("obstacles", &self.obstacles.len())
            .field("margin", &self.margin)
            .finish()
    }
}

fn rect_pose(ob: &RectObstacle) -> (Pose, Cuboid) {
    (
        Pose::new(Vector::new(ob.center[0], ob.center[1]), ob.angle),
        Cuboid::new(Vector::new(ob.half_extents[0], ob.half_extents[1])),
    )
}

impl ParryChecker {
    /// A checker of `model` among `obstacles`; links joined by a joint never
    /// collide with each other, nor do the pairs in `allowed_pairs` (link
    /// names); `margin` is the clearance below which a state collides.
    pub fn new(
        model: RobotModel,
        obstacles: &[RectObstacle],
        allowed_pairs: &[(&str, &str)],
        margin: f64,
    ) -> Result<Self> {
        let poses = model.link_poses(&vec![0.0; model.dof()])?;
        let z = Vector3::z();
        for &k in &model.actuated {
            let j = &model.joints[k];
            let axis = (poses[j.parent] * j.origin).rotation * j.axis.into_inner();
            let planar = match j.kind {
                JointKind::Revolute => (axis.dot(&z).abs() - 1.0).abs() < 1e-9,
                _ => axis.dot(&z).abs() < 1e-9,
            };
            if !planar {
                return Err(Error::InvalidInput(format!(
                    "robot {}: joint {} does not move in the x-y plane",
                    model.name, j.name
                )));
            }
        }
        let mut shapes = Vec::new();
        for (l, link) in model.links.iter().enumerate() {
            for (c, col) in link.collisions.iter().enumerate() {
                if let Shape::Box { .. } = col.shape {
                    let up = (poses[l] * col.origin).rotation * z;
                    if (up.dot(&z).abs() - 1.0).abs() > 1e-9 {
                        return Err(Error::InvalidInput(format!(
                            "robot {}: link {}: a box must keep its z axis vertical",
                            model.name, link.name
                        )));
                    }
                }
                shapes.push((l, c));
            }
        }
        let mut allowed = Vec::new();
        for (a, b) in allowed_pairs {
            let find = |n: &str| {
                model
                    .link_index(n)
                    .ok_or_else(|| Error::InvalidInput(format!("allowed pair: no link named {n}")))
            };
            allowed.push((find(a)?, find(b)?));
        }
        let mut self_pairs = Vec::new();
        for s in 0..shapes.len() {
            for t in s + 1..shapes.len() {
                let (la, lb) = (shapes[s].0, shapes[t].0);
                if la == lb
                    || model.adjacent(la, lb)
                    || allowed.contains(&(la, lb))
                    || allowed.contains(&(lb, la))
                {
                    continue;
                }
                self_pairs.push((s, t));
            }
        }
        Ok(Self {
            limits: model.joint_limits(),
            obstacles: obstacles.iter().map(rect_pose).collect(),
            model,
            shapes,
            self_pairs,
            margin,
        })
    }

    /// The reference checker of a bench scene (no margin).
    pub fn from_scene(scene: &PlanningScene) -> Result<Self> {
        Self::new(
            RobotModel::from_planar_arm(&scene.arm)?,
            &scene.obstacles,
            &[],
            0.0,
        )
    }

    fn planar_shape(pose: &Isometry3<f64>, shape: &Shape) -> (Pose, Box<dyn ParryShape>) {
        let xy = |p: Point3<f64>| Vector::new(p.x, p.y);
        match *shape {
            Shape::Capsule { length, radius } => {
                let a = xy(pose * Point3::new(0.0, 0.0, -0.5 * length));
                let b = xy(pose * Point3::new(0.0, 0.0, 0.5 * length));
                (Pose::IDENTITY, Box::new(Capsule::new(a, b, radius)))
            }
            Shape::Sphere { radius } => {
                let c = pose.translation.vector;
                (
                    Pose::new(Vector::new(c.x, c.y), 0.0),
                    Box::new(Ball::new(radius)),
                )
            }
            Shape::Box { half_extents } => {
                let c = pose.translation.vector;
                let x = pose.rotation * Vector3::x();
                (
                    Pose::new(Vector::new(c.x, c.y), x.y.atan2(x.x)),
                    Box::new(Cuboid::new(Vector::new(half_extents.x, half_extents.y))),
                )
            }
        }
    }

    /// The smallest distance between the robot and the obstacles and
    /// between non-adjacent links (negative values are not reported:
    /// overlapping shapes give 0), or `None` for a state outside the limits.
    pub fn clearance(&self, q: &[f64]) -> Option<f64> {
        if !self.limits.contains(q) {
            return None;
        }
        let poses = self.model.link_poses(q).ok()?;
        let placed: Vec<(Pose, Box<dyn ParryShape>)> = self
            .shapes
            .iter()
            .map(|&(l, c)| {
                let col = &self.model.links[l].collisions[c];
                Self::planar_shape(&(poses[l] * col.origin), &col.shape)
            })
            .collect();
        let mut best = f64::INFINITY;
        for (p, s) in &placed {
            for (op, ob) in &self.obstacles {
                let d = query::distance(p, s.as_ref(), op, ob).expect("supported shapes");
                best = best.min(d.distance);
            }
        }
        for &(a, b) in &self.self_pairs {
            let (pa, sa) = &placed[a];
            let (pb, sb) = &placed[b];
            let d = query::distance(pa, sa.as_ref(), pb, sb.as_ref()).expect("supported shapes");
            best = best.min(d.distance);
        }
        Some(best)
    }
}

impl StateValidityChecker for ParryChecker {
    fn joint_limits(&self) -> &JointLimits {
        &self.limits
    }

    fn is_valid(&self, q: &[f64]) -> bool {
        self.clearance(q).is_some_and(|d| d > self.margin)
    }
}
