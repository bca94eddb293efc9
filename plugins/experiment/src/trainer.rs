//! The training loop (the paper's Algorithm 1 around an agent), with
//! checkpoints and exact resume.

use std::collections::VecDeque;
use std::path::{Path, PathBuf};
use std::time::Instant;

use rand::SeedableRng;

use super::checkpoint_manifest::replace_with_manifest;
use super::end_effector_trace::{truncate_trace, TraceWriter, TRACE_FILE};
use super::policy::{write_policy_dir, AGENT_STREAM};
use crate::{
    evaluate_both, reuse_transitions, task_metrics_of, verify_manifest, EpisodeRecord, EvalRecord,
    ExperimentConfig, MetricMeans, MetricsLog, PlannerUsage, RunState,
};
use waymaker::io::{recover_dir, write_atomic};
use waymaker::rng::derive_seed;
use waymaker::{Agent, AugmentedEnv, Error, Result, SeededRng, Transition};

/// Seed streams derived from the run seed (the agent's is shared with
/// [`load_policy`](super::load_policy)).
const REUSE_STREAM: u64 = 0x0072_6575_7365;
const EVAL_STREAM: u64 = 0x6576_616c_u64;
/// Episodes averaged in the progress figures.
const RECENT_EPISODES: usize = 20;

/// The directory of a run's policy snapshots (`schedule.policy_snapshot_interval`),
/// one `<env steps>/` directory each.
pub const POLICY_SNAPSHOTS_DIR: &str = "policies";

/// What the progress bar shows.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Progress {
    /// Env steps so far.
    pub env_steps: u64,
    /// Env steps the schedule asks for.
    pub total_env_steps: u64,
    /// Policy interactions so far.
    pub policy_interactions: u64,
    /// Finished episodes.
    pub episodes: u64,
    /// Mean return of the last episodes.
    pub mean_return: f64,
    /// Success rate of the last episodes.
    pub success_rate: f64,
    /// Fraction of actions routed to the planner in the last episodes.
    pub planner_ratio: f64,
    /// Env steps per wall-clock second in this session.
    pub env_steps_per_s: f64,
}

/// Hooks into the training loop (progress bars, logging, Ctrl-C).
pub trait TrainObserver {
    /// Called every few hundred env steps and at each episode end.
    fn on_progress(&mut self, _progress: &Progress) {}
    /// Called after each training episode.
    fn on_episode(&mut self, _record: &EpisodeRecord) {}
    /// Called after each evaluation.
    fn on_eval(&mut self, _record: &EvalRecord) {}
    /// Called after each checkpoint.
    fn on_checkpoint(&mut self, _dir: &Path) {}
    /// Polled at each episode boundary: when true, the trainer writes a
    /// checkpoint and returns.
    fn stop_requested(&self) -> bool {
        false
    }
}

impl TrainObserver for () {}

/// Runs one experiment seed in one run directory.
///
/// Layout of the run directory: `config.toml` (the resolved config),
/// `episodes.{csv,jsonl}`, `eval.{csv,jsonl}`, `end_effector.csv` (the
/// exploration trace), `checkpoint/` (`state.json` and `agent/`).
/// Checkpoints are taken at episode boundaries, so a resumed run continues
/// exactly as an uninterrupted one would.
pub struct Trainer {
    config: ExperimentConfig,
    run_dir: PathBuf,
    env: AugmentedEnv,
    eval_env: AugmentedEnv,
    agent: Box<dyn Agent>,
    state: RunState,
    episodes_log: MetricsLog,
    eval_log: MetricsLog,
    recent: VecDeque<EpisodeRecord>,
}

impl Trainer {
    /// Starts a fresh run of `config` with `seed` in `run_dir`. Fails when
    /// `run_dir` already holds a checkpoint (resume it instead).
    pub fn new(config: ExperimentConfig, seed: u64, run_dir: &Path) -> Result<Self> {
        if recover_dir(&run_dir.join("checkpoint")).is_some() {
            return Err(Error::InvalidInput(format!(
                "{} already holds a run; resume it with --resume {0}, or choose another --out",
                run_dir.display()
            )));
        }
        std::fs::create_dir_all(run_dir).map_err(|e| Error::io(run_dir, e))?;
        for stale in [
            "episodes.csv",
            "episodes.jsonl",
            "eval.csv",
            "eval.jsonl",
            TRACE_FILE,
        ] {
            let p = run_dir.join(stale);
            if p.exists() {
                std::fs::remove_file(&p).map_err(|e| Error::io(&p, e))?;
            }
        }
        write_atomic(
            &run_dir.join("config.toml"),
            config.to_toml_string()?.as_bytes(),
        )?;
        let env = config.build_env()?;
        let eval_env = config.build_env()?;
        let agent = config.build_agent(&env, derive_seed(seed, AGENT_STREAM))?;
        Ok(Self {
            state: RunState {
                seed,
                ..RunState::default()
            },
            episodes_log: MetricsLog::new(run_dir, "episodes"),
            eval_log: MetricsLog::new(run_dir, "eval"),
            run_dir: run_dir.to_path_buf(),
            config,
            env,
            eval_env,
            agent,
            recent: VecDeque::new(),
        })
    }

