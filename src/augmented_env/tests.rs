//! Tests of Algorithm 1 on the point robot among boxes.

use super::*;
use crate::testing::{FixedStepParameterizer, PointRobotSim, ScriptedPlanner, StraightLinePlanner};
use crate::{ActionMapping, ActionRouter, AlwaysPlan, GatedThreshold, NeverPlan, NormThreshold};

const STEP: f64 = 0.05;

fn sim_at(start: [f64; 2]) -> PointRobotSim {
    PointRobotSim::builder()
        .start(start)
        .start_noise(0.0)
        .build()
}

fn env_with(
    sim: PointRobotSim,
    planner: Box<dyn Planner>,
    router: Box<dyn ActionRouter>,
    settings: AugmentedEnvSettings,
) -> AugmentedEnv {
    AugmentedEnv::builder(Box::new(sim))
        .planner(planner)
        .time_parameterizer(Box::new(FixedStepParameterizer::new(STEP)))
        .action_space(linear(router))
        .settings(settings)
        .build()
        .expect("valid env")
}

/// The linear map with `A = 2` routed by `router`.
fn linear(router: Box<dyn ActionRouter>) -> ActionSpace {
    ActionSpace::new(ActionMapping::Linear { action_range: 2.0 }, router).unwrap()
}

fn default_env(start: [f64; 2]) -> AugmentedEnv {
    env_with(
        sim_at(start),
        Box::new(StraightLinePlanner),
        Box::new(NormThreshold { eta: 0.1 }),
        AugmentedEnvSettings::default(),
    )
}

fn q(env: &AugmentedEnv) -> Vec<f64> {
    env.simulator().joint_positions()
}

fn close(a: &[f64], b: &[f64], tol: f64) -> bool {
    a.iter().zip(b).all(|(x, y)| (x - y).abs() <= tol)
}

#[test]
fn a_small_action_is_one_direct_step() {
    let mut env = default_env([-0.8, 0.0]);
    env.reset(1);
    // 0.02 * A(2) = 0.04 <= eta
    let s = env.step(&[0.02, -0.01]).unwrap();
    assert_eq!(s.duration, 1);
    assert!(!s.info.planned);
    assert_eq!(s.info.route, Route::Direct);
    assert!(close(&q(&env), &[-0.76, -0.02], 1e-12));
    let dist = ((-0.76f64 - 0.8).powi(2) + 0.02f64.powi(2)).sqrt();
    assert!((s.reward + dist).abs() < 1e-12);
    assert_eq!(env.counters().env_steps, 1);
    assert_eq!(env.counters().policy_interactions, 1);
}

#[test]
fn a_planner_step_lasts_h_steps_and_sums_discounted_rewards() {
    for aggregation in [RewardAggregation::Discounted, RewardAggregation::Sum] {
        let settings = AugmentedEnvSettings {
            reward_aggregation: aggregation,
            gamma: 0.9,
            ..Default::default()
        };
        let mut env = env_with(
            sim_at([-0.8, 0.0]),
            Box::new(StraightLinePlanner),
            Box::new(NormThreshold { eta: 0.1 }),
            settings,
        );
        env.reset(1);
        // displacement (0.4, 0.4): length 0.566 -> 12 samples of <= 0.05
        let s = env.step(&[0.2, 0.2]).unwrap();
        assert!(s.info.planned && s.info.straight_line);
        assert_eq!(s.duration, 12);
        assert_eq!(s.info.samples.len(), 12);
        assert!(close(&q(&env), &[-0.4, 0.4], 1e-12));
        // Replay the same targets on a fresh simulator to get each reward.
        let mut sim = sim_at([-0.8, 0.0]);
        sim.reset(1);
        let mut expected = 0.0;
        let mut discount = 1.0;
        for k in 1..=12 {
            let t = k as f64 / 12.0;
            let r = sim.step(&[-0.8 + 0.4 * t, 0.4 * t]).unwrap().reward;
            assert!((r - s.info.samples[k - 1].reward).abs() < 1e-12);
            expected += discount * r;
            if aggregation == RewardAggregation::Discounted {
                discount *= 0.9;
            }
        }
        assert!((s.reward - expected).abs() < 1e-9, "{aggregation:?}");
        assert_eq!(env.counters().env_steps, 12);
        assert_eq!(env.counters().policy_interactions, 1);
    }
}

