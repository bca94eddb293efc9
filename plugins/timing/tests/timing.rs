//! Behaviour of the time parameterizers: limits, rest, optimality, errors.

use proptest::prelude::*;
use waymaker::{JointPath, MotionLimits, TimeParameterizer, TimeParameterizerConfig, Trajectory};
use waymaker_timing::jerk::{self, JerkProfile, PointToPointMove};
use waymaker_timing::timed::{max_limit_ratios, ContinuousTrajectory};
use waymaker_timing::topp::{self, ToppSettings};
use waymaker_timing::trapezoidal::rest_to_rest_duration;
use waymaker_timing::{
    JerkLimitedConfig, JerkLimitedParameterizer, PathCurve, PathShape, ToppConfig,
    ToppParameterizer, TrapezoidalParameterizer,
};

const TOL: f64 = 1e-6;

fn limits4() -> MotionLimits {
    MotionLimits::uniform(4, 1.0, 2.0)
}

fn bench_like_path() -> Vec<Vec<f64>> {
    vec![
        vec![-1.657403, -1.052758, 1.205098, 0.328648],
        vec![-1.623485, -0.267492, -0.083795, -1.361044],
        vec![0.938309, -1.545312, -0.435087, 0.066961],
        vec![-0.277488, 0.347194, 0.951351, 1.825069],
        vec![-0.863195, 0.594189, 0.784864, -0.829117],
    ]
}

fn spline_topp(grid: usize) -> ToppParameterizer {
    ToppParameterizer::new(ToppConfig {
        path_shape: PathShape::Spline,
        grid_points: grid,
        ..ToppConfig::default()
    })
}

/// Every sample within limits (up to `TOL`), finite, and the last one the
/// goal at rest.
fn check_samples(traj: &Trajectory, limits: &MotionLimits, goal: &[f64]) {
    assert!(!traj.is_empty());
    for (k, (v, a)) in traj.velocities.iter().zip(&traj.accelerations).enumerate() {
        for j in 0..v.len() {
            assert!(
                v[j].abs() <= limits.velocity[j] * (1.0 + TOL),
                "sample {k} joint {j} v {}",
                v[j]
            );
            assert!(
                a[j].abs() <= limits.acceleration[j] * (1.0 + TOL),
                "sample {k} joint {j} a {}",
                a[j]
            );
        }
    }
    assert!(traj.positions.iter().flatten().all(|x| x.is_finite()));
    assert_eq!(traj.positions.last().unwrap().as_slice(), goal);
    assert!(traj.velocities.last().unwrap().iter().all(|v| *v == 0.0));
    assert!(traj.accelerations.last().unwrap().iter().all(|v| *v == 0.0));
    let expected = (traj.duration / traj.dt - 1e-9).ceil().max(1.0) as usize;
    assert_eq!(traj.len(), expected);
}

#[test]
fn topp_spline_respects_limits_on_dense_sampling_and_at_every_sample() {
    let w = bench_like_path();
    let limits = limits4();
    let p = spline_topp(120);
    let timed = p.time(&JointPath::new(w.clone()), &limits).unwrap();
    let (rv, ra) = timed.max_limit_ratios_dense(&limits, 20);
    assert!(rv <= 1.0 + TOL && ra <= 1.0 + TOL, "{rv} {ra}");
    // Some limit is active: the timing is not needlessly slow.
    assert!(rv.max(ra) > 0.999, "{rv} {ra}");
    let (rv, ra) = max_limit_ratios(&timed, &limits, 20_000);
    assert!(rv <= 1.0 + TOL && ra <= 1.0 + TOL);
    let traj = spline_topp(120)
        .parameterize(&JointPath::new(w.clone()), &limits, 0.01)
        .unwrap();
    check_samples(&traj, &limits, w.last().unwrap());
}

#[test]
fn motion_starts_and_ends_at_rest() {
    let w = bench_like_path();
    let timed = spline_topp(80)
        .time(&JointPath::new(w.clone()), &limits4())
        .unwrap();
    let n = 4;
    let (mut q, mut qd, mut qdd) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
    timed.state_at(0.0, &mut q, &mut qd, &mut qdd);
    assert!(qd.iter().all(|v| v.abs() < 1e-12));
    for (a, b) in q.iter().zip(&w[0]) {
        assert!((a - b).abs() < 1e-12);
    }
    timed.state_at(timed.duration(), &mut q, &mut qd, &mut qdd);
    assert!(qd.iter().all(|v| v.abs() < 1e-9), "{qd:?}");
    for (a, b) in q.iter().zip(w.last().unwrap()) {
        assert!((a - b).abs() < 1e-9);
    }
}

