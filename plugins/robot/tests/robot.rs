//! URDF loading, forward kinematics, and the fast checker against the
//! independent parry2d reference.
#![allow(clippy::approx_constant)] // 3.14159 is the file's limit, not an approximation of PI

use std::path::{Path, PathBuf};

use proptest::prelude::*;
use rand::{Rng, SeedableRng};
use waymaker::{MotionValidator, SeededRng, StateValidityChecker};
use waymaker_robot::checker::PlanarArmChecker;
use waymaker_robot::model::RobotModel;
use waymaker_robot::parry_checker::ParryChecker;
use waymaker_robot::planar::{ManipulableObject, PlanarRobot, TaskScene, PLANAR_ARM4_GRIPPER_URDF};
use waymaker_robot::scene::{PlanarArm, PlanningScene, RectObstacle};

fn bench(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../../shared/bench")
        .join(name)
}

fn arm4_urdf() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("assets/planar_arm4.urdf")
}

fn random_state(rng: &mut SeededRng, checker: &dyn StateValidityChecker) -> Vec<f64> {
    checker
        .joint_limits()
        .bounds()
        .iter()
        .map(|&(lo, hi)| rng.random_range(lo..=hi))
        .collect()
}

/// Compares the fast checker with parry's exact distances on `n` random
/// states. parry reports 0 for shapes that touch or overlap; states whose
/// positive clearance is within 1e-9 of the margin are too close to call in
/// floating point (GJK's tolerance) and are only counted.
fn assert_agrees(scene: &PlanningScene, margin: f64, n: usize, seed: u64) -> (usize, usize) {
    let fast = PlanarArmChecker::builder_for_arm(&scene.arm)
        .obstacles(scene.obstacles.iter().copied())
        .safety_margin(margin)
        .build()
        .unwrap();
    let reference = ParryChecker::from_scene(scene).unwrap();
    let mut rng = SeededRng::seed_from_u64(seed);
    let (mut valid, mut ambiguous) = (0, 0);
    for _ in 0..n {
        let q = random_state(&mut rng, &fast);
        let d = reference.clearance(&q).unwrap();
        if d > 0.0 && (d - margin).abs() < 1e-9 {
            ambiguous += 1;
            continue;
        }
        let expected = d > margin;
        assert_eq!(
            fast.is_valid(&q),
            expected,
            "scene {} q {q:?}: parry clearance {d}, margin {margin}",
            scene.name
        );
        valid += expected as usize;
    }
    assert!(ambiguous <= n / 1000, "{ambiguous} ambiguous states");
    (valid, ambiguous)
}

#[test]
fn fast_checker_agrees_with_parry_on_bench_scenes() {
    for file in ["arm4-obs4.json", "arm7-obs8.json"] {
        let scene = PlanningScene::from_json_file(&bench(file)).unwrap();
        let (valid, _) = assert_agrees(&scene, 0.0, 10_000, 11);
        // Both outcomes must be exercised for the comparison to mean much.
        assert!(valid > 300 && valid < 9_700, "{file}: {valid} valid");
        assert_agrees(&scene, 0.004, 2_000, 12);
    }
}

fn random_scene(rng: &mut SeededRng, k: usize) -> PlanningScene {
    let dof = rng.random_range(2..=9);
    random_scene_of(rng, k, dof, 0.04..0.15)
}

fn random_scene_of(
    rng: &mut SeededRng,
    k: usize,
    dof: usize,
    lengths: std::ops::Range<f64>,
) -> PlanningScene {
    let link_lengths: Vec<f64> = (0..dof)
        .map(|_| rng.random_range(lengths.clone()))
        .collect();
    let reach: f64 = link_lengths.iter().sum();
    let arm = PlanarArm {
        base: [rng.random_range(-0.1..0.1), rng.random_range(-0.1..0.1)],
        link_lengths,
        link_radius: rng.random_range(0.0..0.025),
        joint_limits: (0..dof)
            .map(|_| {
                let a = rng.random_range(0.5..3.1);
                [-a, rng.random_range(-a..3.1)]
            })
            .collect(),
    };
    let obstacles = (0..rng.random_range(0..12))
        .map(|_| RectObstacle {
            center: [
                rng.random_range(-reach..reach) + arm.base[0],
                rng.random_range(-reach..reach) + arm.base[1],
            ],
            half_extents: [rng.random_range(0.005..0.08), rng.random_range(0.005..0.08)],
            angle: rng.random_range(-3.2..3.2),
        })
        .collect();
    PlanningScene {
        name: format!("random-{k}"),
        arm,
        obstacles,
        motion_resolution: 0.01,
        time_limit_s: 1.0,
        queries: Vec::new(),
    }
}

