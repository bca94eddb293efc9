//! Plain geometry of a task: the planar arm, rectangular obstacles, forward
//! kinematics and the regions things are sampled in.

use std::path::Path;

use serde::{Deserialize, Serialize};
use waymaker_robot::model::{JointKind, RobotModel, Shape};
use waymaker_robot::scene::{PlanarArm, RectObstacle};

use waymaker::{Error, JointLimits, Result};

/// The shipped URDF of the planar 4-link arm (`waymaker-robot`'s
/// `assets/planar_arm4.urdf`).
pub const PLANAR_ARM4_URDF: &str = include_str!("../../robot/assets/planar_arm4.urdf");

/// Largest number of arm joints the simulator supports (fixed-size scratch
/// buffers keep the step free of allocations).
pub const MAX_JOINTS: usize = 16;

/// A planar serial arm: revolute joints whose angles are relative to the
/// previous link; link `i` is a capsule of length `link_lengths[i]` and radius
/// `link_radius` (the planning-scene kinematics of `docs/bench-formats.md`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ArmGeometry {
    /// Position of joint 0 in the plane.
    pub base: [f64; 2],
    /// Link lengths (m).
    pub link_lengths: Vec<f64>,
    /// Capsule radius of every link (m).
    pub link_radius: f64,
    /// Joint position limits.
    pub joint_limits: JointLimits,
}

impl ArmGeometry {
    /// The shipped 4-link arm (links 0.1 m, capsule radius 0.01).
    pub fn planar_arm4() -> Self {
        Self::from_urdf_str(PLANAR_ARM4_URDF, "planar_arm4.urdf")
            .expect("the shipped URDF is a planar arm")
    }

    /// Loads a planar arm from a URDF file.
    pub fn from_urdf_file(path: &Path) -> Result<Self> {
        let text = std::fs::read_to_string(path).map_err(|e| Error::io(path, e))?;
        Self::from_urdf_str(&text, &path.display().to_string())
    }

    /// Reads a planar arm from URDF text: a chain of revolute joints about z
    /// whose links carry one capsule each; a link's length is the offset of
    /// the next joint (or of the fixed end-effector joint).
    pub fn from_urdf_str(text: &str, file: &str) -> Result<Self> {
        let model = RobotModel::from_urdf_str(text, file)?;
        Self::from_robot_model(&model, file)
    }

    /// The planar arm of a loaded robot model; `file` names it in errors.
    pub fn from_robot_model(model: &RobotModel, file: &str) -> Result<Self> {
        let chain: Vec<usize> = model.actuated.clone();
        if chain.is_empty() {
            return Err(Error::model(file, "<robot>", "expected revolute joints"));
        }
        let mut link_lengths = Vec::with_capacity(chain.len());
        let mut radius: Option<f64> = None;
        for (n, &k) in chain.iter().enumerate() {
            let joint = &model.joints[k];
            if joint.kind != JointKind::Revolute || joint.axis.z.abs() < 0.999 {
                return Err(Error::model(
                    file,
                    format!("joint {}", joint.name),
                    "expected a revolute joint about z (a planar arm)",
                ));
            }
            let next = model.joints.iter().find(|j| j.parent == joint.child);
            let length =
                match next {
                    Some(j) => j.origin.translation.vector.xy().norm(),
                    None => return Err(Error::model(
                        file,
                        format!("link {}", model.links[joint.child].name),
                        "expected a following joint (or fixed tip joint) giving the link length",
                    )),
                };
            link_lengths.push(length);
            let shapes = &model.links[joint.child].collisions;
            for c in shapes {
                if let Shape::Capsule { radius: r, .. } = c.shape {
                    match radius {
                        Some(r0) if (r0 - r).abs() > 1e-9 => {
                            return Err(Error::model(
                                file,
                                format!("link {} collision", model.links[joint.child].name),
                                format!("capsule radius {r} differs from {r0}; expected one radius for all links"),
                            ))
                        }
                        _ => radius = Some(r),
                    }
                }
            }
            if n == 0 && model.joints[k].parent != 0 {
                return Err(Error::model(
                    file,
                    format!("joint {}", joint.name),
                    "expected the first joint on the root link",
                ));
            }
        }
        let radius = radius.ok_or_else(|| {
            Error::model(
                file,
                "<collision>",
                "expected capsule (cylinder) link collisions",
            )
        })?;
        let first = &model.joints[chain[0]].origin.translation.vector;
        let arm = Self {
            base: [first.x, first.y],
            link_lengths,
            link_radius: radius,
            joint_limits: model.joint_limits(),
        };
        arm.validate(file)?;
        Ok(arm)
    }

