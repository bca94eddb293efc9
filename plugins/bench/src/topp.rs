//! The TOPP benchmark on a `topp_paths.json` file (format in
//! `docs/bench-formats.md`), `waymaker bench topp`: each path is the
//! not-a-knot cubic spline through its waypoints, timed by
//! [`waymaker_timing::topp`] under the file's limits.

use std::path::Path;
use std::time::Instant;

use serde::{Deserialize, Serialize};
use waymaker::{Error, MotionLimits, Result};

use waymaker_timing::topp::{self, ToppSettings};
use waymaker_timing::{ContinuousTrajectory, PathCurve};

use crate::stats::{max, median, min, upper_median};

/// The input file.
#[derive(Clone, Debug, Deserialize)]
pub struct ToppPathsFile {
    /// Velocity limit per joint.
    pub vel_limit: Vec<f64>,
    /// Acceleration limit per joint.
    pub acc_limit: Vec<f64>,
    /// Waypoints of each path.
    pub paths: Vec<Vec<Vec<f64>>>,
}

/// Figures of one path.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ToppPathResult {
    /// Index of the path in the file.
    pub index: usize,
    /// Duration of the timed motion (s).
    pub duration_s: f64,
    /// Compute time (s): spline, program, solve and the timed path; the best
    /// of the repeats.
    pub compute_s: f64,
    /// Median compute time over the repeats (s).
    pub compute_s_median_of_repeats: f64,
    /// CPU time of the computing thread (s), best of the repeats: what the
    /// computation costs when the machine is shared.
    pub compute_cpu_s: f64,
    /// Largest |velocity| / limit over the dense sampling.
    pub max_vel_ratio: f64,
    /// Largest |acceleration| / limit over the dense sampling.
    pub max_acc_ratio: f64,
    /// Interior-point iterations.
    pub iterations: u32,
    /// Linear constraints passed to the solver (after simplification).
    pub linear_rows: usize,
    /// Grid points of the returned timing (after the refinement).
    pub output_grid_points: usize,
}

/// The benchmark's report (the keys of `docs/bench-formats.md` and more).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ToppBenchReport {
    /// Per-path figures.
    pub paths: Vec<ToppPathResult>,
    /// Median duration (s).
    pub duration_s_median: f64,
    /// Median of the per-path compute times (s).
    pub compute_s_median: f64,
    /// Largest per-path compute time (s).
    pub compute_s_max: f64,
    /// Median of the per-path thread CPU times (s).
    pub compute_cpu_s_median: f64,
    /// Largest per-path thread CPU time (s).
    pub compute_cpu_s_max: f64,
    /// Grid points of the cone program per path.
    pub grid_points: usize,
    /// Parts each program interval is split into by the refinement.
    pub refine_factor: usize,
    /// Dense samples per grid interval (of the returned timing) used for the
    /// ratios.
    pub dense_samples_per_interval: usize,
    /// Repeats per path for the compute time.
    pub repeats: usize,
    /// Largest velocity ratio over all paths.
    pub max_vel_ratio: f64,
    /// Largest acceleration ratio over all paths.
    pub max_acc_ratio: f64,
    /// Same-process yardstick for a noisy machine: thread CPU time (s,
    /// median) of one fixed solve, the cone program of path 0 on
    /// [`REFERENCE_GRID_POINTS`] points without refinement, timed before and
    /// after the paths.
    pub reference_cpu_s: f64,
    /// `compute_cpu_s_median / reference_cpu_s`.
    pub compute_cpu_ratio_to_reference: f64,
}

/// Grid of the reference solve of [`ToppBenchReport::reference_cpu_s`].
pub const REFERENCE_GRID_POINTS: usize = 220;

/// Options of [`topp_benchmark_with`].
#[derive(Clone, Debug, PartialEq)]
pub struct ToppBenchOptions {
    /// Grid points of the cone program per path.
    pub grid_points: usize,
    /// Refinement factor (see [`ToppSettings::refine_factor`]).
    pub refine_factor: usize,
    /// Timed repeats per path (the best is reported).
    pub repeats: usize,
    /// Dense samples per grid interval for the limit ratios (≥ 10).
    pub dense_samples_per_interval: usize,
}

impl Default for ToppBenchOptions {
    fn default() -> Self {
        Self {
            grid_points: topp::DEFAULT_GRID_POINTS,
            refine_factor: topp::DEFAULT_REFINE_FACTOR,
            repeats: 5,
            dense_samples_per_interval: 16,
        }
    }
}

/// Reads a `topp_paths.json` file.
pub fn read_paths(path: &Path) -> Result<ToppPathsFile> {
    let text = std::fs::read_to_string(path).map_err(|e| Error::io(path, e))?;
    let file: ToppPathsFile = serde_json::from_str(&text).map_err(|e| {
        Error::model(
            path.display().to_string(),
            format!("line {}", e.line()),
            format!("{e}; expected {{\"vel_limit\", \"acc_limit\", \"paths\"}}"),
        )
    })?;
    Ok(file)
}

