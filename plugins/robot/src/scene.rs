//! The planning-scene format (`docs/bench-formats.md`): a planar
//! capsule-link arm, rectangle obstacles, a motion resolution, a time limit
//! and start/goal queries.
//!
//! Semantics, exactly as the format defines them:
//! - joint `i` is revolute about z, its angle relative to the previous link;
//!   link `i` runs from `p_i` to `p_{i+1} = p_i + L_i (cos θ_i, sin θ_i)` with
//!   `θ_i = q_0 + … + q_i` and `p_0 = base`;
//! - each link is the capsule of radius `link_radius` around that segment,
//!   each obstacle the rectangle of `center`, `half_extents`, `angle` (CCW);
//! - a state is valid when every joint is inside its limits (inclusive), no
//!   link touches or overlaps an obstacle, and no two links with `|i - j| >= 2`
//!   touch or overlap.

use std::path::Path;
use std::sync::Arc;

use serde::{Deserialize, Serialize};
use waymaker::{DiscreteMotionValidator, Error, JointLimits, Result};

use crate::checker::PlanarArmChecker;

/// A planning scene: the arm, the static obstacles and the queries.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PlanningScene {
    /// Scene name (`"arm4-obs4"`), echoed by benchmarks as `scene`.
    pub name: String,
    /// The planar capsule-link arm.
    pub arm: PlanarArm,
    /// Static rectangle obstacles (manipulable objects are never part of a
    /// planning scene).
    pub obstacles: Vec<RectObstacle>,
    /// Largest Euclidean joint-space spacing between checked states of a
    /// motion.
    pub motion_resolution: f64,
    /// Time budget of one query in seconds.
    pub time_limit_s: f64,
    /// Start/goal queries.
    pub queries: Vec<Query>,
}

/// A planar serial arm of capsule links.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PlanarArm {
    /// Position of joint 0, `p_0`.
    pub base: [f64; 2],
    /// Length of each link (one per joint).
    pub link_lengths: Vec<f64>,
    /// Radius of every link capsule.
    pub link_radius: f64,
    /// Inclusive `[lower, upper]` limits of each joint.
    pub joint_limits: Vec<[f64; 2]>,
}

/// A rectangle obstacle: the one obstacle type of the planning scenes, the
/// checker and the rapier tasks.
///
/// ```
/// use waymaker_robot::RectObstacle;
/// let o: RectObstacle =
///     serde_json::from_str(r#"{ "center": [1.0, 0.0], "half_extents": [0.5, 0.1] }"#).unwrap();
/// assert_eq!(o, RectObstacle::axis_aligned([1.0, 0.0], [0.5, 0.1]));
/// assert!((o.signed_distance([1.0, 0.3]) - 0.2).abs() < 1e-12);
/// ```
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RectObstacle {
    /// Centre (m).
    pub center: [f64; 2],
    /// Half width and half height in the rectangle's own frame (m).
    pub half_extents: [f64; 2],
    /// Counter-clockwise rotation in radians (0, axis-aligned, when left
    /// out).
    #[serde(default)]
    pub angle: f64,
}

/// One planning query.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Query {
    /// Start state (valid).
    pub start: Vec<f64>,
    /// Goal state (valid), reached exactly.
    pub goal: Vec<f64>,
}

impl PlanarArm {
    /// Number of joints (= links).
    pub fn dof(&self) -> usize {
        self.link_lengths.len()
    }

    /// Total length (the reach from the base).
    pub fn reach(&self) -> f64 {
        self.link_lengths.iter().sum()
    }

    /// Joint positions `p_0 = base, p_1, ..., p_n` (the last is the end
    /// effector) for joint angles `q` (each relative to the previous link),
    /// written into `out` (length `dof + 1`).
    ///
    /// ```
    /// use waymaker_robot::PlanarArm;
    /// let arm = PlanarArm {
    ///     base: [0.0, 0.0],
    ///     link_lengths: vec![0.1, 0.1],
    ///     link_radius: 0.01,
    ///     joint_limits: vec![[-3.0, 3.0]; 2],
    /// };
    /// let quarter = std::f64::consts::FRAC_PI_2;
    /// let p = arm.joint_points(&[quarter, -quarter]);
    /// assert!((p[1][1] - 0.1).abs() < 1e-12 && (p[2][0] - 0.1).abs() < 1e-12);
    /// assert_eq!(arm.end_effector(&[quarter, -quarter]), p[2]);
    /// ```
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

