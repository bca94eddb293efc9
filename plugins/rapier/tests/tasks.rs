//! Behaviour of the rapier tasks: resets, control, contact, rewards.

use rand::{Rng, SeedableRng};
use waymaker::{SeededRng, Simulator, StateValidityChecker, TaskConfig};
use waymaker_rapier::config::{default_spec, Pusher4Obs, PusherConfig};
use waymaker_rapier::geometry::{dist, Region};
use waymaker_rapier::world::{ArmWorld, ObjectSpec, PhysicsSettings};
use waymaker_rapier::{make_task, PlanarTask, PushReward, TASK_NAMES};
use waymaker_robot::checker::PlanarArmChecker;
use waymaker_robot::RectObstacle;
use waymaker_robot::{PlanarArm, PlanarTool};

fn exact_checker(task: &PlanarTask, margin: f64) -> PlanarArmChecker {
    obstacle_checker(task, margin, true)
}

fn obstacle_checker(task: &PlanarTask, margin: f64, self_collision: bool) -> PlanarArmChecker {
    let spec = task.spec();
    PlanarArmChecker::builder_for_arm(&spec.arm)
        .obstacles(spec.obstacles.iter().copied())
        .safety_margin(margin)
        .self_collision(self_collision)
        .build()
        .unwrap()
}

#[test]
fn reset_is_deterministic_and_collision_free() {
    for name in TASK_NAMES {
        let mut a = make_task(name).unwrap();
        let mut b = make_task(name).unwrap();
        let checker = exact_checker(&a, 0.0);
        let mut distinct = std::collections::HashSet::new();
        for seed in 0..25 {
            let oa = a.reset(seed);
            b.reset(seed + 1000);
            let ob = b.reset(seed);
            assert_eq!(oa, ob, "{name} seed {seed}");
            assert_eq!(oa.len(), a.observation_dim());
            let q = a.joint_positions();
            assert!(checker.is_valid(&q), "{name} seed {seed}: {q:?}");
            assert!(a.spec().target_region.contains(a.goal()));
            if let Some(o) = a.object_position() {
                assert!(a.spec().target_region.contains(o));
                assert!(dist(o, a.goal()) >= 0.1);
            }
            distinct.insert(format!("{:?}", a.goal()));
        }
        assert!(
            distinct.len() > 20,
            "{name}: goals should vary with the seed"
        );
    }
}

#[test]
fn pusher_goals_lie_beyond_the_object_unless_turned_off() {
    // Along the axis from the base to the target region's centre (+x for the
    // shipped layout), the goal is never nearer than the object: the arm
    // pushes the object away from itself. Sampled independently, about half
    // of the goals would lie between base and object.
    let behind = |cfg: PusherConfig| {
        let mut task = PlanarTask::new(Pusher4Obs(cfg).spec().unwrap()).unwrap();
        (0..200)
            .filter(|&seed| {
                task.reset(seed);
                let (o, g) = (task.object_position().unwrap(), task.goal());
                task.spec().along_push_axis(g) < task.spec().along_push_axis(o)
            })
            .count()
    };
    assert_eq!(behind(PusherConfig::default()), 0);
    let independent = behind(PusherConfig {
        goal_beyond_object: false,
        ..Default::default()
    });
    assert!((60..=140).contains(&independent), "{independent} of 200");
    let spec = Pusher4Obs(PusherConfig::default()).spec().unwrap();
    assert!((spec.along_push_axis([0.3, 0.05]) - 0.3).abs() < 1e-12);
}

#[test]
fn goal_beyond_object_needs_a_target_region_away_from_the_base() {
    let cfg = PusherConfig {
        target_region: Some(Region {
            min: [-0.1, -0.1],
            max: [0.1, 0.1],
        }),
        ..Default::default()
    };
    let err = Pusher4Obs(cfg).spec().unwrap_err().to_string();
    assert!(err.contains("goal_beyond_object"), "{err}");
    assert!(err.contains("target_region"), "{err}");
}

