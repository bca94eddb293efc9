//! The [`TimeParameterizer`]s of this crate and their typetag configs:
//! `type = "topp"`, `"trapezoidal"`, `"jerk_limited"`.
//!
//! ```
//! use waymaker::{JointPath, MotionLimits, TimeParameterizerConfig};
//! // (a binary registers the configs by linking this crate)
//! let _defaults = waymaker_timing::ToppConfig::default();
//! let cfg: Box<dyn TimeParameterizerConfig> =
//!     toml::from_str("type = \"topp\"\ngrid_points = 60\npath_shape = \"spline\"").unwrap();
//! let mut p = cfg.build().unwrap();
//! let path = JointPath::new(vec![vec![0.0, 0.0], vec![0.5, 0.2], vec![1.0, 0.0]]);
//! let traj = p.parameterize(&path, &MotionLimits::uniform(2, 1.0, 2.0), 0.05).unwrap();
//! assert_eq!(traj.positions.last().unwrap(), &vec![1.0, 0.0]);
//! ```

use serde::{Deserialize, Serialize};
use waymaker::error::{require_positive, require_positive_input};
use waymaker::{
    Error, JointPath, MotionLimits, Result, TimeParameterizer, TimeParameterizerConfig, Trajectory,
};

use crate::curve::{PathCurve, PathShape};
use crate::jerk::{self, PointToPointMove, SmoothedTrajectory};
use crate::timed::{self, ContinuousTrajectory, TimedPath};
use crate::topp::{self, ToppSettings};
use crate::trapezoidal;

/// Time-optimal parameterization (convex program, clarabel).
///
/// With `path_shape = "linear"` (default) the motion follows the planner's
/// straight segments exactly and stops at every corner: the segments the
/// planner validated are the ones executed. With `"spline"` it follows the
/// not-a-knot cubic spline through the waypoints, which is smooth and
/// faster but can leave the validated segments.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ToppConfig {
    /// How waypoints become a curve.
    pub path_shape: PathShape,
    /// Grid points of the program; see [`ToppSettings::grid_points`].
    pub grid_points: usize,
    /// Relative duality-gap tolerance.
    pub tolerance: f64,
    /// Interior-point iteration limit.
    pub max_iterations: u32,
    /// Parts each program interval is split into by the refinement (1: the
    /// program's solution as is); see [`ToppSettings::refine_factor`].
    pub refine_factor: usize,
    /// Most sweeps of the refinement; see [`ToppSettings::refine_sweeps`].
    pub refine_sweeps: usize,
}

impl Default for ToppConfig {
    fn default() -> Self {
        let s = ToppSettings::default();
        Self {
            path_shape: PathShape::default(),
            grid_points: s.grid_points,
            tolerance: s.tolerance,
            max_iterations: s.max_iterations,
            refine_factor: s.refine_factor,
            refine_sweeps: s.refine_sweeps,
        }
    }
}

impl ToppConfig {
    fn settings(&self) -> ToppSettings {
        ToppSettings {
            grid_points: self.grid_points,
            tolerance: self.tolerance,
            max_iterations: self.max_iterations,
            refine_factor: self.refine_factor,
            refine_sweeps: self.refine_sweeps,
        }
    }

    fn check(&self, kind: &str) -> Result<()> {
        if self.grid_points < 3 {
            return Err(Error::config(
                "<time_parameterizer>",
                format!("{kind}.grid_points"),
                format!("is {}; expected at least 3", self.grid_points),
            ));
        }
        if self.refine_factor == 0 {
            return Err(Error::config(
                "<time_parameterizer>",
                format!("{kind}.refine_factor"),
                "is 0; expected at least 1 (1: no refinement)",
            ));
        }
        require_positive(
            "<time_parameterizer>",
            format!("{kind}.tolerance"),
            self.tolerance,
        )
    }
}

#[typetag::serde(name = "topp")]
impl TimeParameterizerConfig for ToppConfig {
    fn build(&self) -> Result<Box<dyn TimeParameterizer>> {
        self.check("topp")?;
        Ok(Box::new(ToppParameterizer {
            config: self.clone(),
        }))
    }
}

/// The time-optimal parameterizer built from a [`ToppConfig`].
#[derive(Clone, Debug)]
pub struct ToppParameterizer {
    config: ToppConfig,
}

impl ToppParameterizer {
    /// A parameterizer with `config`.
    pub fn new(config: ToppConfig) -> Self {
        Self { config }
    }

