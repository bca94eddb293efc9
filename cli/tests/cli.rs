//! End-to-end tests of the `waymaker` binary with short budgets.

use std::path::Path;
use std::process::{Command, Output};

const BIN: &str = env!("CARGO_BIN_EXE_waymaker");

/// A fast experiment: the point robot with the random agent.
const POINT: &str = r#"
name = "point"
[task]
type = "point-robot"
horizon = 60
[planner]
type = "straight_line"
[time_parameterizer]
type = "fixed_step"
max_step = 0.05
[action_space]
mapping = { type = "linear", action_range = 0.5 }
router = { type = "norm_threshold", eta = 0.1 }
[agent]
type = "random"
[schedule]
total_env_steps = 2000
eval_interval = 500
eval_episodes = 3
checkpoint_interval = 1000
"#;

fn waymaker(args: &[&str], cwd: &Path) -> Output {
    Command::new(BIN)
        .args(args)
        .current_dir(cwd)
        .output()
        .expect("the binary runs")
}

/// Runs the binary and asserts that it succeeded, showing its stderr if not.
fn succeeds(args: &[&str], cwd: &Path) -> Output {
    let out = waymaker(args, cwd);
    assert!(
        out.status.success(),
        "waymaker {}: {}",
        args.join(" "),
        String::from_utf8_lossy(&out.stderr)
    );
    out
}

fn write_config(dir: &Path, name: &str, text: &str) -> String {
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p.display().to_string()
}

fn rows(path: &Path) -> Vec<String> {
    std::fs::read_to_string(path)
        .unwrap()
        .lines()
        .map(str::to_string)
        .collect()
}

#[test]
fn a_short_train_run_writes_metrics_checkpoint_and_plot() {
    let dir = tempfile::tempdir().unwrap();
    let cfg = write_config(dir.path(), "point.toml", POINT);
    succeeds(&["train", &cfg, "--quiet", "--out", "run"], dir.path());
    let run = dir.path().join("run");
    for f in [
        "config.toml",
        "episodes.csv",
        "episodes.jsonl",
        "eval.csv",
        "learning_curve.png",
        "learning_curve.svg",
        "end_effector.csv",
        "checkpoint/state.json",
    ] {
        assert!(run.join(f).exists(), "missing {f}");
    }
    let last: serde_json::Value =
        serde_json::from_str(rows(&run.join("episodes.jsonl")).last().unwrap()).unwrap();
    assert!(last["env_steps"].as_u64().unwrap() >= 2000);
    // Each episode records its planner actions by outcome and their H.
    let header = rows(&run.join("episodes.csv"))[0].clone();
    for col in [
        "planner_actions",
        "straight_line",
        "sampling_planner",
        "target_adjusted",
        "failed_invalid_start",
        "failed_invalid_goal",
        "failed_timeout",
        "failed_no_solution",
        "mean_planner_duration",
        "h_h1",
        "h_h64_up",
        "updates",
        "update_time_s",
    ] {
        assert!(
            header.split(',').any(|c| c == col),
            "episodes.csv lacks {col}: {header}"
        );
    }
    // Both evaluation modes, each with its success interval.
    let eval = rows(&run.join("eval.csv"));
    for mode in ["stochastic", "deterministic"] {
        for col in [
            "success_rate",
            "success_ci_low",
            "success_ci_high",
            "mean_return",
            "planner_actions",
            "mean_planner_duration",
        ] {
            let name = format!("{mode}_{col}");
            assert!(
                eval[0].split(',').any(|c| c == name),
                "eval.csv lacks {name}: {}",
                eval[0]
            );
        }
    }
    let cols = eval[0].split(',').count();
    assert!(eval[1..].iter().all(|r| r.split(',').count() == cols));
    let first: serde_json::Value = serde_json::from_str(&rows(&run.join("eval.jsonl"))[0]).unwrap();
    assert_eq!(first["stochastic"]["episodes"], 3);
    assert_eq!(first["deterministic"]["episodes"], 3);
}

