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
//!   selectable in TOML by `type = "topp" | "jerk_limited" | "trapezoidal"`;
//! - [`bench`]: the `topp_paths.json` benchmark.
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
//! On `shared/bench/topp_paths.json` the duration converges roughly as
//! `O(Δs²)` (median over the 20 paths: 20.95 s at 50 points, 20.21 s at 106,
//! 20.00 s at 160, 19.96 s at 200, 19.95 s at 250, 19.92 s at 400, 19.90 s
//! at 1000), always from above, because the limits hold on the continuous
//! motion. The largest per-path excess over the 1000-point solution is
//! 1.2 % at 160 points, 0.52 % at 200, 0.27 % at 250. The default,
//! [`topp::DEFAULT_GRID_POINTS`] = 220, keeps every path within 0.5 % of
//! its 1000-point value (an upper bound of the continuous optimum, which no
//! exactly feasible timing beats).
#![warn(missing_docs)]

pub mod bench;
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