#[test]
fn the_planner_is_called_only_when_the_straight_line_is_blocked() {
    let planner = ScriptedPlanner::via(vec![vec![-0.4, 0.7], vec![0.4, 0.7]]);
    let calls = planner.calls.clone();
    let mut env = env_with(
        sim_at([-0.8, 0.0]),
        Box::new(planner),
        Box::new(NormThreshold { eta: 0.1 }),
        AugmentedEnvSettings::default(),
    );
    env.reset(1);
    let free = env.step(&[0.1, 0.1]).unwrap();
    assert!(free.info.straight_line);
    assert_eq!(*calls.lock().unwrap(), 0);
    // Across the wall: the straight line is blocked, the planner goes around.
    let s = env.step(&[0.75, -0.1]).unwrap();
    assert_eq!(*calls.lock().unwrap(), 1);
    assert!(!s.info.straight_line && !s.info.planner_failed);
    assert_eq!(s.info.planner_status, Some(PlannerStatus::ExactSolution));
    assert!(close(&q(&env), &[0.9, 0.0], 1e-12), "{:?}", q(&env));
    assert!(s.duration > 30);
    assert_eq!(env.counters().straight_line_actions, 1);
}

/// The point robot at (-0.5, 0) in front of the wall, straight-line
/// planner, planning above 0.1.
fn wall_env(settings: AugmentedEnvSettings) -> AugmentedEnv {
    env_with(
        sim_at([-0.5, 0.0]),
        Box::new(StraightLinePlanner),
        Box::new(NormThreshold { eta: 0.1 }),
        settings,
    )
}

#[test]
fn an_invalid_target_backs_off_toward_q() {
    let settings = AugmentedEnvSettings {
        invalid_target: InvalidTargetHandling::BackOff {
            step: 0.04,
            max_tries: 100,
        },
        ..Default::default()
    };
    let mut env = wall_env(settings);
    env.reset(1);
    // g = (0, 0) is inside the wall [-0.2, 0.2] x [-0.5, 0.5].
    let s = env.step(&[0.25, 0.0]).unwrap();
    assert_eq!(s.info.goal_candidates_tried, 6);
    assert!(s.info.target_adjusted);
    let g = s.info.target.clone().unwrap();
    assert!(close(&g, &[-0.24, 0.0], 1e-12), "{g:?}");
    assert!(close(&q(&env), &[-0.24, 0.0], 1e-12));
    assert!(!s.info.planner_failed);
}

#[test]
fn an_invalid_target_fails_when_back_off_is_off_or_exhausted() {
    for handling in [
        InvalidTargetHandling::Fail,
        InvalidTargetHandling::BackOff {
            step: 0.04,
            max_tries: 3,
        },
    ] {
        let settings = AugmentedEnvSettings {
            invalid_target: handling,
            ..Default::default()
        };
        let mut env = wall_env(settings);
        env.reset(1);
        let s = env.step(&[0.25, 0.0]).unwrap();
        assert!(s.info.planner_failed);
        assert_eq!(s.info.planner_status, Some(PlannerStatus::InvalidGoal));
        assert_eq!(s.duration, 1);
        assert!(close(&q(&env), &[-0.5, 0.0], 1e-12));
        assert_eq!(env.counters().planner_failures, 1);
    }
}