/// Arms longer than the checker's unrolled sizes (12 links), than its stack
/// scratch (32) and than one 64-bit mask of pairs (65 and more).
#[test]
fn fast_checker_agrees_with_parry_on_long_arms() {
    let mut rng = SeededRng::seed_from_u64(17);
    for (k, dof) in [13, 33, 70].into_iter().enumerate() {
        let mut scene = random_scene_of(&mut rng, k, dof, 0.01..0.03);
        // Thin, nearly straight arms, so that both outcomes occur.
        scene.arm.link_radius = 0.003;
        let bend = 2.5 / dof as f64;
        scene.arm.joint_limits = vec![[-bend, bend]; dof];
        scene.arm.joint_limits[0] = [-3.1, 3.1];
        scene.validate("long").unwrap();
        let (valid, _) = assert_agrees(&scene, 0.0, 300, k as u64);
        assert!(
            valid > 0 && valid < 300,
            "{dof} links: {valid} of 300 valid"
        );
    }
}

/// The batched check (four states per vector lane group) answers exactly
/// what the one-state check answers, on batches of every length and on
/// arms short enough to unroll and longer.
#[test]
fn batched_check_agrees_with_the_single_state_check() {
    let mut rng = SeededRng::seed_from_u64(23);
    let mut scenes: Vec<PlanningScene> = ["arm4-obs4.json", "arm7-obs8.json"]
        .iter()
        .map(|f| PlanningScene::from_json_file(&bench(f)).unwrap())
        .collect();
    scenes.extend((0..10).map(|k| random_scene(&mut rng, k)));
    let mut long = random_scene_of(&mut rng, 99, 15, 0.01..0.03);
    long.arm.link_radius = 0.003;
    long.arm.joint_limits = vec![[-0.2, 0.2]; 15];
    scenes.push(long);
    let (mut valid_batches, mut invalid_batches) = (0, 0);
    for scene in &scenes {
        let checker = PlanarArmChecker::try_from_scene(scene).unwrap();
        for _ in 0..400 {
            let len = rng.random_range(1..=9);
            let states: Vec<f64> = (0..len)
                .flat_map(|_| random_state(&mut rng, &checker))
                .collect();
            let each: Vec<bool> = states
                .chunks(checker.dof())
                .map(|q| checker.is_valid(q))
                .collect();
            let expected = each.iter().all(|&v| v);
            assert_eq!(
                checker.all_valid(&states),
                expected,
                "{}: {states:?}",
                scene.name
            );
            let mut batched = vec![false; len];
            checker.validity_of_each(&states, &mut batched);
            assert_eq!(batched, each, "{}: {states:?}", scene.name);
            if expected {
                valid_batches += 1;
            } else {
                invalid_batches += 1;
            }
            // One state at a time, in every lane position.
            for q in states.chunks(checker.dof()) {
                assert_eq!(checker.all_valid(q), checker.is_valid(q));
            }
        }
        if checker.dof() > 1 {
            // Not a whole number of states.
            assert!(!checker.all_valid(&vec![0.0; checker.dof() + 1]));
        }
    }
    assert!(
        valid_batches > 100 && invalid_batches > 100,
        "{valid_batches} / {invalid_batches}"
    );
}

#[test]
fn fast_checker_agrees_with_parry_on_random_scenes() {
    let mut rng = SeededRng::seed_from_u64(5);
    for k in 0..40 {
        let scene = random_scene(&mut rng, k);
        scene.validate("random").unwrap();
        let margin = if k % 3 == 0 { 0.003 } else { 0.0 };
        assert_agrees(&scene, margin, 1_000, k as u64);
    }
}

