//! How the validity check's cost grows with the number of obstacles: the
//! arm of a scene file among `k` seeded random rotated squares, for each `k`
//! given (default 4 16 64 256), one `bench validity` JSON line each.
//!
//! `cargo run --release -p waymaker-bench --example validity_scaling -- [SCENE] [K...]`

use std::path::PathBuf;

use rand::{Rng, SeedableRng};
use waymaker::SeededRng;
use waymaker_bench::validity::benchmark_scene;
use waymaker_robot::scene::{PlanningScene, RectObstacle};

fn main() -> waymaker::Result<()> {
    let mut args = std::env::args().skip(1);
    let scene = args.next().map(PathBuf::from).unwrap_or_else(|| {
        PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../../shared/bench/arm4-obs4.json")
    });
    let mut counts: Vec<usize> = args.map(|s| s.parse().expect("K")).collect();
    if counts.is_empty() {
        counts = vec![4, 16, 64, 256];
    }
    let base = PlanningScene::from_json_file(&scene)?;
    let reach: f64 = base.arm.link_lengths.iter().sum::<f64>() * 1.5;
    for k in counts {
        let mut rng = SeededRng::seed_from_u64(k as u64);
        let mut scene = base.clone();
        scene.name = format!("{}-random{k}", base.name);
        scene.queries.clear();
        scene.obstacles = (0..k)
            .map(|_| {
                let half = rng.random_range(0.005..0.03);
                RectObstacle {
                    center: [
                        base.arm.base[0] + rng.random_range(-reach..reach),
                        base.arm.base[1] + rng.random_range(-reach..reach),
                    ],
                    half_extents: [half, half],
                    angle: rng.random_range(-3.0..3.0),
                }
            })
            .collect();
        let result = benchmark_scene(&scene, 1_000_000, 0, 3);
        println!("{}", serde_json::to_string(&result).expect("serializable"));
    }
    Ok(())
}
