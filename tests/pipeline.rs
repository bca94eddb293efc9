//! The whole pipeline with the shipped plugins: rapier tasks, the robot
//! crate's checker, RRT-Connect, TOPP and SAC.

use rand::{Rng, SeedableRng};
use waymaker::{
    AlwaysPlan, AugmentedEnv, PlannerConfig, PlannerStatus, SeededRng, StateValidityChecker,
    TimeParameterizerConfig,
};
use waymaker_experiment::{EpisodeRecord, ExperimentConfig, MetricsLog, TrainObserver, Trainer};
use waymaker_robot::{PathEntry, PathFile, PathVerdict};

/// Planner actions on Pusher-4obs: every accepted goal is valid under the
/// task's static checker, planned actions last several env steps and reach
/// their goal up to the controller's tracking error.
#[test]
fn planner_actions_on_pusher_reach_valid_goals() {
    let sim = waymaker_rapier::make_task("pusher-4obs").unwrap();
    let checker = waymaker::Simulator::static_validity_checker(&sim);
    let mut env = AugmentedEnv::builder(Box::new(sim))
        .planner(
            waymaker_planners::RrtConnectConfig::default()
                .build()
                .unwrap(),
        )
        .time_parameterizer(waymaker_timing::ToppConfig::default().build().unwrap())
        .action_space(
            waymaker::ActionSpace::new(
                waymaker::ActionMapping::Linear { action_range: 1.0 },
                Box::new(AlwaysPlan),
            )
            .unwrap(),
        )
        .build()
        .unwrap();
    let mut rng = SeededRng::seed_from_u64(5);
    let mut obs = env.reset(5);
    let (mut solved, mut sampled_planner) = (0, 0);
    for _ in 0..40 {
        let action: Vec<f64> = (0..env.action_dim())
            .map(|_| rng.random_range(-1.0..1.0))
            .collect();
        let step = env.step(&action).unwrap();
        assert!(step.info.planned);
        if step.info.planner_status == Some(PlannerStatus::ExactSolution) {
            solved += 1;
            sampled_planner += (!step.info.straight_line) as usize;
            let goal = step.info.target.clone().unwrap();
            assert!(checker.is_valid(&goal), "goal {goal:?} is invalid");
            assert!(step.duration >= 1);
            if !(step.terminated || step.truncated) {
                let q = env.simulator().joint_positions();
                let err = q
                    .iter()
                    .zip(&goal)
                    .map(|(a, b)| (a - b).abs())
                    .fold(0.0, f64::max);
                assert!(err < 0.3, "tracking error {err} after a planned motion");
            }
        }
        obs = step.observation;
        if step.terminated || step.truncated {
            obs = env.reset(6);
        }
    }
    let _ = obs;
    assert!(solved >= 20, "only {solved} of 40 planner actions solved");
    assert!(sampled_planner >= 1, "RRT-Connect was never needed");
}

/// Each task's exported static scene is a valid bench scene: random valid
/// queries on it are solved by RRT-Connect and verified independently.
#[test]
fn exported_task_scenes_are_solvable_bench_scenes() {
    for task in ["reacher-4obs", "pusher-2obs", "pusher-4obs"] {
        let mut scene = waymaker_rapier::planning_scene(task).unwrap();
        let checker = scene.validity_checker();
        let mut rng = SeededRng::seed_from_u64(11);
        let limits = checker.joint_limits().clone();
        let mut sample = || loop {
            let q: Vec<f64> = limits
                .bounds()
                .iter()
                .map(|&(lo, hi)| rng.random_range(lo..hi))
                .collect();
            if checker.is_valid(&q) {
                return q;
            }
        };
        scene.queries = (0..5)
            .map(|_| waymaker_robot::Query {
                start: sample(),
                goal: sample(),
            })
            .collect();
        let validator = scene.motion_validator();
        let mut planner = waymaker_planners::RrtConnectConfig::default()
            .build()
            .unwrap();
        let budget = waymaker::PlanningBudget {
            time_limit_s: Some(5.0),
            max_iterations: None,
        };
        let mut paths = Vec::new();
        for (i, q) in scene.queries.iter().enumerate() {
            let problem = waymaker::PlanningProblem {
                start: &q.start,
                goal: &q.goal,
                validator: &validator,
            };
            let out = planner.plan(&problem, &budget, &mut SeededRng::seed_from_u64(i as u64));
            assert_eq!(out.status, PlannerStatus::ExactSolution, "{task} query {i}");
            paths.push(PathEntry {
                query: i,
                states: out.path.map(|p| p.states),
            });
        }
        let file = PathFile {
            scene: scene.name.clone(),
            planner: "rrt_connect".into(),
            paths,
        };
        for verdict in file.verify(&scene) {
            assert_eq!(verdict, PathVerdict::Valid, "{task}");
        }
    }
}