/// The shipped arm with its gripper: the fast checker, links and tool,
/// agrees with parry's exact distances (the gripper not checked against
/// the link before the last, as the fast checker's tool is not) on random
/// states among random obstacles, with and without a margin; its batched
/// check agrees with its single check; and the gripper is what makes many
/// of the colliding states collide.
#[test]
fn the_gripper_is_checked_as_parry_checks_it() {
    let model = RobotModel::from_urdf_str(PLANAR_ARM4_GRIPPER_URDF, "gripper.urdf").unwrap();
    let bare_arm = PlanarArm::planar_arm4();
    let mut rng = SeededRng::seed_from_u64(31);
    let (mut tool_only, mut valid, mut total) = (0, 0, 0);
    for k in 0..30 {
        let obstacles: Vec<RectObstacle> = (0..rng.random_range(1..8))
            .map(|_| RectObstacle {
                center: [rng.random_range(-0.5..0.5), rng.random_range(-0.5..0.5)],
                half_extents: [rng.random_range(0.005..0.06), rng.random_range(0.005..0.06)],
                angle: rng.random_range(-3.2..3.2),
            })
            .collect();
        let margin = if k % 2 == 0 { 0.0 } else { 0.003 };
        let fast = PlanarArmChecker::builder_for_robot(&model)
            .unwrap()
            .obstacles(obstacles.iter().copied())
            .safety_margin(margin)
            .build()
            .unwrap();
        let bare = PlanarArmChecker::builder_for_arm(&bare_arm)
            .obstacles(obstacles.iter().copied())
            .safety_margin(margin)
            .build()
            .unwrap();
        let reference =
            ParryChecker::new(model.clone(), &obstacles, &[("fingertip", "link2")], 0.0).unwrap();
        let mut states = Vec::new();
        for _ in 0..300 {
            let q = random_state(&mut rng, &fast);
            let d = reference.clearance(&q).unwrap();
            if d > 0.0 && (d - margin).abs() < 1e-9 {
                continue;
            }
            let expected = d > margin;
            assert_eq!(
                fast.is_valid(&q),
                expected,
                "q {q:?}: parry clearance {d}, margin {margin}"
            );
            total += 1;
            valid += expected as usize;
            tool_only += (bare.is_valid(&q) && !expected) as usize;
            states.extend(q);
        }
        for batch in states.chunks(7 * 4) {
            let each: Vec<bool> = batch.chunks(4).map(|q| fast.is_valid(q)).collect();
            let mut batched = vec![false; each.len()];
            fast.validity_of_each(batch, &mut batched);
            assert_eq!(batched, each);
            assert_eq!(fast.all_valid(batch), each.iter().all(|&v| v));
        }
    }
    assert!(
        valid > total / 10 && valid < total * 9 / 10,
        "{valid} of {total} valid"
    );
    assert!(
        tool_only > total / 20,
        "{tool_only} of {total} collide by the gripper alone"
    );
}

/// Reading the gripper: its three capsules in the last link's frame and
/// the end effector at the palm's centre; the bench format's arm cannot
/// hold it; fixed geometry between joints and a box on a tool are refused
/// naming the link.
#[test]
fn the_gripper_urdf_reads_as_a_tool_on_the_last_link() {
    let robot = PlanarRobot::planar_arm4_gripper();
    assert_eq!(robot.arm, PlanarArm::planar_arm4());
    assert_eq!(robot.tool.end_effector, [0.11, 0.0]);
    let mut ends: Vec<[i64; 4]> = robot
        .tool
        .capsules
        .iter()
        .map(|c| {
            assert_eq!(c.radius, 0.01);
            let (a, b) = if (c.a[0], c.a[1]) <= (c.b[0], c.b[1]) {
                (c.a, c.b)
            } else {
                (c.b, c.a)
            };
            [a[0], a[1], b[0], b[1]].map(|v| (v * 1000.0).round() as i64)
        })
        .collect();
    ends.sort();
    assert_eq!(
        ends,
        vec![
            [110, -35, 110, 35],
            [110, -35, 150, -35],
            [110, 35, 150, 35]
        ]
    );

    let err = PlanarArm::from_urdf_str(PLANAR_ARM4_GRIPPER_URDF, "gripper.urdf")
        .unwrap_err()
        .to_string();
    assert!(
        err.contains("gripper.urdf") && err.contains("PlanarRobot"),
        "{err}"
    );

    // The gripper's link fixed between joint 2 and joint 3.
    let (head, tail) = PLANAR_ARM4_GRIPPER_URDF
        .split_once("<joint name=\"fingertip_joint\"")
        .unwrap();
    let fingertip = format!(
        "<joint name=\"fingertip_joint\"{}",
        tail.trim_end().trim_end_matches("</robot>")
    );
    let between = head.replace(
        "<parent link=\"link2\"/>\n    <child link=\"link3\"/>",
        "<parent link=\"fingertip\"/>\n    <child link=\"link3\"/>",
    ) + &fingertip.replace("<parent link=\"link3\"/>", "<parent link=\"link2\"/>")
        + "</robot>";
    let robot_error = |text: &str, file: &str| {
        PlanarRobot::from_urdf_str(text, file)
            .unwrap_err()
            .to_string()
    };
    let err = robot_error(&between, "between.urdf");
    assert!(
        err.contains("between.urdf") && err.contains("only past its last joint"),
        "{err}"
    );

    let boxed = PLANAR_ARM4_GRIPPER_URDF.replacen(
        "<cylinder length=\"0.07\" radius=\"0.01\"/>",
        "<box size=\"0.02 0.08 0.02\"/>",
        1,
    );
    let err = robot_error(&boxed, "boxed.urdf");
    assert!(
        err.contains("boxed.urdf") && err.contains("link fingertip"),
        "{err}"
    );
}

