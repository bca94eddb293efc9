//! Trainer tests on the point robot with the random agent.

use super::*;
use waymaker::Error;

const CONFIG: &str = r#"
name = "point"
seeds = [3]

[task]
type = "point-robot"
horizon = 50

[planner]
type = "straight_line"

[time_parameterizer]
type = "fixed_step"
max_step = 0.05

[action_space]
mapping = { type = "linear", action_range = 0.5 }
router = { type = "norm_threshold", eta = 0.1 }

[trajectory_reuse]
max_segments = 5

[agent]
type = "random"

[schedule]
total_env_steps = 2000
eval_interval = 500
eval_episodes = 3
checkpoint_interval = 700
trace_env_steps = 1500
policy_snapshot_interval = 500
"#;

fn config() -> ExperimentConfig {
    ExperimentConfig::from_toml_str(CONFIG, "test.toml").unwrap()
}

struct StopAfter(u64, u64);

impl TrainObserver for StopAfter {
    fn on_episode(&mut self, _: &EpisodeRecord) {
        self.1 += 1;
    }
    fn stop_requested(&self) -> bool {
        self.1 >= self.0
    }
}

fn strip_wall(mut rows: Vec<EpisodeRecord>) -> Vec<EpisodeRecord> {
    for r in &mut rows {
        r.clear_timings();
    }
    rows
}

#[test]
fn a_run_writes_metrics_checkpoint_and_config() {
    let dir = tempfile::tempdir().unwrap();
    let mut t = Trainer::new(config(), 3, dir.path()).unwrap();
    let state = t.run(&mut ()).unwrap();
    assert!(state.finished);
    assert!(state.counters.env_steps >= 2000);
    assert!(state.counters.policy_interactions < state.counters.env_steps);
    let rows: Vec<EpisodeRecord> = MetricsLog::new(dir.path(), "episodes").read().unwrap();
    assert_eq!(rows.len() as u64, state.episodes);
    let evals: Vec<EvalRecord> = MetricsLog::new(dir.path(), "eval").read().unwrap();
    assert_eq!(evals.first().unwrap().env_steps, 0);
    assert!(evals.len() >= 5);
    assert!(dir.path().join("checkpoint/state.json").exists());
    let csv = std::fs::read_to_string(dir.path().join("episodes.csv")).unwrap();
    assert_eq!(csv.lines().count(), rows.len() + 1);
    let trace = std::fs::read_to_string(dir.path().join("end_effector.csv")).unwrap();
    assert_eq!(trace.lines().count(), 1501);
    // The resolved config parses back.
    ExperimentConfig::from_file(&dir.path().join("config.toml")).unwrap();
    // A second fresh run in the same directory is refused.
    assert!(Trainer::new(config(), 3, dir.path()).is_err());
}

#[test]
fn resume_continues_exactly_with_no_gap_or_duplicate() {
    let whole = tempfile::tempdir().unwrap();
    Trainer::new(config(), 3, whole.path())
        .unwrap()
        .run(&mut ())
        .unwrap();

    let split = tempfile::tempdir().unwrap();
    let stopped = Trainer::new(config(), 3, split.path())
        .unwrap()
        .run(&mut StopAfter(7, 0))
        .unwrap();
    assert!(!stopped.finished);
    assert_eq!(stopped.episodes, 7);
    // Rows written after the checkpoint (as by a crash) are dropped on resume.
    let log = MetricsLog::new(split.path(), "episodes");
    let mut bogus: EpisodeRecord = log.read::<EpisodeRecord>().unwrap()[0].clone();
    bogus.episode = 999;
    log.append(&bogus).unwrap();
    // So is a policy snapshot taken after it.
    let late = split.path().join(POLICY_SNAPSHOTS_DIR).join("999999");
    std::fs::create_dir_all(&late).unwrap();
    let mut resumed = Trainer::resume(split.path()).unwrap();
    assert!(!late.exists());
    assert_eq!(resumed.state().episodes, 7);
    resumed.run(&mut ()).unwrap();

    let a: Vec<EpisodeRecord> = MetricsLog::new(whole.path(), "episodes").read().unwrap();
    let b: Vec<EpisodeRecord> = MetricsLog::new(split.path(), "episodes").read().unwrap();
    assert_eq!(strip_wall(a), strip_wall(b));
    let ea: Vec<EvalRecord> = MetricsLog::new(whole.path(), "eval").read().unwrap();
    let eb: Vec<EvalRecord> = MetricsLog::new(split.path(), "eval").read().unwrap();
    assert_eq!(ea, eb);
    let ta = std::fs::read_to_string(whole.path().join("end_effector.csv")).unwrap();
    let tb = std::fs::read_to_string(split.path().join("end_effector.csv")).unwrap();
    assert_eq!(ta, tb);
    assert_eq!(snapshots(whole.path()), snapshots(split.path()));
}