    /// The joint limits as the core's [`JointLimits`].
    pub fn limits(&self) -> JointLimits {
        JointLimits::new(self.joint_limits.iter().map(|b| (b[0], b[1])).collect())
            .expect("limits are checked when the arm is validated")
    }

    /// Checks the arm's numbers; `file` names the source in the error.
    pub fn validate(&self, file: &str) -> Result<()> {
        let bad = |field: String, msg: String| Err(Error::model(file, field, msg));
        if self.link_lengths.is_empty() {
            return bad(
                "arm.link_lengths".into(),
                "expected at least one link".into(),
            );
        }
        if !self.base.iter().all(|v| v.is_finite()) {
            return bad("arm.base".into(), "expected two finite numbers".into());
        }
        for (i, &l) in self.link_lengths.iter().enumerate() {
            if !(l.is_finite() && l > 0.0) {
                return bad(
                    format!("arm.link_lengths[{i}]"),
                    format!("expected a finite length > 0, got {l}"),
                );
            }
        }
        if !(self.link_radius.is_finite() && self.link_radius >= 0.0) {
            return bad(
                "arm.link_radius".into(),
                format!("expected a finite radius >= 0, got {}", self.link_radius),
            );
        }
        if self.joint_limits.len() != self.link_lengths.len() {
            return bad(
                "arm.joint_limits".into(),
                format!(
                    "expected one [lower, upper] pair per link ({}), got {}",
                    self.link_lengths.len(),
                    self.joint_limits.len()
                ),
            );
        }
        for (i, b) in self.joint_limits.iter().enumerate() {
            if !(b[0].is_finite() && b[1].is_finite() && b[0] <= b[1]) {
                return bad(
                    format!("arm.joint_limits[{i}]"),
                    format!(
                        "expected finite [lower, upper] with lower <= upper, got [{}, {}]",
                        b[0], b[1]
                    ),
                );
            }
        }
        Ok(())
    }
}

impl RectObstacle {
    /// An axis-aligned rectangle.
    pub fn axis_aligned(center: [f64; 2], half_extents: [f64; 2]) -> Self {
        Self {
            center,
            half_extents,
            angle: 0.0,
        }
    }

    /// Squared distance from point `p` to the rectangle (0 inside).
    ///
    /// ```
    /// use waymaker_robot::scene::RectObstacle;
    /// let ob = RectObstacle::axis_aligned([1.0, 0.0], [0.5, 0.5]);
    /// assert!((ob.point_dist2([0.0, 0.0]) - 0.25).abs() < 1e-15);
    /// ```
    pub fn point_dist2(&self, p: [f64; 2]) -> f64 {
        crate::geometry::point_rect_dist2(self.local_point(p), self.half_extents)
    }

    /// Point `p` in the rectangle's own frame (centre at the origin, axes
    /// along its sides).
    pub(crate) fn local_point(&self, p: [f64; 2]) -> [f64; 2] {
        let (s, c) = self.angle.sin_cos();
        let (dx, dy) = (p[0] - self.center[0], p[1] - self.center[1]);
        [c * dx + s * dy, -s * dx + c * dy]
    }

    /// Signed distance from point `p` to the rectangle (negative inside).
    pub fn signed_distance(&self, p: [f64; 2]) -> f64 {
        let [lx, ly] = self.local_point(p);
        let qx = lx.abs() - self.half_extents[0];
        let qy = ly.abs() - self.half_extents[1];
        let outside = (qx.max(0.0).powi(2) + qy.max(0.0).powi(2)).sqrt();
        outside + qx.max(qy).min(0.0)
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

    /// Checks the obstacle's numbers; `field` is its path in the file.
    pub fn validate(&self, file: &str, field: &str) -> Result<()> {
        if !self.center.iter().all(|v| v.is_finite()) {
            return Err(Error::model(
                file,
                format!("{field}.center"),
                "expected two finite numbers",
            ));
        }
        if !self.half_extents.iter().all(|v| v.is_finite() && *v >= 0.0) {
            return Err(Error::model(
                file,
                format!("{field}.half_extents"),
                format!(
                    "expected two finite half extents >= 0, got {:?}",
                    self.half_extents
                ),
            ));
        }
        if !self.angle.is_finite() {
            return Err(Error::model(
                file,
                format!("{field}.angle"),
                "expected a finite angle in radians",
            ));
        }
        Ok(())
    }
}

impl PlanningScene {
    /// Reads and validates a scene file. Errors name the file and the field
    /// (`arm.joint_limits[2]`, `queries[3].goal`) and say what was expected.
    ///
    /// ```
    /// let path = concat!(env!("CARGO_MANIFEST_DIR"), "/assets/example_scene.json");
    /// let scene = waymaker_robot::scene::PlanningScene::from_json_file(path.as_ref()).unwrap();
    /// assert_eq!(scene.arm.dof(), 4);
    /// ```
    pub fn from_json_file(path: &Path) -> Result<PlanningScene> {
        let text = std::fs::read_to_string(path).map_err(|e| Error::io(path, e))?;
        Self::from_json_str(&text, &path.display().to_string())
    }