#[test]
fn resume_continues_counters_and_metrics_without_gap_or_duplicate() {
    let dir = tempfile::tempdir().unwrap();
    let cfg = write_config(dir.path(), "point.toml", POINT);
    let first = waymaker(
        &[
            "train",
            &cfg,
            "--quiet",
            "--out",
            "run",
            "--total-env-steps",
            "1000",
        ],
        dir.path(),
    );
    assert!(
        first.status.success(),
        "{}",
        String::from_utf8_lossy(&first.stderr)
    );
    let before = rows(&dir.path().join("run/episodes.jsonl")).len();
    let second = waymaker(
        &[
            "train",
            "--quiet",
            "--resume",
            "run",
            "--total-env-steps",
            "3000",
        ],
        dir.path(),
    );
    assert!(
        second.status.success(),
        "{}",
        String::from_utf8_lossy(&second.stderr)
    );
    let all = rows(&dir.path().join("run/episodes.jsonl"));
    assert!(all.len() > before);
    let episodes: Vec<u64> = all
        .iter()
        .map(|l| {
            serde_json::from_str::<serde_json::Value>(l).unwrap()["episode"]
                .as_u64()
                .unwrap()
        })
        .collect();
    assert_eq!(episodes, (0..episodes.len() as u64).collect::<Vec<_>>());
    let steps: Vec<u64> = all
        .iter()
        .map(|l| {
            serde_json::from_str::<serde_json::Value>(l).unwrap()["env_steps"]
                .as_u64()
                .unwrap()
        })
        .collect();
    assert!(steps.windows(2).all(|w| w[0] < w[1]));
    assert!(*steps.last().unwrap() >= 3000);
    // CSV and JSONL stay in step.
    assert_eq!(
        rows(&dir.path().join("run/episodes.csv")).len(),
        all.len() + 1
    );
}

#[test]
fn bad_configs_give_one_line_errors_and_exit_code_2() {
    let dir = tempfile::tempdir().unwrap();
    let cases = [
        (
            "unknown-type",
            POINT.replace("type = \"random\"", "type = \"randm\""),
            "randm",
        ),
        (
            "misspelt",
            POINT.replace("horizon = 60", "horizont = 60"),
            "horizont",
        ),
        (
            "negative-eta",
            POINT.replace("eta = 0.1", "eta = -0.1"),
            "router.eta",
        ),
        ("wrong-toml", POINT.replace("[agent]", "[agent"), "line"),
    ];
    for (name, text, needle) in cases {
        let cfg = write_config(dir.path(), &format!("{name}.toml"), &text);
        let out = waymaker(&["train", &cfg, "--quiet"], dir.path());
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{name}: {err}");
        assert_eq!(err.trim().lines().count(), 1, "{name}: {err}");
        assert!(
            err.contains(needle) && err.contains(&format!("{name}.toml")),
            "{name}: {err}"
        );
    }
    let out = waymaker(&["train", "missing.toml"], dir.path());
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("missing.toml"));
    let out = waymaker(&["train", "--bogus-flag"], dir.path());
    assert_eq!(out.status.code(), Some(2));
}

#[test]
fn sigint_during_training_leaves_a_loadable_checkpoint() {
    let dir = tempfile::tempdir().unwrap();
    let cfg = write_config(dir.path(), "point.toml", POINT);
    let mut child = Command::new(BIN)
        .args([
            "train",
            &cfg,
            "--quiet",
            "--out",
            "run",
            "--total-env-steps",
            "100000000",
        ])
        .current_dir(dir.path())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    // Wait until training is under way.
    let episodes = dir.path().join("run/episodes.jsonl");
    let t0 = std::time::Instant::now();
    while !episodes.exists() && t0.elapsed().as_secs() < 60 {
        std::thread::sleep(std::time::Duration::from_millis(50));
    }
    std::thread::sleep(std::time::Duration::from_millis(300));
    let kill = Command::new("kill")
        .args(["-INT", &child.id().to_string()])
        .status()
        .unwrap();
    assert!(kill.success());
    let status = child.wait().unwrap();
    assert!(status.success(), "{status}");
    let state: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(dir.path().join("run/checkpoint/state.json")).unwrap(),
    )
    .unwrap();
    assert!(!state["finished"].as_bool().unwrap());
    let steps = state["counters"]["env_steps"].as_u64().unwrap();
    assert!(steps > 0);
    assert_eq!(
        rows(&episodes).len() as u64,
        state["episode_rows"].as_u64().unwrap()
    );
    // The checkpoint loads: evaluation and resume both work from it.
    succeeds(&["eval", "run", "--episodes", "2"], dir.path());
    let more = (steps + 500).to_string();
    succeeds(
        &[
            "train",
            "--quiet",
            "--resume",
            "run",
            "--total-env-steps",
            &more,
        ],
        dir.path(),
    );
}

