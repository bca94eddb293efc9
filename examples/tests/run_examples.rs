//! Every example runs to the end in a few seconds (`--quick`) and prints
//! what its tutorial page says it prints.

use std::path::{Path, PathBuf};
use std::process::Command;

/// The repository root: the examples read their files relative to it, as
/// `cargo run` from there does.
fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("..")
}

/// An example's executable, built by `cargo test` beside this test.
fn example(name: &str) -> PathBuf {
    let deps = std::env::current_exe().expect("the test's path");
    let dir = deps
        .parent()
        .and_then(Path::parent)
        .expect("target/<profile>/deps");
    let exe = dir.join("examples").join(name);
    assert!(exe.is_file(), "{} is not built", exe.display());
    exe
}

/// Runs `name` with `args` from the repository root; its standard output.
fn run(name: &str, args: &[&str]) -> String {
    let out = Command::new(example(name))
        .args(args)
        .current_dir(root())
        .env("OMP_NUM_THREADS", "1")
        .output()
        .expect("the example starts");
    let stdout = String::from_utf8_lossy(&out.stdout).into_owned();
    assert!(
        out.status.success(),
        "{name} {args:?} failed:\n{stdout}\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
    stdout
}

#[test]
fn point_robot_reports_its_planner_use() {
    let out = run("point_robot", &[]);
    assert!(out.contains("% planned"), "{out}");
}

#[test]
fn own_robot_trains_its_task_from_the_toml_file() {
    let dir = tempfile::tempdir().unwrap();
    let run_dir = dir.path().join("run");
    let out = run(
        "own_robot",
        &["--quick", "--out", run_dir.to_str().unwrap()],
    );
    assert!(out.contains("env steps: success"), "{out}");
    assert!(out.contains("policy interactions"), "{out}");
    for file in ["config.toml", "episodes.csv", "eval.csv"] {
        assert!(run_dir.join(file).is_file(), "{file} missing:\n{out}");
    }
    let resolved = std::fs::read_to_string(run_dir.join("config.toml")).unwrap();
    assert!(
        resolved.contains("type = \"three-link-reacher\""),
        "{resolved}"
    );
}

#[test]
fn own_planner_router_runs_its_plugins_and_reports_the_wrong_files() {
    let out = run("own_planner_router", &["--quick"]);
    assert!(out.contains("200 random actions on reacher-4obs"), "{out}");
    assert!(out.contains("straight line"), "{out}");
    assert!(out.contains("planner: ExactSolution"), "{out}");
    assert!(out.contains("unknown variant `random_detuor`"), "{out}");
    assert!(out.contains("unknown field `trys`"), "{out}");
    assert!(out.contains("needs type = \"linear\""), "{out}");
}

#[test]
fn own_agent_trains_the_cross_entropy_method_through_the_agent_trait() {
    let dir = tempfile::tempdir().unwrap();
    let run_dir = dir.path().join("run");
    let out = run(
        "own_agent",
        &["--quick", "--out", run_dir.to_str().unwrap()],
    );
    assert!(out.contains("env steps: success"), "{out}");
    // 4,000 env steps of 400-step episodes: at least one generation of 16
    // policies is tried and refitted (a checkpoint holds the agent's state).
    let episodes = std::fs::read_to_string(run_dir.join("episodes.csv")).unwrap();
    assert!(episodes.lines().count() > 10, "{episodes}");
    assert!(run_dir.join("checkpoint/agent/cem.json").is_file());
}

#[test]
fn pusher_4obs_assembles_exactly_the_preset_and_trains() {
    waymaker_plugins::link();
    let printed = run("pusher_4obs", &["--print-config"]);
    let preset = waymaker_experiment::ExperimentConfig::from_file(
        &root().join("configs/pusher-4obs-mp-sac.toml"),
    )
    .unwrap()
    .to_toml_string()
    .unwrap();
    assert_eq!(
        printed, preset,
        "the library calls build another experiment than the preset"
    );
    let dir = tempfile::tempdir().unwrap();
    let run_dir = dir.path().join("run");
    let out = run(
        "pusher_4obs",
        &["--quick", "--out", run_dir.to_str().unwrap()],
    );
    assert!(out.contains("policy interactions"), "{out}");
    assert!(run_dir.join("eval.csv").is_file());
}

#[test]
fn timing_and_roadmaps_compares_planners_and_parameterizers_on_its_scene() {
    let dir = tempfile::tempdir().unwrap();
    let scene = dir.path().join("own_scene.json");
    let out = run(
        "timing_and_roadmaps",
        &["--quick", "--write-scene", scene.to_str().unwrap()],
    );
    for row in [
        "| prm | 5/5 |",
        "| rrt_connect | 5/5 |",
        "| topp (linear) |",
        "| trapezoidal |",
    ] {
        assert!(out.contains(row), "{row} missing:\n{out}");
    }
    // The written scene is in the benchmark format, with its queries.
    let written = waymaker_plugins::robot::PlanningScene::from_json_file(&scene).unwrap();
    assert_eq!(written.queries.len(), 5);
}