#[test]
fn a_planner_failure_costs_one_step_and_is_reported() {
    let settings = AugmentedEnvSettings {
        failure_penalty: -5.0,
        ..Default::default()
    };
    let mut env = env_with(
        sim_at([-0.8, 0.0]),
        Box::new(ScriptedPlanner::failing(PlannerStatus::Timeout)),
        Box::new(NormThreshold { eta: 0.1 }),
        settings,
    );
    env.reset(1);
    let s = env.step(&[0.8, 0.0]).unwrap();
    assert!(s.info.planner_failed && s.info.planned);
    assert_eq!(s.info.planner_status, Some(PlannerStatus::Timeout));
    assert_eq!(s.duration, 1);
    assert!(close(&q(&env), &[-0.8, 0.0], 1e-12));
    assert!((s.reward - (-1.6 - 5.0)).abs() < 1e-12);
    assert_eq!(env.counters().env_steps, 1);

    let settings = AugmentedEnvSettings {
        planner_failure: PlannerFailureHandling::ClippedStep { max_step: 0.05 },
        ..Default::default()
    };
    let mut env = env_with(
        sim_at([-0.8, 0.0]),
        Box::new(ScriptedPlanner::failing(PlannerStatus::NoSolution)),
        Box::new(NormThreshold { eta: 0.1 }),
        settings,
    );
    env.reset(1);
    let s = env.step(&[0.8, 0.0]).unwrap();
    assert!(s.info.planner_failed);
    assert!(close(&q(&env), &[-0.75, 0.0], 1e-12));
}

#[test]
fn an_episode_that_ends_mid_path_stops_the_path() {
    // The goal (0.8, 0) lies on the way from (0.3, 0) to (1.0, 0).
    let mut env = env_with(
        PointRobotSim::builder()
            .start([0.3, 0.0])
            .start_noise(0.0)
            .goal_tolerance(0.06)
            .boxes(vec![])
            .build(),
        Box::new(StraightLinePlanner),
        Box::new(NormThreshold { eta: 0.1 }),
        AugmentedEnvSettings::default(),
    );
    env.reset(1);
    let s = env.step(&[0.35, 0.0]).unwrap();
    assert!(s.terminated && s.info.success);
    assert_eq!(s.duration, 9); // 0.3 + 9 * 0.05 = 0.75, within 0.06 of 0.8
    assert!(close(&q(&env), &[0.75, 0.0], 1e-9));

    // Truncation by the horizon also stops the path.
    let mut env = env_with(
        PointRobotSim::builder()
            .start([-0.8, 0.0])
            .start_noise(0.0)
            .horizon(5)
            .build(),
        Box::new(StraightLinePlanner),
        Box::new(NormThreshold { eta: 0.1 }),
        AugmentedEnvSettings::default(),
    );
    env.reset(1);
    let s = env.step(&[0.0, 0.4]).unwrap();
    assert!(s.truncated && !s.terminated);
    assert_eq!(s.duration, 5);
}

#[test]
fn each_router_routes_as_documented() {
    // AlwaysPlan: even a tiny action goes through the planning pipeline.
    let mut env = env_with(
        sim_at([-0.8, 0.0]),
        Box::new(StraightLinePlanner),
        Box::new(AlwaysPlan),
        AugmentedEnvSettings::default(),
    );
    env.reset(1);
    let s = env.step(&[0.01, 0.0]).unwrap();
    assert!(s.info.planned && s.info.straight_line);

    // NeverPlan: a large action is one direct step (the robot moves at most
    // its per-step limit), and no planner is needed to build the env.
    let mut env = AugmentedEnv::builder(Box::new(sim_at([-0.8, 0.0])))
        .action_space(linear(Box::new(NeverPlan)))
        .build()
        .unwrap();
    env.reset(1);
    let s = env.step(&[0.5, 0.0]).unwrap();
    assert!(!s.info.planned);
    assert_eq!(s.duration, 1);
    assert!(close(&q(&env), &[-0.7, 0.0], 1e-12));

    // Gated: the extra (last) dimension decides.
    let mut env = env_with(
        sim_at([-0.8, 0.0]),
        Box::new(StraightLinePlanner),
        Box::new(GatedThreshold { threshold: 0.0 }),
        AugmentedEnvSettings::default(),
    );
    env.reset(1);
    assert_eq!(env.action_dim(), 3);
    assert!(env.step(&[0.0, 0.2, 0.5]).unwrap().info.planned);
    assert!(!env.step(&[0.0, 0.2, -0.5]).unwrap().info.planned);
    assert!(env.step(&[0.0, 0.2]).is_err());

    // NormThreshold: strictly greater than eta plans.
    let r = NormThreshold { eta: 0.1 };
    assert_eq!(r.route(&[], &[0.1, -0.1]), Route::Direct);
    assert_eq!(r.route(&[], &[0.1, -0.1000001]), Route::Plan);
}