    /// The arm in the shared scene format.
    pub fn to_planar_arm(&self) -> PlanarArm {
        PlanarArm {
            base: self.base,
            link_lengths: self.link_lengths.clone(),
            link_radius: self.link_radius,
            joint_limits: self
                .joint_limits
                .bounds()
                .iter()
                .map(|&(a, b)| [a, b])
                .collect(),
        }
    }

    /// Checks the arm; `source` names where it came from.
    pub fn validate(&self, source: &str) -> Result<()> {
        let n = self.link_lengths.len();
        if n == 0 || n > MAX_JOINTS {
            return Err(Error::model(
                source,
                "link_lengths",
                format!("has {n} links; expected 1..={MAX_JOINTS}"),
            ));
        }
        Error::check_dim("arm joint limits", n, self.joint_limits.dof())?;
        if let Some((i, l)) = self
            .link_lengths
            .iter()
            .enumerate()
            .find(|(_, l)| !(l.is_finite() && **l > 0.0))
        {
            return Err(Error::model(
                source,
                format!("link_lengths[{i}]"),
                format!("is {l}; expected a finite length > 0"),
            ));
        }
        if !(self.link_radius.is_finite() && self.link_radius > 0.0) {
            return Err(Error::model(
                source,
                "link_radius",
                format!("is {}; expected a finite radius > 0", self.link_radius),
            ));
        }
        Ok(())
    }

    /// Number of joints.
    pub fn dof(&self) -> usize {
        self.link_lengths.len()
    }

    /// Total length (reach from the base).
    pub fn reach(&self) -> f64 {
        self.link_lengths.iter().sum()
    }

    /// Joint positions `p_0 = base, p_1, ..., p_n` (the last is the
    /// end-effector), written into `out` (length `dof + 1`).
    pub fn joint_points_into(&self, q: &[f64], out: &mut [[f64; 2]]) {
        let mut p = self.base;
        let mut theta = 0.0;
        out[0] = p;
        for (i, (&qi, &len)) in q.iter().zip(&self.link_lengths).enumerate() {
            theta += qi;
            p = [p[0] + len * theta.cos(), p[1] + len * theta.sin()];
            out[i + 1] = p;
        }
    }

    /// Joint positions `p_0, ..., p_n` as a vector.
    pub fn joint_points(&self, q: &[f64]) -> Vec<[f64; 2]> {
        let mut out = vec![[0.0; 2]; self.dof() + 1];
        self.joint_points_into(q, &mut out);
        out
    }

    /// End-effector position (the tip of the last link).
    pub fn end_effector(&self, q: &[f64]) -> [f64; 2] {
        let mut p = self.base;
        let mut theta = 0.0;
        for (&qi, &len) in q.iter().zip(&self.link_lengths) {
            theta += qi;
            p = [p[0] + len * theta.cos(), p[1] + len * theta.sin()];
        }
        p
    }
}

/// A static rectangular obstacle.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Obstacle {
    /// Centre (m).
    pub center: [f64; 2],
    /// Half extents along the box axes (m).
    pub half_extents: [f64; 2],
    /// Counter-clockwise rotation (rad).
    #[serde(default)]
    pub angle: f64,
}

impl Obstacle {
    /// An axis-aligned box.
    pub fn axis_aligned(center: [f64; 2], half_extents: [f64; 2]) -> Self {
        Self {
            center,
            half_extents,
            angle: 0.0,
        }
    }

    /// Signed distance from point `p` to the rectangle (negative inside).
    pub fn signed_distance(&self, p: [f64; 2]) -> f64 {
        let (s, c) = self.angle.sin_cos();
        let dx = p[0] - self.center[0];
        let dy = p[1] - self.center[1];
        let lx = c * dx + s * dy;
        let ly = -s * dx + c * dy;
        let qx = lx.abs() - self.half_extents[0];
        let qy = ly.abs() - self.half_extents[1];
        let outside = (qx.max(0.0).powi(2) + qy.max(0.0).powi(2)).sqrt();
        outside + qx.max(qy).min(0.0)
    }

    /// The obstacle in the shared scene format.
    pub fn to_rect(&self) -> RectObstacle {
        RectObstacle {
            center: self.center,
            half_extents: self.half_extents,
            angle: self.angle,
        }
    }

    /// Corners, counter-clockwise.
    pub fn corners(&self) -> [[f64; 2]; 4] {
        let (s, c) = self.angle.sin_cos();
        let [hx, hy] = self.half_extents;
        [(-hx, -hy), (hx, -hy), (hx, hy), (-hx, hy)].map(|(x, y)| {
            [
                self.center[0] + c * x - s * y,
                self.center[1] + s * x + c * y,
            ]
        })
    }

