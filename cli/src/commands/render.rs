//! `waymaker render RUN_DIR`: a filmstrip of one episode (the paper's Fig. 4).

use std::path::{Path, PathBuf};

use anyhow::Result;
use waymaker::experiment::load_policy;
use waymaker_rapier::render::{EpisodeFrame, EpisodeRecorder};
use waymaker_rapier::PlanarTask;

/// Render one episode of a run's deterministic policy as a filmstrip, with
/// the planner's target configurations drawn as ghost arms.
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
}

/// Runs the command.
pub fn run(args: Args) -> Result<()> {
    if args.frames == 0 {
        return super::usage("--frames must be at least 1");
    }
    let out = render_run(&args.run_dir, args.seed, args.frames)?;
    eprintln!("wrote {} (and .svg, episode.png/.svg)", out.display());
    Ok(())
}

/// Renders one episode of the run in `run_dir` to `filmstrip.{png,svg}` and
/// `episode.{png,svg}` there; returns the filmstrip PNG path. The policy is
/// loaded read-only from the last (verified) checkpoint: metrics and the
/// checkpoint are left as they are, so a run that is still training can be
/// rendered.
pub fn render_run(run_dir: &Path, seed: u64, frames: usize) -> Result<PathBuf> {
    let mut policy = load_policy(run_dir)?;
    let mut env = policy.build_env()?;
    let Some(spec) = env
        .simulator()
        .as_any()
        .and_then(|s| s.downcast_ref::<PlanarTask>())
        .map(|t| t.spec().clone())
    else {
        return super::usage(format!(
            "task '{}' has no renderer (the rapier tasks do)",
            env.simulator().name()
        ));
    };
    let dof = env.simulator().dof();
    let mut recorder = EpisodeRecorder::new(&spec);
    let mut obs = env.reset(seed);
    let frame = |q: &[f64], o: &[f64]| EpisodeFrame::from_observation(dof, q, o);
    recorder.record_frame(frame(&env.simulator().joint_positions(), &obs)?);
    let agent = policy.agent_mut();
    loop {
        let step = env.step(&agent.act(&obs, false))?;
        if step.info.planned && !step.info.planner_failed {
            if let Some(target) = &step.info.target {
                recorder.add_target(target.clone());
            }
        }
        if step.info.samples.is_empty() {
            recorder.record_frame(frame(
                &env.simulator().joint_positions(),
                &step.observation,
            )?);
        } else {
            for s in &step.info.samples {
                recorder.record_frame(frame(&s.joint_positions, &s.observation)?);
            }
        }
        obs = step.observation;
        if step.terminated || step.truncated {
            break;
        }
    }
    let png = run_dir.join("filmstrip.png");
    recorder.render_filmstrip(&png, frames)?;
    recorder.render_filmstrip(&run_dir.join("filmstrip.svg"), frames)?;
    recorder.render(&run_dir.join("episode.png"))?;
    recorder.render(&run_dir.join("episode.svg"))?;
    Ok(png)
}