#[test]
fn straight_segment_matches_closed_form_bang_coast_bang_and_bang_bang() {
    let limits = MotionLimits {
        velocity: vec![1.0, 0.5, 2.0],
        acceleration: vec![2.0, 3.0, 1.0],
        jerk: None,
    };
    for (goal, label) in [
        (vec![3.0, -2.0, 1.0], "coast"),
        (vec![0.1, -0.05, 0.02], "bang-bang"),
    ] {
        let start = vec![0.0; 3];
        let len = goal.iter().map(|x| x * x).sum::<f64>().sqrt();
        let dir: Vec<f64> = goal.iter().map(|x| x / len).collect();
        let (v, a) = waymaker_timing::trapezoidal::segment_limits(&dir, &limits);
        let exact = rest_to_rest_duration(len, v, a);
        let path = JointPath::new(vec![start.clone(), goal.clone()]);
        for shape in [PathShape::Linear, PathShape::Spline] {
            let p = ToppParameterizer::new(ToppConfig {
                path_shape: shape,
                grid_points: 100,
                ..ToppConfig::default()
            });
            let t = p.time(&path, &limits).unwrap().duration();
            assert!(
                t >= exact * (1.0 - 1e-6) && t <= exact * 1.005,
                "{label} {shape:?}: {t} vs {exact}"
            );
        }
        let t = TrapezoidalParameterizer
            .time(&path, &limits)
            .unwrap()
            .duration();
        assert!((t - exact).abs() < 1e-9 * exact, "{label}: {t} vs {exact}");
    }
}

#[test]
fn finer_grid_is_never_longer_beyond_discretisation_error() {
    let w = bench_like_path();
    let limits = limits4();
    let mut prev = f64::INFINITY;
    for grid in [30, 60, 120, 240] {
        let t = spline_topp(grid)
            .time(&JointPath::new(w.clone()), &limits)
            .unwrap()
            .duration();
        assert!(t <= prev * 1.002, "grid {grid}: {t} after {prev}");
        prev = t;
    }
}

#[test]
fn refinement_is_faster_than_the_program_and_keeps_the_limits_on_dense_samples() {
    let curve = PathCurve::not_a_knot(&bench_like_path()).unwrap();
    let limits = limits4();
    let solve = |grid_points, refine_factor| {
        topp::solve(
            &curve,
            &limits,
            &ToppSettings {
                grid_points,
                refine_factor,
                ..ToppSettings::default()
            },
        )
        .unwrap()
    };
    let (plain, plain_stats) = solve(60, 1);
    let (refined, stats) = solve(60, 4);
    assert_eq!(plain_stats.grid_points, plain_stats.solver_grid_points);
    assert_eq!(stats.solver_grid_points, plain_stats.solver_grid_points);
    assert_eq!(stats.grid_points, 4 * (stats.solver_grid_points - 1) + 1);
    let (tp, tr) = (plain.duration(), refined.duration());
    assert!(tr <= tp, "refined {tr} slower than the program's {tp}");
    // Close to the fine program (which is itself an upper bound of the optimum).
    let (fine, _) = solve(400, 1);
    assert!(
        tr <= fine.duration() * 1.005,
        "{tr} vs fine {}",
        fine.duration()
    );
    let (rv, ra) = refined.max_limit_ratios_dense(&limits, 16);
    assert!(rv <= 1.0 + 1e-9 && ra <= 1.0 + 1e-9, "{rv} {ra}");
    // The refinement only raises b: at every point of the finer grid it is at
    // least the linear interpolation of the program's solution.
    let (g, b) = (plain.grid(), plain.path_speed_squared());
    let (gf, bf) = (refined.grid(), refined.path_speed_squared());
    let mut raised = 0;
    for (i, (&s, &v)) in gf.iter().zip(bf).enumerate() {
        let k = (i / 4).min(g.len() - 2);
        let l = (s - g[k]) / (g[k + 1] - g[k]);
        let start = (1.0 - l) * b[k] + l * b[k + 1];
        // (up to the final rescaling that removes rounding: 1e-12)
        assert!(v >= start * (1.0 - 1e-12), "point {i}: {v} < {start}");
        raised += usize::from(v > start * (1.0 + 1e-6));
    }
    assert!(raised > gf.len() / 2, "only {raised} points raised");
}

