//! What a tool on the arm's last link does to the planner's queries: in a
//! task's static scene (default pusher-4obs), start states drawn around the
//! task's initial pose (± 1.5 rad per joint) and goals within ± 1 rad of
//! each, both valid and the straight line between them blocked; the share of
//! such queries RRT-Connect (range 0.2 rad, MoPA-RL's) solves within 5,000
//! and within 50,000 iterations, for the bare arm, the arm with the shipped
//! gripper, and the gripper with each obstacle taken out in turn. One JSON
//! line per setting.
//!
//! `cargo run --release -p waymaker-bench --example tool_connectivity -- [TASK] [QUERIES]`

use std::sync::Arc;

use rand::{Rng, SeedableRng};
use waymaker::{
    DiscreteMotionValidator, MotionValidator, Planner, PlanningBudget, PlanningProblem, SeededRng,
    StateValidityChecker,
};
use waymaker_planners::{RrtConnect, RrtConnectConfig};
use waymaker_rapier::config::default_spec;
use waymaker_robot::checker::PlanarArmChecker;
use waymaker_robot::{PlanarRobot, RectObstacle, ToolCapsule};

/// Solved shares of `queries` blocked queries, within each of `budgets`
/// iterations (a query unsolved within one budget is tried again with the
/// next, larger one).
fn solved_shares(
    checker: Arc<dyn StateValidityChecker>,
    initial: &[f64],
    queries: usize,
    budgets: &[usize],
) -> Vec<f64> {
    let validator = DiscreteMotionValidator::new(checker.clone(), 0.01);
    let mut rng = SeededRng::seed_from_u64(1);
    let mut planner = RrtConnect::new(RrtConnectConfig {
        range: Some(0.2),
        ..Default::default()
    })
    .expect("a valid planner config");
    let limits = checker.joint_limits().clone();
    let mut solved = vec![0usize; budgets.len()];
    let mut blocked = 0;
    while blocked < queries {
        let start: Vec<f64> = initial
            .iter()
            .map(|x| x + rng.random_range(-1.5..1.5))
            .collect();
        let start = limits.clamp(&start);
        let goal: Vec<f64> = start
            .iter()
            .map(|x| x + rng.random_range(-1.0..1.0))
            .collect();
        let goal = limits.clamp(&goal);
        if !checker.is_valid(&start)
            || !checker.is_valid(&goal)
            || validator.is_motion_valid(&start, &goal)
        {
            continue;
        }
        blocked += 1;
        let problem = PlanningProblem {
            start: &start,
            goal: &goal,
            validator: &validator,
        };
        for (k, &iterations) in budgets.iter().enumerate() {
            let budget = PlanningBudget {
                time_limit_s: None,
                max_iterations: Some(iterations),
            };
            if planner.plan(&problem, &budget, &mut rng).path.is_some() {
                for s in &mut solved[k..] {
                    *s += 1;
                }
                break;
            }
        }
    }
    solved.iter().map(|&s| s as f64 / queries as f64).collect()
}

fn main() -> waymaker::Result<()> {
    let mut args = std::env::args().skip(1);
    let task = args.next().unwrap_or_else(|| "pusher-4obs".into());
    let queries: usize = args.next().map_or(200, |s| s.parse().expect("QUERIES"));
    let spec = default_spec(&task)?;
    let gripper = PlanarRobot::planar_arm4_gripper().tool.capsules;
    let checker = |obstacles: &[RectObstacle], tool: &[ToolCapsule]| {
        PlanarArmChecker::builder_for_arm(&spec.arm)
            .obstacles(obstacles.iter().copied())
            .tool(tool.iter().copied())
            .safety_margin(spec.planner_safety_margin)
            .build()
            .map(|c| Arc::new(c) as Arc<dyn StateValidityChecker>)
    };
    let budgets = [5_000, 50_000];
    let mut settings = vec![
        ("bare arm".to_string(), spec.obstacles.clone(), Vec::new()),
        (
            "gripper".to_string(),
            spec.obstacles.clone(),
            gripper.clone(),
        ),
    ];
    for k in 0..spec.obstacles.len() {
        let mut obstacles = spec.obstacles.clone();
        let removed = obstacles.remove(k);
        settings.push((
            format!("gripper without obstacle {k} at {:?}", removed.center),
            obstacles,
            gripper.clone(),
        ));
    }
    for (name, obstacles, tool) in settings {
        let shares = solved_shares(
            checker(&obstacles, &tool)?,
            &spec.initial_qpos,
            queries,
            &budgets,
        );
        println!(
            "{}",
            serde_json::json!({
                "task": task,
                "setting": name,
                "blocked_queries": queries,
                "solved_within_5000_iterations": shares[0],
                "solved_within_50000_iterations": shares[1],
            })
        );
    }
    Ok(())
}
