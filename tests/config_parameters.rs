//! The semi-MDP's parameters are written once: the planner threshold is the
//! piecewise map's `eta`, the discount is `[env] gamma`, and a config that
//! repeats either with another value is refused with an error that says
//! what to write instead. Configs written before (every committed run's
//! `config.toml`) still load.

use std::path::{Path, PathBuf};

use waymaker::Error;
use waymaker_experiment::ExperimentConfig;
// Link the plugins so that their typetag registrations are present.
use waymaker_planners as _;
use waymaker_rapier as _;
use waymaker_sac as _;
use waymaker_timing as _;

fn repo(path: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("..").join(path)
}

fn preset_text(name: &str) -> String {
    std::fs::read_to_string(repo(&format!("configs/{name}.toml"))).unwrap()
}

/// The config error of `text`, from parsing or from building the agent.
fn config_error(text: &str) -> String {
    let err = match ExperimentConfig::from_toml_str(text, "edited.toml") {
        Err(e) => e,
        Ok(config) => {
            let env = config.build_env().unwrap();
            match config.build_agent(&env, 0) {
                Err(e) => e,
                Ok(_) => panic!("the config should be refused"),
            }
        }
    };
    assert!(matches!(err, Error::Config { .. }), "{err}");
    err.to_string()
}

fn toml_files(dir: &Path, out: &mut Vec<PathBuf>) {
    for entry in std::fs::read_dir(dir).unwrap() {
        let path = entry.unwrap().path();
        if path.is_dir() {
            toml_files(&path, out);
        } else if path.file_name().is_some_and(|n| n == "config.toml") {
            out.push(path);
        }
    }
}

#[test]
fn every_committed_run_config_still_loads_and_builds() {
    let mut files = Vec::new();
    toml_files(&repo("docs/results"), &mut files);
    assert!(files.len() >= 5, "{files:?}");
    for path in files {
        let config = ExperimentConfig::from_file(&path)
            .unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        let env = config.build_env().unwrap();
        config
            .build_agent(&env, 0)
            .unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    }
}

#[test]
fn the_planner_threshold_is_the_piecewise_maps_eta() {
    let text = preset_text("pusher-4obs-mp-sac");
    assert!(!text.contains("[action_space.router]\ntype = \"norm_threshold\"\neta"));
    let env = ExperimentConfig::from_toml_str(&text, "preset.toml")
        .unwrap()
        .build_env()
        .unwrap();
    let dof = env.simulator().dof();
    // Just above the map's eta (0.1 rad on one joint) is a planner goal.
    let mut d = vec![0.0; dof];
    d[1] = 0.1001;
    let space = env.action_space();
    let action = space.mapping().to_action(&d);
    assert_eq!(space.route(&action, &d), waymaker::Route::Plan);
    d[1] = 0.0999;
    let action = space.mapping().to_action(&d);
    assert_eq!(space.route(&action, &d), waymaker::Route::Direct);

    let agreeing = text.replace(
        "[action_space.router]\ntype = \"norm_threshold\"\n",
        "[action_space.router]\ntype = \"norm_threshold\"\neta = 0.1\n",
    );
    ExperimentConfig::from_toml_str(&agreeing, "old.toml").unwrap();
    let contradicting = text.replace(
        "[action_space.router]\ntype = \"norm_threshold\"\n",
        "[action_space.router]\ntype = \"norm_threshold\"\neta = 0.2\n",
    );
    let err = config_error(&contradicting);
    assert!(
        err.contains("router.eta") && err.contains("remove router.eta"),
        "{err}"
    );
}

#[test]
fn routers_that_ignore_the_piecewise_eta_are_refused() {
    let text = preset_text("pusher-4obs-mp-sac");
    for router in [
        "type = \"gated\"\nthreshold = 0.0",
        "type = \"always_plan\"",
        "type = \"never_plan\"",
    ] {
        let edited = text.replace(
            "[action_space.router]\ntype = \"norm_threshold\"\n",
            &format!("[action_space.router]\n{router}\n"),
        );
        let err = config_error(&edited);
        assert!(
            err.contains("action_space.mapping.type") && err.contains("linear"),
            "{router}: {err}"
        );
    }
}

#[test]
fn the_discount_is_written_once_in_env() {
    let text = preset_text("pusher-4obs-mp-sac");
    assert_eq!(text.matches("gamma").count(), 1, "only [env] gamma");
    for (table, line) in [
        ("[agent]\n", "gamma = 0.95\n"),
        ("[trajectory_reuse]\n", "gamma = 0.95\n"),
    ] {
        let edited = text.replace(table, &format!("{table}{line}"));
        let field = format!("{}.gamma", table.trim_matches(['[', ']', '\n']));
        let err = config_error(&edited);
        assert!(
            err.contains(&field) && err.contains("env.gamma") && err.contains("remove"),
            "{field}: {err}"
        );
        // The same value as [env] is what configs written before said: it loads.
        let agreeing = text.replace(table, &format!("{table}gamma = 0.99\n"));
        let config = ExperimentConfig::from_toml_str(&agreeing, "old.toml").unwrap();
        let env = config.build_env().unwrap();
        config.build_agent(&env, 0).unwrap();
    }
    // The resolved config of the preset holds the discount once.
    let resolved = ExperimentConfig::from_toml_str(&text, "preset.toml")
        .unwrap()
        .to_toml_string()
        .unwrap();
    assert_eq!(resolved.matches("gamma").count(), 1, "{resolved}");
}

#[test]
fn a_bad_task_parameter_names_the_file_and_the_task_field() {
    // The task is checked when the file is read, not only when it is
    // built, so the error names the file, the table and the field.
    let text = preset_text("pusher-4obs-mp-sac").replace(
        "type = \"pusher-4obs\"",
        "type = \"pusher-4obs\"\nhorizon = 0",
    );
    let err = ExperimentConfig::from_toml_str(&text, "edited.toml").unwrap_err();
    assert!(matches!(err, Error::Config { .. }), "{err}");
    assert_eq!(err.to_string(), "edited.toml: task.horizon: expected >= 1");
    let text = preset_text("reacher-4obs-sac").replace(
        "type = \"reacher-4obs\"",
        "type = \"reacher-4obs\"\nsuccess_threshold = -1.0",
    );
    let err = config_error(&text);
    assert!(
        err.starts_with("edited.toml: task.success_threshold"),
        "{err}"
    );
}
