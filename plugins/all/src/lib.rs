//! Every shipped waymaker plugin in one dependency.
//!
//! Plugins register themselves with `typetag` when their crate is linked
//! into the program, and a crate that the program never names is not
//! linked. A binary that reads experiment configs (its own trainer, a
//! benchmark, a notebook kernel) calls [`link`] once, before it parses a
//! config, and every shipped `type` is available next to its own:
//!
//! ```
//! waymaker_plugins::link();
//! let planner: Box<dyn waymaker::PlannerConfig> =
//!     toml::from_str("type = \"rrt_connect\"\nrange = 0.2").unwrap();
//! # let _ = planner;
//! ```
//!
//! The crates are re-exported under short names ([`planners`], [`timing`],
//! [`robot`], [`rapier`] and, with the default `sac` feature, [`sac`]).
#![warn(missing_docs)]

pub use waymaker_planners as planners;
pub use waymaker_rapier as rapier;
pub use waymaker_robot as robot;
#[cfg(feature = "sac")]
pub use waymaker_sac as sac;
pub use waymaker_timing as timing;

/// Makes sure that every shipped plugin crate is linked, so that its
/// `typetag` registrations (tasks, planners, time parameterizers and, with
/// the `sac` feature, the agent) exist. Cheap; call it once at start-up.
pub fn link() {
    std::hint::black_box((
        std::any::type_name::<robot::PlanningScene>(),
        std::any::type_name::<timing::TimedPath>(),
        std::any::type_name::<planners::RrtConnectConfig>(),
        std::any::type_name::<rapier::PusherConfig>(),
    ));
    #[cfg(feature = "sac")]
    std::hint::black_box(std::any::type_name::<sac::SacConfig>());
}
