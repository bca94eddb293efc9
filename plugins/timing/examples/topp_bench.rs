//! Runs the TOPP benchmark and prints its JSON report.
//!
//! `cargo run --release -p waymaker-timing --example topp_bench -- PATHS_JSON [GRID] [REPEATS] [REFINE_FACTOR]`

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut args = std::env::args().skip(1);
    let path = args
        .next()
        .unwrap_or_else(|| "../shared/bench/topp_paths.json".to_string());
    let grid = args
        .next()
        .map(|g| g.parse())
        .transpose()?
        .unwrap_or(waymaker_timing::topp::DEFAULT_GRID_POINTS);
    let repeats = args.next().map(|g| g.parse()).transpose()?.unwrap_or(5);
    let refine_factor = args
        .next()
        .map(|g| g.parse())
        .transpose()?
        .unwrap_or(waymaker_timing::topp::DEFAULT_REFINE_FACTOR);
    let report = waymaker_timing::bench::topp_benchmark_with(
        std::path::Path::new(&path),
        &waymaker_timing::bench::ToppBenchOptions {
            grid_points: grid,
            repeats,
            refine_factor,
            ..Default::default()
        },
    )?;
    println!("{}", serde_json::to_string_pretty(&report)?);
    Ok(())
}