    /// The continuous timed motion (before sampling).
    pub fn time(&self, path: &JointPath, limits: &MotionLimits) -> Result<TimedPath> {
        let curve = PathCurve::new(path, self.config.path_shape)?;
        limits.validate(curve.dof())?;
        Ok(topp::solve(&curve, limits, &self.config.settings())?.0)
    }
}

impl TimeParameterizer for ToppParameterizer {
    fn name(&self) -> &str {
        "topp"
    }

    fn parameterize(
        &mut self,
        path: &JointPath,
        limits: &MotionLimits,
        dt: f64,
    ) -> Result<Trajectory> {
        check_dt(dt)?;
        timed::sample(&self.time(path, limits)?, dt)
    }

    fn straight_line_samples(
        &mut self,
        from: &[f64],
        to: &[f64],
        limits: &MotionLimits,
        dt: f64,
    ) -> Result<usize> {
        check_dt(dt)?;
        trapezoidal::straight_line_samples(from, to, limits, dt)
    }
}

/// Trapezoidal (bang-coast-bang) profile on every straight segment, at rest
/// at every waypoint: closed form, for comparison and for tiny moves.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TrapezoidalConfig {}

#[typetag::serde(name = "trapezoidal")]
impl TimeParameterizerConfig for TrapezoidalConfig {
    fn build(&self) -> Result<Box<dyn TimeParameterizer>> {
        Ok(Box::new(TrapezoidalParameterizer))
    }
}

/// The trapezoidal parameterizer.
#[derive(Clone, Copy, Debug, Default)]
pub struct TrapezoidalParameterizer;

impl TrapezoidalParameterizer {
    /// The continuous timed motion (before sampling).
    pub fn time(&self, path: &JointPath, limits: &MotionLimits) -> Result<TimedPath> {
        let curve = PathCurve::linear(&path.states)?;
        trapezoidal::time_linear(&curve, limits)
    }
}

impl TimeParameterizer for TrapezoidalParameterizer {
    fn name(&self) -> &str {
        "trapezoidal"
    }

    fn parameterize(
        &mut self,
        path: &JointPath,
        limits: &MotionLimits,
        dt: f64,
    ) -> Result<Trajectory> {
        check_dt(dt)?;
        timed::sample(&self.time(path, limits)?, dt)
    }

    fn straight_line_samples(
        &mut self,
        from: &[f64],
        to: &[f64],
        limits: &MotionLimits,
        dt: f64,
    ) -> Result<usize> {
        check_dt(dt)?;
        trapezoidal::straight_line_samples(from, to, limits, dt)
    }
}

/// Jerk-limited motion: the time-optimal 7-phase straight-line move for a
/// single segment; for longer paths the faster of (a) a 7-phase move per
/// segment, stopping at every waypoint (linear shape only; no deviation) and
/// (b) the time-optimal timing under reduced accelerations, smoothed by a
/// box filter whose deviation from the planned path is at most
/// `max_deviation`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct JerkLimitedConfig {
    /// Largest Euclidean joint-space distance between the motion and the
    /// timed planned path (rad).
    pub max_deviation: f64,
    /// Jerk limit as a multiple of the acceleration limit (1/s), used when
    /// the [`MotionLimits`] carry no jerk limits.
    pub jerk_per_acceleration: f64,
    /// The time-optimal timing that is smoothed.
    pub topp: ToppConfig,
}

impl Default for JerkLimitedConfig {
    fn default() -> Self {
        Self {
            max_deviation: 0.01,
            jerk_per_acceleration: 10.0,
            topp: ToppConfig::default(),
        }
    }
}

#[typetag::serde(name = "jerk_limited")]
impl TimeParameterizerConfig for JerkLimitedConfig {
    fn build(&self) -> Result<Box<dyn TimeParameterizer>> {
        for (field, x) in [
            ("max_deviation", self.max_deviation),
            ("jerk_per_acceleration", self.jerk_per_acceleration),
        ] {
            require_positive("<time_parameterizer>", format!("jerk_limited.{field}"), x)?;
        }
        self.topp.check("jerk_limited.topp")?;
        Ok(Box::new(JerkLimitedParameterizer {
            config: self.clone(),
        }))
    }
}

/// The jerk-limited parameterizer.
#[derive(Clone, Debug)]
pub struct JerkLimitedParameterizer {
    config: JerkLimitedConfig,
}

/// A jerk-limited motion: one of the two constructions.
pub enum JerkLimitedMotion {
    /// 7-phase moves, one per segment.
    Moves(Vec<PointToPointMove>, Vec<f64>),
    /// A smoothed time-optimal timing.
    Smoothed(SmoothedTrajectory),
}

