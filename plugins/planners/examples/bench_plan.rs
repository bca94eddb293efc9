//! Prints the planner benchmark of scene files as JSON lines, like
//! `waymaker bench plan`.
//!
//! `cargo run --release -p waymaker-planners --example bench_plan -- SCENE.json [PLANNER ...]`

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let Some(scene) = args.first() else {
        return Err("usage: bench_plan SCENE.json [PLANNER ...]".into());
    };
    let planners: Vec<&str> = if args.len() > 1 {
        args[1..].iter().map(|s| s.as_str()).collect()
    } else {
        waymaker_planners::bench::PLANNER_NAMES.to_vec()
    };
    for planner in planners {
        let report = waymaker_planners::bench::plan_benchmark(scene.as_ref(), planner, 0)?;
        println!("{}", serde_json::to_string(&report)?);
    }
    Ok(())
}