/// Runs the benchmark with `grid` grid points and default options.
pub fn topp_benchmark(path: &Path, grid: usize) -> Result<ToppBenchReport> {
    topp_benchmark_with(
        path,
        &ToppBenchOptions {
            grid_points: grid,
            ..ToppBenchOptions::default()
        },
    )
}

/// Runs the benchmark.
pub fn topp_benchmark_with(path: &Path, options: &ToppBenchOptions) -> Result<ToppBenchReport> {
    let file = read_paths(path)?;
    let limits = MotionLimits {
        velocity: file.vel_limit.clone(),
        acceleration: file.acc_limit.clone(),
        jerk: None,
    };
    let settings = ToppSettings {
        grid_points: options.grid_points,
        refine_factor: options.refine_factor,
        ..ToppSettings::default()
    };
    let repeats = options.repeats.max(1);
    let reference_settings = ToppSettings {
        grid_points: REFERENCE_GRID_POINTS,
        refine_factor: 1,
        ..ToppSettings::default()
    };
    let mut reference_cpu = Vec::new();
    let reference = |cpu: &mut Vec<f64>| -> Result<()> {
        let Some(waypoints) = file.paths.first() else {
            return Ok(());
        };
        for _ in 0..repeats {
            let start = thread_cpu_time();
            let curve = PathCurve::not_a_knot(waypoints)?;
            topp::solve(&curve, &limits, &reference_settings)?;
            cpu.push(thread_cpu_time() - start);
        }
        Ok(())
    };
    reference(&mut reference_cpu)
        .map_err(|e| Error::model(path.display().to_string(), "paths[0]", e.to_string()))?;
    let mut results = Vec::with_capacity(file.paths.len());
    for (index, waypoints) in file.paths.iter().enumerate() {
        let context = |e: Error| {
            Error::model(
                path.display().to_string(),
                format!("paths[{index}]"),
                e.to_string(),
            )
        };
        let mut times = Vec::with_capacity(repeats);
        let mut cpu = Vec::with_capacity(repeats);
        let mut last = None;
        for _ in 0..repeats {
            let cpu_start = thread_cpu_time();
            let start = Instant::now();
            let curve = PathCurve::not_a_knot(waypoints).map_err(context)?;
            let solved = topp::solve(&curve, &limits, &settings).map_err(context)?;
            times.push(start.elapsed().as_secs_f64());
            cpu.push(thread_cpu_time() - cpu_start);
            last = Some(solved);
        }
        let (timed, stats) = last.expect("at least one repeat");
        let (rv, ra) = timed.max_limit_ratios_dense(&limits, options.dense_samples_per_interval);
        results.push(ToppPathResult {
            index,
            duration_s: ContinuousTrajectory::duration(&timed),
            compute_s: min(&times).expect("at least one repeat"),
            compute_s_median_of_repeats: upper_median(&mut times).expect("at least one repeat"),
            compute_cpu_s: min(&cpu).expect("at least one repeat"),
            max_vel_ratio: rv,
            max_acc_ratio: ra,
            iterations: stats.iterations,
            linear_rows: stats.linear_rows,
            output_grid_points: stats.grid_points,
        });
    }
    reference(&mut reference_cpu)
        .map_err(|e| Error::model(path.display().to_string(), "paths[0]", e.to_string()))?;
    // The median of no values (a file without paths) is NaN.
    let median_or_nan = |mut v: Vec<f64>| median(&mut v).unwrap_or(f64::NAN);
    let reference_cpu_s = median_or_nan(reference_cpu);
    let compute_cpu_s_median = median_or_nan(results.iter().map(|r| r.compute_cpu_s).collect());
    Ok(ToppBenchReport {
        reference_cpu_s,
        compute_cpu_ratio_to_reference: compute_cpu_s_median / reference_cpu_s,
        duration_s_median: median_or_nan(results.iter().map(|r| r.duration_s).collect()),
        compute_s_median: median_or_nan(results.iter().map(|r| r.compute_s).collect()),
        compute_s_max: max(results.iter().map(|r| r.compute_s)),
        compute_cpu_s_median,
        compute_cpu_s_max: max(results.iter().map(|r| r.compute_cpu_s)),
        max_vel_ratio: max(results.iter().map(|r| r.max_vel_ratio)),
        max_acc_ratio: max(results.iter().map(|r| r.max_acc_ratio)),
        grid_points: options.grid_points,
        refine_factor: options.refine_factor,
        dense_samples_per_interval: options.dense_samples_per_interval,
        repeats,
        paths: results,
    })
}

/// CPU time consumed by the calling thread (s), NaN where the clock is not
/// available: what a computation costs when other processes share the
/// machine.
pub fn thread_cpu_time() -> f64 {
    let mut ts = libc::timespec {
        tv_sec: 0,
        tv_nsec: 0,
    };
    // SAFETY: `ts` is a valid, writable timespec; CLOCK_THREAD_CPUTIME_ID is
    // supported on every platform libc targets for this crate.
    let rc = unsafe { libc::clock_gettime(libc::CLOCK_THREAD_CPUTIME_ID, &mut ts) };
    if rc != 0 {
        return f64::NAN;
    }
    ts.tv_sec as f64 + ts.tv_nsec as f64 * 1e-9
}
