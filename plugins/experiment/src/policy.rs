//! Loading a run's trained policy without touching the run: what `eval` and
//! `render` need, safe to use on a run that is still training; and
//! exporting it as a small directory that can be committed beside the run's
//! results and loaded the same way.

use std::path::{Path, PathBuf};

use crate::checkpoint_manifest::replace_with_manifest;
use crate::{verify_manifest, ExperimentConfig, RunState, MANIFEST_FILE};
use waymaker::io::recover_dir;
use waymaker::rng::derive_seed;
use waymaker::{Agent, AugmentedEnv, Error, Result};

/// Seed stream of the agent, derived from the run seed (shared with the
/// trainer, so that a loaded agent is built exactly as the training one).
pub(crate) const AGENT_STREAM: u64 = 0x0061_6765_6e74;

/// Attempts at loading when a live run replaces its checkpoint meanwhile.
const ATTEMPTS: usize = 3;

/// The directory, inside a run or results directory, of a policy written by
/// [`export_policy`]: the agent's `save_policy` files under `agent/`, the
/// run state and a manifest, laid out as a checkpoint.
pub const POLICY_DIR: &str = "policy";

/// A run's configuration, checkpointed state and agent, loaded read-only by
/// [`load_policy`].
pub struct LoadedPolicy {
    config: ExperimentConfig,
    state: RunState,
    agent: Box<dyn Agent>,
    checkpoint_dir: PathBuf,
}

impl std::fmt::Debug for LoadedPolicy {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("LoadedPolicy")
            .field("config", &self.config)
            .field("state", &self.state)
            .field("agent", &self.agent.name())
            .field("checkpoint_dir", &self.checkpoint_dir)
            .finish()
    }
}

impl LoadedPolicy {
    /// The run's configuration (its `config.toml`).
    pub fn config(&self) -> &ExperimentConfig {
        &self.config
    }

    /// The run state stored with the checkpoint.
    pub fn state(&self) -> &RunState {
        &self.state
    }

    /// The agent, restored from the checkpoint.
    pub fn agent_mut(&mut self) -> &mut dyn Agent {
        self.agent.as_mut()
    }

    /// A fresh environment built from the run's configuration.
    pub fn build_env(&self) -> Result<AugmentedEnv> {
        self.config.build_env()
    }

    /// The checkpoint directory the agent was loaded from (`checkpoint/`, or
    /// `checkpoint.old/` left by an interrupted checkpoint replacement).
    pub fn checkpoint_dir(&self) -> &Path {
        &self.checkpoint_dir
    }
}

/// Loads the policy of the run in `run_dir` from its last checkpoint, or,
/// in a directory without one, from the policy [`export_policy`] wrote into
/// its `policy/`, without writing, truncating or removing anything in
/// `run_dir` (unlike [`Trainer::resume`](crate::Trainer::resume),
/// which drops metric rows written after the checkpoint).
///
/// The checkpoint's files are verified against its `manifest.json` before
/// anything is read from them, so a damaged checkpoint is refused with an
/// [`Error::Checkpoint`] naming the file. When a run that is still training
/// replaces its checkpoint while it is being loaded, loading starts again
/// from the new one.
pub fn load_policy(run_dir: &Path) -> Result<LoadedPolicy> {
    let config = ExperimentConfig::from_file(&run_dir.join("config.toml"))?;
    let mut attempt = 1;
    loop {
        let (ckpt, part) = match recover_dir(&run_dir.join("checkpoint")) {
            Some(ckpt) => (ckpt, Part::Everything),
            None => match recover_dir(&run_dir.join(POLICY_DIR)) {
                Some(policy) => (policy, Part::Policy),
                None => {
                    return Err(Error::Checkpoint {
                        path: run_dir.join("checkpoint"),
                        message: "no checkpoint to load the policy from; expected a directory \
                                  written by `waymaker train` (or a `policy/` written by \
                                  `waymaker export-policy`)"
                            .into(),
                    })
                }
            },
        };
        let manifest_before = std::fs::read(ckpt.join(MANIFEST_FILE)).ok();
        let loaded = load_from(&config, &ckpt, part);
        // Checkpoint directories are never modified in place, only replaced;
        // an unchanged manifest (which holds the digest of every file) means
        // that everything read belongs to the verified checkpoint.
        let manifest_after = std::fs::read(ckpt.join(MANIFEST_FILE)).ok();
        let replaced = manifest_before.is_none() || manifest_before != manifest_after;
        match loaded {
            Ok((state, agent)) if !replaced => {
                return Ok(LoadedPolicy {
                    config,
                    state,
                    agent,
                    checkpoint_dir: ckpt,
                })
            }
            Err(e) if !replaced || attempt >= ATTEMPTS => return Err(e),
            Ok(_) if attempt >= ATTEMPTS => {
                return Err(Error::Checkpoint {
                    path: ckpt,
                    message: format!(
                        "replaced while it was being loaded, {ATTEMPTS} times in a row; \
                         expected a checkpoint that stays in place for a moment (try again)"
                    ),
                })
            }
            _ => attempt += 1,
        }
    }
}

