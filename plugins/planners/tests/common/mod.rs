//! Random planar-arm scenes of the shared bench format, with queries that are
//! solvable by construction (the goal is the end of a random walk of valid
//! motions from the start).

#![allow(dead_code)]

use rand::{Rng, SeedableRng};
use waymaker::{
    DiscreteMotionValidator, JointPath, MotionValidator, SeededRng, StateValidityChecker,
};
use waymaker_robot::{PlanarArm, PlanningScene, Query, RectObstacle};

/// A random scene: `dof` links of equal length (reach about 0.45), `n_obs`
/// rotated rectangles in a ring around the base, `n_queries` queries.
pub fn random_scene(seed: u64, dof: usize, n_obs: usize, n_queries: usize) -> PlanningScene {
    let mut rng = SeededRng::seed_from_u64(seed);
    let link = 0.45 / dof as f64;
    let mut joint_limits = vec![[-std::f64::consts::PI, std::f64::consts::PI]];
    for _ in 1..dof {
        let l = rng.random_range(2.5..3.0);
        joint_limits.push([-l, l]);
    }
    let arm = PlanarArm {
        base: [0.0, 0.0],
        link_lengths: vec![link; dof],
        link_radius: rng.random_range(0.006..0.012),
        joint_limits,
    };
    let obstacles = (0..n_obs)
        .map(|_| {
            let r = rng.random_range(0.14..0.32);
            let a = rng.random_range(-std::f64::consts::PI..std::f64::consts::PI);
            RectObstacle {
                center: [r * a.cos(), r * a.sin()],
                half_extents: [rng.random_range(0.015..0.05), rng.random_range(0.015..0.05)],
                angle: rng.random_range(-1.5..1.5),
            }
        })
        .collect();
    let mut scene = PlanningScene {
        name: format!("random-arm{dof}-obs{n_obs}-{seed}"),
        arm,
        obstacles,
        motion_resolution: 0.01,
        time_limit_s: 1.0,
        queries: Vec::new(),
    };
    let checker = scene.validity_checker();
    let validator = scene.motion_validator();
    while scene.queries.len() < n_queries {
        let start = random_valid(&checker, &mut rng);
        let mut q = start.clone();
        for _ in 0..60 {
            let step: Vec<f64> = q.iter().map(|x| x + rng.random_range(-0.5..0.5)).collect();
            let step = checker.joint_limits().clamp(&step);
            if validator.check_motion(&q, &step).is_valid() {
                q = step;
            }
        }
        if waymaker::space::distance(&start, &q) > 1.0 {
            scene.queries.push(Query { start, goal: q });
        }
    }
    scene
}

/// A uniform random valid state.
pub fn random_valid(checker: &dyn StateValidityChecker, rng: &mut SeededRng) -> Vec<f64> {
    loop {
        let q: Vec<f64> = checker
            .joint_limits()
            .bounds()
            .iter()
            .map(|&(lo, hi)| rng.random_range(lo..=hi))
            .collect();
        if checker.is_valid(&q) {
            return q;
        }
    }
}

/// Whether `path` goes from exactly `start` to exactly `goal` through valid
/// motions of the scene's own (in-order) validator.
pub fn is_solution(
    path: &JointPath,
    start: &[f64],
    goal: &[f64],
    v: &DiscreteMotionValidator,
) -> bool {
    path.start() == Some(start)
        && path.goal() == Some(goal)
        && path
            .states
            .windows(2)
            .all(|w| v.check_motion(&w[0], &w[1]).is_valid())
}
