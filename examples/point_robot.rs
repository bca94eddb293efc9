//! The augmented loop on the point robot among boxes, with a random agent:
//! how often the router plans, how long planner actions last, and how often
//! the straight line suffices.
//!
//! ```sh
//! cargo run --release --example point_robot
//! ```

use waymaker::testing::{FixedStepParameterizer, PointRobotSim, StraightLinePlanner};
use waymaker::{ActionMapping, ActionSpace, Agent, AugmentedEnv, NormThreshold, RandomAgent};

fn main() -> waymaker::Result<()> {
    let sim = PointRobotSim::builder()
        .random_goal(true)
        .horizon(200)
        .build();
    let mut env = AugmentedEnv::builder(Box::new(sim))
        .planner(Box::new(StraightLinePlanner))
        .time_parameterizer(Box::new(FixedStepParameterizer::new(0.05)))
        .action_space(ActionSpace::new(
            ActionMapping::Linear { action_range: 0.6 },
            Box::new(NormThreshold { eta: 0.1 }),
        )?)
        .build()?;
    let mut agent = RandomAgent::new(env.action_dim(), 0);
    let (mut actions, mut planned, mut durations) = (0u64, 0u64, 0u64);
    for episode in 0..20 {
        let mut obs = env.reset(episode);
        loop {
            let step = env.step(&agent.act(&obs, true)?)?;
            actions += 1;
            if step.info.planned {
                planned += 1;
                durations += step.duration as u64;
            }
            obs = step.observation;
            if step.terminated || step.truncated {
                break;
            }
        }
    }
    let c = env.counters();
    println!(
        "{} actions, {} env steps, {:.0}% planned (mean H {:.1}), {:.0}% of those straight-line, {} planner failures",
        c.policy_interactions,
        c.env_steps,
        100.0 * planned as f64 / actions as f64,
        durations as f64 / planned.max(1) as f64,
        100.0 * c.straight_line_actions as f64 / c.planner_actions.max(1) as f64,
        c.planner_failures
    );
    Ok(())
}