#[test]
fn the_obstacles_block_the_straight_sweep_to_the_front() {
    // From the start (pointing back-down) to a stretched arm in front, the
    // straight joint-space line collides: the arm must go around.
    for name in ["pusher-2obs", "pusher-4obs", "reacher-4obs"] {
        let task = make_task(name).unwrap();
        let checker = task.static_validity_checker();
        let start = [-2.4, 0.0, 0.0, 0.0];
        let goal = [0.0, 0.0, 0.0, 0.0];
        let blocked = (0..=100).any(|k| {
            let t = k as f64 / 100.0;
            let q: Vec<f64> = start
                .iter()
                .zip(&goal)
                .map(|(a, b)| a + t * (b - a))
                .collect();
            !checker.is_valid(&q)
        });
        assert!(blocked, "{name}");
    }
}

fn open_spec() -> waymaker_rapier::TaskSpec {
    let cfg = waymaker_rapier::ReacherConfig {
        obstacles: Some(vec![RectObstacle::axis_aligned(
            [-0.35, -0.35],
            [0.02, 0.02],
        )]),
        initial_qpos: Some(vec![0.0; 4]),
        initial_noise: 0.0,
        ..Default::default()
    };
    waymaker_rapier::Reacher4Obs(cfg).spec().unwrap()
}

#[test]
fn position_control_reaches_a_commanded_target() {
    let mut task = PlanarTask::new(open_spec()).unwrap();
    task.reset(0);
    let target = [0.6, -0.5, 0.4, 0.3];
    let mut steps = None;
    for k in 1..=40 {
        let out = task.step(&target).unwrap();
        if out.terminated {
            task.reset(0);
        }
        let q = task.joint_positions();
        let err = q
            .iter()
            .zip(&target)
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max);
        if err < 2e-3 {
            steps = Some(k);
            break;
        }
    }
    // 0.6 rad at the 3 rad/s reference limit takes 5 steps of 0.04 s.
    let steps = steps.expect("target not reached within 40 steps");
    assert!(steps <= 15, "took {steps} steps");
}

#[test]
fn a_direct_step_of_each_joint_reaches_its_target_in_one_env_step() {
    // The largest direct step (eta = 0.1 rad) of each joint, from rest with
    // the arm stretched (the most inertia about every joint), must end
    // within 10 % of its target in one env step; the torque cap must not
    // stop it short.
    for joint in 0..4 {
        for sign in [1.0, -1.0] {
            let mut task = PlanarTask::new(open_spec()).unwrap();
            task.reset(0);
            let start = task.joint_positions();
            assert!(start.iter().all(|x| x.abs() < 1e-6), "stretched: {start:?}");
            let mut target = start.clone();
            target[joint] += sign * 0.1;
            task.step(&target).unwrap();
            let q = task.joint_positions();
            let err = (q[joint] - target[joint]).abs();
            assert!(
                err <= 0.01,
                "joint {joint} ({sign:+}): ended {err} rad short of a 0.1 rad step"
            );
        }
    }
}

#[test]
fn a_planned_trajectory_is_tracked_at_the_motion_limits() {
    let mut task = PlanarTask::new(open_spec()).unwrap();
    task.reset(0);
    let v = task.motion_limits().velocity[0];
    let dt = task.control_period();
    let mut worst: f64 = 0.0;
    for k in 1..=20 {
        let s = (k as f64 * v * dt).min(0.7);
        let target = [s, -s, s, -s];
        task.step(&target).unwrap();
        let q = task.joint_positions();
        let err = q
            .iter()
            .zip(&target)
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max);
        worst = worst.max(err);
    }
    assert!(worst < 0.015, "tracking error {worst} rad");
}

