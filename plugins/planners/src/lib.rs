//! # waymaker-planners
//!
//! Sampling-based motion planners for waymaker, in OMPL's shape: the
//! planner, the state validity checker and the motion validator are separate
//! and swappable, and every query ends with a [`waymaker::PlannerStatus`].
//!
//! - [`RrtConnect`]: RRT-Connect (Kuffner & LaValle 2000), `type = "rrt_connect"`.
//! - [`Prm`]: PRM (Kavraki et al. 1996) with a roadmap kept across queries,
//!   `type = "prm"`, and its lazy variant, `type = "lazy_prm"`.
//! - [`InterpolateFirst`]: the straight line first, `type = "interpolate_first"`.
//! - [`Simplified`] / [`PathSimplifier`]: OMPL-style shortcutting, vertex
//!   reduction and corner cutting, `type = "simplified"`.
//!
//! The planner benchmark on the shared scene files (`waymaker bench plan`)
//! and the solver of `waymaker plan` are in the `waymaker-bench` crate.
//!
//! ```
//! use std::sync::Arc;
//! use rand::SeedableRng;
//! use waymaker::testing::BoxWorld;
//! use waymaker::{DiscreteMotionValidator, PlannerConfig, PlanningBudget, PlanningProblem};
//!
//! // Or from TOML: `type = "rrt_connect"` as a `Box<dyn PlannerConfig>`.
//! let cfg = waymaker_planners::RrtConnectConfig::default();
//! let mut planner = cfg.build().unwrap();
//! let validator = DiscreteMotionValidator::new(Arc::new(BoxWorld::default()), 0.01);
//! let problem = PlanningProblem { start: &[-0.8, 0.0], goal: &[0.8, 0.0], validator: &validator };
//! let mut rng = waymaker::SeededRng::seed_from_u64(1);
//! let outcome = planner.plan(&problem, &PlanningBudget::default(), &mut rng);
//! assert!(outcome.status.is_success());
//! assert_eq!(outcome.path.unwrap().goal(), Some(&[0.8, 0.0][..]));
//! ```
#![warn(missing_docs)]

pub mod budget;
pub mod counting;
mod extend;
pub mod graph;
pub mod interpolate_first;
pub mod motion;
pub mod nn;
pub mod prm;
pub mod rrt_connect;
pub mod simplified;
pub mod simplify;

pub use interpolate_first::{InterpolateFirst, InterpolateFirstConfig};
pub use motion::{MotionChecking, SegmentChecker};
pub use prm::{GrowthReport, LazyPrmConfig, Prm, PrmConfig};
pub use rrt_connect::{RrtConnect, RrtConnectConfig};
pub use simplified::{Simplified, SimplifiedConfig};
pub use simplify::{PathSimplifier, SimplifierConfig};