#[test]
fn both_action_mappings_reach_the_env() {
    let mapping = ActionMapping::Piecewise {
        omega: 0.5,
        eta: 0.1,
        action_range: 1.0,
    };
    let mut env = AugmentedEnv::builder(Box::new(sim_at([-0.8, 0.0])))
        .planner(Box::new(StraightLinePlanner))
        .time_parameterizer(Box::new(FixedStepParameterizer::new(STEP)))
        .action_space(ActionSpace::new(mapping, Box::new(NormThreshold { eta: 0.1 })).unwrap())
        .build()
        .unwrap();
    env.reset(1);
    // |a| = 0.5 = omega -> displacement exactly eta: direct.
    let s = env.step(&[0.5, 0.0]).unwrap();
    assert!(!s.info.planned);
    assert!(close(&q(&env), &[-0.7, 0.0], 1e-12));
    // 0.75 -> 0.1 + 0.5 * 0.9 = 0.55: planned, straight line.
    let s = env.step(&[0.0, 0.75]).unwrap();
    assert!(s.info.planned);
    assert!(close(&q(&env), &[-0.7, 0.55], 1e-12));
}

#[test]
fn a_planning_router_without_a_planner_is_a_config_error() {
    let err = AugmentedEnv::builder(Box::new(sim_at([-0.8, 0.0])))
        .build()
        .err()
        .expect("must fail");
    assert!(err.to_string().contains("planner"), "{err}");
}

#[test]
fn bad_actions_are_errors_not_panics() {
    let mut env = default_env([-0.8, 0.0]);
    env.reset(1);
    assert!(matches!(env.step(&[0.1]), Err(Error::Dimension { .. })));
    assert!(matches!(
        env.step(&[f64::NAN, 0.0]),
        Err(Error::InvalidInput(_))
    ));
    let bad = AugmentedEnvSettings {
        gamma: 1.5,
        ..Default::default()
    };
    assert!(AugmentedEnv::builder(Box::new(sim_at([-0.8, 0.0])))
        .action_space(linear(Box::new(NeverPlan)))
        .settings(bad)
        .build()
        .is_err());
}

#[test]
fn the_same_seed_replays_the_same_episode() {
    let run = || {
        let mut env = default_env([-0.8, 0.0]);
        let mut obs = env.reset(42);
        for a in [[0.3, 0.2], [0.01, 0.0], [-0.2, 0.3]] {
            obs.extend(env.step(&a).unwrap().observation);
        }
        obs
    };
    assert_eq!(run(), run());
}

#[test]
fn an_invalid_target_is_projected_to_the_nearest_valid_goal() {
    // g = (0.15, 0) is 0.05 from the wall's far face and 0.35 from its near
    // face: projection picks the far side, where back-off toward q would
    // pick the near one. The scripted planner goes around the wall.
    let planner = ScriptedPlanner::via(vec![vec![-0.4, 0.7], vec![0.4, 0.7]]);
    let mut env = env_with(
        sim_at([-0.5, 0.0]),
        Box::new(planner),
        Box::new(NormThreshold { eta: 0.1 }),
        AugmentedEnvSettings::default(),
    );
    env.reset(1);
    let s = env.step(&[0.325, 0.0]).unwrap();
    assert!(!s.info.planner_failed, "{:?}", s.info.planner_status);
    assert!(s.info.target_adjusted && s.info.goal_candidates_tried > 0);
    let g = s.info.target.clone().unwrap();
    assert!(g[0] > 0.2 && distance_to(&g, &[0.15, 0.0]) < 0.15, "{g:?}");
    assert!(close(&q(&env), &g, 1e-12));
    assert_eq!(env.counters().targets_adjusted, 1);
}