/// The env steps of a run's policy snapshots, ascending.
fn snapshots(run_dir: &std::path::Path) -> Vec<u64> {
    let mut steps: Vec<u64> = std::fs::read_dir(run_dir.join(POLICY_SNAPSHOTS_DIR))
        .map(|d| {
            d.map(|e| e.unwrap().file_name().to_str().unwrap().parse().unwrap())
                .collect()
        })
        .unwrap_or_default();
    steps.sort_unstable();
    steps
}

#[test]
fn policy_snapshots_are_kept_at_the_first_checkpoint_of_each_interval_and_load_as_runs() {
    let dir = tempfile::tempdir().unwrap();
    let state = Trainer::new(config(), 3, dir.path())
        .unwrap()
        .run(&mut ())
        .unwrap();
    // Checkpoints come every 700 env steps and at the end, snapshots every
    // 500: one at each of the three checkpoints.
    let steps = snapshots(dir.path());
    assert_eq!(steps.len(), 3, "{steps:?}");
    assert!(steps[0] >= 700 && steps[1] >= 1400, "{steps:?}");
    assert_eq!(*steps.last().unwrap(), state.counters.env_steps);
    for s in steps {
        let snapshot = dir.path().join(POLICY_SNAPSHOTS_DIR).join(s.to_string());
        let policy = load_policy(&snapshot).unwrap();
        assert_eq!(policy.state().counters.env_steps, s);
    }
}

#[test]
fn bad_configs_name_the_problem() {
    let cases = [
        (
            CONFIG.replace("eta = 0.1", "eta = -0.1"),
            "action_space.router.eta",
        ),
        (
            CONFIG.replace("type = \"straight_line\"", "type = \"nope\""),
            "straight_line",
        ),
        (
            CONFIG.replace("horizon = 50", "horizon = 50\nhorizn = 3"),
            "horizn",
        ),
        (CONFIG.replace("[agent]", "[agent"), "line"),
        (
            CONFIG.replace("total_env_steps = 2000", "total_env_steps = 0"),
            "total_env_steps",
        ),
    ];
    for (text, needle) in cases {
        let err = ExperimentConfig::from_toml_str(&text, "bad.toml").unwrap_err();
        let msg = err.to_string();
        assert!(matches!(err, Error::Config { .. }), "{msg}");
        assert!(msg.starts_with("bad.toml"), "{msg}");
        assert!(msg.contains(needle), "{needle}: {msg}");
    }
    let missing = ExperimentConfig::from_file(std::path::Path::new("/nonexistent/x.toml"));
    assert!(matches!(missing, Err(Error::Io { .. })));
}

#[test]
fn a_run_without_planner_needs_a_never_plan_router() {
    let text = CONFIG
        .replace("[planner]\ntype = \"straight_line\"\n", "")
        .replace(
            "{ type = \"norm_threshold\", eta = 0.1 }",
            "{ type = \"never_plan\" }",
        );
    ExperimentConfig::from_toml_str(&text, "ok.toml").unwrap();
    let text = CONFIG.replace("[planner]\ntype = \"straight_line\"\n", "");
    let err = ExperimentConfig::from_toml_str(&text, "bad.toml").unwrap_err();
    assert!(err.to_string().contains("planner"), "{err}");
}

