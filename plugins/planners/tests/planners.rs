//! Behaviour of the planners on random planar-arm scenes of the shared
//! format: exact ends, validity at the resolution, reproducibility, statuses,
//! roadmap reuse, simplification.

mod common;

use std::sync::Arc;

use proptest::prelude::*;
use rand::SeedableRng;
use waymaker::testing::{Aabb, BoxWorld};
use waymaker::{
    DiscreteMotionValidator, JointPath, Planner, PlannerConfig, PlannerStatus, PlanningBudget,
    PlanningProblem, SeededRng, StateValidityChecker,
};
use waymaker_planners::counting::CountingChecker;
use waymaker_planners::{
    InterpolateFirst, LazyPrmConfig, PathSimplifier, Prm, PrmConfig, RrtConnect, RrtConnectConfig,
    SimplifierConfig,
};

use common::{is_solution, random_scene};

fn planners() -> Vec<Box<dyn Planner>> {
    vec![
        Box::new(RrtConnect::new(RrtConnectConfig::default()).unwrap()),
        Box::new(
            RrtConnect::new(RrtConnectConfig {
                coarse_factor: 1.0,
                backoff: 0,
                ..RrtConnectConfig::default()
            })
            .unwrap(),
        ),
        Box::new(
            Prm::new(PrmConfig {
                roadmap_milestones: 300,
                ..PrmConfig::default()
            })
            .unwrap(),
        ),
        Box::new(
            Prm::lazy(LazyPrmConfig {
                roadmap_milestones: 500,
                ..LazyPrmConfig::default()
            })
            .unwrap(),
        ),
        Box::new(InterpolateFirst::new(Box::new(
            RrtConnect::new(RrtConnectConfig::default()).unwrap(),
        ))),
    ]
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 12, ..ProptestConfig::default() })]

    /// Every returned path starts at the start, ends exactly at the goal and
    /// is valid under the scene's own in-order validator; so is its
    /// simplification, which is never longer.
    #[test]
    fn paths_are_exact_and_valid(seed in 0u64..10_000, dof in 3usize..=7, n_obs in 2usize..=8) {
        let scene = random_scene(seed, dof, n_obs, 2);
        let validator = scene.motion_validator();
        let mut simplifier = PathSimplifier::new(SimplifierConfig { time_limit_s: 0.2, ..Default::default() }).unwrap();
        for mut planner in planners() {
            for (k, q) in scene.queries.iter().enumerate() {
                let problem = PlanningProblem { start: &q.start, goal: &q.goal, validator: &validator };
                let mut rng = SeededRng::seed_from_u64(seed ^ k as u64);
                // A generous wall-clock budget: the hardest cases take about a second
                // alone in a debug build, several when the machine is loaded.
                let outcome = planner.plan(&problem, &PlanningBudget { time_limit_s: Some(20.0), max_iterations: None }, &mut rng);
                prop_assert!(outcome.status.is_success(), "{} failed on {} query {k}: {:?}", planner.name(), scene.name, outcome.status);
                let path = outcome.path.unwrap();
                prop_assert!(is_solution(&path, &q.start, &q.goal, &validator), "{} path invalid", planner.name());
                let short = simplifier.simplify(&path, &validator, &mut rng);
                prop_assert!(is_solution(&short, &q.start, &q.goal, &validator), "simplified path invalid");
                prop_assert!(short.length() <= path.length() + 1e-9);
            }
        }
    }

    /// Simplification of an arbitrary valid path (a random walk of valid
    /// motions) keeps it valid with the same ends and never lengthens it.
    #[test]
    fn simplification_never_invalidates_nor_lengthens(seed in 0u64..10_000) {
        let scene = random_scene(seed, 5, 5, 1);
        let validator = scene.motion_validator();
        let checker = scene.validity_checker();
        let mut rng = SeededRng::seed_from_u64(seed);
        let mut states = vec![scene.queries[0].start.clone()];
        while states.len() < 25 {
            let last = states.last().unwrap().clone();
            let next: Vec<f64> = last.iter().map(|x| x + rand::Rng::random_range(&mut rng, -0.4..0.4)).collect();
            let next = checker.joint_limits().clamp(&next);
            if waymaker::MotionValidator::check_motion(&validator, &last, &next).is_valid() {
                states.push(next);
            }
        }
        let path = JointPath::new(states);
        let mut simplifier = PathSimplifier::new(SimplifierConfig::default()).unwrap();
        let short = simplifier.simplify(&path, &validator, &mut rng);
        prop_assert!(is_solution(&short, path.start().unwrap(), path.goal().unwrap(), &validator));
        prop_assert!(short.length() <= path.length() + 1e-9);
    }
}