/// Random paths of the benchmark's kind: 8 waypoints of 4 joints, uniform
/// in the range of `shared/bench/topp_paths.json`.
fn random_paths(count: usize, waypoints: usize, seed: u64) -> Vec<Vec<Vec<f64>>> {
    use rand::{Rng, SeedableRng};
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    (0..count)
        .map(|_| {
            (0..waypoints)
                .map(|_| (0..4).map(|_| rng.random_range(-1.9..1.9)).collect())
                .collect()
        })
        .collect()
}

#[test]
fn default_settings_stay_within_half_a_percent_of_a_fine_program_on_random_paths() {
    let limits = limits4();
    let fine = ToppSettings {
        grid_points: 1500,
        refine_factor: 1,
        tolerance: 1e-7,
        ..ToppSettings::default()
    };
    // 8 waypoints as in the benchmark, and 15: more pieces on the same
    // number of program points.
    for (count, waypoints, seed) in [(8, 8, 11), (3, 15, 12)] {
        for w in random_paths(count, waypoints, seed) {
            let curve = PathCurve::not_a_knot(&w).unwrap();
            let (timed, _) = topp::solve(&curve, &limits, &ToppSettings::default()).unwrap();
            let (reference, _) = topp::solve(&curve, &limits, &fine).unwrap();
            let excess = timed.duration() / reference.duration() - 1.0;
            // Measured up to 0.21 % (docs/results.md, time parameterization).
            assert!(
                excess < 0.005,
                "{waypoints} waypoints: {} vs {} ({excess})",
                timed.duration(),
                reference.duration()
            );
            let (rv, ra) = timed.max_limit_ratios_dense(&limits, 16);
            assert!(rv <= 1.0 + 1e-9 && ra <= 1.0 + 1e-9, "{rv} {ra}");
            assert!(rv.max(ra) > 0.999, "{rv} {ra}");
        }
    }
}

#[test]
fn linear_path_stops_at_corners_and_matches_trapezoidal() {
    let w = vec![
        vec![0.0, 0.0],
        vec![1.0, 0.0],
        vec![1.0, 1.0],
        vec![0.5, 1.5],
    ];
    let limits = MotionLimits::uniform(2, 1.0, 2.0);
    let path = JointPath::new(w);
    let topp = ToppParameterizer::new(ToppConfig {
        grid_points: 90,
        ..ToppConfig::default()
    })
    .time(&path, &limits)
    .unwrap();
    let trap = TrapezoidalParameterizer.time(&path, &limits).unwrap();
    let (t, e) = (topp.duration(), trap.duration());
    assert!(t >= e * (1.0 - 1e-6) && t <= e * 1.005, "{t} vs {e}");
    // At rest at the corners.
    let corners = topp.curve().corners().to_vec();
    assert_eq!(corners.len(), 2);
    for c in corners {
        let s = topp.curve().knots()[c];
        let k = topp
            .grid()
            .iter()
            .position(|g| (g - s).abs() < 1e-12)
            .unwrap();
        assert_eq!(topp.path_speed_squared()[k], 0.0);
    }
}