    /// Reopens the run in `run_dir` at its last checkpoint. Metric rows
    /// written after that checkpoint are dropped, so none is duplicated.
    pub fn resume(run_dir: &Path) -> Result<Self> {
        let config = ExperimentConfig::from_file(&run_dir.join("config.toml"))?;
        let ckpt = recover_dir(&run_dir.join("checkpoint")).ok_or_else(|| Error::Checkpoint {
            path: run_dir.join("checkpoint"),
            message: "no checkpoint to resume from".into(),
        })?;
        verify_manifest(&ckpt)?;
        let state = RunState::load(&ckpt)?;
        let mut env = config.build_env()?;
        env.set_counters(state.counters);
        let eval_env = config.build_env()?;
        let mut agent = config.build_agent(&env, derive_seed(state.seed, AGENT_STREAM))?;
        agent.load(&ckpt.join("agent"))?;
        let episodes_log = MetricsLog::new(run_dir, "episodes");
        let eval_log = MetricsLog::new(run_dir, "eval");
        episodes_log.truncate(state.episode_rows)?;
        eval_log.truncate(state.eval_rows)?;
        truncate_trace(&run_dir.join(TRACE_FILE), state.trace_rows)?;
        remove_snapshots_after(
            &run_dir.join(POLICY_SNAPSHOTS_DIR),
            state.counters.env_steps,
        )?;
        let recent: VecDeque<EpisodeRecord> = episodes_log
            .read::<EpisodeRecord>()?
            .into_iter()
            .rev()
            .take(RECENT_EPISODES)
            .rev()
            .collect();
        Ok(Self {
            config,
            run_dir: run_dir.to_path_buf(),
            env,
            eval_env,
            agent,
            state,
            episodes_log,
            eval_log,
            recent,
        })
    }

    /// The run state (counters, schedule positions).
    pub fn state(&self) -> &RunState {
        &self.state
    }

    /// The experiment config.
    pub fn config(&self) -> &ExperimentConfig {
        &self.config
    }

    /// The run directory.
    pub fn run_dir(&self) -> &Path {
        &self.run_dir
    }

    /// Changes the schedule's env-step budget (e.g. to extend a finished
    /// run) and rewrites the run's `config.toml`.
    pub fn set_total_env_steps(&mut self, total: u64) -> Result<()> {
        if total == 0 {
            return Err(Error::config(
                "--total-env-steps",
                "schedule.total_env_steps",
                "expected a value > 0",
            ));
        }
        self.config.schedule.total_env_steps = total;
        if total > self.state.counters.env_steps {
            self.state.finished = false;
        }
        write_atomic(
            &self.run_dir.join("config.toml"),
            self.config.to_toml_string()?.as_bytes(),
        )
    }

    /// The agent.
    pub fn agent_mut(&mut self) -> &mut dyn Agent {
        self.agent.as_mut()
    }

    /// Trains until the schedule's env-step budget is spent or the observer
    /// asks to stop; writes a checkpoint either way.
    pub fn run(&mut self, observer: &mut dyn TrainObserver) -> Result<RunState> {
        let started = Instant::now();
        let session_start_steps = self.state.counters.env_steps;
        let wall_at_start = self.state.wall_time_s;
        let total = self.config.schedule.total_env_steps;
        let mut trace = TraceWriter::open(
            &self.run_dir.join(TRACE_FILE),
            self.config.schedule.trace_env_steps,
            self.state.trace_rows,
        );
        while self.env.counters().env_steps < total {
            if self.state.next_eval_at <= self.env.counters().env_steps {
                self.evaluate_now(observer)?;
            }
            if observer.stop_requested() {
                break;
            }
            let record = self.run_episode(
                observer,
                &mut trace,
                started,
                session_start_steps,
                wall_at_start,
            )?;
            self.episodes_log.append(&record)?;
            self.state.episode_rows += 1;
            observer.on_episode(&record);
            self.recent.push_back(record);
            if self.recent.len() > RECENT_EPISODES {
                self.recent.pop_front();
            }
            observer.on_progress(&self.progress(started, session_start_steps));
            if self.env.counters().env_steps >= self.state.next_checkpoint_at {
                self.state.wall_time_s = wall_at_start + started.elapsed().as_secs_f64();
                self.checkpoint(&mut trace)?;
                observer.on_checkpoint(&self.run_dir.join("checkpoint"));
            }
        }
        if self.env.counters().env_steps >= total && !self.state.finished {
            if self.state.next_eval_at <= self.env.counters().env_steps || self.state.eval_rows == 0
            {
                self.evaluate_now(observer)?;
            }
            self.state.finished = true;
        }
        self.state.wall_time_s = wall_at_start + started.elapsed().as_secs_f64();
        self.checkpoint(&mut trace)?;
        observer.on_checkpoint(&self.run_dir.join("checkpoint"));
        Ok(self.state.clone())
    }

