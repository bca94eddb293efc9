//! Prints one JSON line of simulator speed per task:
//! `cargo run --release -p waymaker-rapier --example bench_sim [TASK] [N_STEPS]`.
fn main() -> waymaker::Result<()> {
    let args: Vec<String> = std::env::args().collect();
    let tasks: Vec<String> = match args.get(1) {
        Some(t) => vec![t.clone()],
        None => waymaker_rapier::TASK_NAMES
            .iter()
            .map(|s| s.to_string())
            .collect(),
    };
    let n: usize = args.get(2).and_then(|s| s.parse().ok()).unwrap_or(20_000);
    for t in tasks {
        println!(
            "{}",
            waymaker_rapier::bench::sim_benchmark(&t, n, 0)?.json_line()
        );
    }
    Ok(())
}
