//! The validity-check benchmark on a planning scene (`docs/bench-formats.md`),
//! `waymaker bench validity`: `{"scene", "n_states", "ns_per_check",
//! "valid_fraction"}` over uniform random states within the joint limits,
//! one thread, for the scene's fast checker
//! ([`waymaker_robot::PlanarArmChecker`]), its batched check, a plain
//! reference checker and the general parry2d checker.

use std::hint::black_box;
use std::path::Path;
use std::time::Instant;

use rand::{Rng, SeedableRng};
use serde::{Deserialize, Serialize};
use waymaker::{Result, SeededRng, StateValidityChecker};

use waymaker_robot::parry_checker::ParryChecker;
use waymaker_robot::scene::{PlanarArm, PlanningScene};
use waymaker_robot::PlanarArmChecker;

use crate::stats::median_pass;

/// States are drawn in blocks of this many, outside the timed region.
const BLOCK: usize = 4096;

/// Figures of one validity benchmark run.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ValidityBenchmark {
    /// The scene's name.
    pub scene: String,
    /// Number of states checked.
    pub n_states: usize,
    /// Mean wall-clock nanoseconds per `is_valid` call (state generation
    /// excluded), in the median of `passes` timed passes over the same
    /// states.
    pub ns_per_check: f64,
    /// The same in the fastest pass.
    pub ns_per_check_min: f64,
    /// Timed passes over the states (each checker's figures are its median
    /// pass, so that a burst of load from other processes moves them less).
    pub passes: usize,
    /// Fraction of the states that are valid.
    pub valid_fraction: f64,
    /// Mean nanoseconds of the forward kinematics alone (all joint
    /// positions) on the same states.
    pub fk_ns: f64,
    /// Number of joints.
    pub dof: usize,
    /// Number of obstacles.
    pub n_obstacles: usize,
    /// The seed of the state sampler.
    pub seed: u64,
    /// Mean ns per check of a plain checker with the same semantics, run
    /// in the same process on the same states (libm sin/cos, every pair
    /// measured exactly, no bounding volumes), for machine-independent
    /// ratios.
    pub reference_ns_per_check: f64,
    /// `reference_ns_per_check / ns_per_check`.
    pub speedup_vs_reference: f64,
    /// Mean ns per state of the batched check
    /// ([`StateValidityChecker::validity_of_each`], which tests four states
    /// per group of vector lanes) on the same states, each state's answer
    /// reported: the throughput a planner gets when it checks many states
    /// at once (the samples along a segment).
    pub batch_ns_per_check: f64,
    /// Mean ns per check of the general parry2d checker
    /// ([`ParryChecker`]) on the first states.
    pub parry_ns_per_check: f64,
}

/// The plain reference checker: libm kinematics and an exact distance for
/// every link–obstacle and non-adjacent link pair, in order.
struct PlainChecker {
    limits: waymaker::JointLimits,
    arm: PlanarArm,
    obstacles: Vec<([f64; 2], f64, f64, [f64; 2])>,
}

impl PlainChecker {
    fn new(scene: &PlanningScene) -> Self {
        Self {
            limits: scene.joint_limits(),
            arm: scene.arm.clone(),
            obstacles: scene
                .obstacles
                .iter()
                .map(|o| (o.center, o.angle.cos(), o.angle.sin(), o.half_extents))
                .collect(),
        }
    }
}

impl StateValidityChecker for PlainChecker {
    fn joint_limits(&self) -> &waymaker::JointLimits {
        &self.limits
    }

    fn is_valid(&self, q: &[f64]) -> bool {
        use waymaker_robot::geometry::{segment_rect_dist2, segment_segment_dist2};
        if !self.limits.contains(q) {
            return false;
        }
        let n = q.len();
        let mut pts = [[0.0f64; 2]; 65];
        if n > 64 {
            return false;
        }
        pts[0] = self.arm.base;
        let mut theta = 0.0;
        for i in 0..n {
            theta += q[i];
            let l = self.arm.link_lengths[i];
            pts[i + 1] = [pts[i][0] + l * theta.cos(), pts[i][1] + l * theta.sin()];
        }
        let r = self.arm.link_radius;
        for i in 0..n {
            for &(c, cos, sin, h) in &self.obstacles {
                let local = |p: [f64; 2]| {
                    let (dx, dy) = (p[0] - c[0], p[1] - c[1]);
                    [cos * dx + sin * dy, -sin * dx + cos * dy]
                };
                if segment_rect_dist2(local(pts[i]), local(pts[i + 1]), h) <= r * r {
                    return false;
                }
            }
        }
        for i in 0..n {
            for j in i + 2..n {
                if segment_segment_dist2(pts[i], pts[i + 1], pts[j], pts[j + 1]) <= 4.0 * r * r {
                    return false;
                }
            }
        }
        true
    }
}

/// Timed passes of [`validity_benchmark`] unless told otherwise.
pub const DEFAULT_PASSES: usize = 5;

/// Benchmarks the scene's fast checker on `n_states` uniform random states
/// within the joint limits (seeded), one thread, in `passes` timed passes
/// over the same states.
pub fn validity_benchmark(
    scene_path: &Path,
    n_states: usize,
    seed: u64,
    passes: usize,
) -> Result<ValidityBenchmark> {
    let scene = PlanningScene::from_json_file(scene_path)?;
    Ok(benchmark_scene(&scene, n_states, seed, passes))
}

