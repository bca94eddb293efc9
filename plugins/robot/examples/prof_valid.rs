use rand::{Rng, SeedableRng};
use std::hint::black_box;
use waymaker::StateValidityChecker;
fn main() {
    for f in ["arm4-obs4", "arm7-obs8"] {
        let scene = waymaker_robot::scene::PlanningScene::from_json_file(std::path::Path::new(
            &format!("../shared/bench/{f}.json"),
        ))
        .unwrap();
        let c = scene.validity_checker();
        let bounds = c.joint_limits().bounds().to_vec();
        let mut rng = waymaker::SeededRng::seed_from_u64(1);
        let mut states = Vec::new();
        while states.len() < 4096 * bounds.len() {
            let q: Vec<f64> = bounds
                .iter()
                .map(|&(lo, hi)| rng.random_range(lo..=hi))
                .collect();
            if c.is_valid(&q) {
                states.extend(q);
            }
        }
        let dyn_c: &dyn StateValidityChecker = &c;
        let mut best = f64::MAX;
        for _ in 0..20 {
            let t = std::time::Instant::now();
            let mut v = 0;
            for _ in 0..10 {
                for q in states.chunks_exact(bounds.len()) {
                    v += dyn_c.is_valid(black_box(q)) as usize;
                }
            }
            best = best.min(t.elapsed().as_secs_f64() * 1e9 / 40960.0);
            assert_eq!(v, 40960);
        }
        println!("{f}: valid states {best:.1} ns");
    }
}
