//! Grid-size trade-off of the time-optimal parameterization: for each
//! setting, the thread CPU time per path and the duration relative to a
//! 2000-point program (no refinement, gap tolerance 1e-7), on the paths of a `topp_paths.json`
//! file and on random paths of the same kind (as many waypoints, joints
//! uniform in the range of the file's waypoints, seed 7), timed both as
//! not-a-knot splines and as straight segments with stops at the corners.
//!
//! `cargo run --release -p waymaker-bench --example topp_tradeoff -- PATHS_JSON [RANDOM_PATHS[xWAYPOINTS]] [REPEATS] [N:F:SWEEPS:TOL ...]`
//!
//! Prints one JSON object per (path set, setting).

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use waymaker::MotionLimits;
use waymaker_bench::stats::median;
use waymaker_bench::topp::{read_paths, thread_cpu_time};
use waymaker_timing::timed::ContinuousTrajectory;
use waymaker_timing::topp::{self, ToppSettings};
use waymaker_timing::PathCurve;

/// Field `i` of a `N:F:SWEEPS:TOL` setting, `default` where absent.
fn field<T: std::str::FromStr>(
    f: &[&str],
    i: usize,
    default: T,
) -> Result<T, Box<dyn std::error::Error>>
where
    T::Err: std::error::Error + 'static,
{
    match f.get(i) {
        Some(s) if !s.is_empty() => Ok(s.parse()?),
        _ => Ok(default),
    }
}

/// The median of a path set's figures (never empty).
fn median_of(mut v: Vec<f64>) -> f64 {
    median(&mut v).expect("a path set has paths")
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let path = args
        .first()
        .cloned()
        .unwrap_or_else(|| "../shared/bench/topp_paths.json".into());
    // `COUNT` or `COUNTxWAYPOINTS` (default: as many waypoints as the file's paths).
    let random_spec = args.get(1).cloned().unwrap_or_else(|| "40".into());
    let (n_random, random_waypoints) = match random_spec.split_once('x') {
        Some((n, w)) => (n.parse::<usize>()?, Some(w.parse::<usize>()?)),
        None => (random_spec.parse::<usize>()?, None),
    };
    let repeats: usize = args.get(2).map(|s| s.parse()).transpose()?.unwrap_or(5);
    let mut configs: Vec<ToppSettings> = Vec::new();
    for spec in args.iter().skip(3) {
        let f: Vec<&str> = spec.split(':').collect();
        let d = ToppSettings::default();
        configs.push(ToppSettings {
            grid_points: field(&f, 0, d.grid_points)?,
            refine_factor: field(&f, 1, d.refine_factor)?,
            refine_sweeps: field(&f, 2, d.refine_sweeps)?,
            tolerance: field(&f, 3, d.tolerance)?,
            ..d
        });
    }
    if configs.is_empty() {
        configs.push(ToppSettings::default());
    }
    let file = read_paths(std::path::Path::new(&path))?;
    let limits = MotionLimits {
        velocity: file.vel_limit.clone(),
        acceleration: file.acc_limit.clone(),
        jerk: None,
    };
    let dof = limits.velocity.len();
    let waypoints_per_path =
        random_waypoints.unwrap_or_else(|| file.paths.first().map_or(8, |p| p.len()));
    // Random paths of the same kind: as many waypoints, joints uniform in
    // the range the file's waypoints span.
    let (lo, hi) = file
        .paths
        .iter()
        .flatten()
        .flatten()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &x| {
            (a.min(x), b.max(x))
        });
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    let random: Vec<Vec<Vec<f64>>> = (0..n_random)
        .map(|_| {
            (0..waypoints_per_path)
                .map(|_| (0..dof).map(|_| rng.random_range(lo..hi)).collect())
                .collect()
        })
        .collect();
    let fine = ToppSettings {
        grid_points: 2000,
        refine_factor: 1,
        tolerance: 1e-7,
        ..ToppSettings::default()
    };
    let make = |linear: bool, w: &[Vec<f64>]| {
        if linear {
            PathCurve::linear(w)
        } else {
            PathCurve::not_a_knot(w)
        }
    };
    for (label, set, linear) in [
        ("file", &file.paths, false),
        ("random", &random, false),
        ("random_linear", &random, true),
    ] {
        if set.is_empty() {
            continue;
        }
        let curves: Vec<PathCurve> = set
            .iter()
            .map(|w| make(linear, w))
            .collect::<Result<_, _>>()?;
        let reference: Vec<f64> = curves
            .iter()
            .map(|c| topp::solve(c, &limits, &fine).map(|(t, _)| t.duration()))
            .collect::<Result<_, _>>()?;
        for s in &configs {
            let mut cpu = Vec::new();
            let mut ratio = Vec::new();
            let mut durations = Vec::new();
            let (mut rv, mut ra) = (0.0_f64, 0.0_f64);
            let mut iters = Vec::new();
            let mut sweeps = Vec::new();
            for (i, w) in set.iter().enumerate() {
                let mut best = f64::INFINITY;
                let mut last = None;
                for _ in 0..repeats {
                    let t0 = thread_cpu_time();
                    let c = make(linear, w)?;
                    let r = topp::solve(&c, &limits, s)?;
                    best = best.min(thread_cpu_time() - t0);
                    last = Some(r);
                }
                let (timed, stats) = last.expect("one repeat");
                let (v, a) = timed.max_limit_ratios_dense(&limits, 16);
                rv = rv.max(v);
                ra = ra.max(a);
                cpu.push(best);
                durations.push(timed.duration());
                ratio.push(timed.duration() / reference[i] - 1.0);
                iters.push(stats.iterations as f64);
                sweeps.push(stats.refine_sweeps as f64);
            }
            let max_cpu = cpu.iter().copied().fold(0.0, f64::max);
            let max_ratio = ratio.iter().copied().fold(f64::NEG_INFINITY, f64::max);
            println!(
                "{}",
                serde_json::json!({
                    "set": label,
                    "grid_points": s.grid_points,
                    "refine_factor": s.refine_factor,
                    "refine_sweeps": s.refine_sweeps,
                    "tolerance": s.tolerance,
                    "cpu_ms_median": median_of(cpu) * 1e3,
                    "cpu_ms_max": max_cpu * 1e3,
                    "iterations_median": median_of(iters),
                    "refine_sweeps_median": median_of(sweeps.clone()),
                    "refine_sweeps_max": sweeps.iter().copied().fold(0.0, f64::max),
                    "duration_median": median_of(durations),
                    "fine_duration_median": median_of(reference.clone()),
                    "longer_than_fine_pct_median": median_of(ratio) * 100.0,
                    "longer_than_fine_pct_max": max_ratio * 100.0,
                    "max_vel_ratio": rv,
                    "max_acc_ratio": ra,
                })
            );
        }
    }
    Ok(())
}