#[test]
fn the_arm_never_passes_through_an_obstacle_under_random_actions() {
    for name in ["pusher-4obs", "reacher-4obs"] {
        let mut task = make_task(name).unwrap();
        // Contact is soft, so the arm may press a little into an obstacle;
        // measure the deepest penetration (1 mm steps, up to the 10 mm link
        // radius: the checker's limit) and require it to
        // stay well below the obstacles' half size (30 mm): no passing through.
        let checkers: Vec<(f64, PlanarArmChecker)> = (0..=10)
            .map(|mm| {
                let depth = mm as f64 * 1e-3;
                (depth, obstacle_checker(&task, -depth, false))
            })
            .collect();
        let mut rng = SeededRng::seed_from_u64(7);
        let limits = task.joint_limits().clone();
        let mut deepest: f64 = 0.0;
        for episode in 0..3 {
            task.reset(episode);
            for _ in 0..400 {
                let q = task.joint_positions();
                // Random targets up to 0.6 rad away (beyond the paper's eta of
                // 0.1 rad, so that the reference rate limit is active).
                let target: Vec<f64> = q.iter().map(|x| x + rng.random_range(-0.6..=0.6)).collect();
                let out = task.step(&limits.clamp(&target)).unwrap();
                let q = task.joint_positions();
                // Joint limits are hard: pressed by contacts or driven by the
                // other joints, a joint still ends every step inside its limits
                // (up to f32 rounding of the limit itself).
                let inside = limits.clamp(&q);
                let over = q
                    .iter()
                    .zip(&inside)
                    .map(|(a, b)| (a - b).abs())
                    .fold(0.0, f64::max);
                assert!(over < 1e-5, "{name}: joint limit overshoot {over} rad");
                let depth = checkers
                    .iter()
                    .find(|(_, c)| c.is_valid(&inside))
                    .map(|(d, _)| *d)
                    .unwrap_or(f64::INFINITY);
                deepest = deepest.max(depth);
                if out.terminated || out.truncated {
                    break;
                }
            }
        }
        assert!(deepest <= 0.01, "{name}: penetration {deepest} m");
        eprintln!("{name}: deepest penetration {deepest} m");
    }
}

#[test]
fn a_fast_sweep_into_an_obstacle_is_stopped_at_its_surface() {
    // The straight arm swings about its base at the rate limit into the
    // obstacle at (0.13, 0.11), which the second link meets away from its
    // joint; the arm must stop at the surface and stay there.
    let task = make_task("pusher-4obs").unwrap();
    let spec = task.spec().clone();
    let q0 = [0.0; 4];
    assert!(obstacle_checker(&task, 0.0, false).is_valid(&q0));
    let touching = obstacle_checker(&task, -0.01, false);
    let mut world = ArmWorld::new(
        &spec.arm,
        &spec.tool,
        &spec.obstacles,
        None,
        &spec.physics,
        &q0,
    )
    .unwrap();
    let mut q = [0.0; 4];
    for _ in 0..40 {
        world.control_step(&[1.5, 0.0, 0.0, 0.0]);
        world.joint_positions_into(&mut q);
        // The centre line never enters the obstacle: penetration below the
        // 10 mm link radius.
        assert!(touching.is_valid(&q), "passed into the obstacle at {q:?}");
    }
    // Blocked near the touching angle, far from the commanded 1.5 rad.
    assert!(q[0] > 0.3 && q[0] < 0.8, "joint 0 at {}", q[0]);
}

#[test]
fn pushing_moves_the_object() {
    let arm = PlanarArm::planar_arm4();
    let settings = PhysicsSettings::default();
    let start = [0.30, 0.0, 0.0, 0.0];
    let object = [0.35, 0.0];
    let mut world = ArmWorld::new(
        &arm,
        &PlanarTool::bare(&arm),
        &[],
        Some((ObjectSpec { radius: 0.02 }, object)),
        &settings,
        &start,
    )
    .unwrap();
    for k in 1..=40 {
        let a = 0.30 - 0.6 * (k as f64 / 40.0);
        world.control_step(&[a, 0.0, 0.0, 0.0]);
    }
    let moved = world.object_position().unwrap();
    assert!(dist(moved, object) > 0.02, "object at {moved:?}");
    assert!(
        moved[1] < -0.01,
        "swept clockwise, the object goes down: {moved:?}"
    );
    // The object then slides to rest (damping).
    for _ in 0..100 {
        world.control_step(&[-0.9, 0.0, 0.0, 0.0]);
    }
    let v = world.object_velocity().unwrap();
    assert!(v[0].hypot(v[1]) < 1e-3, "object still moving: {v:?}");
}

