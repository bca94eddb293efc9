//! # waymaker-robot
//!
//! Robot models and collision checking for waymaker's planners:
//!
//! - [`scene`]: the shared planning-scene format (planar capsule arm,
//!   rectangle obstacles, queries) and [`path_file`]: planners' solutions;
//! - [`checker`]: the fast exact validity checker of a planar capsule arm
//!   ([`checker::PlanarArmChecker`]), built from a scene or a robot model;
//! - [`planar`] and [`planar_tool`]: a robot model read as a planar arm
//!   and the tool (a gripper) fixed to its last link.
//!
//! The validity-check benchmark (`waymaker bench validity`) is in the
//! `waymaker-bench` crate.
//!
//! ```
//! use waymaker::{MotionValidator, StateValidityChecker};
//! use waymaker_robot::scene::PlanningScene;
//! let path = concat!(env!("CARGO_MANIFEST_DIR"), "/assets/example_scene.json");
//! let scene = PlanningScene::from_json_file(path.as_ref()).unwrap();
//! let checker = scene.validity_checker();
//! let q = &scene.queries[0];
//! assert!(checker.is_valid(&q.start) && checker.is_valid(&q.goal));
//! let validator = scene.motion_validator();
//! assert_eq!(validator.resolution(), scene.motion_resolution);
//! ```
#![warn(missing_docs)]

pub mod checker;
pub mod geometry;
pub mod model;
pub mod parry_checker;
pub mod path_file;
pub mod planar;
pub mod planar_tool;
pub mod scene;
pub mod urdf;

pub use checker::{PlanarArmChecker, PlanarArmCheckerBuilder, PlanarLink};
pub use path_file::{PathEntry, PathFile, PathVerdict};
pub use planar::PlanarRobot;
pub use planar_tool::{PlanarTool, ToolCapsule};
pub use scene::{PlanarArm, PlanningScene, Query, RectObstacle};