#[test]
fn degenerate_and_infeasible_input_gives_clear_errors() {
    let limits = limits4();
    let mut p = spline_topp(50);
    let cases: Vec<(Vec<Vec<f64>>, &str)> = vec![
        (vec![], "waypoint"),
        (vec![vec![0.0; 4]], "zero-length"),
        (vec![vec![0.0; 4], vec![0.0; 4]], "repeated"),
        (vec![vec![0.0; 4], vec![1.0; 4], vec![1.0; 4]], "repeated"),
        (vec![vec![0.0; 4], vec![f64::NAN, 0.0, 0.0, 0.0]], "finite"),
        (vec![vec![0.0; 4], vec![1.0; 3]], "dimension"),
    ];
    for (w, needle) in cases {
        for shape in [PathShape::Spline, PathShape::Linear] {
            let mut tp = ToppParameterizer::new(ToppConfig {
                path_shape: shape,
                ..ToppConfig::default()
            });
            let err = tp
                .parameterize(&JointPath::new(w.clone()), &limits, 0.01)
                .unwrap_err();
            assert!(err.to_string().contains(needle), "{err}");
        }
        let err = TrapezoidalParameterizer
            .parameterize(&JointPath::new(w.clone()), &limits, 0.01)
            .unwrap_err();
        assert!(err.to_string().contains(needle), "{err}");
    }
    let path = JointPath::new(bench_like_path());
    for bad in [0.0, -1.0, f64::NAN, f64::INFINITY] {
        let mut l = limits.clone();
        l.velocity[2] = bad;
        assert!(p
            .parameterize(&path, &l, 0.01)
            .unwrap_err()
            .to_string()
            .contains("velocity"));
        let mut l = limits.clone();
        l.acceleration[0] = bad;
        assert!(p
            .parameterize(&path, &l, 0.01)
            .unwrap_err()
            .to_string()
            .contains("acceleration"));
        assert!(p
            .parameterize(&path, &limits, bad)
            .unwrap_err()
            .to_string()
            .contains("dt"));
    }
    let short = MotionLimits::uniform(3, 1.0, 1.0);
    assert!(p.parameterize(&path, &short, 0.01).is_err());
}

#[test]
fn jerk_profile_durations_match_closed_forms() {
    // All limits reached.
    let p = JerkProfile::new(10.0, 1.0, 2.0, 10.0).unwrap();
    assert!((p.duration() - 10.7).abs() < 1e-12);
    // Velocity not reached, acceleration reached: 4 Tj + 2 Ta with vp from the quadratic.
    let p = JerkProfile::new(0.5, 10.0, 2.0, 10.0).unwrap();
    let vp = 0.5 * (-0.4 + (0.16f64 + 8.0 * 0.5).sqrt()); // vp² + vp a²/j − a D = 0
    let expected = 4.0 * 0.2 + 2.0 * (vp / 2.0 - 0.2);
    assert!(
        (p.duration() - expected).abs() < 1e-9,
        "{} {expected}",
        p.duration()
    );
    // Neither reached: 4 Tj with D = 2 j Tj³.
    let p = JerkProfile::new(0.002, 10.0, 20.0, 10.0).unwrap();
    let tj = (0.002f64 / 20.0).cbrt();
    assert!((p.duration() - 4.0 * tj).abs() < 1e-12);
    let end = p.state(p.duration());
    assert_eq!(end, [0.002, 0.0, 0.0, 0.0]);
}

fn dense_check_jerk(
    traj: &dyn ContinuousTrajectory,
    jerk_at: &dyn Fn(f64) -> Vec<f64>,
    limits: &MotionLimits,
    jerk: &[f64],
) {
    let (rv, ra) = max_limit_ratios(traj, limits, 5000);
    assert!(rv <= 1.0 + TOL && ra <= 1.0 + TOL, "{rv} {ra}");
    for k in 0..=5000 {
        let t = traj.duration() * k as f64 / 5000.0;
        for (j, x) in jerk_at(t).iter().enumerate() {
            assert!(
                x.abs() <= jerk[j] * (1.0 + 1e-9),
                "t {t} joint {j}: jerk {x}"
            );
        }
    }
}

#[test]
fn point_to_point_move_respects_velocity_acceleration_and_jerk() {
    let limits = MotionLimits {
        velocity: vec![1.0, 2.0],
        acceleration: vec![2.0, 1.0],
        jerk: Some(vec![5.0, 20.0]),
    };
    let jerk = limits.jerk.clone().unwrap();
    for goal in [[2.0, -1.5], [0.05, 0.01], [0.0, 0.3]] {
        let m = PointToPointMove::new(&[0.0, 0.0], &goal, &limits, &jerk).unwrap();
        dense_check_jerk(&m, &|t| m.jerk_at(t), &limits, &jerk);
        let (mut q, mut qd, mut qdd) = (vec![0.0; 2], vec![0.0; 2], vec![0.0; 2]);
        m.state_at(m.duration(), &mut q, &mut qd, &mut qdd);
        assert!((q[0] - goal[0]).abs() < 1e-12 && qd.iter().all(|v| v.abs() < 1e-12));
        // On the segment at all times.
        m.state_at(0.37 * m.duration(), &mut q, &mut qd, &mut qdd);
        assert!((q[0] * goal[1] - q[1] * goal[0]).abs() < 1e-12);
    }
    assert!(PointToPointMove::new(&[0.0, 0.0], &[0.0, 0.0], &limits, &jerk).is_err());
}