#[test]
fn a_projection_that_finds_nothing_can_fall_back_to_backing_off() {
    // g = (0, 0) is 0.2 deep in the wall: a 0.1 rad ball around it holds no
    // valid state, so projection alone fails; with `then_back_off` the
    // goal is the valid point of the line back toward q nearest g, in steps
    // of 0.05.
    for then_back_off in [false, true] {
        let settings = AugmentedEnvSettings {
            invalid_target: InvalidTargetHandling::Project {
                max_distance: 0.1,
                rings: 2,
                samples_per_ring: 16,
                then_back_off,
            },
            ..Default::default()
        };
        let mut env = wall_env(settings);
        env.reset(1);
        let s = env.step(&[0.25, 0.0]).unwrap();
        assert_eq!(s.info.planner_failed, !then_back_off, "{then_back_off}");
        if then_back_off {
            let g = s.info.target.clone().unwrap();
            assert!(
                g[0] < -0.2 + 1e-9 && g[0] > -0.25 - 1e-9 && g[1] == 0.0,
                "{g:?}"
            );
            assert!(close(&q(&env), &g, 1e-12));
        } else {
            assert_eq!(s.info.planner_status, Some(PlannerStatus::InvalidGoal));
            assert!(close(&q(&env), &[-0.5, 0.0], 1e-12));
        }
    }
}

fn distance_to(a: &[f64], b: &[f64]) -> f64 {
    crate::space::distance(a, b)
}

#[test]
fn a_target_clipped_onto_the_current_state_is_a_direct_step() {
    // At the corner (1, 1) of the joint box, a large action further out is
    // clipped onto q: nothing to plan, no failure.
    let mut env = default_env([0.95, 0.95]);
    env.reset(1);
    for _ in 0..3 {
        env.step(&[0.05, 0.05]).unwrap();
    }
    assert!(close(&q(&env), &[1.0, 1.0], 1e-12));
    let s = env.step(&[1.0, 1.0]).unwrap();
    assert_eq!(s.info.route, Route::Direct);
    assert!(!s.info.planned && !s.info.planner_failed);
    assert_eq!(s.duration, 1);
    assert_eq!(env.counters().planner_actions, 0);
    // Clipped to a small displacement: a direct step of what is left.
    let s = env.step(&[1.0, -0.02]).unwrap();
    assert_eq!(s.info.route, Route::Direct);
    assert!(close(&q(&env), &[1.0, 0.96], 1e-12), "{:?}", q(&env));
}

/// A point robot that sinks 0.01 into boxes it is driven against, its
/// contact-tolerant checker allowing that.
fn pressed_env(settings: AugmentedEnvSettings) -> AugmentedEnv {
    let sim = PointRobotSim::builder()
        .start([-0.3, 0.0])
        .start_noise(0.0)
        .penetration(0.01)
        .build();
    env_with(
        sim,
        Box::new(StraightLinePlanner),
        Box::new(NormThreshold { eta: 0.1 }),
        settings,
    )
}

