//! The planner benchmark and the solver of `waymaker plan` on random
//! planar-arm scenes of the shared format.

// The random scenes of the planners' own tests, so that both test the same
// kind of scene.
#[path = "../../planners/tests/common/mod.rs"]
mod common;

use waymaker_bench::plan::{plan_benchmark, plan_scene};

use common::random_scene;

/// 100 % success within the scene's time limit on random scenes of the
/// bench's kind, through the benchmark function (which also verifies every
/// path with the scene's own validator).
#[test]
fn bench_solves_random_scenes() {
    let dir = tempfile::tempdir().unwrap();
    for (seed, dof, n_obs) in [(101, 4, 4), (202, 7, 8), (303, 6, 6)] {
        let scene = random_scene(seed, dof, n_obs, 8);
        let path = dir.path().join(format!("{}.json", scene.name));
        scene.to_json_file(&path).unwrap();
        for planner in ["rrt_connect", "interpolate_first", "lazy_prm"] {
            let r = plan_benchmark(&path, planner, 0).unwrap();
            assert_eq!(r.success_rate, 1.0, "{planner} on {}", scene.name);
            assert_eq!(r.invalid_paths, 0);
            assert!(r.simplified_length_median.unwrap() <= r.raw_length_median.unwrap());
        }
        let out = dir.path().join("paths.json");
        let file = plan_scene(&path, "rrt_connect", 0, true).unwrap();
        file.to_json_file(&out).unwrap();
        let back = waymaker_robot::PathFile::from_json_file(&out).unwrap();
        let verdicts = back.verify(&scene);
        assert!(
            verdicts
                .iter()
                .all(|v| *v == waymaker_robot::PathVerdict::Valid),
            "{verdicts:?}"
        );
    }
}

#[test]
fn bench_rejects_an_unknown_planner_with_a_clear_error() {
    let dir = tempfile::tempdir().unwrap();
    let scene = random_scene(1, 3, 2, 1);
    let path = dir.path().join("s.json");
    scene.to_json_file(&path).unwrap();
    let err = plan_benchmark(&path, "rrt", 0).unwrap_err().to_string();
    assert!(
        err.contains("unknown planner") && err.contains("rrt_connect"),
        "{err}"
    );
    let err = plan_benchmark(&dir.path().join("missing.json"), "prm", 0)
        .unwrap_err()
        .to_string();
    assert!(err.contains("missing.json"), "{err}");
}