#[test]
fn smoothing_keeps_limits_bounds_jerk_and_deviation() {
    let w = bench_like_path();
    let limits = limits4();
    let jerk_limits = vec![8.0; 4];
    for max_dev in [0.5, 0.01] {
        let timed = spline_topp(80)
            .time(&JointPath::new(w.clone()), &limits)
            .unwrap();
        let original = timed.clone();
        let s = jerk::smooth(Box::new(timed), &limits, &jerk_limits, max_dev).unwrap();
        assert!(s.deviation_bound() <= max_dev * (1.0 + 1e-12));
        dense_check_jerk(&s, &|t| s.jerk_at(t), &limits, &jerk_limits);
        let n = 4;
        let (mut q, mut qd, mut qdd) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
        let mut worst = 0.0_f64;
        for k in 0..=2000 {
            let t = s.duration() * k as f64 / 2000.0;
            s.state_at(t, &mut q, &mut qd, &mut qdd);
            let o = s.original_position(t - s.window() / 2.0);
            worst = worst.max(
                q.iter()
                    .zip(&o)
                    .map(|(a, b)| (a - b) * (a - b))
                    .sum::<f64>()
                    .sqrt(),
            );
        }
        assert!(
            worst <= s.deviation_bound() * 1.01 + 1e-9,
            "{worst} > {}",
            s.deviation_bound()
        );
        assert!(s.duration() >= original.duration());
    }
}

#[test]
fn jerk_limited_parameterizer_respects_all_limits() {
    let limits = MotionLimits {
        velocity: vec![1.0, 1.0],
        acceleration: vec![2.0, 2.0],
        jerk: Some(vec![10.0, 10.0]),
    };
    let jerk_limits = limits.jerk.clone().unwrap();
    let paths = [
        vec![vec![0.0, 0.0], vec![0.8, -0.3]],
        vec![
            vec![0.0, 0.0],
            vec![1.0, 0.0],
            vec![1.0, 1.0],
            vec![2.0, 1.5],
        ],
    ];
    for shape in [PathShape::Linear, PathShape::Spline] {
        for w in &paths {
            let p = JerkLimitedParameterizer::new(JerkLimitedConfig {
                topp: ToppConfig {
                    path_shape: shape,
                    grid_points: 80,
                    ..ToppConfig::default()
                },
                ..JerkLimitedConfig::default()
            });
            let path = JointPath::new(w.clone());
            let motion = p.time(&path, &limits).unwrap();
            assert!(motion.deviation_bound() <= 0.01 + 1e-12);
            dense_check_jerk(&motion, &|t| motion.jerk_at(t), &limits, &jerk_limits);
            let traj = waymaker_timing::timed::sample(&motion, 0.02).unwrap();
            check_samples(&traj, &limits, w.last().unwrap());
        }
    }
}

#[test]
fn configs_select_by_type_with_defaults_and_reject_unknown_fields() {
    for (text, name) in [
        ("type = \"topp\"", "topp"),
        ("type = \"trapezoidal\"", "trapezoidal"),
        (
            "type = \"jerk_limited\"\nmax_deviation = 0.02",
            "jerk_limited",
        ),
        (
            "type = \"jerk_limited\"\n[topp]\npath_shape = \"spline\"\ngrid_points = 40",
            "jerk_limited",
        ),
    ] {
        let cfg: Box<dyn TimeParameterizerConfig> = toml::from_str(text).unwrap();
        let mut p = cfg.build().unwrap();
        assert_eq!(p.name(), name);
        let path = JointPath::new(vec![vec![0.0, 0.0], vec![0.3, 0.1], vec![0.5, 0.4]]);
        let traj = p
            .parameterize(&path, &MotionLimits::uniform(2, 1.0, 2.0), 0.05)
            .unwrap();
        assert_eq!(traj.positions.last().unwrap(), &vec![0.5, 0.4]);
    }
    let err = toml::from_str::<Box<dyn TimeParameterizerConfig>>("type = \"topp\"\ngrid = 3")
        .unwrap_err();
    assert!(err.to_string().contains("grid"), "{err}");
    let cfg: Box<dyn TimeParameterizerConfig> =
        toml::from_str("type = \"topp\"\ngrid_points = 2").unwrap();
    assert!(cfg
        .build()
        .err()
        .unwrap()
        .to_string()
        .contains("grid_points"));
    let cfg: Box<dyn TimeParameterizerConfig> =
        toml::from_str("type = \"jerk_limited\"\nmax_deviation = -1.0").unwrap();
    assert!(cfg
        .build()
        .err()
        .unwrap()
        .to_string()
        .contains("max_deviation"));
}