    fn progress(&self, started: Instant, session_start_steps: u64) -> Progress {
        let c = self.env.counters();
        let n = self.recent.len().max(1) as f64;
        let actions: u64 = self.recent.iter().map(|r| r.episode_actions).sum();
        let planned: f64 = self
            .recent
            .iter()
            .map(|r| r.planner_ratio * r.episode_actions as f64)
            .sum();
        Progress {
            env_steps: c.env_steps,
            total_env_steps: self.config.schedule.total_env_steps,
            policy_interactions: c.policy_interactions,
            episodes: self.state.episodes,
            mean_return: self.recent.iter().map(|r| r.episode_return).sum::<f64>() / n,
            success_rate: self.recent.iter().filter(|r| r.success).count() as f64 / n,
            planner_ratio: if actions == 0 {
                0.0
            } else {
                planned / actions as f64
            },
            env_steps_per_s: (c.env_steps - session_start_steps) as f64
                / started.elapsed().as_secs_f64().max(1e-9),
        }
    }

    fn run_episode(
        &mut self,
        observer: &mut dyn TrainObserver,
        trace: &mut TraceWriter,
        started: Instant,
        session_start_steps: u64,
        wall_at_start: f64,
    ) -> Result<EpisodeRecord> {
        let episode = self.state.episodes;
        let seed = derive_seed(self.state.seed, episode);
        let mut reuse_rng = SeededRng::seed_from_u64(derive_seed(seed, REUSE_STREAM));
        let before = self.env.counters();
        let mut obs = self.env.reset(seed);
        let task_at_start = task_metrics_of(self.env.simulator());
        let dof = self.env.simulator().dof();
        let mut episode_return = 0.0;
        let mut success = false;
        let mut planning_time_s = 0.0;
        let mut time = EpisodeTimes::default();
        let mut last_progress = before.env_steps;
        let mut stats = MetricMeans::default();
        loop {
            let q = self.env.joint_positions();
            let clock = Instant::now();
            let action = self.agent.act(&obs, true)?;
            time.act_s += clock.elapsed().as_secs_f64();
            let clock = Instant::now();
            let step = self.env.step(&action)?;
            time.env_s += clock.elapsed().as_secs_f64();
            episode_return += step.undiscounted_reward;
            success |= step.info.success;
            planning_time_s += step.info.planning_time_s;
            let step_base = self.env.counters().env_steps - step.duration as u64;
            if step.info.samples.is_empty() {
                trace.record(step_base + 1, step.info.end_effector.as_deref())?;
            } else {
                for (k, s) in step.info.samples.iter().enumerate() {
                    trace.record(step_base + 1 + k as u64, s.end_effector.as_deref())?;
                }
            }
            if let Some(reuse) = &self.config.trajectory_reuse {
                if step.info.planned && !step.info.planner_failed {
                    let extra = reuse_transitions(
                        reuse,
                        &mut self.env,
                        &obs,
                        &q,
                        &step.info.samples,
                        step.terminated,
                        &action[dof..],
                        &mut reuse_rng,
                    )?;
                    for t in extra {
                        self.agent.observe(t)?;
                        time.update(self.agent.as_mut(), &mut stats)?;
                    }
                }
            }
            self.agent.observe(Transition {
                observation: std::mem::take(&mut obs),
                action,
                reward: step.reward,
                next_observation: step.observation.clone(),
                terminated: step.terminated,
                truncated: step.truncated,
                duration: step.duration,
            })?;
            time.update(self.agent.as_mut(), &mut stats)?;
            obs = step.observation;
            let now = self.env.counters().env_steps;
            if now - last_progress >= 200 {
                last_progress = now;
                observer.on_progress(&self.progress(started, session_start_steps));
            }
            if step.terminated || step.truncated {
                break;
            }
        }
        self.state.episodes += 1;
        let after = self.env.counters();
        self.state.counters = after;
        let delta = after.since(&before);
        let actions = delta.policy_interactions;
        let planned = delta.planner_actions;
        let straight = delta.straight_line_actions;
        Ok(EpisodeRecord {
            episode,
            env_steps: after.env_steps,
            policy_interactions: after.policy_interactions,
            episode_return,
            episode_env_steps: after.env_steps - before.env_steps,
            episode_actions: actions,
            success,
            task_at_start,
            task_at_end: task_metrics_of(self.env.simulator()),
            planner_ratio: planned as f64 / actions.max(1) as f64,
            straight_line_ratio: straight as f64 / planned.max(1) as f64,
            planner_failures: delta.planner_failures,
            planner: PlannerUsage::from_counters(&delta),
            updates: time.gradient_steps,
            agent: stats.means(),
            planning_time_s,
            env_time_s: time.env_s,
            act_time_s: time.act_s,
            update_time_s: time.update_s,
            wall_time_s: wall_at_start + started.elapsed().as_secs_f64(),
        })
    }

