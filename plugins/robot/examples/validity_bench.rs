//! Prints the validity benchmark of each scene given on the command line
//! (default: the two shared bench scenes), `repeats` times each:
//! `cargo run --release -p waymaker-robot --example validity_bench -- [N] [REPEATS] [SCENE...]`.

use std::path::PathBuf;

fn main() -> waymaker::Result<()> {
    let mut args = std::env::args().skip(1);
    let n: usize = args.next().map_or(1_000_000, |s| s.parse().expect("N"));
    let repeats: usize = args.next().map_or(3, |s| s.parse().expect("REPEATS"));
    let mut scenes: Vec<PathBuf> = args.map(PathBuf::from).collect();
    if scenes.is_empty() {
        let bench = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../../shared/bench");
        scenes = vec![bench.join("arm4-obs4.json"), bench.join("arm7-obs8.json")];
    }
    for scene in &scenes {
        for r in 0..repeats {
            let result = waymaker_robot::bench::validity_benchmark(scene, n, 1 + r as u64, 1)?;
            println!("{}", serde_json::to_string(&result).expect("serializable"));
        }
    }
    Ok(())
}