/// What a directory laid out as a checkpoint holds of the agent.
#[derive(Clone, Copy)]
enum Part {
    /// The whole agent ([`Agent::save`]).
    Everything,
    /// What acting needs ([`Agent::save_policy`]).
    Policy,
}

/// Verifies the checkpoint (or exported policy) `ckpt`, then reads its run
/// state and agent.
fn load_from(
    config: &ExperimentConfig,
    ckpt: &Path,
    part: Part,
) -> Result<(RunState, Box<dyn Agent>)> {
    verify_manifest(ckpt)?;
    let state = RunState::load(ckpt)?;
    let env = config.build_env()?;
    let mut agent = config.build_agent(&env, derive_seed(state.seed, AGENT_STREAM))?;
    match part {
        Part::Everything => agent.load(&ckpt.join("agent"))?,
        Part::Policy => agent.load_policy(&ckpt.join("agent"))?,
    }
    Ok((state, agent))
}

/// Writes the policy of the run in `run_dir` (from its last checkpoint,
/// read-only as [`load_policy`] reads it) into `dest/policy/`, with the
/// run's `config.toml` beside it unless `dest` is the run directory itself:
/// a directory that [`load_policy`], and so `eval` and `render`, accept in
/// place of the run. The policy holds only what acting needs (for SAC the
/// actor and the temperature, a few hundred kilobytes, where a checkpoint
/// with its replay buffer takes tens of megabytes). Returns the policy
/// directory.
pub fn export_policy(run_dir: &Path, dest: &Path) -> Result<PathBuf> {
    let policy = load_policy(run_dir)?;
    let config = run_dir.join("config.toml");
    let same_dir = match (run_dir.canonicalize(), dest.canonicalize()) {
        (Ok(a), Ok(b)) => a == b,
        _ => false,
    };
    let config = if same_dir {
        None
    } else {
        Some(std::fs::read(&config).map_err(|e| Error::io(&config, e))?)
    };
    write_policy_dir(
        policy.agent.as_ref(),
        &policy.state,
        config.as_deref(),
        dest,
    )
}