    fn evaluate_now(&mut self, observer: &mut dyn TrainObserver) -> Result<()> {
        let c = self.env.counters();
        let mut record = evaluate_both(
            &mut self.eval_env,
            self.agent.as_mut(),
            self.config.schedule.eval_episodes,
            derive_seed(self.state.seed, EVAL_STREAM),
        )?;
        record.env_steps = c.env_steps;
        record.policy_interactions = c.policy_interactions;
        self.eval_log.append(&record)?;
        self.state.eval_rows += 1;
        let interval = self.config.schedule.eval_interval;
        while self.state.next_eval_at <= c.env_steps {
            self.state.next_eval_at += interval;
        }
        observer.on_eval(&record);
        Ok(())
    }

    fn checkpoint(&mut self, trace: &mut TraceWriter) -> Result<()> {
        trace.flush()?;
        self.state.trace_rows = trace.rows;
        self.state.counters = self.env.counters();
        let interval = self.config.schedule.checkpoint_interval;
        while self.state.next_checkpoint_at <= self.state.counters.env_steps {
            self.state.next_checkpoint_at += interval;
        }
        // Decided before the checkpoint is written, so that a run resumed
        // from it does not take the same snapshot again.
        let snapshot_interval = self.config.schedule.policy_snapshot_interval;
        let steps = self.state.counters.env_steps;
        let snapshot_due = snapshot_interval > 0
            && steps >= self.state.next_policy_snapshot_at.max(snapshot_interval);
        if snapshot_due {
            self.state.next_policy_snapshot_at =
                (steps / snapshot_interval + 1) * snapshot_interval;
        }
        let (agent, state) = (&self.agent, &self.state);
        replace_with_manifest(
            &self.run_dir.join("checkpoint.staging"),
            &self.run_dir.join("checkpoint"),
            |staged| {
                let agent_dir = staged.join("agent");
                std::fs::create_dir_all(&agent_dir).map_err(|e| Error::io(&agent_dir, e))?;
                agent.save(&agent_dir)?;
                state.save(staged)
            },
        )?;
        if snapshot_due {
            self.snapshot_policy()?;
        }
        Ok(())
    }

    /// Keeps the policy in `policies/<env steps>/`, a directory that
    /// [`load_policy`](crate::load_policy) accepts as a run.
    fn snapshot_policy(&self) -> Result<()> {
        let config = self.run_dir.join("config.toml");
        let bytes = std::fs::read(&config).map_err(|e| Error::io(&config, e))?;
        let dest = self
            .run_dir
            .join(POLICY_SNAPSHOTS_DIR)
            .join(self.state.counters.env_steps.to_string());
        write_policy_dir(self.agent.as_ref(), &self.state, Some(&bytes), &dest)?;
        Ok(())
    }
}

/// Wall-clock seconds of one episode by part of the loop.
#[derive(Default)]
struct EpisodeTimes {
    act_s: f64,
    env_s: f64,
    update_s: f64,
    /// Gradient steps the agent's updates ran.
    gradient_steps: u64,
}

impl EpisodeTimes {
    /// Lets `agent` update if one is due, timing it and counting its
    /// gradient steps; its other statistics go to `stats`.
    fn update(&mut self, agent: &mut dyn Agent, stats: &mut MetricMeans) -> Result<()> {
        let clock = Instant::now();
        if let Some(mut update) = agent.update()? {
            let steps = update.remove(waymaker::GRADIENT_STEPS).unwrap_or(1.0);
            self.gradient_steps += steps as u64;
            stats.add(update);
        }
        self.update_s += clock.elapsed().as_secs_f64();
        Ok(())
    }
}

/// Removes the policy snapshots in `dir` taken after `env_steps` (by a
/// session whose training after its last checkpoint is being discarded).
fn remove_snapshots_after(dir: &Path, env_steps: u64) -> Result<()> {
    let Ok(entries) = std::fs::read_dir(dir) else {
        return Ok(());
    };
    for entry in entries {
        let path = entry.map_err(|e| Error::io(dir, e))?.path();
        let taken_at = path
            .file_name()
            .and_then(|n| n.to_str())
            .and_then(|n| n.parse::<u64>().ok());
        if taken_at.is_some_and(|s| s > env_steps) {
            std::fs::remove_dir_all(&path).map_err(|e| Error::io(&path, e))?;
        }
    }
    Ok(())
}