    /// Checks the obstacle; `field` names it in errors.
    pub fn validate(&self, file: &str, field: &str) -> Result<()> {
        let finite = self.center.iter().all(|x| x.is_finite()) && self.angle.is_finite();
        if !finite {
            return Err(Error::config(
                file,
                field,
                "centre and angle must be finite numbers",
            ));
        }
        if !self.half_extents.iter().all(|h| h.is_finite() && *h > 0.0) {
            return Err(Error::config(
                file,
                format!("{field}.half_extents"),
                format!("is {:?}; expected two finite values > 0", self.half_extents),
            ));
        }
        Ok(())
    }
}

/// An axis-aligned rectangle `[min, max]` that goals and objects are sampled
/// in.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Region {
    /// Lower-left corner.
    pub min: [f64; 2],
    /// Upper-right corner.
    pub max: [f64; 2],
}

impl Region {
    /// Checks `min <= max`, finite.
    pub fn validate(&self, file: &str, field: &str) -> Result<()> {
        let ok = (0..2).all(|i| {
            self.min[i].is_finite() && self.max[i].is_finite() && self.min[i] <= self.max[i]
        });
        if ok {
            Ok(())
        } else {
            Err(Error::config(
                file,
                field,
                format!(
                    "min {:?} / max {:?}: expected finite corners with min <= max",
                    self.min, self.max
                ),
            ))
        }
    }

    /// Whether `p` lies inside (boundary included).
    pub fn contains(&self, p: [f64; 2]) -> bool {
        (0..2).all(|i| p[i] >= self.min[i] && p[i] <= self.max[i])
    }

    /// The rectangle's centre.
    pub fn centre(&self) -> [f64; 2] {
        self.lerp(0.5, 0.5)
    }

    /// A point at fractions `(u, v)` in `[0, 1]^2` of the rectangle.
    pub fn lerp(&self, u: f64, v: f64) -> [f64; 2] {
        [
            self.min[0] + u * (self.max[0] - self.min[0]),
            self.min[1] + v * (self.max[1] - self.min[1]),
        ]
    }
}

/// Distance from point `p` to segment `a -> b`.
pub fn point_segment_distance(p: [f64; 2], a: [f64; 2], b: [f64; 2]) -> f64 {
    let ab = [b[0] - a[0], b[1] - a[1]];
    let ap = [p[0] - a[0], p[1] - a[1]];
    let len2 = ab[0] * ab[0] + ab[1] * ab[1];
    let t = if len2 > 0.0 {
        ((ap[0] * ab[0] + ap[1] * ab[1]) / len2).clamp(0.0, 1.0)
    } else {
        0.0
    };
    let d = [ap[0] - t * ab[0], ap[1] - t * ab[1]];
    (d[0] * d[0] + d[1] * d[1]).sqrt()
}

/// Euclidean distance of two points.
pub fn dist(a: [f64; 2], b: [f64; 2]) -> f64 {
    ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2)).sqrt()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn signed_distance_of_a_rotated_box() {
        let b = Obstacle {
            center: [1.0, 0.0],
            half_extents: [0.5, 0.1],
            angle: std::f64::consts::FRAC_PI_2,
        };
        assert!((b.signed_distance([1.0, 0.0]) + 0.1).abs() < 1e-12);
        assert!((b.signed_distance([1.0, 0.7]) - 0.2).abs() < 1e-12);
        assert!((b.signed_distance([1.3, 0.0]) - 0.2).abs() < 1e-12);
    }

    #[test]
    fn the_shipped_urdf_is_the_mopa_arm() {
        let arm = ArmGeometry::planar_arm4();
        assert_eq!(arm.dof(), 4);
        assert!(arm.link_lengths.iter().all(|l| (l - 0.1).abs() < 1e-12));
        assert!((arm.link_radius - 0.01).abs() < 1e-12);
        assert_eq!(arm.joint_limits.bounds()[1], (-3.0, 3.0));
        assert!(
            ArmGeometry::from_urdf_str("<robot name='x'><link name='a'/></robot>", "bad.urdf")
                .is_err()
        );
    }

    #[test]
    fn forward_kinematics_of_a_bent_arm() {
        let arm = ArmGeometry {
            base: [0.0, 0.0],
            link_lengths: vec![0.1, 0.1],
            link_radius: 0.01,
            joint_limits: JointLimits::new(vec![(-3.0, 3.0); 2]).unwrap(),
        };
        let ee = arm.end_effector(&[std::f64::consts::FRAC_PI_2, -std::f64::consts::FRAC_PI_2]);
        assert!((ee[0] - 0.1).abs() < 1e-12 && (ee[1] - 0.1).abs() < 1e-12);
    }
}
