//! `waymaker render RUN_DIR`: a filmstrip of one episode (the paper's Fig. 4).

use std::path::{Path, PathBuf};

use anyhow::{Context, Result};
use waymaker::EpisodeRenderer;
use waymaker_experiment::{load_policy, EvalMode, LoadedPolicy};

/// Render one episode of a run's policy as a filmstrip, with the planner's
/// target configurations drawn as ghost arms. The run directory is only
/// read; the pictures go to `--out`.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// The run directory.
    pub run_dir: PathBuf,
    /// Seed of the rendered episode.
    #[arg(long, default_value_t = 12345)]
    pub seed: u64,
    /// Frames in the filmstrip.
    #[arg(long, default_value_t = 8)]
    pub frames: usize,
    /// How the policy acts: `stochastic` (sampled, as the planner-augmented
    /// agent is evaluated) or `deterministic`.
    #[arg(long, value_enum, default_value_t = ModeArg::Stochastic)]
    pub mode: ModeArg,
    /// Directory for `filmstrip.{png,svg}` and `episode.{png,svg}`; default
    /// `render-<run>-<seed>` in the current directory.
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Render the first successful episode among this many (seeds `--seed`,
    /// `--seed + 1`, …); fails if none of them succeeds. Default: render the
    /// episode of `--seed` whatever its outcome.
    #[arg(long, value_name = "EPISODES")]
    pub successful: Option<u64>,
}

/// `--mode` on the command line.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum ModeArg {
    /// Sampled actions.
    Stochastic,
    /// The policy's mode.
    Deterministic,
}

impl From<ModeArg> for EvalMode {
    fn from(m: ModeArg) -> Self {
        match m {
            ModeArg::Stochastic => EvalMode::Stochastic,
            ModeArg::Deterministic => EvalMode::Deterministic,
        }
    }
}

/// The default output directory for renders of `run_dir`:
/// `render-<name>-<seed>` in the current directory.
pub fn default_out(run_dir: &Path) -> PathBuf {
    PathBuf::from(format!("render-{}", super::run_label(run_dir)))
}

/// Runs the command.
pub fn run(args: Args) -> Result<()> {
    if args.frames == 0 {
        return super::usage("--frames must be at least 1");
    }
    let out_dir = args
        .out
        .clone()
        .unwrap_or_else(|| default_out(&args.run_dir));
    if args.successful == Some(0) {
        return super::usage("--successful needs at least 1 episode to try");
    }
    let mut policy = load_policy(&args.run_dir)?;
    let tries = args.successful.unwrap_or(1);
    for seed in args.seed..args.seed + tries {
        let (renderer, success) = record_episode(&mut policy, seed, args.mode.into())?;
        if success || args.successful.is_none() {
            let out = write_pictures(renderer.as_ref(), args.frames, &out_dir)?;
            eprintln!(
                "episode seed {seed} ({}): wrote {} (and .svg, episode.png/.svg)",
                if success { "success" } else { "no success" },
                out.display()
            );
            return Ok(());
        }
    }
    anyhow::bail!(
        "none of the {tries} episodes (seeds {}..{}) succeeded; try more with a larger --successful",
        args.seed,
        args.seed + tries
    )
}

/// Renders one episode of the run in `run_dir`, its policy acting in `mode`,
/// to `filmstrip.{png,svg}` and `episode.{png,svg}` in `out_dir`; returns
/// the filmstrip PNG path. The policy is loaded read-only from the last
/// (verified) checkpoint and nothing is written into the run directory, so a
/// run that is still training can be rendered.
pub fn render_run(
    run_dir: &Path,
    seed: u64,
    frames: usize,
    mode: EvalMode,
    out_dir: &Path,
) -> Result<PathBuf> {
    let mut policy = load_policy(run_dir)?;
    let (renderer, _) = record_episode(&mut policy, seed, mode)?;
    write_pictures(renderer.as_ref(), frames, out_dir)
}

/// Plays one episode (reset with `seed`) and records every executed state,
/// marked by the route of the action that reached it, and the planner's
/// targets; returns the recording and whether the episode succeeded.
fn record_episode(
    policy: &mut LoadedPolicy,
    seed: u64,
    mode: EvalMode,
) -> Result<(Box<dyn EpisodeRenderer>, bool)> {
    let mut env = policy.build_env()?;
    let Some(mut renderer) = env.simulator().episode_renderer() else {
        return super::usage(format!(
            "task '{}' cannot draw itself (its simulator offers no episode renderer; the rapier tasks do)",
            env.simulator().name()
        ));
    };
    let mut obs = env.reset(seed);
    renderer.add_frame(&env.simulator().joint_positions(), &obs, false)?;
    let agent = policy.agent_mut();
    loop {
        let step = env.step(&agent.act(&obs, mode.explore())?)?;
        if step.info.planned && !step.info.planner_failed {
            if let Some(target) = &step.info.target {
                renderer.add_planner_target(target);
            }
        }
        let by_planner = step.info.planned;
        if step.info.samples.is_empty() {
            renderer.add_frame(
                &env.simulator().joint_positions(),
                &step.observation,
                by_planner,
            )?;
        } else {
            for s in &step.info.samples {
                renderer.add_frame(&s.joint_positions, &s.observation, by_planner)?;
            }
        }
        obs = step.observation;
        if step.terminated || step.truncated {
            return Ok((renderer, step.info.success));
        }
    }
}

/// Writes the filmstrip and the whole-episode picture; returns the
/// filmstrip PNG path.
fn write_pictures(
    renderer: &dyn EpisodeRenderer,
    frames: usize,
    out_dir: &Path,
) -> Result<PathBuf> {
    std::fs::create_dir_all(out_dir).with_context(|| format!("creating {}", out_dir.display()))?;
    let png = out_dir.join("filmstrip.png");
    renderer.draw_filmstrip(&png, frames)?;
    renderer.draw_filmstrip(&out_dir.join("filmstrip.svg"), frames)?;
    renderer.draw_episode(&out_dir.join("episode.png"))?;
    renderer.draw_episode(&out_dir.join("episode.svg"))?;
    Ok(png)
}