impl JerkLimitedMotion {
    /// Jerk of every joint at `t`.
    pub fn jerk_at(&self, t: f64) -> Vec<f64> {
        match self {
            Self::Moves(moves, starts) => {
                let i = segment_at(starts, t);
                moves[i].jerk_at(t - starts[i])
            }
            Self::Smoothed(s) => s.jerk_at(t),
        }
    }

    /// Bound on the deviation from the planned path (0 for segment moves).
    pub fn deviation_bound(&self) -> f64 {
        match self {
            Self::Moves(..) => 0.0,
            Self::Smoothed(s) => s.deviation_bound(),
        }
    }
}

fn segment_at(starts: &[f64], t: f64) -> usize {
    starts.iter().rposition(|&s| t >= s).unwrap_or(0)
}

impl ContinuousTrajectory for JerkLimitedMotion {
    fn dof(&self) -> usize {
        match self {
            Self::Moves(m, _) => m[0].dof(),
            Self::Smoothed(s) => s.dof(),
        }
    }
    fn duration(&self) -> f64 {
        match self {
            Self::Moves(m, starts) => starts[starts.len() - 1] + m[m.len() - 1].duration(),
            Self::Smoothed(s) => s.duration(),
        }
    }
    fn state_at(&self, t: f64, q: &mut [f64], qd: &mut [f64], qdd: &mut [f64]) {
        match self {
            Self::Moves(moves, starts) => {
                let i = segment_at(starts, t);
                moves[i].state_at(t - starts[i], q, qd, qdd)
            }
            Self::Smoothed(s) => s.state_at(t, q, qd, qdd),
        }
    }
    fn end_position(&self) -> Vec<f64> {
        match self {
            Self::Moves(m, _) => m[m.len() - 1].end_position(),
            Self::Smoothed(s) => s.end_position(),
        }
    }
}

impl JerkLimitedParameterizer {
    /// A parameterizer with `config`.
    pub fn new(config: JerkLimitedConfig) -> Self {
        Self { config }
    }

    /// The jerk limits in force: `limits.jerk`, or
    /// `jerk_per_acceleration × acceleration`.
    pub fn jerk_limits(&self, limits: &MotionLimits) -> Vec<f64> {
        limits.jerk.clone().unwrap_or_else(|| {
            limits
                .acceleration
                .iter()
                .map(|a| a * self.config.jerk_per_acceleration)
                .collect()
        })
    }

    /// The continuous jerk-limited motion (before sampling).
    pub fn time(&self, path: &JointPath, limits: &MotionLimits) -> Result<JerkLimitedMotion> {
        let curve = PathCurve::new(path, self.config.topp.path_shape)?;
        limits.validate(curve.dof())?;
        let jerk = self.jerk_limits(limits);
        let linear = self.config.topp.path_shape == PathShape::Linear;
        let moves = if linear {
            let mut moves = Vec::with_capacity(path.len() - 1);
            let mut starts = Vec::with_capacity(path.len() - 1);
            let mut t = 0.0;
            for w in path.states.windows(2) {
                let m = PointToPointMove::new(&w[0], &w[1], limits, &jerk)?;
                starts.push(t);
                t += m.duration();
                moves.push(m);
            }
            if moves.len() == 1 {
                return Ok(JerkLimitedMotion::Moves(moves, starts));
            }
            Some(JerkLimitedMotion::Moves(moves, starts))
        } else {
            None
        };
        let kappa =
            jerk::acceleration_scale(&limits.acceleration, &jerk, self.config.max_deviation)?;
        let reduced = MotionLimits {
            velocity: limits.velocity.clone(),
            acceleration: limits.acceleration.iter().map(|a| a * kappa).collect(),
            jerk: None,
        };
        let (timed, _) = topp::solve(&curve, &reduced, &self.config.topp.settings())?;
        let window = jerk::filter_window(&reduced.acceleration, &jerk);
        let smoothed = JerkLimitedMotion::Smoothed(SmoothedTrajectory::new(
            Box::new(timed),
            window,
            &reduced.acceleration,
        ));
        Ok(match moves {
            Some(m) if m.duration() <= smoothed.duration() => m,
            _ => smoothed,
        })
    }
}

impl TimeParameterizer for JerkLimitedParameterizer {
    fn name(&self) -> &str {
        "jerk_limited"
    }

    fn parameterize(
        &mut self,
        path: &JointPath,
        limits: &MotionLimits,
        dt: f64,
    ) -> Result<Trajectory> {
        check_dt(dt)?;
        timed::sample(&self.time(path, limits)?, dt)
    }
}

fn check_dt(dt: f64) -> Result<()> {
    require_positive_input("control period dt", dt)
}
