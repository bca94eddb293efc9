//! The planning-scene and path-file formats: reading, writing, errors.

use std::path::{Path, PathBuf};

use waymaker::{MotionValidator, StateValidityChecker};
use waymaker_robot::path_file::{PathEntry, PathFile, PathVerdict};
use waymaker_robot::scene::PlanningScene;

fn bench(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../../shared/bench")
        .join(name)
}

fn bench_scenes() -> Vec<PlanningScene> {
    ["arm4-obs4.json", "arm7-obs8.json"]
        .iter()
        .map(|f| PlanningScene::from_json_file(&bench(f)).unwrap())
        .collect()
}

#[test]
fn bench_scenes_load_and_their_queries_are_valid() {
    let scenes = bench_scenes();
    assert_eq!(scenes[0].name, "arm4-obs4");
    assert_eq!(scenes[0].dof(), 4);
    assert_eq!(scenes[1].dof(), 7);
    for scene in &scenes {
        assert!(!scene.queries.is_empty());
        scene.check_queries(&scene.name).unwrap();
        let mv = scene.motion_validator();
        assert_eq!(mv.resolution(), scene.motion_resolution);
        assert_eq!(mv.state_checker().dof(), scene.dof());
    }
}

#[test]
fn scene_round_trips_through_json() {
    let dir = tempfile::tempdir().unwrap();
    for scene in bench_scenes() {
        let path = dir.path().join("scene.json");
        scene.to_json_file(&path).unwrap();
        assert_eq!(PlanningScene::from_json_file(&path).unwrap(), scene);
    }
}

fn error_of(text: &str) -> String {
    PlanningScene::from_json_str(text, "bad.json")
        .unwrap_err()
        .to_string()
}

fn arm4_text() -> String {
    std::fs::read_to_string(bench("arm4-obs4.json")).unwrap()
}

#[test]
fn malformed_scene_errors_name_file_and_field() {
    let missing = std::fs::read_to_string(bench("arm4-obs4.json"))
        .unwrap()
        .replace("\"link_radius\"", "\"link_radiu\"");
    let e = error_of(&missing);
    assert!(e.starts_with("bad.json: arm"), "{e}");
    assert!(e.contains("link_radiu"), "{e}");

    let mut v: serde_json::Value = serde_json::from_str(&arm4_text()).unwrap();
    v["arm"]["joint_limits"][2] = serde_json::json!([1.0, -1.0]);
    let e = error_of(&v.to_string());
    assert!(e.contains("bad.json: arm.joint_limits[2]"), "{e}");

    let mut v: serde_json::Value = serde_json::from_str(&arm4_text()).unwrap();
    v["queries"][3]["goal"] = serde_json::json!([0.0, 0.0]);
    let e = error_of(&v.to_string());
    assert!(e.contains("bad.json: queries[3].goal"), "{e}");

    let mut v: serde_json::Value = serde_json::from_str(&arm4_text()).unwrap();
    v["obstacles"][1]["half_extents"] = serde_json::json!("wide");
    let e = error_of(&v.to_string());
    assert!(e.contains("bad.json: obstacles[1].half_extents"), "{e}");

    let mut v: serde_json::Value = serde_json::from_str(&arm4_text()).unwrap();
    v["motion_resolution"] = serde_json::json!(0.0);
    let e = error_of(&v.to_string());
    assert!(e.contains("bad.json: motion_resolution"), "{e}");

    let mut v: serde_json::Value = serde_json::from_str(&arm4_text()).unwrap();
    v["arm"]["joint_limits"].as_array_mut().unwrap().pop();
    let e = error_of(&v.to_string());
    assert!(e.contains("bad.json: arm.joint_limits"), "{e}");

    let e = PlanningScene::from_json_file(Path::new("/nonexistent/scene.json"))
        .unwrap_err()
        .to_string();
    assert!(e.contains("/nonexistent/scene.json"), "{e}");
}

#[test]
fn path_file_round_trips_and_verifies() {
    let scene = &bench_scenes()[0];
    let q = &scene.queries[0];
    let checker = scene.validity_checker();
    // A straight line is usually blocked; the file format does not care.
    let direct_ok = scene
        .motion_validator()
        .check_motion(&q.start, &q.goal)
        .is_valid();
    let file = PathFile {
        scene: scene.name.clone(),
        planner: "straight_line".into(),
        paths: vec![
            PathEntry {
                query: 0,
                states: Some(vec![q.start.clone(), q.goal.clone()]),
            },
            PathEntry {
                query: 1,
                states: None,
            },
            PathEntry {
                query: 2,
                states: Some(vec![q.start.clone()]),
            },
        ],
    };
    assert!(checker.is_valid(&q.start));
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("paths.json");
    file.to_json_file(&path).unwrap();
    let text = std::fs::read_to_string(&path).unwrap();
    assert!(text.contains("\"states\": null"), "{text}");
    let back = PathFile::from_json_file(&path).unwrap();
    assert_eq!(back, file);
    let verdicts = back.verify(scene);
    assert_eq!(verdicts[0] == PathVerdict::Valid, direct_ok);
    assert_eq!(verdicts[1], PathVerdict::Unsolved);
    assert!(matches!(verdicts[2], PathVerdict::Invalid(_)));

    std::fs::write(&path, text.replace("\"query\": 1", "\"query\": 5")).unwrap();
    let e = PathFile::from_json_file(&path).unwrap_err().to_string();
    assert!(e.contains("paths[1].query"), "{e}");
}

#[test]
fn an_obstacle_without_an_angle_is_axis_aligned_and_a_rotated_one_measures_in_its_frame() {
    let mut v: serde_json::Value = serde_json::from_str(&arm4_text()).unwrap();
    let first = v["obstacles"][0].clone();
    v["obstacles"][0].as_object_mut().unwrap().remove("angle");
    let scene = PlanningScene::from_json_str(&v.to_string(), "no-angle.json").unwrap();
    let ob = scene.obstacles[0];
    assert_eq!(ob.angle, 0.0);
    assert_eq!(ob.center[0], first["center"][0].as_f64().unwrap());

    let rotated = waymaker_robot::RectObstacle {
        center: [1.0, 0.0],
        half_extents: [0.5, 0.1],
        angle: std::f64::consts::FRAC_PI_2,
    };
    assert!((rotated.signed_distance([1.0, 0.0]) + 0.1).abs() < 1e-12);
    assert!((rotated.signed_distance([1.0, 0.7]) - 0.2).abs() < 1e-12);
    assert!((rotated.signed_distance([1.3, 0.0]) - 0.2).abs() < 1e-12);
    // The checker's squared distance agrees outside the rectangle.
    let d2 = rotated.point_dist2([1.3, 0.0]);
    assert!((d2.sqrt() - 0.2).abs() < 1e-12);
    let corners = rotated.corners();
    assert!(corners
        .iter()
        .all(|c| rotated.signed_distance(*c).abs() < 1e-12));
}
