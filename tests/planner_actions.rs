//! Planner actions on the rapier tasks as the presets configure them: the
//! states the physics produces (a joint at its limit, an arm pressed into an
//! obstacle or folded onto itself) never doom a plan, and planned motions
//! are about as fast per radian as direct steps.

use waymaker::{AugmentedEnv, MotionValidator, PlannerStatus};
use waymaker_experiment::ExperimentConfig;
// Link the plugins so that their typetag registrations are present.
use waymaker_planners as _;
use waymaker_rapier as _;
use waymaker_sac as _;
use waymaker_timing as _;

/// The environment of a shipped preset, with the task table replaced.
fn preset_env(preset: &str, task: Option<&str>) -> AugmentedEnv {
    let path = format!("{}/../configs/{preset}.toml", env!("CARGO_MANIFEST_DIR"));
    let mut text = std::fs::read_to_string(&path).unwrap();
    if let Some(task) = task {
        let start = text.find("[task]").unwrap();
        let end = start + text[start..].find("\n\n").unwrap();
        text.replace_range(start..end, task);
    }
    ExperimentConfig::from_toml_str(&text, &path)
        .unwrap()
        .build_env()
        .unwrap()
}

/// Piecewise map of the presets: `a` in [-1, 1] per joint, 0.5 -> 0.1 rad,
/// 1.0 -> 1.0 rad.
fn action_for(displacement: &[f64]) -> Vec<f64> {
    waymaker::ActionMapping::Piecewise {
        omega: 0.5,
        eta: 0.1,
        action_range: 1.0,
    }
    .to_action(displacement)
}

fn linf(a: &[f64], b: &[f64]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max)
}

/// An open table: one far-away obstacle, the arm stretched.
const OPEN_TASK: &str = "[task]\ntype = \"reacher-4obs\"\nobstacles = [{ center = [-0.35, -0.35], half_extents = [0.02, 0.02] }]\ninitial_qpos = [0.0, 0.0, 0.0, 0.0]\ninitial_noise = 0.0";

#[test]
fn a_planner_action_away_from_the_base_joint_limit_succeeds() {
    let mut env = preset_env("pusher-4obs-mp-sac", Some(OPEN_TASK));
    env.reset(0);
    let lower = env.simulator().joint_limits().bounds()[0].0;
    // Drive joint 0 onto its lower limit with direct steps, and press on.
    for _ in 0..40 {
        env.step(&action_for(&[-0.1, 0.0, 0.0, 0.0])).unwrap();
    }
    let raw = env.simulator().joint_positions();
    assert!(
        (raw[0] - lower).abs() < 1e-5,
        "joint 0 at {} (limit {lower})",
        raw[0]
    );
    let q = env.joint_positions();
    assert!(q[0] >= lower, "clamped into the limits: {q:?}");
    let s = env.step(&action_for(&[0.8, 0.0, 0.0, 0.0])).unwrap();
    assert!(s.info.planned);
    assert_eq!(s.info.planner_status, Some(PlannerStatus::ExactSolution));
    assert!(!s.info.planner_failed);
    let after = env.joint_positions();
    assert!((after[0] - (q[0] + 0.8)).abs() < 0.02, "{after:?}");
}

#[test]
fn planned_motions_are_about_as_fast_per_radian_as_direct_steps() {
    for (rad, max_steps) in [(1.0, 12), (0.2, 4)] {
        for joint in 0..4 {
            let mut env = preset_env("pusher-4obs-mp-sac", Some(OPEN_TASK));
            env.reset(0);
            let mut d = vec![0.0; 4];
            d[joint] = rad;
            let s = env.step(&action_for(&d)).unwrap();
            assert!(s.info.planned && s.info.straight_line, "{:?}", s.info);
            assert!(
                s.duration <= max_steps,
                "a {rad} rad planner action of joint {joint} took {} env steps",
                s.duration
            );
        }
    }
}

/// Presses the arm into an obstacle or onto itself by commanding direct
/// steps toward `target` for `steps` steps; returns whether the state ended
/// invalid for the planner's checker. The tests below make the planner ask
/// for 5 mm of clearance, so that a resting contact (the physics keeps the
/// default arm within about 2 mm) is a start the planner rejects, as deeper
/// contacts are under the default margin.
fn press(env: &mut AugmentedEnv, target: &[f64], steps: usize) -> bool {
    for _ in 0..steps {
        let q = env.joint_positions();
        let d: Vec<f64> = target
            .iter()
            .zip(&q)
            .map(|(t, x)| (t - x).clamp(-0.1, 0.1))
            .collect();
        env.step(&action_for(&d)).unwrap();
    }
    !env.motion_validator()
        .state_checker()
        .is_valid(&env.joint_positions())
}

#[test]
fn a_planner_action_from_an_arm_pressed_into_an_obstacle_escapes_it() {
    // The obstacle at (0.13, 0.11) lies across the arm's sweep from the
    // stretched pose toward +y.
    let task = "[task]\ntype = \"reacher-4obs\"\nobstacles = [{ center = [0.2, 0.12], half_extents = [0.03, 0.03] }]\ninitial_qpos = [0.0, 0.0, 0.0, 0.0]\ninitial_noise = 0.0\nplanner_safety_margin = 0.005";
    let mut env = preset_env("pusher-4obs-mp-sac", Some(task));
    env.reset(0);
    let pressed = press(&mut env, &[1.2, 0.0, 0.0, 0.0], 30);
    assert!(
        pressed,
        "the arm must end pressed into the obstacle: {:?}",
        env.joint_positions()
    );
    let q = env.joint_positions();
    // Ask to swing back and beyond: the plan starts by leaving the contact.
    let s = env.step(&action_for(&[-0.8, 0.3, 0.0, 0.0])).unwrap();
    assert!(s.info.start_escaped, "{:?}", s.info);
    assert!(!s.info.planner_failed, "{:?}", s.info.planner_status);
    assert!(linf(&env.joint_positions(), &q) > 0.5);
}

#[test]
fn a_planner_action_from_an_arm_folded_onto_itself_succeeds() {
    // Folding links come to rest a few millimetres apart (the physics'
    // speculative contacts stop them before they touch), a start the
    // planner accepts; the escape from deeper self-contact is the one the
    // core's tests check on the point robot. Either way the unfolding
    // action must succeed rather than hold the arm folded.
    let mut env = preset_env("pusher-4obs-mp-sac", Some(OPEN_TASK));
    env.reset(0);
    press(&mut env, &[0.0, 3.0, 3.0, 0.0], 60);
    let folded = env.joint_positions();
    assert!(folded[1] > 1.5 && folded[2] > 1.5, "folded: {folded:?}");
    let s = env.step(&action_for(&[0.0, -0.8, -0.8, 0.0])).unwrap();
    assert!(!s.info.planner_failed, "{:?}", s.info.planner_status);
    let checker = env.simulator().static_validity_checker();
    assert!(checker.is_valid(&env.joint_positions()));
    assert!(env.joint_positions()[1] < folded[1] - 0.5);
}