#[test]
fn every_preset_parses_and_builds() {
    let out = Command::new(BIN).args(["config", "list"]).output().unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let listing = String::from_utf8_lossy(&out.stdout);
    for task in ["pusher-4obs", "pusher-2obs", "reacher-4obs"] {
        for kind in ["mp-sac", "sac"] {
            let name = format!("{task}-{kind}");
            assert!(listing.contains(&name), "{listing}");
            let show = Command::new(BIN)
                .args(["config", "show", &name])
                .output()
                .unwrap();
            assert!(String::from_utf8_lossy(&show.stdout).contains(&format!("name = \"{name}\"")));
        }
    }
    let check = Command::new(BIN)
        .args(["config", "check"])
        .output()
        .unwrap();
    assert!(
        check.status.success(),
        "{}",
        String::from_utf8_lossy(&check.stderr)
    );
    assert!(listing.contains("pusher-4obs-sac-large"), "{listing}");
    // Every file of configs/ is a preset, and every preset checks.
    let files = std::fs::read_dir(concat!(env!("CARGO_MANIFEST_DIR"), "/../configs"))
        .unwrap()
        .filter(|e| {
            e.as_ref()
                .unwrap()
                .path()
                .extension()
                .is_some_and(|x| x == "toml")
        })
        .count();
    assert_eq!(
        String::from_utf8_lossy(&check.stdout)
            .matches("ok ")
            .count(),
        files
    );
}

#[test]
fn compare_trains_every_config_and_seed_and_plots_them() {
    let dir = tempfile::tempdir().unwrap();
    let a = write_config(
        dir.path(),
        "a.toml",
        &POINT.replace("name = \"point\"", "name = \"a\""),
    );
    let b = write_config(
        dir.path(),
        "b.toml",
        &POINT.replace("name = \"point\"", "name = \"b\"").replace(
            "type = \"norm_threshold\"\neta = 0.1",
            "type = \"never_plan\"",
        ),
    );
    let out = succeeds(
        &[
            "compare",
            &a,
            &b,
            "--seeds",
            "2",
            "--out",
            "cmp",
            "--total-env-steps",
            "600",
        ],
        dir.path(),
    );
    let cmp = dir.path().join("cmp");
    for run in ["a/0", "a/1", "b/0", "b/1"] {
        assert!(
            cmp.join(run).join("checkpoint/state.json").exists(),
            "{run}"
        );
    }
    for f in ["compare.png", "compare.svg", "compare.md"] {
        assert!(cmp.join(f).exists(), "{f}");
    }
    let table = String::from_utf8_lossy(&out.stdout);
    assert!(
        table.contains("| a | 2 |") && table.contains("| b | 2 |"),
        "{table}"
    );
    // The planner-augmented config gets a planner-share curve.
    assert!(cmp.join("compare-planner-share.png").exists());

    // The same figures and table from the run directories alone, as from
    // committed results: only the CSV files are kept.
    let kept = dir.path().join("results/cmp");
    for run in ["a/0", "a/1", "b/0", "b/1"] {
        std::fs::create_dir_all(kept.join(run)).unwrap();
        for f in ["eval.csv", "episodes.csv"] {
            std::fs::copy(cmp.join(run).join(f), kept.join(run).join(f)).unwrap();
        }
    }
    let out = succeeds(
        &[
            "compare",
            "--from",
            "results/cmp",
            "--out",
            "figs",
            "--stem",
            "fig3",
        ],
        dir.path(),
    );
    assert_eq!(String::from_utf8_lossy(&out.stdout), table);
    for f in ["fig3.png", "fig3.svg", "fig3.md", "fig3-planner-share.svg"] {
        assert!(dir.path().join("figs").join(f).exists(), "{f}");
    }
    // Names after --from pick configs.
    let out = waymaker(
        &[
            "compare",
            "--from",
            "results/cmp",
            "a",
            "--out",
            "figs",
            "--stem",
            "only-a",
        ],
        dir.path(),
    );
    let only_a = String::from_utf8_lossy(&out.stdout);
    assert!(
        only_a.contains("| a |") && !only_a.contains("| b |"),
        "{only_a}"
    );
    // --seeds after --from keeps the seed directories 0 to N-1.
    let out = succeeds(
        &[
            "compare",
            "--from",
            "results/cmp",
            "--seeds",
            "1",
            "--out",
            "figs",
            "--stem",
            "seed-0",
        ],
        dir.path(),
    );
    let seed_0 = String::from_utf8_lossy(&out.stdout);
    assert!(
        seed_0.contains("| a | 1 |") && seed_0.contains("| b | 1 |"),
        "{seed_0}"
    );
    assert!(table.contains("| a | 2 |"), "{table}");
    let out = waymaker(&["compare", "--from", "nowhere"], dir.path());
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("nowhere"));
}