/// With the gripper, a sideways sweep of the base joint carries an object
/// held between the fingers: the tool's colliders are part of the last
/// link's body. The object ends where it started in the gripper, in front
/// of the palm and between the fingers.
#[test]
fn the_gripper_carries_the_object_through_a_sweep() {
    let robot = waymaker_robot::PlanarRobot::planar_arm4_gripper();
    let settings = PhysicsSettings {
        object_table_friction: 0.5,
        ..PhysicsSettings::default()
    };
    // The object in the gripper, 0.003 m in front of the palm.
    let object = [0.3 + 0.11 + 0.01 + 0.02 + 0.003, 0.0];
    let mut world = ArmWorld::new(
        &robot.arm,
        &robot.tool,
        &[],
        Some((ObjectSpec { radius: 0.02 }, object)),
        &settings,
        &[0.0; 4],
    )
    .unwrap();
    let sweep = 0.5;
    for k in 1..=25 {
        world.control_step(&[sweep * k as f64 / 25.0, 0.0, 0.0, 0.0]);
    }
    for _ in 0..50 {
        world.control_step(&[sweep, 0.0, 0.0, 0.0]);
    }
    let end = world.object_position().unwrap();
    assert!(dist(end, object) > 0.2, "the object stayed at {end:?}");
    // In the last link's frame (the arm stretched, rotated by `sweep`).
    let (s, c) = sweep.sin_cos();
    let local = [c * end[0] + s * end[1] - 0.3, -s * end[0] + c * end[1]];
    assert!(
        local[0] > 0.11 + 0.01 && local[0] < 0.11 + 0.01 + 0.04 && local[1].abs() < 0.01,
        "the object left the gripper: at {local:?} in the last link's frame"
    );
}

/// A task with `arm = "planar_arm4_gripper"`: the end effector it observes
/// is the palm's centre, and the planner's checker counts the gripper, so
/// that some states whose links are clear are invalid by the gripper alone.
#[test]
fn a_task_with_the_gripper_observes_the_palm_and_plans_around_the_gripper() {
    let cfg: Box<dyn TaskConfig> = waymaker::config::from_toml_str(
        "type = \"pusher-4obs\"\narm = \"planar_arm4_gripper\"",
        "t.toml",
    )
    .unwrap();
    let mut task = cfg.build().unwrap();
    let obs = task.reset(3);
    let q = task.joint_positions();
    let robot = waymaker_robot::PlanarRobot::planar_arm4_gripper();
    let palm = robot.tool.end_effector_at(&robot.arm, &q);
    assert_eq!(task.end_effector().unwrap(), palm.to_vec());
    assert_eq!(obs[14..16], palm);
    let spec = default_spec("pusher-4obs").unwrap();
    let links_only = PlanarArmChecker::builder_for_arm(&spec.arm)
        .obstacles(spec.obstacles.iter().copied())
        .safety_margin(spec.planner_safety_margin)
        .build()
        .unwrap();
    let checker = task.static_validity_checker();
    let mut rng = SeededRng::seed_from_u64(4);
    let (mut by_gripper, mut clear) = (0, 0);
    for _ in 0..2000 {
        let q: Vec<f64> = (0..4).map(|_| rng.random_range(-3.0..3.0)).collect();
        let valid = checker.is_valid(&q);
        assert!(
            !valid || links_only.is_valid(&q),
            "{q:?}: valid with the gripper, not without"
        );
        by_gripper += (links_only.is_valid(&q) && !valid) as usize;
        clear += valid as usize;
    }
    assert!(
        by_gripper > 20 && clear > 200,
        "{by_gripper} invalid by the gripper alone, {clear} clear"
    );
}

