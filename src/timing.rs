//! Time parameterization: a geometric path becomes a trajectory sampled at the
//! control period.

use serde::{Deserialize, Serialize};

use crate::{Error, JointPath, Result};

/// Per-joint kinematic limits (symmetric: `|qdot_i| <= velocity[i]`, ...).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MotionLimits {
    /// Velocity limit per joint (rad/s or m/s), > 0.
    pub velocity: Vec<f64>,
    /// Acceleration limit per joint, > 0.
    pub acceleration: Vec<f64>,
    /// Optional jerk limit per joint, > 0.
    #[serde(default)]
    pub jerk: Option<Vec<f64>>,
}

impl MotionLimits {
    /// The same limits for each of `dof` joints.
    pub fn uniform(dof: usize, velocity: f64, acceleration: f64) -> Self {
        Self {
            velocity: vec![velocity; dof],
            acceleration: vec![acceleration; dof],
            jerk: None,
        }
    }

    /// Checks that there are `dof` limits of each kind and that each is
    /// finite and positive.
    pub fn validate(&self, dof: usize) -> Result<()> {
        let mut groups = vec![
            ("velocity", &self.velocity),
            ("acceleration", &self.acceleration),
        ];
        if let Some(j) = &self.jerk {
            groups.push(("jerk", j));
        }
        for (name, v) in groups {
            Error::check_dim(&format!("motion limits ({name})"), dof, v.len())?;
            for (i, &x) in v.iter().enumerate() {
                crate::error::require_positive_input(&format!("{name} limit of joint {i}"), x)?;
            }
        }
        Ok(())
    }
}

/// A trajectory sampled every `dt` seconds. Sample `k` is the state at time
/// `(k + 1) dt`; the last sample is the path's end, reached at rest. The
/// start state (time 0) is not included, so each sample is one control step.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Trajectory {
    /// Sampling period (s).
    pub dt: f64,
    /// Total duration (s) of the continuous motion.
    pub duration: f64,
    /// Positions at `dt, 2 dt, ...`.
    pub positions: Vec<Vec<f64>>,
    /// Velocities at the same instants.
    pub velocities: Vec<Vec<f64>>,
    /// Accelerations at the same instants.
    pub accelerations: Vec<Vec<f64>>,
}

impl Trajectory {
    /// Number of samples (the semi-MDP duration `H` when executed).
    pub fn len(&self) -> usize {
        self.positions.len()
    }

    /// Whether there is no sample.
    pub fn is_empty(&self) -> bool {
        self.positions.is_empty()
    }
}

/// Turns a path into a trajectory that respects [`MotionLimits`].
pub trait TimeParameterizer: Send {
    /// Short name, e.g. `"topp"`.
    fn name(&self) -> &str;
    /// Times `path` under `limits` and samples it every `dt` seconds.
    fn parameterize(
        &mut self,
        path: &JointPath,
        limits: &MotionLimits,
        dt: f64,
    ) -> Result<Trajectory>;

    /// Number of samples (env steps at `dt`) of the rest-to-rest motion
    /// along the straight segment `from -> to`. The default parameterizes
    /// the segment and counts; parameterizers with a closed form for one
    /// segment override it (trajectory reuse asks this for every relabelled
    /// segment).
    fn straight_line_samples(
        &mut self,
        from: &[f64],
        to: &[f64],
        limits: &MotionLimits,
        dt: f64,
    ) -> Result<usize> {
        let path = JointPath::new(vec![from.to_vec(), to.to_vec()]);
        Ok(self.parameterize(&path, limits, dt)?.len())
    }
}

/// A time parameterizer's configuration, selectable in TOML by `type`.
#[typetag::serde(tag = "type")]
pub trait TimeParameterizerConfig: std::fmt::Debug + Send + Sync {
    /// Builds the parameterizer.
    fn build(&self) -> Result<Box<dyn TimeParameterizer>>;
}