#[test]
fn a_planner_action_from_a_state_pressed_into_an_obstacle_escapes_it() {
    let mut env = pressed_env(AugmentedEnvSettings::default());
    env.reset(1);
    // Drive into the wall (x >= -0.2) with direct steps: the robot sinks in.
    for _ in 0..4 {
        env.step(&[0.05, 0.0]).unwrap();
    }
    let pressed = q(&env);
    assert!(
        pressed[0] > -0.2 && pressed[0] <= -0.19 + 1e-9,
        "{pressed:?}"
    );
    let strict = env.simulator().static_validity_checker();
    assert!(!strict.is_valid(&pressed), "the start must be in contact");
    // A planner action up and away: the path first leaves the contact
    // along the line to the goal, then goes there.
    let s = env.step(&[-0.05, 0.3]).unwrap();
    assert!(!s.info.planner_failed, "{:?}", s.info.planner_status);
    assert!(s.info.start_escaped);
    assert!(strict.is_valid(&q(&env)), "ends valid: {:?}", q(&env));
    assert!(q(&env)[1] > 0.5, "moved up: {:?}", q(&env));
    assert_eq!(env.counters().start_escapes, 1);
    // Asked to go further in, the target is projected out of the wall and
    // the escape found around the start.
    env.reset(1);
    for _ in 0..4 {
        env.step(&[0.05, 0.0]).unwrap();
    }
    let s = env.step(&[0.075, 0.0]).unwrap();
    assert!(
        s.info.start_escaped && s.info.target_adjusted,
        "{:?}",
        s.info
    );
    assert!(!s.info.planner_failed, "{:?}", s.info.planner_status);
    assert!(strict.is_valid(&q(&env)));
}

#[test]
fn without_escapes_a_pressed_start_fails_as_invalid_start() {
    let settings = AugmentedEnvSettings {
        start_escape_distance: 0.0,
        ..Default::default()
    };
    let mut env = pressed_env(settings);
    env.reset(1);
    for _ in 0..4 {
        env.step(&[0.05, 0.0]).unwrap();
    }
    let s = env.step(&[-0.3, 0.0]).unwrap();
    assert!(s.info.planner_failed);
    assert_eq!(s.info.planner_status, Some(PlannerStatus::InvalidStart));
    assert_eq!(env.counters().failed_invalid_start, 1);
}

#[test]
fn an_adjusted_target_costs_the_configured_penalty_and_nothing_else_changes() {
    // g = (0, 0) is inside the wall; the projection moves it to a valid goal.
    let run = |penalty: f64| {
        let mut env = wall_env(AugmentedEnvSettings {
            adjusted_target_penalty: penalty,
            ..Default::default()
        });
        env.reset(1);
        let adjusted = env.step(&[0.25, 0.0]).unwrap();
        assert!(adjusted.info.target_adjusted && !adjusted.info.planner_failed);
        let valid = env.step(&[-0.15, 0.0]).unwrap();
        assert!(valid.info.planned && !valid.info.target_adjusted);
        (adjusted, valid, q(&env))
    };
    let (a0, v0, q0) = run(0.0);
    let (a1, v1, q1) = run(-2.0);
    assert!((a1.reward - (a0.reward - 2.0)).abs() < 1e-12);
    assert!((a1.undiscounted_reward - (a0.undiscounted_reward - 2.0)).abs() < 1e-12);
    assert_eq!(a1.info.samples, a0.info.samples);
    assert_eq!((v1.reward, q1), (v0.reward, q0));
    let bad = AugmentedEnvSettings {
        adjusted_target_penalty: f64::NAN,
        ..Default::default()
    };
    let err = bad.validate().unwrap_err().to_string();
    assert!(err.contains("env.adjusted_target_penalty"), "{err}");
}

#[test]
fn a_planner_that_takes_the_straight_line_itself_is_counted_as_straight_line() {
    // With the environment's own straight-line check off, the planner's
    // stats say whether it took the straight line.
    let settings = AugmentedEnvSettings {
        interpolate_first: false,
        ..AugmentedEnvSettings::default()
    };
    let mut env = env_with(
        sim_at([-0.8, 0.0]),
        Box::new(StraightLinePlanner),
        Box::new(NormThreshold { eta: 0.1 }),
        settings,
    );
    env.reset(1);
    let s = env.step(&[0.1, 0.1]).unwrap();
    assert!(s.info.planned && s.info.straight_line, "{:?}", s.info);
    assert_eq!(env.counters().straight_line_actions, 1);
}