/// The object's travel after one `step` rad push of the base joint with
/// the arm stretched (the fingertip moves `0.4 step` m through it): from
/// where the push ends to rest, its speed when the push ends, and from
/// where it started to rest.
fn slide_after_a_push(settings: &PhysicsSettings, step: f64) -> (f64, f64, f64) {
    let arm = PlanarArm::planar_arm4();
    let object = [0.40, -0.0305];
    let mut world = ArmWorld::new(
        &arm,
        &PlanarTool::bare(&arm),
        &[],
        Some((ObjectSpec { radius: 0.02 }, object)),
        settings,
        &[0.0; 4],
    )
    .unwrap();
    let target = [-step, 0.0, 0.0, 0.0];
    world.control_step(&target);
    let released = world.object_position().unwrap();
    let v = world.object_velocity().unwrap();
    for _ in 0..100 {
        world.control_step(&target);
    }
    let rest = world.object_position().unwrap();
    let still = world.object_velocity().unwrap();
    assert!(
        still[0].hypot(still[1]) < 1e-6,
        "object still moving: {still:?}"
    );
    (dist(released, rest), v[0].hypot(v[1]), dist(object, rest))
}

#[test]
fn table_friction_stops_a_pushed_object_within_its_coulomb_distance() {
    let mu = 0.5;
    let settings = PhysicsSettings {
        object_linear_damping: 0.0,
        object_table_friction: mu,
        ..Default::default()
    };
    let (slide, v, _) = slide_after_a_push(&settings, 0.1);
    // Constant deceleration mu g: v^2 / (2 mu g), less up to one pipeline
    // step's travel (each step moves at the velocity already slowed).
    let coulomb = v * v / (2.0 * mu * 9.81);
    let dt = settings.substep_s();
    assert!(v > 0.5, "the push was fast: {v} m/s");
    assert!(
        slide <= coulomb + 1e-4 && slide >= coulomb - v * dt - 1e-4,
        "slid {slide} m from {v} m/s; Coulomb {coulomb} m"
    );
    // The viscous damping alone lets each push slide the object more than
    // twice as far as with the table's friction added to it; the figures
    // docs/results.md quotes (`-- --nocapture` prints them).
    let damped = PhysicsSettings::default();
    let with_table = PhysicsSettings {
        object_table_friction: mu,
        ..Default::default()
    };
    for step in [0.02, 0.05, 0.1] {
        let (_, _, far) = slide_after_a_push(&damped, step);
        let (_, _, near) = slide_after_a_push(&with_table, step);
        println!(
            "{step} rad push, fingertip {:.3} m: object moves {far:.3} m (damping only), {near:.3} m (table friction {mu})",
            0.4 * step
        );
        assert!(
            far > 2.0 * near,
            "{step} rad: damping only {far} m, with the table {near} m"
        );
    }
}

fn push_reward(obs: &[f64], variant: PushReward, success: bool) -> f64 {
    let goal = [obs[12], obs[13]];
    let ee = [obs[14], obs[15]];
    let obj = [obs[16], obs[17]];
    let bonus = if success { 150.0 } else { 0.0 };
    let gate = |d: f64| if d < 0.1 { 1.0 - (5.0 * d).tanh() } else { 0.0 };
    match variant {
        // The paper, as printed.
        PushReward::Paper => -0.3 * dist(ee, goal) - 0.9 * dist(ee, obj) + bonus,
        // MoPA-RL's dense variant.
        PushReward::MopaDense => -0.3 * dist(ee, obj) - 0.9 * dist(obj, goal) + bonus,
        // MoPA-RL's current gated reward, written out.
        PushReward::MopaGated => 0.1 * gate(dist(ee, obj)) + 0.3 * gate(dist(obj, goal)) + bonus,
        // The gated reach term with the dense push term.
        PushReward::GatedReach => 0.1 * gate(dist(ee, obj)) - 0.9 * dist(obj, goal) + bonus,
    }
}

