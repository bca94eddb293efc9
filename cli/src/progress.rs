//! The training progress bar and Ctrl-C handling.

use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;

use indicatif::{ProgressBar, ProgressStyle};
use waymaker_experiment::{EvalRecord, Progress, TrainObserver};

/// Shows progress with indicatif and stops at Ctrl-C (at the next episode
/// boundary, after a checkpoint). A second Ctrl-C exits at once; the last
/// checkpoint stays intact.
pub struct BarObserver {
    bar: ProgressBar,
    stop: Arc<AtomicBool>,
    run_dir: PathBuf,
    last_eval: Option<EvalRecord>,
}

impl BarObserver {
    /// A bar for `total` env steps of the run in `run_dir`.
    pub fn new(total: u64, run_dir: PathBuf) -> anyhow::Result<Self> {
        let bar = ProgressBar::new(total);
        bar.set_style(
            ProgressStyle::with_template(
                "{spinner} [{elapsed_precise}] {bar:30.cyan/blue} {pos}/{len} env steps ({eta}) {msg}",
            )?
            .progress_chars("=> "),
        );
        let stop = Arc::new(AtomicBool::new(false));
        let flag = stop.clone();
        ctrlc::set_handler(move || {
            if flag.swap(true, Ordering::SeqCst) {
                eprintln!("\nsecond Ctrl-C: exiting now; the last checkpoint is kept");
                std::process::exit(130);
            }
            eprintln!("\nCtrl-C: finishing the episode, writing a checkpoint, then exiting");
        })?;
        Ok(Self {
            bar,
            stop,
            run_dir,
            last_eval: None,
        })
    }

    /// Whether Ctrl-C was pressed.
    pub fn interrupted(&self) -> bool {
        self.stop.load(Ordering::SeqCst)
    }

    /// Hides the bar (for logs and scripts).
    pub fn hide(&self) {
        self.bar
            .set_draw_target(indicatif::ProgressDrawTarget::hidden());
    }

    /// Ends the bar where the run stopped: full after a finished run, at
    /// the step reached after Ctrl-C (indicatif's `finish` would jump to
    /// the end).
    pub fn finish(&self) {
        if self.interrupted() || self.bar.position() < self.bar.length().unwrap_or(0) {
            self.bar.abandon();
        } else {
            self.bar.finish();
        }
    }
}

impl TrainObserver for BarObserver {
    fn on_progress(&mut self, p: &Progress) {
        self.bar.set_position(p.env_steps);
        let eval = self
            .last_eval
            .as_ref()
            .map(|e| {
                format!(
                    " | eval {:.2} (deterministic {:.2})",
                    e.stochastic.success_rate, e.deterministic.success_rate
                )
            })
            .unwrap_or_default();
        self.bar.set_message(format!(
            "| {} actions | return {:.1} | success {:.2} | planner {:.2} | {:.0} steps/s{eval}",
            p.policy_interactions,
            p.mean_return,
            p.success_rate,
            p.planner_ratio,
            p.env_steps_per_s
        ));
    }

    fn on_eval(&mut self, record: &EvalRecord) {
        self.last_eval = Some(record.clone());
        if let Err(e) = crate::commands::train::plot_learning_curve(&self.run_dir) {
            self.bar
                .println(format!("warning: learning-curve plot: {e:#}"));
        }
    }

    fn stop_requested(&self) -> bool {
        self.interrupted()
    }
}