#[test]
fn touching_counts_as_collision() {
    // Link 0 lies on the x axis, radius 0.01; an obstacle whose face is at
    // exactly y = 0.01 touches it (0.01 and 0.02 are exact enough in binary
    // that the sums below are exact: 0.015 - 0.005 = 0.01).
    let arm = PlanarArm {
        base: [0.0, 0.0],
        link_lengths: vec![0.5],
        link_radius: 0.25,
        joint_limits: vec![[-1.0, 1.0]],
    };
    let touching = RectObstacle::axis_aligned([0.25, 0.5], [0.125, 0.25]);
    let apart = RectObstacle::axis_aligned([0.25, 0.5 + 1e-12], [0.125, 0.25]);
    let c = |ob| {
        PlanarArmChecker::builder_for_arm(&arm)
            .obstacle(ob)
            .build()
            .unwrap()
    };
    assert!(!c(touching).is_valid(&[0.0]));
    assert!(c(apart).is_valid(&[0.0]));
    // Corner contact: the end cap touches the rectangle's corner exactly.
    let corner = RectObstacle::axis_aligned([0.75 + 0.125, 0.0], [0.125, 0.25]);
    assert!(!c(corner).is_valid(&[0.0]));
    // Self contact of links 0 and 2 folded back onto each other.
    let folded = PlanarArm {
        base: [0.0, 0.0],
        link_lengths: vec![1.0, 0.5, 1.0],
        link_radius: 0.25,
        joint_limits: vec![[-4.0, 4.0]; 3],
    };
    let checker = PlanarArmChecker::builder_for_arm(&folded).build().unwrap();
    let half_pi = std::f64::consts::FRAC_PI_2;
    assert!(!checker.is_valid(&[0.0, half_pi, half_pi]));
    let allowed = PlanarArmChecker::builder_for_arm(&folded)
        .allow_pair(2, 0)
        .build()
        .unwrap();
    assert!(allowed.is_valid(&[0.0, half_pi, half_pi]));
    assert!(!checker.is_valid(&[0.0, 0.0, 4.5]), "outside the limits");
    assert!(!checker.is_valid(&[0.0, 0.0]), "wrong dimension");
    assert!(!checker.is_valid(&[f64::NAN, 0.0, 0.0]));
}

#[test]
fn urdf_arm_forward_kinematics_matches_hand_computed_poses() {
    let robot = RobotModel::from_urdf_file(&arm4_urdf()).unwrap();
    assert_eq!(robot.dof(), 4);
    assert_eq!(robot.links[robot.end_effector].name, "fingertip");
    let limits = robot.joint_limits();
    assert_eq!(limits.bounds()[0], (-3.14159, 3.14159)); // MoPA-RL's value, not PI
    assert_eq!(limits.bounds()[3], (-3.0, 3.0));
    let h = std::f64::consts::FRAC_PI_2;
    // Up, then right, straight: joints at (0,0) (0,0.1) (0.1,0.1) (0.2,0.1), tip (0.3,0.1).
    let poses = robot.link_poses(&[h, -h, 0.0, 0.0]).unwrap();
    let expect = [
        (0.0, 0.0),
        (0.0, 0.0),
        (0.0, 0.1),
        (0.1, 0.1),
        (0.2, 0.1),
        (0.3, 0.1),
    ];
    for (pose, (x, y)) in poses.iter().zip(expect) {
        let t = pose.translation.vector;
        assert!(
            (t.x - x).abs() < 1e-12 && (t.y - y).abs() < 1e-12,
            "{t:?} vs {x},{y}"
        );
    }
    // Tip of a triangle-ish pose: angles 0.3, 0.3+0.4, 0.3+0.4-1.0, ... by hand.
    let q = [0.3, 0.4, -1.0, 2.0];
    let mut th = 0.0;
    let (mut x, mut y) = (0.0, 0.0);
    for v in q {
        th += v;
        x += 0.1 * f64::cos(th);
        y += 0.1 * f64::sin(th);
    }
    let tip = robot.end_effector_pose(&q).unwrap();
    assert!((tip.translation.x - x).abs() < 1e-12 && (tip.translation.y - y).abs() < 1e-12);
    assert!((tip.rotation.angle() - th.abs()).abs() < 1e-12);
    // The fast checker's kinematics agree.
    let fast = PlanarArmChecker::builder_for_robot(&robot)
        .unwrap()
        .build()
        .unwrap();
    let pts = fast.joint_positions(&q);
    assert!((pts[4][0] - x).abs() < 1e-12 && (pts[4][1] - y).abs() < 1e-12);
}

