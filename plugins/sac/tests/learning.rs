//! SAC learns to drive a 2-D point robot to random goals.

use waymaker::testing::PointRobotSim;
use waymaker::{ActionMapping, ActionSpace, Agent, AugmentedEnv, NeverPlan, Transition};
use waymaker_sac::{Sac, SacConfig};

fn env() -> AugmentedEnv {
    let sim = PointRobotSim::builder()
        .boxes(vec![])
        .random_goal(true)
        .horizon(50)
        .build();
    AugmentedEnv::builder(Box::new(sim))
        .action_space(ActionSpace::new(ActionMapping::default(), Box::new(NeverPlan)).unwrap())
        .build()
        .unwrap()
}

fn success_rate(agent: &mut Sac, episodes: u64) -> f64 {
    let mut env = env();
    let mut successes = 0;
    for ep in 0..episodes {
        let mut obs = env.reset(1_000_000 + ep);
        loop {
            let step = env.step(&agent.act(&obs, false).unwrap()).unwrap();
            obs = step.observation;
            if step.terminated || step.truncated {
                successes += usize::from(step.info.success);
                break;
            }
        }
    }
    successes as f64 / episodes as f64
}

#[test]
fn sac_reaches_random_goals() {
    let config = SacConfig {
        actor_hidden: vec![64, 64],
        critic_hidden: vec![64, 64],
        batch_size: 128,
        buffer_size: 20_000,
        learning_starts: 1_000,
        actor_lr: 1e-3,
        critic_lr: 1e-3,
        alpha_lr: 1e-3,
        num_threads: Some(1),
        ..SacConfig::default()
    };
    let mut env = env();
    let mut agent = Sac::new(config, env.observation_dim(), env.action_dim(), 3).unwrap();
    let budget = 12_000;
    let mut obs = env.reset(0);
    let mut episode = 0;
    for _ in 0..budget {
        let action = agent.act(&obs, true).unwrap();
        let step = env.step(&action).unwrap();
        agent
            .observe(Transition {
                observation: obs,
                action,
                reward: step.reward,
                next_observation: step.observation.clone(),
                terminated: step.terminated,
                truncated: step.truncated,
                duration: step.duration,
            })
            .unwrap();
        agent.update().unwrap();
        obs = if step.terminated || step.truncated {
            episode += 1;
            env.reset(episode)
        } else {
            step.observation
        };
    }
    let rate = success_rate(&mut agent, 50);
    println!("success rate after {budget} steps: {rate}");
    assert!(
        rate >= 0.9,
        "success rate {rate} < 0.9 after {budget} env steps"
    );
}