#[test]
fn explore_and_render_draw_runs() {
    let dir = tempfile::tempdir().unwrap();
    let cfg = write_config(dir.path(), "point.toml", POINT);
    assert!(
        waymaker(&["train", &cfg, "--quiet", "--out", "p"], dir.path())
            .status
            .success()
    );
    let out = succeeds(
        &["explore", "p", "p", "--steps", "1000", "--out", "ex"],
        dir.path(),
    );
    assert!(dir.path().join("ex.png").exists() && dir.path().join("ex.svg").exists());
    // One coverage line per run; the same run twice covers the same cells.
    let stdout = String::from_utf8_lossy(&out.stdout);
    let lines: Vec<serde_json::Value> = stdout
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    assert_eq!(lines.len(), 2);
    let cells = lines[0]["cells_visited"].as_u64().unwrap();
    assert!(cells > 0 && lines[1]["cells_visited"].as_u64() == Some(cells));
    let out = waymaker(&["explore", "p", "--cell", "0"], dir.path());
    assert_eq!(out.status.code(), Some(2));
    // The cell counts stand in for the trace, at the same coverage.
    std::fs::create_dir_all(dir.path().join("kept/p")).unwrap();
    succeeds(
        &[
            "explore",
            "p",
            "--steps",
            "1000",
            "--out",
            "ex2",
            "--cells-to",
            "kept/p/end_effector_cells.csv",
        ],
        dir.path(),
    );
    let out = succeeds(
        &["explore", "kept/p", "--steps", "1000", "--out", "ex3"],
        dir.path(),
    );
    let line: serde_json::Value =
        serde_json::from_str(String::from_utf8_lossy(&out.stdout).trim()).unwrap();
    assert_eq!(line["cells_visited"].as_u64(), Some(cells));
    let out = waymaker(&["explore", "kept/p", "--steps", "500"], dir.path());
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("--steps"));
    // The point robot has no renderer: a clear error, exit code 2.
    let out = waymaker(&["render", "p"], dir.path());
    assert_eq!(out.status.code(), Some(2));
    // A rapier task renders a filmstrip.
    succeeds(
        &[
            "train",
            "reacher-4obs-sac",
            "--quiet",
            "--out",
            "r",
            "--total-env-steps",
            "400",
        ],
        dir.path(),
    );
    let out = waymaker(&["render", "r", "--successful", "0"], dir.path());
    assert_eq!(out.status.code(), Some(2));
    succeeds(
        &["render", "r", "--frames", "4", "--out", "film"],
        dir.path(),
    );
    for f in [
        "filmstrip.png",
        "filmstrip.svg",
        "episode.png",
        "episode.svg",
    ] {
        assert!(dir.path().join("film").join(f).exists(), "{f}");
        assert!(!dir.path().join("r").join(f).exists(), "{f} in the run dir");
    }
    // The exported policy (a small fraction of the checkpoint) renders the
    // same episode, and evaluates, without the run's checkpoint.
    succeeds(&["export-policy", "r", "kept/r"], dir.path());
    let size = |d: &str| -> u64 {
        std::fs::read_dir(dir.path().join(d))
            .unwrap()
            .map(|e| e.unwrap().metadata().unwrap().len())
            .sum()
    };
    assert!(size("kept/r/policy/agent") * 5 < size("r/checkpoint/agent"));
    assert!(!dir.path().join("kept/r/checkpoint").exists());
    for mode in ["stochastic", "deterministic"] {
        for (run, out) in [("r", "film-r"), ("kept/r", "film-kept")] {
            succeeds(
                &["render", run, "--mode", mode, "--frames", "4", "--out", out],
                dir.path(),
            );
        }
        let svg = |d: &str| std::fs::read(dir.path().join(d).join("episode.svg")).unwrap();
        assert!(svg("film-r") == svg("film-kept"), "{mode}");
    }
    succeeds(&["eval", "kept/r", "--episodes", "2"], dir.path());
}

/// Every file under `dir` (recursively), by relative path, with its bytes.
fn snapshot(dir: &Path) -> std::collections::BTreeMap<std::path::PathBuf, Vec<u8>> {
    let mut out = std::collections::BTreeMap::new();
    let mut pending = vec![dir.to_path_buf()];
    while let Some(d) = pending.pop() {
        for entry in std::fs::read_dir(&d).unwrap() {
            let p = entry.unwrap().path();
            if p.is_dir() {
                pending.push(p);
            } else {
                let rel = p.strip_prefix(dir).unwrap().to_path_buf();
                out.insert(rel, std::fs::read(&p).unwrap());
            }
        }
    }
    out
}