#[test]
fn urdf_arm_matches_the_bench_arm_and_exports_its_scene() {
    let robot = RobotModel::from_urdf_file(&arm4_urdf()).unwrap();
    let bench_scene = PlanningScene::from_json_file(&bench("arm4-obs4.json")).unwrap();
    let task = TaskScene::new(robot)
        .with_object(ManipulableObject {
            name: "puck".into(),
            half_extents: [0.01, 0.01],
        })
        .with_obstacle(bench_scene.obstacles[0]);
    let exported = task
        .export("urdf-arm", 0.01, 1.0, bench_scene.queries.clone())
        .unwrap();
    assert_eq!(exported.arm.link_lengths, vec![0.1; 4]);
    assert_eq!(exported.arm.link_radius, 0.01);
    assert_eq!(exported.arm.joint_limits, bench_scene.arm.joint_limits);
    // The task's checker and the exported scene's checker agree.
    let a = task.planning_checker(0.0).unwrap();
    let b = exported.validity_checker();
    let mut rng = SeededRng::seed_from_u64(3);
    for _ in 0..2000 {
        let q = random_state(&mut rng, &a);
        assert_eq!(a.is_valid(&q), b.is_valid(&q));
    }
    let dir = tempfile::tempdir().unwrap();
    exported.to_json_file(&dir.path().join("s.json")).unwrap();
    assert_eq!(
        PlanningScene::from_json_file(&dir.path().join("s.json")).unwrap(),
        exported
    );
}

const PRISMATIC: &str = r#"<robot name="slider">
  <link name="world"/>
  <joint name="slide" type="prismatic">
    <parent link="world"/><child link="carriage"/>
    <origin xyz="1 2 0" rpy="0 0 0"/><axis xyz="1 0 0"/>
    <limit lower="-0.5" upper="0.5" effort="1" velocity="1"/>
  </joint>
  <link name="carriage"><collision><geometry><box size="0.2 0.1 0.1"/></geometry></collision></link>
  <joint name="mount" type="fixed">
    <parent link="carriage"/><child link="tool"/>
    <origin xyz="0 0.3 0" rpy="0 0 1.5707963267948966"/>
  </joint>
  <link name="tool"><collision><geometry><sphere radius="0.05"/></geometry></collision></link>
</robot>"#;

#[test]
fn prismatic_and_fixed_joints_and_the_general_checker() {
    let robot = RobotModel::from_urdf_str(PRISMATIC, "slider.urdf").unwrap();
    assert_eq!(robot.dof(), 1);
    let poses = robot.link_poses(&[0.25]).unwrap();
    let tool = poses[robot.link_index("tool").unwrap()];
    assert!((tool.translation.x - 1.25).abs() < 1e-12 && (tool.translation.y - 2.3).abs() < 1e-12);
    assert!(
        robot.planar_chain().is_err(),
        "prismatic is not a capsule arm"
    );
    let wall = RectObstacle::axis_aligned([1.6, 2.3], [0.05, 0.5]);
    let checker = ParryChecker::new(robot, &[wall], &[], 0.0).unwrap();
    // Sphere of radius 0.05 at x = 1 + q; the wall's face is at x = 1.55.
    assert!(checker.is_valid(&[0.45]));
    assert!(!checker.is_valid(&[0.5]));
    assert!(!checker.is_valid(&[0.6]), "outside the limits");
}

fn urdf_error(text: &str) -> String {
    RobotModel::from_urdf_str(text, "bad.urdf")
        .unwrap_err()
        .to_string()
}

