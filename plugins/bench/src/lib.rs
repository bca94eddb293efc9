//! # waymaker-bench
//!
//! Every benchmark of waymaker, one module each; the `waymaker bench`
//! subcommands run them and print their reports as JSON (the formats of
//! `docs/bench-formats.md`):
//!
//! | module | measures | run by |
//! |---|---|---|
//! | [`validity`] | nanoseconds per state validity check of a scene's fast checker, with its batched check, a plain reference checker and the parry2d checker on the same states | `waymaker bench validity` |
//! | [`plan`] | success rate, solve time, raw and simplified path lengths and validity checks per query of a planner on every query of a scene file; also the solver of `waymaker plan`, which writes the path file | `waymaker bench plan`, `waymaker plan` |
//! | [`topp`] | duration, compute time and limit ratios of the time-optimal parameterization of each path of a `topp_paths.json` file | `waymaker bench topp` |
//! | [`sim`] | env steps and physics substeps per second of a rapier task under random actions | `waymaker bench sim` |
//! | [`sac`] | SAC gradient updates per second and GFLOP/s, against a naive autograd update in the same process | `waymaker bench sac` |
//! | [`stats`] | the medians, percentiles and best-of-passes the others report | |
//!
//! Each benchmark runs on one thread (SAC: the threads of its update), and
//! its report says what each timing covers.
//!
//! ```
//! let scene = concat!(env!("CARGO_MANIFEST_DIR"), "/../robot/assets/example_scene.json");
//! let report = waymaker_bench::validity::validity_benchmark(scene.as_ref(), 1000, 7, 1).unwrap();
//! assert_eq!(report.n_states, 1000);
//! assert!(report.valid_fraction > 0.0);
//! ```
#![warn(missing_docs)]

pub mod plan;
pub mod sac;
pub mod sim;
pub mod stats;
pub mod topp;
pub mod validity;
