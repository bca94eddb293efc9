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

#[test]
fn a_checkpoint_is_measured_with_its_own_dimensions() {
    use waymaker::{Agent, Transition};
    use waymaker_sac::{Sac, SacConfig};
    let config = SacConfig {
        actor_hidden: vec![12, 12],
        critic_hidden: vec![12, 12],
        batch_size: 16,
        buffer_size: 500,
        learning_starts: 0,
        num_threads: Some(1),
        ..SacConfig::default()
    };
    let mut sac = Sac::new(config, 6, 3, 7).unwrap();
    for k in 0..100 {
        sac.observe(Transition {
            observation: vec![0.01 * k as f64; 6],
            action: vec![0.1; 3],
            reward: -1.0,
            next_observation: vec![0.01 * (k + 1) as f64; 6],
            terminated: false,
            truncated: false,
            duration: 1,
        })
        .unwrap();
    }
    sac.train_steps(5).unwrap();
    let run = tempfile::tempdir().unwrap();
    let agent_dir = run.path().join("checkpoint").join("agent");
    sac.save(&agent_dir).unwrap();
    // a run directory and the agent's own directory are both accepted
    for path in [run.path().to_path_buf(), agent_dir.clone()] {
        let opts = BenchOptions {
            threads: Some(1),
            seconds_per_repeat: 0.05,
            repeats: 1,
            reference: false,
            checkpoint: Some(path),
            ..BenchOptions::default()
        };
        let results = sac_benchmark(&opts).unwrap();
        assert_eq!(
            results.len(),
            1,
            "one result for the checkpoint, not one per --hidden"
        );
        let r = &results[0];
        assert_eq!((r.hidden.clone(), r.batch), (vec![12, 12], 16));
        assert_eq!(r.checkpoint.as_deref(), Some(agent_dir.to_str().unwrap()));
        assert_eq!(r.subnormal_adam_moments, 0);
        assert!(r.updates_per_s > 0.0);
    }
    let opts = BenchOptions {
        checkpoint: Some(run.path().join("missing")),
        ..BenchOptions::default()
    };
    let err = sac_benchmark(&opts).unwrap_err().to_string();
    assert!(
        err.contains("missing") && err.contains("sac_checkpoint.bin"),
        "{err}"
    );
}
