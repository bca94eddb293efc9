//! Tutorial 5 (docs/tutorials/05-pusher-4obs.md): the paper's
//! planner-augmented SAC on the 4-obstacle Pusher, assembled from library
//! calls (no CLI, no TOML file): the same experiment as the preset
//! `pusher-4obs-mp-sac`, each of the paper's choices one field.
//!
//! ```sh
//! cargo run --release -p waymaker-examples --example pusher_4obs                   # 300k env steps, about 25 min
//! cargo run --release -p waymaker-examples --example pusher_4obs -- --quick        # 2,000 env steps
//! cargo run --release -p waymaker-examples --example pusher_4obs -- --print-config # the experiment as TOML
//! ```

use std::path::PathBuf;

use waymaker::{
    ActionMapping, ActionSpaceConfig, AugmentedEnvSettings, InvalidTargetHandling,
    NormThresholdConfig, PlannerFailureHandling, PlanningBudget, RewardAggregation,
};
use waymaker_experiment::{EnvConfig, ExperimentConfig, Schedule, Trainer, TrajectoryReuse};
use waymaker_plugins::planners::{RrtConnectConfig, SimplifiedConfig, SimplifierConfig};
use waymaker_plugins::rapier::{PhysicsSettings, PushReward, Pusher4Obs, PusherConfig};
use waymaker_plugins::sac::SacConfig;
use waymaker_plugins::timing::ToppConfig;

/// The paper's experiment on the 4-obstacle Pusher, with MoPA-RL's 2-D
/// settings where the paper is silent.
fn paper_setup() -> ExperimentConfig {
    // The task: push the object (a disc the arm may touch) into the goal
    // among four static obstacles. The planner's checker sees only the
    // static obstacles, never the object. MoPA-RL's gated reward, paid
    // only within 0.1 m of the object, plus 150 on success; the object
    // slides on the table with Coulomb friction.
    let task = Pusher4Obs(PusherConfig {
        reward: PushReward::MopaGated,
        physics: PhysicsSettings {
            object_table_friction: 0.5,
            ..PhysicsSettings::default()
        },
        ..PusherConfig::default()
    });

    // RRT-Connect with extensions of 0.2 rad (MoPA-RL's 2-D planner), its
    // paths shortcut before they are timed.
    let planner = SimplifiedConfig {
        inner: Box::new(RrtConnectConfig {
            range: Some(0.2),
            ..RrtConnectConfig::default()
        }),
        simplifier: SimplifierConfig {
            bspline_steps: 0,
            time_limit_s: 10.0,
            ..SimplifierConfig::default()
        },
    };

    // Planner paths are timed optimally under the task's velocity and
    // acceleration limits, then executed one control step at a time.
    let time_parameterizer = ToppConfig::default();

    // The action space. The policy's action a in [-1, 1]^4: |a_i| <= omega
    // maps to a direct displacement of at most eta = 0.1 rad; beyond,
    // linearly up to 1 rad, a planner goal. The router plans when
    // max_i |displacement_i| > eta, and reads eta from the map (it is
    // written once).
    let action_space = ActionSpaceConfig {
        mapping: ActionMapping::Piecewise {
            omega: 0.5,
            eta: 0.1,
            action_range: 1.0,
        },
        router: Box::new(NormThresholdConfig { eta: None }),
    };

    // The semi-MDP: a planner action's rewards are summed with discount,
    // and the agent discounts the transition by gamma^H. The straight line
    // to the goal is tried first (interpolation first); the sampling
    // planner runs only when it is blocked. A goal inside an obstacle moves
    // to the nearest valid one within 0.6 rad; a failed plan holds for one
    // step. The planning budget counts iterations, so runs repeat exactly.
    let settings = AugmentedEnvSettings {
        gamma: 0.99,
        reward_aggregation: RewardAggregation::Discounted,
        interpolate_first: true,
        invalid_target: InvalidTargetHandling::Project {
            max_distance: 0.6,
            rings: 12,
            samples_per_ring: 32,
            then_back_off: false,
        },
        planner_failure: PlannerFailureHandling::Hold,
        planning_budget: PlanningBudget::iterations(5000),
        ..AugmentedEnvSettings::default()
    };

    // MoPA-RL's trajectory reuse: up to 30 sub-segments of each planner
    // path longer than 3 env steps become extra transitions.
    let trajectory_reuse = TrajectoryReuse {
        max_segments: 30,
        gamma: None,
    };

    // SAC with the paper's hyperparameters (SacConfig's defaults) and
    // MoPA-RL's reward scale for its planner-augmented 2-D agent.
    let agent = SacConfig {
        reward_scale: 0.2,
        ..SacConfig::default()
    };

    ExperimentConfig {
        name: "pusher-4obs-mp-sac".into(),
        seeds: vec![0, 1, 2, 3],
        output_dir: PathBuf::from("runs"),
        environment: EnvConfig {
            task: Box::new(task),
            planner: Some(Box::new(planner)),
            time_parameterizer: Some(Box::new(time_parameterizer)),
            action_space,
            settings,
        },
        trajectory_reuse: Some(trajectory_reuse),
        agent: Box::new(agent),
        schedule: Schedule {
            total_env_steps: 1_000_000,
            eval_interval: 10_000,
            eval_episodes: 20,
            checkpoint_interval: 25_000,
            trace_env_steps: 100_000,
            policy_snapshot_interval: 25_000,
        },
    }
}

fn main() -> anyhow::Result<()> {
    waymaker_plugins::link();
    let args: Vec<String> = std::env::args().skip(1).collect();
    let has = |flag: &str| args.iter().any(|a| a == flag);
    let mut config = paper_setup();
    config.validate()?;
    if has("--print-config") {
        print!("{}", config.to_toml_string()?);
        return Ok(());
    }
    if has("--quick") {
        config.schedule.total_env_steps = 2_000;
        config.schedule.eval_interval = 1_000;
        config.schedule.eval_episodes = 1;
    } else {
        config.schedule.total_env_steps = 300_000;
    }
    let out = args
        .iter()
        .position(|a| a == "--out")
        .and_then(|i| args.get(i + 1))
        .map(PathBuf::from);
    let seed = config.seeds[0];
    let run_dir = out.unwrap_or_else(|| config.run_dir(seed));
    let state = Trainer::new(config, seed, &run_dir)?.run(&mut ())?;
    println!(
        "{} env steps, {} policy interactions, {} episodes; run directory {}",
        state.counters.env_steps,
        state.counters.policy_interactions,
        state.episodes,
        run_dir.display()
    );
    Ok(())
}