#[test]
fn topp_settings_reject_a_too_small_grid() {
    let c = PathCurve::not_a_knot(&bench_like_path()).unwrap();
    let s = ToppSettings {
        grid_points: 2,
        ..ToppSettings::default()
    };
    assert!(topp::solve(&c, &limits4(), &s).is_err());
    let s = ToppSettings {
        refine_factor: 0,
        ..ToppSettings::default()
    };
    assert!(topp::solve(&c, &limits4(), &s)
        .unwrap_err()
        .to_string()
        .contains("refine_factor"));
}

fn arb_path() -> impl Strategy<Value = Vec<Vec<f64>>> {
    (2usize..6).prop_flat_map(|n| {
        prop::collection::vec(prop::collection::vec(-1.5f64..1.5, 3), n).prop_filter(
            "consecutive waypoints apart",
            |w| {
                w.windows(2).all(|p| {
                    p[0].iter()
                        .zip(&p[1])
                        .map(|(a, b)| (a - b) * (a - b))
                        .sum::<f64>()
                        .sqrt()
                        > 0.05
                })
            },
        )
    })
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 24, ..ProptestConfig::default() })]

    #[test]
    fn every_parameterizer_keeps_limits_and_ends_at_the_goal_at_rest(
        w in arb_path(),
        v in 0.3f64..2.0,
        a in 0.5f64..4.0,
    ) {
        let limits = MotionLimits::uniform(3, v, a);
        let path = JointPath::new(w.clone());
        let goal = w.last().unwrap().clone();
        let mut ps: Vec<Box<dyn TimeParameterizer>> = vec![
            Box::new(spline_topp(60)),
            Box::new(ToppParameterizer::new(ToppConfig { grid_points: 60, ..ToppConfig::default() })),
            Box::new(TrapezoidalParameterizer),
        ];
        for p in ps.iter_mut() {
            let traj = p.parameterize(&path, &limits, 0.02).unwrap();
            check_samples(&traj, &limits, &goal);
        }
        let timed = spline_topp(60).time(&path, &limits).unwrap();
        let (rv, ra) = timed.max_limit_ratios_dense(&limits, 12);
        prop_assert!(rv <= 1.0 + TOL && ra <= 1.0 + TOL);
        // Time-optimal: some limit is reached somewhere.
        prop_assert!(rv.max(ra) > 0.99);
    }
}

/// The closed-form sample count of one straight segment (what trajectory
/// reuse asks for every relabelled segment) agrees with parameterizing the
/// segment and counting, for TOPP and the trapezoid.
#[test]
fn straight_line_samples_agree_with_parameterizing_the_segment() {
    use rand::{Rng, SeedableRng};
    let mut rng = waymaker::SeededRng::seed_from_u64(11);
    let limits = waymaker::MotionLimits {
        velocity: vec![2.5, 2.0, 3.0, 2.5],
        acceleration: vec![40.0, 30.0, 50.0, 40.0],
        jerk: None,
    };
    for config in ["type = \"topp\"", "type = \"trapezoidal\""] {
        let cfg: Box<dyn waymaker::TimeParameterizerConfig> = toml::from_str(config).unwrap();
        let mut p = cfg.build().unwrap();
        for _ in 0..200 {
            let from: Vec<f64> = (0..4).map(|_| rng.random_range(-1.0..1.0)).collect();
            let to: Vec<f64> = from
                .iter()
                .map(|x| x + rng.random_range(-1.0..1.0))
                .collect();
            let counted = p
                .parameterize(
                    &waymaker::JointPath::new(vec![from.clone(), to.clone()]),
                    &limits,
                    0.04,
                )
                .unwrap()
                .len();
            let closed = p.straight_line_samples(&from, &to, &limits, 0.04).unwrap();
            assert!(
                closed.abs_diff(counted) <= 1,
                "{config}: closed form {closed}, parameterized {counted}"
            );
        }
    }
}
