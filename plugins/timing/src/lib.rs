//! # waymaker-timing
//!
//! Time parameterization for waymaker: a geometric path and per-joint
//! limits become the trajectory that `AugmentedEnv` executes, one sample per
//! control step.
//!
//! - [`topp`]: time-optimal path parameterization as a second-order cone
//!   program (Verscheure et al. 2009) solved with clarabel, with limits
//!   enforced on the whole continuous motion (not only at grid points);
//! - [`jerk`]: jerk-limited motion of our own — the 7-phase point-to-point
//!   move and a box-filter smoothing of any timed trajectory with a stated
//!   deviation bound;
//! - [`trapezoidal`]: closed-form bang-coast-bang timing of straight
//!   segments;
//! - [`parameterizers`]: the three as [`waymaker::TimeParameterizer`]s,
//!   selectable in TOML by `type = "topp" | "jerk_limited" | "trapezoidal"`.
//!
//! The `topp_paths.json` benchmark (`waymaker bench topp`) is in the
//! `waymaker-bench` crate.
//!
//! ## Paths
//!
//! [`PathCurve`] turns waypoints into `q(s)`: the not-a-knot cubic spline
//! (scipy's `CubicSpline(s, q, bc_type="not-a-knot")`, `s = linspace(0, 1,
//! n)`; the benchmark's curve) or straight segments with a stop at every
//! corner. Planner paths are timed as straight segments by default
//! ([`PathShape::Linear`]): those are the motions the planner validated;
//! the spline is smoother and faster but may leave them.
//!
//! ## Grid size
//!
//! The cone program is solved on [`topp::DEFAULT_GRID_POINTS`] = 40 points
//! (graded towards the rest points) and its solution refined on a 12× finer
//! grid ([`topp::DEFAULT_REFINE_FACTOR`], 469 points): a small program
//! refined on a fine grid comes closer to a much larger program than the
//! larger program alone, for less compute (`docs/results.md`, time
//! parameterization, has the measured trade-off). The duration converges
//! from above, because the limits hold on the continuous motion, so a
//! fine-grid duration is an upper bound of the continuous optimum.
#![warn(missing_docs)]

pub mod curve;
pub mod jerk;
pub mod parameterizers;
pub mod timed;
pub mod topp;
pub mod trapezoidal;

pub use curve::{PathCurve, PathShape};
pub use parameterizers::{
    JerkLimitedConfig, JerkLimitedParameterizer, ToppConfig, ToppParameterizer, TrapezoidalConfig,
    TrapezoidalParameterizer,
};
pub use timed::{ContinuousTrajectory, TimedPath};