#[test]
fn pusher_rewards_follow_the_formula() {
    for variant in [
        PushReward::Paper,
        PushReward::MopaDense,
        PushReward::MopaGated,
        PushReward::GatedReach,
    ] {
        let cfg = PusherConfig {
            reward: variant,
            ..PusherConfig::default()
        };
        let mut task = PlanarTask::new(Pusher4Obs(cfg).spec().unwrap()).unwrap();
        task.reset(3);
        let mut rng = SeededRng::seed_from_u64(1);
        for _ in 0..50 {
            let q = task.joint_positions();
            let target: Vec<f64> = q.iter().map(|x| x + rng.random_range(-0.1..=0.1)).collect();
            let out = task.step(&task.joint_limits().clamp(&target)).unwrap();
            let obs = task.observation();
            let success = dist([obs[16], obs[17]], [obs[12], obs[13]]) < 0.05;
            assert_eq!(out.info.success, success);
            assert!((out.reward - push_reward(&obs, variant, success)).abs() < 1e-9);
            assert_eq!(out.info.end_effector.as_deref(), Some(&obs[14..16]));
            let goal = [obs[12], obs[13]];
            let ee = [obs[14], obs[15]];
            let obj = [obs[16], obs[17]];
            let metrics = task.task_metrics();
            let expected = [
                ("end_effector_goal_distance", dist(ee, goal)),
                ("end_effector_object_distance", dist(ee, obj)),
                ("object_goal_distance", dist(obj, goal)),
            ];
            assert_eq!(metrics.len(), expected.len());
            for ((name, value), (want_name, want)) in metrics.iter().zip(expected) {
                assert_eq!(*name, want_name);
                assert!((value - want).abs() < 1e-12, "{name}: {value} vs {want}");
            }
        }
    }
}

#[test]
fn reacher_reward_is_minus_one_until_success_then_terminates() {
    let mut spec = open_spec();
    let q_goal = [0.5, -0.4, 0.3, 0.2];
    let g = spec.arm.end_effector(&q_goal);
    spec.target_region = Region { min: g, max: g };
    let mut task = PlanarTask::new(spec).unwrap();
    task.reset(0);
    let mut last = None;
    for _ in 0..60 {
        let out = task.step(&q_goal).unwrap();
        let d = dist(task.end_effector_xy(), g);
        assert_eq!(out.reward, if d >= 0.04 { -1.0 } else { 0.0 });
        assert_eq!(out.info.success, d < 0.04);
        if out.terminated {
            last = Some(out);
            break;
        }
    }
    let last = last.expect("the reacher reaches a reachable goal");
    assert!(last.info.success && !last.truncated);
    assert!(
        task.step(&q_goal).is_err(),
        "stepping a finished episode is an error"
    );
}

#[test]
fn episodes_are_truncated_at_the_horizon() {
    let cfg: Box<dyn TaskConfig> =
        waymaker::config::from_toml_str("type = \"pusher-2obs\"\nhorizon = 7", "t.toml").unwrap();
    let mut sim = cfg.build().unwrap();
    sim.reset(0);
    let q = sim.joint_positions();
    for k in 1..=7 {
        let out = sim.step(&q).unwrap();
        assert_eq!(out.truncated, k == 7);
    }
}

#[test]
fn the_default_substep_agrees_with_a_four_times_finer_reference() {
    // The same random joint targets, with the default physics (1 pipeline
    // step x 2 solver substeps per 0.04 s) and with 4 pipeline steps x 2
    // substeps (4x finer in time, collision detection 4x as often).
    let mut fine = PhysicsSettings::default();
    fine.substeps *= 4;
    let mut coarse_task = make_task("pusher-4obs").unwrap();
    let cfg = PusherConfig {
        physics: fine,
        ..Default::default()
    };
    let mut fine_task = PlanarTask::new(Pusher4Obs(cfg).spec().unwrap()).unwrap();
    let mut worst_q: f64 = 0.0;
    for seed in 0..3 {
        coarse_task.reset(seed);
        fine_task.reset(seed);
        let mut rng = SeededRng::seed_from_u64(seed);
        for _ in 0..200 {
            let q = coarse_task.joint_positions();
            let target: Vec<f64> = q.iter().map(|x| x + rng.random_range(-0.1..=0.1)).collect();
            let target = coarse_task.joint_limits().clamp(&target);
            let a = coarse_task.step(&target).unwrap();
            let b = fine_task.step(&target).unwrap();
            let qa = coarse_task.joint_positions();
            let qb = fine_task.joint_positions();
            let e = qa
                .iter()
                .zip(&qb)
                .map(|(x, y)| (x - y).abs())
                .fold(0.0, f64::max);
            worst_q = worst_q.max(e);
            if a.terminated || a.truncated || b.terminated || b.truncated {
                break;
            }
        }
    }
    assert!(
        worst_q < 0.04,
        "joint deviation from the reference {worst_q} rad"
    );
}