/// Writes `dest/policy/` (the agent's [`Agent::save_policy`] files under
/// `agent/`, the run state and a manifest, staged and then moved into
/// place) and, when given, `dest/config.toml`; returns the policy
/// directory.
pub(crate) fn write_policy_dir(
    agent: &dyn Agent,
    state: &RunState,
    config_toml: Option<&[u8]>,
    dest: &Path,
) -> Result<PathBuf> {
    std::fs::create_dir_all(dest).map_err(|e| Error::io(dest, e))?;
    if let Some(bytes) = config_toml {
        waymaker::io::write_atomic(&dest.join("config.toml"), bytes)?;
    }
    let out = dest.join(POLICY_DIR);
    replace_with_manifest(
        &dest.join(format!(".{POLICY_DIR}.staged")),
        &out,
        |staged| {
            agent.save_policy(&staged.join("agent"))?;
            state.save(staged)
        },
    )?;
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::write_manifest;

    const CONFIG: &str = r#"
name = "point"
seeds = [5]
[task]
type = "point-robot"
horizon = 30
[action_space]
router = { type = "never_plan" }
[agent]
type = "random"
[schedule]
total_env_steps = 200
"#;

    /// A run directory as the trainer writes it: config, metrics and a
    /// checkpoint with a manifest.
    fn run_dir() -> tempfile::TempDir {
        let dir = tempfile::tempdir().unwrap();
        std::fs::write(dir.path().join("config.toml"), CONFIG).unwrap();
        std::fs::write(dir.path().join("episodes.csv"), "episode\n0\n1\n2\n").unwrap();
        let config = ExperimentConfig::from_toml_str(CONFIG, "test.toml").unwrap();
        let env = config.build_env().unwrap();
        let state = RunState {
            seed: 5,
            episode_rows: 1,
            ..RunState::default()
        };
        let agent = config
            .build_agent(&env, derive_seed(state.seed, AGENT_STREAM))
            .unwrap();
        let ckpt = dir.path().join("checkpoint");
        std::fs::create_dir_all(ckpt.join("agent")).unwrap();
        agent.save(&ckpt.join("agent")).unwrap();
        state.save(&ckpt).unwrap();
        write_manifest(&ckpt).unwrap();
        dir
    }

    fn snapshot(dir: &Path) -> Vec<(PathBuf, Vec<u8>)> {
        let mut out = Vec::new();
        let mut pending = vec![dir.to_path_buf()];
        while let Some(d) = pending.pop() {
            for e in std::fs::read_dir(d).unwrap() {
                let p = e.unwrap().path();
                if p.is_dir() {
                    pending.push(p);
                } else {
                    out.push((p.clone(), std::fs::read(&p).unwrap()));
                }
            }
        }
        out.sort();
        out
    }

    #[test]
    fn loading_changes_nothing_in_the_run_directory() {
        let dir = run_dir();
        let before = snapshot(dir.path());
        let mut policy = load_policy(dir.path()).unwrap();
        assert_eq!(policy.state().seed, 5);
        assert_eq!(policy.config().name, "point");
        assert_eq!(policy.agent_mut().name(), "random");
        assert_eq!(policy.checkpoint_dir(), dir.path().join("checkpoint"));
        let mut env = policy.build_env().unwrap();
        let obs = env.reset(1);
        let action = policy.agent_mut().act(&obs, false).unwrap();
        env.step(&action).unwrap();
        assert_eq!(snapshot(dir.path()), before);
    }

    #[test]
    fn the_agent_is_restored_from_the_checkpoint() {
        let dir = run_dir();
        let mut a = load_policy(dir.path()).unwrap();
        let mut b = load_policy(dir.path()).unwrap();
        let obs = vec![0.0; 8];
        assert_eq!(
            a.agent_mut().act(&obs, false).unwrap(),
            b.agent_mut().act(&obs, false).unwrap()
        );
    }

    #[test]
    fn an_interrupted_checkpoint_replacement_is_recovered_read_only() {
        let dir = run_dir();
        std::fs::rename(
            dir.path().join("checkpoint"),
            dir.path().join("checkpoint.old"),
        )
        .unwrap();
        let before = snapshot(dir.path());
        let policy = load_policy(dir.path()).unwrap();
        assert_eq!(policy.checkpoint_dir(), dir.path().join("checkpoint.old"));
        assert_eq!(snapshot(dir.path()), before);
    }

    #[test]
    fn a_corrupted_checkpoint_is_refused_naming_the_file() {
        let dir = run_dir();
        let p = dir.path().join("checkpoint/agent/random_agent.json");
        let mut bytes = std::fs::read(&p).unwrap();
        bytes[3] ^= 0x04;
        std::fs::write(&p, &bytes).unwrap();
        match load_policy(dir.path()).unwrap_err() {
            Error::Checkpoint { path, .. } => assert_eq!(path, p),
            other => panic!("expected a checkpoint error, got {other}"),
        }
    }

    #[test]
    fn a_checkpoint_without_manifest_is_refused() {
        let dir = run_dir();
        std::fs::remove_file(dir.path().join("checkpoint").join(MANIFEST_FILE)).unwrap();
        let err = load_policy(dir.path()).unwrap_err().to_string();
        assert!(
            err.contains("manifest.json") && err.contains("predates"),
            "{err}"
        );
    }

    #[test]
    fn an_exported_policy_loads_in_place_of_the_run() {
        let dir = run_dir();
        let before = snapshot(dir.path());
        let dest = tempfile::tempdir().unwrap();
        let out = export_policy(dir.path(), dest.path()).unwrap();
        assert_eq!(out, dest.path().join(POLICY_DIR));
        assert_eq!(snapshot(dir.path()), before, "the run is only read");
        assert!(!dest.path().join("checkpoint").exists());
        let mut exported = load_policy(dest.path()).unwrap();
        let mut original = load_policy(dir.path()).unwrap();
        assert_eq!(exported.state(), original.state());
        assert_eq!(exported.checkpoint_dir(), out);
        let obs = vec![0.0; 8];
        assert_eq!(
            exported.agent_mut().act(&obs, true).unwrap(),
            original.agent_mut().act(&obs, true).unwrap()
        );
        // A damaged export is refused as a damaged checkpoint is.
        let p = out.join("agent/random_agent.json");
        let mut bytes = std::fs::read(&p).unwrap();
        bytes[2] ^= 0x01;
        std::fs::write(&p, &bytes).unwrap();
        assert!(matches!(
            load_policy(dest.path()).unwrap_err(),
            Error::Checkpoint { .. }
        ));
    }

    #[test]
    fn a_run_without_checkpoint_is_an_error() {
        let dir = run_dir();
        std::fs::remove_dir_all(dir.path().join("checkpoint")).unwrap();
        let err = load_policy(dir.path()).unwrap_err();
        assert!(matches!(err, Error::Checkpoint { .. }), "{err}");
        let err = load_policy(&dir.path().join("missing")).unwrap_err();
        assert!(err.to_string().contains("config.toml"), "{err}");
    }
}
