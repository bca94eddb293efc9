//! `waymaker bench sac`: SAC gradient updates per second, one JSON line per
//! hidden size (keys `hidden`, `batch`, `updates_per_s`, `gflops_per_s`,
//! `device`, plus the median, the FLOP counts, the thread count, the
//! in-process naive autograd reference and, with `--checkpoint`, the
//! trained agent measured and its subnormal Adam moments).

use waymaker_bench::sac::{sac_benchmark, BenchOptions};
use waymaker_sac::DeviceChoice;

/// Measures SAC gradient updates per second (obs 20, action 4 by default).
#[derive(clap::Args, Debug)]
pub struct Args {
    /// Device: cpu, cuda or auto.
    #[arg(long, default_value = "cpu", value_parser = ["cpu", "cuda", "auto"])]
    pub device: String,
    /// Minibatch size.
    #[arg(long, default_value_t = 256)]
    pub batch: usize,
    /// Hidden sizes to measure, e.g. `--hidden 256,256 --hidden 64,64`.
    #[arg(long, value_delimiter = ';', default_values_t = ["256,256".to_string(), "64,64".to_string()])]
    pub hidden: Vec<String>,
    /// Observation dimension.
    #[arg(long, default_value_t = 20)]
    pub obs_dim: usize,
    /// Action dimension.
    #[arg(long, default_value_t = 4)]
    pub action_dim: usize,
    /// Threads of an update (with 2 or more, its halves run side by side).
    #[arg(long, default_value_t = 2)]
    pub threads: usize,
    /// Timed repeats (best and median are reported).
    #[arg(long, default_value_t = 5)]
    pub repeats: usize,
    /// Seconds per timed repeat.
    #[arg(long, default_value_t = 1.0)]
    pub seconds: f64,
    /// Skip the naive autograd reference.
    #[arg(long)]
    pub no_reference: bool,
    /// Measure a trained agent instead of random ones: a run directory or
    /// its `checkpoint/agent/` (dimensions, widths and batch size come from
    /// the checkpoint; `--hidden`, `--obs-dim`, `--action-dim` and `--batch`
    /// are not used).
    #[arg(long, value_name = "DIR")]
    pub checkpoint: Option<std::path::PathBuf>,
}

/// Runs the benchmark and prints one JSON line per hidden size.
pub fn run(args: Args) -> anyhow::Result<()> {
    let device = match args.device.as_str() {
        "cuda" => DeviceChoice::Cuda,
        "auto" => DeviceChoice::Auto,
        _ => DeviceChoice::Cpu,
    };
    let hidden = args
        .hidden
        .iter()
        .map(|h| {
            h.split(',')
                .map(|w| w.trim().parse::<usize>())
                .collect::<Result<Vec<_>, _>>()
                .map_err(|e| anyhow::anyhow!("--hidden {h:?}: expected widths like 256,256 ({e})"))
        })
        .collect::<anyhow::Result<Vec<_>>>()?;
    let opts = BenchOptions {
        obs_dim: args.obs_dim,
        action_dim: args.action_dim,
        batch: args.batch,
        hidden,
        device,
        threads: Some(args.threads),
        seconds_per_repeat: args.seconds,
        repeats: args.repeats,
        reference: !args.no_reference,
        checkpoint: args.checkpoint,
    };
    for result in sac_benchmark(&opts)? {
        println!("{}", serde_json::to_string(&result)?);
    }
    Ok(())
}