    /// Parses and validates a scene from JSON text; `origin` names the source
    /// in errors.
    pub fn from_json_str(text: &str, origin: &str) -> Result<PlanningScene> {
        let scene: PlanningScene = parse_json(text, origin)?;
        scene.validate(origin)?;
        Ok(scene)
    }

    /// Writes the scene as pretty JSON.
    pub fn to_json_file(&self, path: &Path) -> Result<()> {
        let text = serde_json::to_string_pretty(self)
            .map_err(|e| Error::model(path.display().to_string(), "<scene>", e.to_string()))?;
        std::fs::write(path, text + "\n").map_err(|e| Error::io(path, e))
    }

    /// Checks every number and every dimension; `file` names the source.
    pub fn validate(&self, file: &str) -> Result<()> {
        self.arm.validate(file)?;
        for (k, ob) in self.obstacles.iter().enumerate() {
            ob.validate(file, &format!("obstacles[{k}]"))?;
        }
        if !(self.motion_resolution.is_finite() && self.motion_resolution > 0.0) {
            return Err(Error::model(
                file,
                "motion_resolution",
                format!(
                    "expected a finite number > 0, got {}",
                    self.motion_resolution
                ),
            ));
        }
        if !(self.time_limit_s.is_finite() && self.time_limit_s > 0.0) {
            return Err(Error::model(
                file,
                "time_limit_s",
                format!(
                    "expected a finite number of seconds > 0, got {}",
                    self.time_limit_s
                ),
            ));
        }
        let dof = self.arm.dof();
        for (k, query) in self.queries.iter().enumerate() {
            for (which, q) in [("start", &query.start), ("goal", &query.goal)] {
                if q.len() != dof || !q.iter().all(|v| v.is_finite()) {
                    return Err(Error::model(
                        file,
                        format!("queries[{k}].{which}"),
                        format!("expected {dof} finite joint values, got {q:?}"),
                    ));
                }
            }
        }
        Ok(())
    }

    /// Number of joints of the arm.
    pub fn dof(&self) -> usize {
        self.arm.dof()
    }

    /// The arm's joint limits.
    pub fn joint_limits(&self) -> JointLimits {
        self.arm.limits()
    }

    /// The fast exact state checker of this scene.
    pub fn validity_checker(&self) -> PlanarArmChecker {
        PlanarArmChecker::from_scene(self)
    }

    /// A motion validator over [`Self::validity_checker`] sampling at the
    /// scene's `motion_resolution` (the core's [`DiscreteMotionValidator`]).
    pub fn motion_validator(&self) -> DiscreteMotionValidator {
        DiscreteMotionValidator::new(Arc::new(self.validity_checker()), self.motion_resolution)
    }

    /// Checks the format's promise that every query's start and goal are
    /// valid states; the error names the first offending query.
    pub fn check_queries(&self, file: &str) -> Result<()> {
        use waymaker::StateValidityChecker;
        let checker = self.validity_checker();
        for (k, query) in self.queries.iter().enumerate() {
            for (which, q) in [("start", &query.start), ("goal", &query.goal)] {
                if !checker.is_valid(q) {
                    return Err(Error::model(
                        file,
                        format!("queries[{k}].{which}"),
                        "expected a valid state (inside the limits, collision-free)",
                    ));
                }
            }
        }
        Ok(())
    }
}

/// Parses JSON with the failing field's path in the error.
pub(crate) fn parse_json<T: serde::de::DeserializeOwned>(text: &str, origin: &str) -> Result<T> {
    let mut de = serde_json::Deserializer::from_str(text);
    serde_path_to_error::deserialize(&mut de).map_err(|e| {
        let path = e.path().to_string();
        let inner = e.into_inner();
        let field = if path.is_empty() || path == "." {
            "<root>".to_string()
        } else {
            path
        };
        Error::model(origin, field, inner.to_string())
    })
}
