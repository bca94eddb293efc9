//! Tutorial 6 (docs/tutorials/06-timing-and-roadmaps.md): a reusable PRM
//! roadmap against RRT-Connect on a scene of your own, and the shipped time
//! parameterizers on the paths they find.
//!
//! ```sh
//! cargo run --release -p waymaker-examples --example timing_and_roadmaps
//! cargo run --release -p waymaker-examples --example timing_and_roadmaps -- --quick
//! cargo run --release -p waymaker-examples --example timing_and_roadmaps -- --write-scene own_scene.json
//! ```

use std::time::Instant;

use rand::{Rng, SeedableRng};
use waymaker::{
    JointPath, MotionLimits, MotionValidator, Planner, PlannerConfig, PlanningBudget,
    PlanningProblem, Result, SeededRng, TimeParameterizerConfig,
};
use waymaker_plugins::planners::{
    Prm, PrmConfig, RrtConnectConfig, SimplifiedConfig, SimplifierConfig,
};
use waymaker_plugins::robot::{PlanarArm, PlanningScene, Query, RectObstacle};
use waymaker_plugins::timing::{JerkLimitedConfig, PathShape, ToppConfig, TrapezoidalConfig};

/// The control period the trajectories are sampled at (s).
const DT: f64 = 0.05;

/// A three-link arm (the robot of tutorial 2) behind three walls, in the
/// benchmark scene format, with `n` queries whose straight line is blocked.
fn own_scene(n: usize, rng: &mut SeededRng) -> PlanningScene {
    let mut scene = PlanningScene {
        name: "three-link-walls".into(),
        arm: PlanarArm {
            base: [0.0, 0.0],
            link_lengths: vec![0.25, 0.2, 0.15],
            link_radius: 0.02,
            joint_limits: vec![[-2.6, 2.6]; 3],
        },
        obstacles: vec![
            RectObstacle::axis_aligned([0.35, 0.0], [0.03, 0.15]),
            RectObstacle::axis_aligned([-0.3, 0.2], [0.15, 0.03]),
            RectObstacle::axis_aligned([0.0, -0.35], [0.2, 0.03]),
        ],
        motion_resolution: 0.02,
        time_limit_s: 1.0,
        queries: Vec::new(),
    };
    let validator = scene.motion_validator();
    let checker = validator.state_checker();
    let mut valid = || loop {
        let q: Vec<f64> = (0..3).map(|_| rng.random_range(-2.6..2.6)).collect();
        if checker.is_valid(&q) {
            return q;
        }
    };
    let mut queries = Vec::new();
    while queries.len() < n {
        let (start, goal) = (valid(), valid());
        if !validator.is_motion_valid(&start, &goal) {
            queries.push(Query { start, goal });
        }
    }
    scene.queries = queries;
    scene
}

/// What a planner did on the scene's queries.
struct PlannerRun {
    name: &'static str,
    paths: Vec<JointPath>,
    seconds: Vec<f64>,
}

/// Solves every query with `planner`, one after the other (a roadmap planner
/// keeps what it learned between them).
fn solve_all(
    name: &'static str,
    planner: &mut dyn Planner,
    scene: &PlanningScene,
    rng: &mut SeededRng,
) -> PlannerRun {
    let validator = scene.motion_validator();
    let budget = PlanningBudget::iterations(20_000);
    let mut run = PlannerRun {
        name,
        paths: Vec::new(),
        seconds: Vec::new(),
    };
    for q in &scene.queries {
        let problem = PlanningProblem {
            start: &q.start,
            goal: &q.goal,
            validator: &validator,
        };
        let clock = Instant::now();
        let outcome = planner.plan(&problem, &budget, rng);
        run.seconds.push(clock.elapsed().as_secs_f64());
        run.paths.extend(outcome.path);
    }
    run
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v.get(v.len() / 2).copied().unwrap_or(f64::NAN)
}

fn main() -> Result<()> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let quick = args.iter().any(|a| a == "--quick");
    let mut rng = SeededRng::seed_from_u64(7);
    let scene = own_scene(if quick { 5 } else { 40 }, &mut rng);
    if let Some(i) = args.iter().position(|a| a == "--write-scene") {
        let path = args
            .get(i + 1)
            .map(String::as_str)
            .unwrap_or("own_scene.json");
        scene.to_json_file(path.as_ref())?;
        println!("wrote {path}: `waymaker bench plan --scene {path}` benchmarks it");
    }

    // A roadmap grown once, before the first query, answers them all;
    // RRT-Connect grows two fresh trees for every query.
    let validator = scene.motion_validator();
    let mut prm = Prm::new(PrmConfig {
        roadmap_milestones: 0,
        ..PrmConfig::default()
    })?;
    let growth = prm.grow_to(
        &validator,
        if quick { 200 } else { 1000 },
        &PlanningBudget::iterations(50_000),
        &mut rng,
    );
    println!(
        "roadmap: {} milestones, {} edges in {:.3} s",
        growth.milestones, growth.edges, growth.time_s
    );
    let mut rrt = RrtConnectConfig {
        range: Some(0.2),
        ..RrtConnectConfig::default()
    }
    .build()?;
    // RRT-Connect's paths shortcut (OMPL's simplifySolution), as the
    // presets plan.
    let mut simplified = SimplifiedConfig {
        inner: Box::new(RrtConnectConfig {
            range: Some(0.2),
            ..RrtConnectConfig::default()
        }),
        simplifier: SimplifierConfig::default(),
    }
    .build()?;
    let runs = [
        solve_all("prm", &mut prm, &scene, &mut rng),
        solve_all("rrt_connect", rrt.as_mut(), &scene, &mut rng),
        solve_all(
            "rrt_connect, simplified",
            simplified.as_mut(),
            &scene,
            &mut rng,
        ),
    ];
    println!("| planner | solved | median ms per query | median path length (rad) |");
    println!("|---|---|---|---|");
    for r in &runs {
        println!(
            "| {} | {}/{} | {:.2} | {:.2} |",
            r.name,
            r.paths.len(),
            scene.queries.len(),
            1e3 * median(r.seconds.clone()),
            median(r.paths.iter().map(JointPath::length).collect())
        );
    }

    // The simplified paths timed by each shipped parameterizer under the
    // same limits: how long the motion takes, and what the timing costs.
    let limits = MotionLimits::uniform(scene.dof(), 2.0, 20.0);
    let parameterizers: [(&str, Box<dyn TimeParameterizerConfig>); 4] = [
        ("topp (linear)", Box::new(ToppConfig::default())),
        (
            "topp (spline)",
            Box::new(ToppConfig {
                path_shape: PathShape::Spline,
                ..ToppConfig::default()
            }),
        ),
        ("trapezoidal", Box::new(TrapezoidalConfig {})),
        ("jerk_limited", Box::new(JerkLimitedConfig::default())),
    ];
    println!("| parameterizer | median duration (s) | median env steps | median ms per path |");
    println!("|---|---|---|---|");
    for (name, config) in parameterizers {
        let mut timing = config.build()?;
        let (mut durations, mut steps, mut seconds) = (Vec::new(), Vec::new(), Vec::new());
        for path in &runs[2].paths {
            let clock = Instant::now();
            let trajectory = timing.parameterize(path, &limits, DT)?;
            seconds.push(clock.elapsed().as_secs_f64());
            durations.push(trajectory.duration);
            steps.push(trajectory.positions.len() as f64);
        }
        println!(
            "| {name} | {:.2} | {:.0} | {:.2} |",
            median(durations),
            median(steps),
            1e3 * median(seconds)
        );
    }
    Ok(())
}