/// As [`validity_benchmark`] on a scene already loaded.
pub fn benchmark_scene(
    scene: &PlanningScene,
    n_states: usize,
    seed: u64,
    passes: usize,
) -> ValidityBenchmark {
    let checker = scene.validity_checker();
    let (ns_per_check, ns_per_check_min, valid) =
        median_pass(passes, || time_checker(&checker, n_states, seed));
    let (batch_ns_per_check, _, batch_valid) =
        median_pass(passes, || time_batched(&checker, n_states, seed));
    assert_eq!(
        batch_valid, valid,
        "the batched check disagrees with the single one"
    );
    let fk_ns = time_fk(&checker, n_states.min(1 << 20), seed);
    let plain = PlainChecker::new(scene);
    let (reference_ns_per_check, _, reference_valid) =
        median_pass(passes, || time_checker(&plain, n_states, seed));
    debug_assert_eq!(reference_valid, valid);
    let parry =
        ParryChecker::from_scene(scene).expect("a validated scene builds the parry checker");
    let (parry_ns_per_check, _) = time_checker(&parry, n_states.min(20_000), seed);
    ValidityBenchmark {
        scene: scene.name.clone(),
        n_states,
        ns_per_check,
        ns_per_check_min,
        passes: passes.max(1),
        valid_fraction: if n_states == 0 {
            0.0
        } else {
            valid as f64 / n_states as f64
        },
        fk_ns,
        dof: scene.dof(),
        n_obstacles: scene.obstacles.len(),
        seed,
        reference_ns_per_check,
        speedup_vs_reference: reference_ns_per_check / ns_per_check,
        batch_ns_per_check,
        parry_ns_per_check,
    }
}

fn fill(rng: &mut SeededRng, bounds: &[(f64, f64)], states: &mut [f64]) {
    let dof = bounds.len();
    for s in states.chunks_exact_mut(dof) {
        for (x, &(lo, hi)) in s.iter_mut().zip(bounds) {
            *x = rng.random_range(lo..=hi);
        }
    }
}

/// Mean ns per check and the number of valid states, for any checker.
pub fn time_checker(
    checker: &dyn StateValidityChecker,
    n_states: usize,
    seed: u64,
) -> (f64, usize) {
    time_blocks(checker, n_states, seed, |states, _| {
        states
            .chunks_exact(checker.dof())
            .filter(|q| checker.is_valid(black_box(q)))
            .count()
    })
}

/// Mean ns per state and the number of valid states of
/// [`StateValidityChecker::validity_of_each`] on the states of
/// [`time_checker`] (same seed, same states).
pub fn time_batched(
    checker: &dyn StateValidityChecker,
    n_states: usize,
    seed: u64,
) -> (f64, usize) {
    time_blocks(checker, n_states, seed, |states, flags| {
        checker.validity_of_each(black_box(states), flags);
        flags.iter().filter(|&&v| v).count()
    })
}

/// Draws `n_states` uniform random states in blocks and times `check` on
/// each block (state generation excluded); `check` gets the block and a
/// flag per state, and returns the number of valid states.
fn time_blocks(
    checker: &dyn StateValidityChecker,
    n_states: usize,
    seed: u64,
    mut check: impl FnMut(&[f64], &mut [bool]) -> usize,
) -> (f64, usize) {
    let bounds = checker.joint_limits().bounds().to_vec();
    let dof = bounds.len();
    let mut rng = SeededRng::seed_from_u64(seed);
    let mut states = vec![0.0; BLOCK * dof];
    let mut flags = vec![false; BLOCK];
    let mut valid = 0usize;
    let mut elapsed = 0.0;
    let mut done = 0;
    while done < n_states {
        let m = BLOCK.min(n_states - done);
        fill(&mut rng, &bounds, &mut states[..m * dof]);
        let t = Instant::now();
        valid += check(&states[..m * dof], &mut flags[..m]);
        elapsed += t.elapsed().as_secs_f64();
        done += m;
    }
    (elapsed * 1e9 / n_states.max(1) as f64, valid)
}

/// Mean ns of the forward kinematics alone (every joint position) on
/// `n_states` states of their own seed.
fn time_fk(checker: &PlanarArmChecker, n_states: usize, seed: u64) -> f64 {
    let dof = checker.dof();
    let mut points = vec![[0.0; 2]; dof + 1];
    let mut sink = 0.0;
    let (ns, _) = time_blocks(checker, n_states, seed ^ 0x5eed, |states, _| {
        for q in states.chunks_exact(dof) {
            checker.joint_positions_into(black_box(q), &mut points);
            sink += points[dof][0];
        }
        0
    });
    black_box(sink);
    ns
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn prints_the_readme_keys_and_the_median_pass() {
        let path =
            Path::new(env!("CARGO_MANIFEST_DIR")).join("../../../shared/bench/arm4-obs4.json");
        let result = validity_benchmark(&path, 3000, 7, 3).unwrap();
        assert_eq!((result.n_states, result.passes), (3000, 3));
        assert!(result.ns_per_check_min <= result.ns_per_check);
        assert!(result.valid_fraction > 0.0 && result.valid_fraction < 1.0);
        let json = serde_json::to_value(&result).unwrap();
        for key in ["scene", "n_states", "ns_per_check", "valid_fraction"] {
            assert!(json.get(key).is_some(), "missing {key}");
        }
        // The same states give the same answers whatever the pass count.
        let once = validity_benchmark(&path, 3000, 7, 1).unwrap();
        assert_eq!(once.valid_fraction, result.valid_fraction);
    }
}
