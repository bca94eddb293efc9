//! The TOPP benchmark reports the keys of `docs/bench-formats.md` and names
//! the file it failed on.

use waymaker_bench::topp::topp_benchmark;

const TOL: f64 = 1e-6;

/// Five waypoints of four joints, in the range of `shared/bench/topp_paths.json`.
fn bench_like_path() -> Vec<Vec<f64>> {
    vec![
        vec![-1.657403, -1.052758, 1.205098, 0.328648],
        vec![-1.623485, -0.267492, -0.083795, -1.361044],
        vec![0.938309, -1.545312, -0.435087, 0.066961],
        vec![-0.277488, 0.347194, 0.951351, 1.825069],
        vec![-0.863195, 0.594189, 0.784864, -0.829117],
    ]
}

#[test]
fn benchmark_reports_the_readme_keys() {
    let dir = tempfile::tempdir().unwrap();
    let dir = dir.path();
    let file = dir.join("topp_paths.json");
    let json = serde_json::json!({
        "vel_limit": [1.0, 1.0, 1.0, 1.0], "acc_limit": [2.0, 2.0, 2.0, 2.0],
        "path_param": "cubic spline (not-a-knot)",
        "paths": [bench_like_path(), bench_like_path()[1..].to_vec(), bench_like_path()[..3].to_vec()]
    });
    std::fs::write(&file, json.to_string()).unwrap();
    let report = topp_benchmark(&file, 60).unwrap();
    let v = serde_json::to_value(&report).unwrap();
    for key in ["paths", "duration_s_median", "compute_s_median"] {
        assert!(v.get(key).is_some(), "{key}");
    }
    for p in v["paths"].as_array().unwrap() {
        for key in [
            "index",
            "duration_s",
            "compute_s",
            "max_vel_ratio",
            "max_acc_ratio",
        ] {
            assert!(p.get(key).is_some(), "{key}");
        }
        assert!(p["max_vel_ratio"].as_f64().unwrap() <= 1.0 + TOL);
        assert!(p["max_acc_ratio"].as_f64().unwrap() <= 1.0 + TOL);
    }
    assert_eq!(report.paths.len(), 3);
    let err = topp_benchmark(&dir.join("missing.json"), 60).unwrap_err();
    assert!(err.to_string().contains("missing.json"));
    std::fs::write(&file, "{\"vel_limit\": [1.0]}").unwrap();
    let err = topp_benchmark(&file, 60).unwrap_err();
    assert!(err.to_string().contains("topp_paths.json"), "{err}");
}