#[test]
fn episodes_and_evaluations_record_where_the_task_stood_at_start_and_end() {
    let dir = tempfile::tempdir().unwrap();
    Trainer::new(config(), 3, dir.path())
        .unwrap()
        .run(&mut ())
        .unwrap();
    let rows: Vec<EpisodeRecord> = MetricsLog::new(dir.path(), "episodes").read().unwrap();
    // The point robot's goal tolerance is 0.05 and its resets put the goal
    // more than twice that away.
    for r in &rows {
        let start = r.task_at_start["goal_distance"];
        let end = r.task_at_end["goal_distance"];
        assert!(
            start > 0.1,
            "episode {}: starts {start} from the goal",
            r.episode
        );
        assert_eq!(
            r.success,
            end <= 0.05,
            "episode {}: ends {end} from the goal",
            r.episode
        );
    }
    let csv = std::fs::read_to_string(dir.path().join("episodes.csv")).unwrap();
    let header = csv.lines().next().unwrap();
    assert!(header.contains("task_at_start_goal_distance"), "{header}");
    assert!(header.contains("task_at_end_goal_distance"), "{header}");
    let evals: Vec<EvalRecord> = MetricsLog::new(dir.path(), "eval").read().unwrap();
    for e in &evals {
        for mode in EvalMode::BOTH {
            let s = e.mode(mode);
            let start = s.mean_task_at_start["goal_distance"];
            let end = s.mean_task_at_end["goal_distance"];
            assert!(start > 0.1 && end.is_finite(), "{start} {end}");
            if s.success_rate == 1.0 {
                assert!(
                    end <= 0.05,
                    "all episodes succeeded but the mean ends {end} away"
                );
            }
        }
    }
    let csv = std::fs::read_to_string(dir.path().join("eval.csv")).unwrap();
    assert!(csv
        .lines()
        .next()
        .unwrap()
        .contains("stochastic_mean_task_at_end_goal_distance"));
}

#[test]
fn a_record_with_new_columns_widens_the_csv_and_keeps_earlier_rows() {
    let dir = tempfile::tempdir().unwrap();
    let log = MetricsLog::new(dir.path(), "rows");
    log.append(&serde_json::json!({"a": 1, "m": {}})).unwrap();
    log.append(&serde_json::json!({"a": 2, "m": {"x": 0.5}}))
        .unwrap();
    log.append(&serde_json::json!({"a": 3, "m": {}})).unwrap();
    let csv = std::fs::read_to_string(log.csv_path()).unwrap();
    assert_eq!(csv, "a,m_x\n1,\n2,0.5\n3,\n");
    let rows: Vec<serde_json::Value> = log.read().unwrap();
    assert_eq!(rows.len(), 3);
}

#[test]
fn the_env_tables_of_an_experiment_build_the_same_environment_as_the_experiment() {
    let from_experiment = config().build_env().unwrap();
    let from_env_tables = EnvConfig::from_toml_str(CONFIG, "test.toml")
        .unwrap()
        .build()
        .unwrap();
    let mut envs = [from_experiment, from_env_tables];
    let obs = envs.each_mut().map(|e| e.reset(9));
    assert_eq!(obs[0], obs[1]);
    for action in [[0.9, -0.4], [0.05, 0.02], [-1.0, 1.0]] {
        let [a, b] = envs.each_mut().map(|e| e.step(&action).unwrap());
        assert_eq!(a.observation, b.observation);
        assert_eq!((a.reward, a.duration), (b.reward, b.duration));
    }
}

#[test]
fn the_env_tables_reject_unknown_keys_and_bad_values_by_name() {
    let unknown = CONFIG.replace("name = \"point\"", "tipo = 1\nname = \"point\"");
    let err = EnvConfig::from_toml_str(&unknown, "x.toml").unwrap_err();
    assert!(err.to_string().contains("tipo"), "{err}");
    let bad = CONFIG.replace("eta = 0.1", "eta = -1.0");
    let err = EnvConfig::from_toml_str(&bad, "x.toml").unwrap_err();
    assert!(err.to_string().starts_with("x.toml"), "{err}");
    assert!(err.to_string().contains("eta"), "{err}");
}

/// `CONFIG` in the layout before `[action_space]`: top-level `[router]`
/// and `[action_mapping]` tables.
fn legacy_layout() -> String {
    CONFIG.replace(
        "[action_space]\nmapping = { type = \"linear\", action_range = 0.5 }\nrouter = { type = \"norm_threshold\", eta = 0.1 }\n",
        "[router]\ntype = \"norm_threshold\"\neta = 0.1\n\n[action_mapping]\ntype = \"linear\"\naction_range = 0.5\n",
    )
}