#[test]
fn malformed_urdf_errors_name_the_element() {
    let e = RobotModel::from_urdf_file(Path::new("/nonexistent/arm.urdf"))
        .unwrap_err()
        .to_string();
    assert!(e.contains("/nonexistent/arm.urdf"), "{e}");

    let good = std::fs::read_to_string(arm4_urdf()).unwrap();
    let e = urdf_error(&good.replacen(
        r#"name="joint2" type="revolute""#,
        r#"name="joint2" type="ball""#,
        1,
    ));
    assert!(
        e.contains("bad.urdf") && e.contains("joint \"joint2\"") && e.contains("ball"),
        "{e}"
    );

    let e = urdf_error(&good.replacen(
        r#"<limit lower="-3.0" upper="3.0" effort="10" velocity="2"/>"#,
        "",
        1,
    ));
    assert!(e.contains("joint \"joint1\"") && e.contains("limit"), "{e}");

    let e = urdf_error(&good.replacen(r#"lower="-3.0" "#, "", 1));
    assert!(e.contains("joint \"joint1\"") && e.contains("lower"), "{e}");

    let e = urdf_error(&good.replacen(
        r#"<collision>
      <origin xyz="0.05 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder length="0.1" radius="0.01"/></geometry>"#,
        r#"<collision>
      <geometry><mesh filename="link.stl"/></geometry>"#,
        1,
    ));
    assert!(e.contains("link \"link0\"") && e.contains("mesh"), "{e}");

    let e = urdf_error(&good.replacen(r#"<child link="link3"/>"#, r#"<child link="link9"/>"#, 1));
    assert!(e.contains("joint \"joint3\"") && e.contains("link9"), "{e}");

    let e = urdf_error("<robot name=\"x\"><link name=\"a\"></robot>");
    assert!(e.contains("bad.urdf") && e.contains("XML"), "{e}");
}

fn arm4() -> PlanningScene {
    PlanningScene::from_json_file(&bench("arm4-obs4.json")).unwrap()
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    /// A valid motion has every state sampled at the resolution valid, and
    /// a blocked one reports a last valid fraction whose state is valid.
    #[test]
    fn motion_validation_is_sound(a in prop::collection::vec(-3.0f64..3.0, 4),
                                  b in prop::collection::vec(-3.0f64..3.0, 4)) {
        let scene = arm4();
        let mv = scene.motion_validator();
        let checker = scene.validity_checker();
        match mv.check_motion(&a, &b) {
            waymaker::MotionCheck::Valid => {
                let d = waymaker::space::distance(&a, &b);
                let n = (d / scene.motion_resolution).ceil().max(1.0) as usize;
                for k in 0..=n {
                    let q = waymaker::space::interpolate(&a, &b, k as f64 / n as f64);
                    prop_assert!(checker.is_valid(&q));
                }
            }
            waymaker::MotionCheck::Invalid { last_valid } => {
                if checker.is_valid(&a) {
                    let q = waymaker::space::interpolate(&a, &b, last_valid);
                    prop_assert!(checker.is_valid(&q));
                }
            }
        }
    }

    /// A larger safety margin never makes a state valid.
    #[test]
    fn margin_is_monotone(q in prop::collection::vec(-3.0f64..3.0, 4), m in 0.0f64..0.05) {
        let scene = arm4();
        let loose = scene.validity_checker();
        let strict = PlanarArmChecker::builder_for_arm(&scene.arm)
            .obstacles(scene.obstacles.iter().copied())
            .safety_margin(m)
            .build()
            .unwrap();
        prop_assert!(!strict.is_valid(&q) || loose.is_valid(&q));
    }

    /// Rotating and translating the whole scene (base and obstacles) about
    /// the base with joint 0 keeps validity away from contact.
    #[test]
    fn validity_is_invariant_under_a_rigid_motion(q in prop::collection::vec(-2.0f64..2.0, 4),
                                                  phi in -1.0f64..1.0, dx in -1.0f64..1.0) {
        let scene = arm4();
        let reference = ParryChecker::from_scene(&scene).unwrap();
        let d = reference.clearance(&q).unwrap();
        prop_assume!(d.abs() > 1e-9);
        let mut moved = scene.clone();
        moved.arm.base = [dx, 0.5 * dx];
        moved.arm.joint_limits[0] = [-4.0, 4.0];
        for ob in &mut moved.obstacles {
            let (s, c) = phi.sin_cos();
            let [x, y] = ob.center;
            ob.center = [c * x - s * y + dx, s * x + c * y + 0.5 * dx];
            ob.angle += phi;
        }
        let mut q2 = q.clone();
        q2[0] += phi;
        prop_assert_eq!(scene.validity_checker().is_valid(&q), moved.validity_checker().is_valid(&q2));
    }
}