/// Trains the point robot into `dir/run` and returns the run directory.
fn train_point(dir: &Path) -> std::path::PathBuf {
    let cfg = write_config(dir, "point.toml", POINT);
    succeeds(&["train", &cfg, "--quiet", "--out", "run"], dir);
    let run = dir.join("run");
    assert!(
        run.join("checkpoint/manifest.json").exists(),
        "the trainer writes checkpoint/manifest.json"
    );
    run
}

#[test]
fn eval_and_render_leave_every_file_of_a_live_run_byte_identical() {
    let dir = tempfile::tempdir().unwrap();
    let run = train_point(dir.path());
    // Emulate a run that is still training: rows written after the last
    // checkpoint, which `train --resume` would drop but `eval` must keep.
    for name in [
        "episodes.csv",
        "episodes.jsonl",
        "eval.csv",
        "eval.jsonl",
        "end_effector.csv",
    ] {
        let p = run.join(name);
        let last = rows(&p).last().unwrap().clone();
        let mut f = std::fs::OpenOptions::new().append(true).open(&p).unwrap();
        std::io::Write::write_all(&mut f, format!("{last}\n").as_bytes()).unwrap();
    }
    let episodes_rows = rows(&run.join("episodes.csv")).len();
    let eval_rows = rows(&run.join("eval.csv")).len();
    let before = snapshot(&run);
    assert!(before.keys().any(|p| p.starts_with("checkpoint/agent")));

    let out = waymaker(&["eval", "run", "--episodes", "2"], dir.path());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{err}");
    let record: serde_json::Value =
        serde_json::from_str(String::from_utf8_lossy(&out.stdout).trim()).unwrap();
    assert!(record.to_string().contains("success_rate"), "{record}");
    assert_eq!(rows(&run.join("episodes.csv")).len(), episodes_rows);
    assert_eq!(rows(&run.join("eval.csv")).len(), eval_rows);
    let after = snapshot(&run);
    assert_eq!(
        before.keys().collect::<Vec<_>>(),
        after.keys().collect::<Vec<_>>(),
        "eval added or removed files"
    );
    for (path, bytes) in &before {
        assert!(after[path] == *bytes, "eval changed {}", path.display());
    }

    // `render` reads the run the same way; the point robot has no renderer,
    // so it fails (exit code 2) and must leave the run as it was too.
    let out = waymaker(&["render", "run"], dir.path());
    assert_eq!(
        out.status.code(),
        Some(2),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(snapshot(&run) == before, "render changed the run directory");
}

#[test]
fn eval_refuses_a_corrupted_checkpoint_naming_the_file() {
    let dir = tempfile::tempdir().unwrap();
    let run = train_point(dir.path());
    let ckpt = run.join("checkpoint");
    let agent_file = {
        let mut files: Vec<_> = std::fs::read_dir(ckpt.join("agent"))
            .unwrap()
            .map(|e| e.unwrap().path())
            .filter(|p| p.is_file())
            .collect();
        files.sort();
        files.into_iter().next().expect("the agent wrote a file")
    };
    let state_file = ckpt.join("state.json");
    let run_before = snapshot(&run);
    let eval = || waymaker(&["eval", "run", "--episodes", "2"], dir.path());
    let refused = |what: &str, needle: &str| {
        let out = eval();
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{what}: {err}");
        assert!(!err.contains("panicked"), "{what}: {err}");
        assert_eq!(err.trim().lines().count(), 1, "{what}: {err}");
        assert!(err.contains(needle), "{what}: expected {needle:?} in {err}");
    };
    // Intact, it loads.
    assert!(eval().status.success());

    for file in [&agent_file, &state_file] {
        let name = file.file_name().unwrap().to_string_lossy().into_owned();
        let original = std::fs::read(file).unwrap();
        // One flipped bit anywhere: never loaded silently.
        let n = original.len();
        for (k, i) in [0, 1, n / 7, n / 3, n / 2, 2 * n / 3, n - 2, n - 1]
            .into_iter()
            .enumerate()
        {
            let mut bytes = original.clone();
            bytes[i] ^= 1 << (k % 8);
            std::fs::write(file, &bytes).unwrap();
            refused(&format!("{name}: bit {} of byte {i}", k % 8), &name);
        }
        // Truncated.
        std::fs::write(file, &original[..n - 1]).unwrap();
        refused(&format!("{name} truncated"), &name);
        // Deleted.
        std::fs::remove_file(file).unwrap();
        refused(&format!("{name} deleted"), &name);
        std::fs::write(file, &original).unwrap();
        assert!(eval().status.success(), "{name} restored");
    }
    // An extra file in the checkpoint.
    let extra = ckpt.join("agent/stray.bin");
    std::fs::write(&extra, b"x").unwrap();
    refused("extra file", "stray.bin");
    std::fs::remove_file(&extra).unwrap();
    // A missing manifest (a checkpoint from before checksums).
    let manifest = ckpt.join("manifest.json");
    let original = std::fs::read(&manifest).unwrap();
    std::fs::remove_file(&manifest).unwrap();
    refused("no manifest", "manifest.json");
    std::fs::write(&manifest, &original).unwrap();
    // After all that, the run is as it was and loads again.
    assert!(snapshot(&run) == run_before);
    assert!(eval().status.success());
}

#[test]
fn inspect_summarizes_a_run_without_changing_it() {
    let dir = tempfile::tempdir().unwrap();
    let run = train_point(dir.path());
    let before = snapshot(&run);
    let out = succeeds(
        &["inspect", "run", "--block", "200", "--out", "fig"],
        dir.path(),
    );
    let text = String::from_utf8_lossy(&out.stdout);
    for key in [
        "policy interactions",
        "planner share of actions",
        "failed: invalid goal",
        "mean H of planner actions",
        "updates per env step",
        "env steps / s",
        "## H of successful planner actions",
        "## Over training",
        "| updates / env step | env steps / s |",
        "## Where training episodes end",
        "| goal_distance |",
        "## How training episodes end",
        "| succeeded | failed | failed, goal_distance unchanged |",
    ] {
        assert!(text.contains(key), "missing {key:?} in\n{text}");
    }
    assert!(dir.path().join("fig.png").exists() && dir.path().join("fig.svg").exists());
    assert_eq!(snapshot(&run), before, "inspect must not change the run");
    // JSON: the planner counts add up to the planner actions.
    let out = waymaker(&["inspect", "run", "--json", "--out", "fig"], dir.path());
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let p = &v["totals"]["planner"];
    let sum: u64 = [
        "straight_line",
        "sampling_planner",
        "failed_invalid_start",
        "failed_invalid_goal",
        "failed_timeout",
        "failed_no_solution",
    ]
    .iter()
    .map(|k| p[k].as_u64().unwrap())
    .sum();
    assert_eq!(sum, p["planner_actions"].as_u64().unwrap(), "{p}");
    // An episode that left a task metric unchanged is among the failures.
    let t = &v["totals"];
    let failed = t["episodes"].as_u64().unwrap() - t["successes"].as_u64().unwrap();
    let unchanged = t["failed_unchanged"]["goal_distance"].as_u64().unwrap();
    assert!(unchanged <= failed, "{t}");
    // A published run (CSV files only, as scripts/publish-run.sh keeps
    // them) gives the same summary.
    let published = dir.path().join("published");
    std::fs::create_dir(&published).unwrap();
    for f in ["episodes.csv", "eval.csv", "config.toml"] {
        std::fs::copy(run.join(f), published.join(f)).unwrap();
    }
    let again = waymaker(
        &["inspect", "published", "--json", "--out", "fig2"],
        dir.path(),
    );
    assert!(
        again.status.success(),
        "{}",
        String::from_utf8_lossy(&again.stderr)
    );
    let w: serde_json::Value = serde_json::from_slice(&again.stdout).unwrap();
    assert_eq!(w["totals"], v["totals"]);
    // Not a run directory: a clear error.
    let out = waymaker(&["inspect", "nowhere"], dir.path());
    assert_eq!(out.status.code(), Some(2));
}

/// A reader that closes the pipe early (`waymaker config show X | head -1`)
/// ends the tool quietly, as it ends any Unix tool: no panic message.
#[cfg(unix)]
#[test]
fn a_closed_output_pipe_ends_the_tool_without_a_panic() {
    use std::process::Stdio;
    let mut child = Command::new(BIN)
        .args(["config", "show", "pusher-4obs-mp-sac"])
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    // Close the read end before the tool has written anything.
    drop(child.stdout.take());
    let out = child.wait_with_output().unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(!stderr.contains("panicked"), "{stderr}");
}