#[test]
fn a_config_in_the_layout_before_action_space_reads_as_the_same_experiment() {
    let legacy = legacy_layout();
    assert!(legacy.contains("[router]") && !legacy.contains("[action_space]"));
    let old = ExperimentConfig::from_toml_str(&legacy, "old.toml").unwrap();
    assert_eq!(
        old.to_toml_string().unwrap(),
        config().to_toml_string().unwrap()
    );
    let mut envs = [old.build_env().unwrap(), config().build_env().unwrap()];
    let obs = envs.each_mut().map(|e| e.reset(4));
    assert_eq!(obs[0], obs[1]);
    for action in [[0.9, -0.4], [0.05, 0.02]] {
        let [a, b] = envs.each_mut().map(|e| e.step(&action).unwrap());
        assert_eq!((a.observation, a.duration), (b.observation, b.duration));
    }
}

#[test]
fn an_action_space_written_twice_or_not_at_all_is_refused_with_what_to_write() {
    let both = CONFIG.replace("[agent]", "[router]\ntype = \"never_plan\"\n\n[agent]");
    let err = ExperimentConfig::from_toml_str(&both, "both.toml")
        .unwrap_err()
        .to_string();
    assert!(
        err.starts_with("both.toml") && err.contains("router"),
        "{err}"
    );
    assert!(err.contains("action_space.router"), "{err}");
    let none = legacy_layout().replace("[router]\ntype = \"norm_threshold\"\neta = 0.1\n", "");
    let err = ExperimentConfig::from_toml_str(&none, "none.toml")
        .unwrap_err()
        .to_string();
    assert!(
        err.contains("[action_space]") && err.contains("router"),
        "{err}"
    );
}

#[test]
fn the_resolved_config_reads_back_as_the_same_experiment() {
    let text = config().to_toml_string().unwrap();
    assert!(text.contains("[action_space"), "{text}");
    let again = ExperimentConfig::from_toml_str(&text, "resolved.toml").unwrap();
    assert_eq!(again.to_toml_string().unwrap(), text);
}

#[test]
fn a_published_run_reads_its_records_back_from_the_csv_files() {
    let dir = tempfile::tempdir().unwrap();
    Trainer::new(config(), 3, dir.path())
        .unwrap()
        .run(&mut ())
        .unwrap();
    let episodes = MetricsLog::new(dir.path(), "episodes");
    let from_jsonl: Vec<EpisodeRecord> = episodes.read().unwrap();
    let from_csv = episodes.read_csv(&EpisodeRecord::default()).unwrap();
    assert_eq!(from_csv, from_jsonl);
    assert!(!from_csv[0].task_at_end.is_empty());
    let evals = MetricsLog::new(dir.path(), "eval");
    let from_jsonl: Vec<EvalRecord> = evals.read().unwrap();
    assert_eq!(evals.read_csv(&EvalRecord::default()).unwrap(), from_jsonl);
}

#[test]
fn csv_records_keep_statistics_that_appear_later_and_refuse_a_torn_row() {
    let dir = tempfile::tempdir().unwrap();
    let log = MetricsLog::new(dir.path(), "episodes");
    let mut early = EpisodeRecord {
        env_steps: 400,
        planner_ratio: 0.25,
        ..EpisodeRecord::default()
    };
    early
        .task_at_end
        .insert("object_goal_distance".into(), 0.125);
    let mut late = early.clone();
    late.episode = 1;
    late.agent.insert("alpha".into(), 0.5);
    late.agent.insert("q_mean".into(), -3.0e-7);
    log.append(&early).unwrap();
    log.append(&late).unwrap();
    let rows = log.read_csv(&EpisodeRecord::default()).unwrap();
    assert_eq!(rows, vec![early, late]);
    let mut text = std::fs::read_to_string(log.csv_path()).unwrap();
    text.push_str("2,800\n");
    std::fs::write(log.csv_path(), text).unwrap();
    let err = log
        .read_csv(&EpisodeRecord::default())
        .unwrap_err()
        .to_string();
    assert!(
        err.contains("episodes.csv") && err.contains("line 4"),
        "{err}"
    );
}
