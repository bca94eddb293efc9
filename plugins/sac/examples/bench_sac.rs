//! Prints `waymaker bench sac` lines: `cargo run --release -p waymaker-sac --example bench_sac [cpu|cuda|auto] [batch]`.
fn main() -> anyhow::Result<()> {
    let mut args = std::env::args().skip(1);
    let device = match args.next().as_deref() {
        Some("cuda") => waymaker_sac::DeviceChoice::Cuda,
        Some("auto") => waymaker_sac::DeviceChoice::Auto,
        _ => waymaker_sac::DeviceChoice::Cpu,
    };
    let batch = args.next().map(|b| b.parse()).transpose()?.unwrap_or(256);
    let threads = args.next().map(|b| b.parse()).transpose()?.or(Some(2));
    let opts = waymaker_sac::bench::BenchOptions {
        device,
        batch,
        threads,
        ..Default::default()
    };
    for r in waymaker_sac::bench::sac_benchmark(&opts)? {
        println!("{}", serde_json::to_string(&r)?);
    }
    Ok(())
}