/// With an iteration budget the same seed gives the same path, whatever
/// the clock does.
#[test]
fn seeded_runs_are_reproducible() {
    let scene = random_scene(7, 6, 6, 3);
    let validator = scene.motion_validator();
    let budget = PlanningBudget {
        time_limit_s: Some(60.0),
        max_iterations: Some(200_000),
    };
    for make in [0, 1, 2] {
        let run = || {
            let mut planner: Box<dyn Planner> = match make {
                0 => Box::new(RrtConnect::new(RrtConnectConfig::default()).unwrap()),
                1 => Box::new(
                    Prm::new(PrmConfig {
                        roadmap_milestones: 300,
                        ..PrmConfig::default()
                    })
                    .unwrap(),
                ),
                _ => Box::new(
                    Prm::lazy(LazyPrmConfig {
                        roadmap_milestones: 300,
                        ..LazyPrmConfig::default()
                    })
                    .unwrap(),
                ),
            };
            scene
                .queries
                .iter()
                .map(|q| {
                    let problem = PlanningProblem {
                        start: &q.start,
                        goal: &q.goal,
                        validator: &validator,
                    };
                    let mut rng = SeededRng::seed_from_u64(11);
                    let o = planner.plan(&problem, &budget, &mut rng);
                    (o.status, o.path, o.stats.iterations)
                })
                .collect::<Vec<_>>()
        };
        let (a, b) = (run(), run());
        assert!(a.iter().all(|r| r.0.is_success()));
        assert_eq!(a, b, "planner {make} is not reproducible");
    }
}

#[test]
fn invalid_start_and_goal_are_reported() {
    let world = Arc::new(BoxWorld::default());
    let validator = DiscreteMotionValidator::new(world, 0.01);
    let free = [-0.8, 0.0];
    let blocked = [0.0, 0.0];
    let outside = [2.0, 0.0];
    for mut planner in planners() {
        for (start, goal, expected) in [
            (&blocked[..], &free[..], PlannerStatus::InvalidStart),
            (&outside[..], &free[..], PlannerStatus::InvalidStart),
            (&free[..], &blocked[..], PlannerStatus::InvalidGoal),
            (&free[..], &[0.5][..], PlannerStatus::InvalidGoal),
        ] {
            let problem = PlanningProblem {
                start,
                goal,
                validator: &validator,
            };
            let mut rng = SeededRng::seed_from_u64(0);
            let o = planner.plan(&problem, &PlanningBudget::default(), &mut rng);
            assert_eq!(o.status, expected, "{}", planner.name());
            assert!(o.path.is_none());
        }
    }
}

#[test]
fn an_unreachable_goal_times_out() {
    // The goal is walled in.
    let world = Arc::new(BoxWorld::new(vec![Aabb {
        min: [0.4, -1.0],
        max: [0.5, 1.0],
    }]));
    let validator = DiscreteMotionValidator::new(world, 0.01);
    let problem = PlanningProblem {
        start: &[-0.8, 0.0],
        goal: &[0.8, 0.0],
        validator: &validator,
    };
    for mut planner in planners() {
        let mut rng = SeededRng::seed_from_u64(0);
        let budget = PlanningBudget {
            time_limit_s: Some(0.05),
            max_iterations: None,
        };
        let o = planner.plan(&problem, &budget, &mut rng);
        assert_eq!(o.status, PlannerStatus::Timeout, "{}", planner.name());
    }
}

/// The roadmap is built once and reused: a second query on the same scene
/// draws no new milestone when the first left the roadmap connected, and
/// `clear()` or another scene drops it.
#[test]
fn prm_roadmap_is_reused_across_queries() {
    for lazy in [false, true] {
        let scene = random_scene(3, 4, 4, 6);
        let counter = Arc::new(CountingChecker::new(Arc::new(scene.validity_checker())));
        let validator = DiscreteMotionValidator::new(
            counter.clone() as Arc<dyn StateValidityChecker>,
            scene.motion_resolution,
        );
        let mut prm = if lazy {
            Prm::lazy(LazyPrmConfig {
                roadmap_milestones: 800,
                ..LazyPrmConfig::default()
            })
            .unwrap()
        } else {
            Prm::new(PrmConfig {
                roadmap_milestones: 800,
                ..PrmConfig::default()
            })
            .unwrap()
        };
        let mut rng = SeededRng::seed_from_u64(1);
        let report = prm.grow_to(&validator, 800, &PlanningBudget::default(), &mut rng);
        assert_eq!(report.milestones, 800);
        let build_checks = counter.take();
        let mut query_checks = Vec::new();
        for q in &scene.queries {
            let before = prm.milestones();
            let problem = PlanningProblem {
                start: &q.start,
                goal: &q.goal,
                validator: &validator,
            };
            let o = prm.plan(&problem, &PlanningBudget::default(), &mut rng);
            assert!(o.status.is_success());
            assert!(is_solution(
                o.path.as_ref().unwrap(),
                &q.start,
                &q.goal,
                &scene.motion_validator()
            ));
            assert!(prm.milestones() >= before, "roadmap shrank");
            if o.stats.iterations == 0 {
                assert_eq!(
                    prm.milestones(),
                    before,
                    "a query without growth changed the roadmap"
                );
            }
            query_checks.push(counter.take());
        }
        let median = {
            let mut c = query_checks.clone();
            c.sort();
            c[c.len() / 2]
        };
        assert!(
            median * 10 < build_checks,
            "queries ({median}) should cost far less than the build ({build_checks})"
        );
        let n = prm.milestones();
        assert!(n >= 800);
        // Another checker (another scene) drops the roadmap.
        let other = DiscreteMotionValidator::new(
            Arc::new(scene.validity_checker()),
            scene.motion_resolution,
        );
        let q = &scene.queries[0];
        let problem = PlanningProblem {
            start: &q.start,
            goal: &q.goal,
            validator: &other,
        };
        prm.plan(&problem, &PlanningBudget::default(), &mut rng);
        assert!(
            prm.milestones() <= 800 + 200,
            "roadmap was not rebuilt for the new scene"
        );
        prm.clear();
        assert_eq!(prm.milestones(), 0);
    }
}