#[test]
fn configs_reject_bad_values_naming_the_field() {
    let bad = waymaker::config::from_toml_str::<Box<dyn TaskConfig>>(
        "type = \"reacher-4obs\"\nhorizonn = 3",
        "t.toml",
    )
    .unwrap_err();
    assert!(bad.to_string().contains("horizonn"), "{bad}");
    let build_error = |toml: &str| {
        let cfg: Box<dyn TaskConfig> = waymaker::config::from_toml_str(toml, "t.toml").unwrap();
        cfg.build().err().expect(toml).to_string()
    };
    let err = build_error("type = \"pusher-4obs\"\n[physics]\nsubsteps = 0");
    assert!(err.contains("physics.substeps"), "{err}");
    let err = build_error("type = \"pusher-4obs\"\n[physics]\nobject_table_friction = -0.5");
    assert!(err.contains("physics.object_table_friction"), "{err}");
    let err =
        build_error("type = \"pusher-4obs\"\narm = \"planar_arm4_gripper\"\narm_urdf = \"a.urdf\"");
    assert!(err.contains("arm: is given with arm_urdf"), "{err}");
    assert!(default_spec("pusher-9obs").is_err());
    // An obstacle is the scene format's rectangle: a degenerate one is
    // refused (a physics body needs a size), a missing angle is 0.
    for (obstacle, field) in [
        (
            "{ center = [0.3, 0.3], half_extents = [0.0, 0.02] }",
            "obstacles[0].half_extents",
        ),
        (
            "{ center = [0.3, 0.3], half_extents = [0.02, 0.02], angle = nan }",
            "obstacles[0]",
        ),
    ] {
        let cfg: Box<dyn TaskConfig> = waymaker::config::from_toml_str(
            &format!("type = \"reacher-4obs\"\nobstacles = [{obstacle}]"),
            "t.toml",
        )
        .unwrap();
        let err = cfg.build().err().expect("a bad obstacle is refused");
        assert!(err.to_string().contains(field), "{obstacle}: {err}");
    }
}

#[test]
fn scene_export_round_trips_in_the_bench_format() {
    let scene = waymaker_rapier::planning_scene("pusher-4obs").unwrap();
    assert_eq!(scene.obstacles.len(), 4);
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("scene.json");
    scene.to_json_file(&path).unwrap();
    let back = waymaker_robot::scene::PlanningScene::from_json_file(&path).unwrap();
    assert_eq!(back, scene);
    assert_eq!(back.arm.link_lengths, vec![0.1; 4]);
}

#[test]
fn episodes_render_to_svg_png_and_filmstrip() {
    let mut task = make_task("pusher-4obs").unwrap();
    task.reset(0);
    let mut rec = waymaker_rapier::EpisodeRecorder::new(task.spec());
    rec.record(&task);
    for k in 0..30 {
        let mut q = task.joint_positions();
        q[0] += 0.05;
        q[1] = 0.4 * (k as f64 * 0.2).sin();
        task.step(&q).unwrap();
        rec.record(&task);
    }
    rec.add_target(vec![-0.5, 1.0, 0.5, 0.2]);
    let dir = tempfile::tempdir().unwrap();
    let svg = dir.path().join("e.svg");
    let png = dir.path().join("e.png");
    let strip = dir.path().join("s.png");
    rec.render(&svg).unwrap();
    rec.render(&png).unwrap();
    rec.render_filmstrip(&strip, 4).unwrap();
    let text = std::fs::read_to_string(&svg).unwrap();
    assert!(text.contains("<svg") && text.contains("polygon"));
    assert!(std::fs::metadata(&png).unwrap().len() > 1000);
    assert!(std::fs::metadata(&strip).unwrap().len() > std::fs::metadata(&png).unwrap().len());
    assert!(rec.render(&dir.path().join("e.gif")).is_err());
}