const POINT_SAC: &str = r#"
name = "point-sac"
[task]
type = "point-robot"
wall = false
random_goal = true
horizon = 40
[planner]
type = "rrt_connect"
[time_parameterizer]
type = "trapezoidal"
[action_space.mapping]
type = "piecewise"
omega = 0.5
eta = 0.1
action_range = 0.5
[action_space.router]
type = "norm_threshold"
[trajectory_reuse]
max_segments = 4
[agent]
type = "sac"
actor_hidden = [32, 32]
critic_hidden = [32, 32]
batch_size = 32
learning_starts = 200
buffer_size = 5000
num_threads = 1
[schedule]
total_env_steps = 1200
eval_interval = 400
eval_episodes = 2
checkpoint_interval = 100000
"#;

struct StopAfter(u64);

impl TrainObserver for StopAfter {
    fn on_episode(&mut self, _: &EpisodeRecord) {
        self.0 = self.0.saturating_sub(1);
    }
    fn stop_requested(&self) -> bool {
        self.0 == 0
    }
}

fn episodes(dir: &std::path::Path) -> Vec<EpisodeRecord> {
    let mut rows: Vec<EpisodeRecord> = MetricsLog::new(dir, "episodes").read().unwrap();
    for r in &mut rows {
        r.clear_timings();
    }
    rows
}

/// Links the SAC and timing plugins so that their typetag registrations
/// exist.
fn link_sac_and_timing() {
    std::hint::black_box((
        waymaker_sac::SacConfig::default(),
        waymaker_timing::TrapezoidalConfig::default(),
    ));
}

/// SAC with planner actions and trajectory reuse: a run interrupted and
/// resumed from its checkpoint equals an uninterrupted run.
#[test]
fn sac_training_resumes_exactly() {
    link_sac_and_timing();
    let config = || ExperimentConfig::from_toml_str(POINT_SAC, "point-sac.toml").unwrap();
    let whole = tempfile::tempdir().unwrap();
    Trainer::new(config(), 1, whole.path())
        .unwrap()
        .run(&mut ())
        .unwrap();
    let split = tempfile::tempdir().unwrap();
    Trainer::new(config(), 1, split.path())
        .unwrap()
        .run(&mut StopAfter(12))
        .unwrap();
    Trainer::resume(split.path()).unwrap().run(&mut ()).unwrap();
    let (a, b) = (episodes(whole.path()), episodes(split.path()));
    assert!(a.len() > 12);
    assert_eq!(a, b);
}

/// An episode's `updates` counts gradient steps, not update calls: with
/// `updates_per_step = k` and no trajectory reuse, every action stored after
/// the warm-up adds `k` of them.
#[test]
fn episode_updates_count_gradient_steps() {
    link_sac_and_timing();
    for k in [1u64, 2] {
        let toml = POINT_SAC
            .replace("[trajectory_reuse]\nmax_segments = 4\n", "")
            .replace("total_env_steps = 1200", "total_env_steps = 2000")
            .replace(
                "learning_starts = 200",
                &format!("learning_starts = 200\nupdates_per_step = {k}.0"),
            );
        let config = ExperimentConfig::from_toml_str(&toml, "point-sac.toml").unwrap();
        let dir = tempfile::tempdir().unwrap();
        Trainer::new(config, 1, dir.path())
            .unwrap()
            .run(&mut ())
            .unwrap();
        let rows = episodes(dir.path());
        let actions: u64 = rows.iter().map(|r| r.episode_actions).sum();
        let updates: u64 = rows.iter().map(|r| r.updates).sum();
        assert!(actions > 300, "{actions} actions");
        assert_eq!(updates, k * (actions - 200), "updates_per_step = {k}");
    }
}
