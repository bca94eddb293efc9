//! The benchmark runs and reports what `waymaker bench sac` prints (speed
//! itself is shown by the benchmark command, not asserted here).

use waymaker_bench::sac::{sac_benchmark, BenchOptions};

#[test]
fn benchmark_reports_every_key() {
    let opts = BenchOptions {
        batch: 32,
        hidden: vec![vec![16, 16], vec![8]],
        threads: Some(1),
        seconds_per_repeat: 0.05,
        repeats: 2,
        ..BenchOptions::default()
    };
    let results = sac_benchmark(&opts).unwrap();
    assert_eq!(results.len(), 2);
    for r in &results {
        assert!(r.updates_per_s > 0.0 && r.gflops_per_s > 0.0);
        assert_eq!(r.batch, 32);
        assert_eq!(r.device, "cpu");
        assert!(r.reference_updates_per_s.unwrap() > 0.0);
        let json = serde_json::to_value(r).unwrap();
        for key in ["hidden", "batch", "updates_per_s", "gflops_per_s", "device"] {
            assert!(json.get(key).is_some(), "missing {key}");
        }
    }
    assert_eq!(results[0].hidden, vec![16, 16]);
}
