//! The programs of waymaker's tutorials (`docs/tutorials/`), one example
//! each; this library is empty. The tests build every example, run it for a
//! few seconds (`--quick`) and check that each page's Rust blocks are taken
//! word for word from its example, so a page cannot drift from code that
//! compiles and runs.
//!
//! | tutorial | example |
//! |---|---|
//! | `docs/tutorials/02-own-robot.md` | `own_robot` |
//! | `docs/tutorials/03-own-planner-and-router.md` | `own_planner_router` |
//! | `docs/tutorials/04-own-agent.md` | `own_agent` |
//! | `docs/tutorials/05-pusher-4obs.md` | `pusher_4obs` |
//! | `docs/tutorials/06-timing-and-roadmaps.md` | `timing_and_roadmaps` |
//!
//! `point_robot` is the augmented loop on the core crate's test fixtures
//! with a random agent.
