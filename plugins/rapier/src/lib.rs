//! # waymaker-rapier
//!
//! The paper's planar tasks (section IV) simulated in rapier2d: the
//! 4-obstacle Reacher (`reacher-4obs`) and the 2- and 4-obstacle Pusher
//! (`pusher-2obs`, `pusher-4obs`), with the arm of the shipped URDF under
//! joint-position control and rendering of episodes to SVG/PNG. The
//! simulation speed benchmark (`waymaker bench sim`) is in the
//! `waymaker-bench` crate.
//!
//! ```
//! use waymaker::Simulator;
//! let mut sim = waymaker_rapier::make_task("pusher-4obs").unwrap();
//! let obs = sim.reset(3);
//! assert_eq!(obs.len(), 20);
//! let q = sim.joint_positions();
//! let out = sim.step(&q).unwrap();
//! assert!(out.reward < 0.0 && !out.truncated);
//! ```
#![warn(missing_docs)]

pub mod config;
pub mod geometry;
pub mod render;
pub mod task;
pub mod world;

pub use config::{
    default_spec, make_task, Pusher2Obs, Pusher4Obs, PusherConfig, Reacher4Obs, ReacherConfig,
    TASK_NAMES,
};
pub use geometry::Region;
pub use render::{EpisodeFrame, EpisodeRecorder};
pub use task::{PlanarTask, PushReward, TaskSpec};
pub use waymaker_robot::RectObstacle;
pub use world::{ArmWorld, PhysicsSettings};

/// The static planning scene of a named task in the shared scene format
/// (`waymaker scene export`).
pub fn planning_scene(task: &str) -> waymaker::Result<waymaker_robot::scene::PlanningScene> {
    default_spec(task)?.planning_scene()
}