/// A query that the roadmap does not connect (here: an empty roadmap) is
/// solved by expanding the roadmap between start and goal; the bridge
/// persists, so the same query is then answered from the roadmap alone.
#[test]
fn prm_expansion_bridges_components_and_persists() {
    let scene = random_scene(11, 6, 6, 2);
    let validator = scene.motion_validator();
    let mut prm = Prm::new(PrmConfig {
        roadmap_milestones: 0,
        ..PrmConfig::default()
    })
    .unwrap();
    let mut rng = SeededRng::seed_from_u64(5);
    for q in &scene.queries {
        let problem = PlanningProblem {
            start: &q.start,
            goal: &q.goal,
            validator: &validator,
        };
        let budget = PlanningBudget {
            time_limit_s: Some(5.0),
            max_iterations: None,
        };
        let first = prm.plan(&problem, &budget, &mut rng);
        assert!(first.status.is_success(), "{:?}", first.status);
        assert!(
            first.stats.iterations > 0,
            "an empty roadmap needs expansion"
        );
        assert!(is_solution(
            first.path.as_ref().unwrap(),
            &q.start,
            &q.goal,
            &validator
        ));
        let milestones = prm.milestones();
        assert!(milestones >= 2, "start and goal stay as milestones");
        let again = prm.plan(&problem, &budget, &mut rng);
        assert!(again.status.is_success());
        assert_eq!(again.stats.iterations, 0, "the bridge was not kept");
        assert_eq!(prm.milestones(), milestones);
        assert!(is_solution(
            again.path.as_ref().unwrap(),
            &q.start,
            &q.goal,
            &validator
        ));
    }
}

#[test]
fn interpolate_first_uses_the_straight_line_when_free() {
    let world = Arc::new(BoxWorld::default());
    let validator = DiscreteMotionValidator::new(world, 0.01);
    let mut planner = InterpolateFirst::new(Box::new(
        RrtConnect::new(RrtConnectConfig::default()).unwrap(),
    ));
    let mut rng = SeededRng::seed_from_u64(0);
    let free = PlanningProblem {
        start: &[-0.8, 0.8],
        goal: &[0.8, 0.8],
        validator: &validator,
    };
    let o = planner.plan(&free, &PlanningBudget::default(), &mut rng);
    assert!(o.stats.straight_line);
    assert_eq!(o.path.unwrap().len(), 2);
    let blocked = PlanningProblem {
        start: &[-0.8, 0.0],
        goal: &[0.8, 0.0],
        validator: &validator,
    };
    let o = planner.plan(&blocked, &PlanningBudget::default(), &mut rng);
    assert!(o.status.is_success() && !o.stats.straight_line);
    assert!(o.path.unwrap().len() > 2);
}

#[test]
fn configs_are_selected_by_type_and_reject_unknown_fields() {
    for (text, name) in [
        (
            "type = \"rrt_connect\"\nrange = 0.5\ncoarse_factor = 1.0",
            "rrt_connect",
        ),
        (
            "type = \"prm\"\nk_neighbors = 12\nmax_redundant_edges = 0",
            "prm",
        ),
        ("type = \"lazy_prm\"\nroadmap_milestones = 100", "lazy_prm"),
        (
            "type = \"interpolate_first\"\n[inner]\ntype = \"prm\"",
            "interpolate_first",
        ),
        (
            "type = \"simplified\"\n[inner]\ntype = \"rrt_connect\"",
            "simplified",
        ),
    ] {
        let cfg: Box<dyn PlannerConfig> = waymaker::config::from_toml_str(text, "p.toml").unwrap();
        assert_eq!(cfg.build().unwrap().name(), name);
    }
    let err = waymaker::config::from_toml_str::<Box<dyn PlannerConfig>>(
        "type = \"rrt_connect\"\nrnage = 1.0",
        "p.toml",
    )
    .unwrap_err()
    .to_string();
    assert!(err.contains("p.toml") && err.contains("rnage"), "{err}");
    let bad: Box<dyn PlannerConfig> =
        waymaker::config::from_toml_str("type = \"rrt_connect\"\nrange = -1.0", "p.toml").unwrap();
    assert!(bad.build().is_err());
}
