//! The planner benchmark on a planning scene (`docs/bench-formats.md`),
//! `waymaker bench plan`: solve every query of a scene file on one thread
//! and report success rate, solve times, raw and simplified path lengths
//! and validity checks per query; and the solver behind `waymaker plan`
//! ([`plan_scene`]), which writes the path file of the same page.

use std::path::Path;
use std::sync::Arc;
use std::time::Instant;

use rand::SeedableRng;
use serde::{Deserialize, Serialize};
use waymaker::rng::derive_seed;
use waymaker::{
    DiscreteMotionValidator, Error, MotionValidator, Planner, PlannerConfig, PlanningBudget,
    PlanningProblem, Result, SeededRng, StateValidityChecker,
};
use waymaker_robot::{PathEntry, PathFile, PlanningScene};

use waymaker_planners::counting::CountingChecker;
use waymaker_planners::{
    InterpolateFirstConfig, LazyPrmConfig, PathSimplifier, Prm, PrmConfig, RrtConnectConfig,
    SimplifierConfig,
};

use crate::stats::{median, p95};

/// The planners the benchmark knows by name.
pub const PLANNER_NAMES: [&str; 4] = ["rrt_connect", "prm", "lazy_prm", "interpolate_first"];

/// Time allowed for building a roadmap up-front (the learning phase).
pub const ROADMAP_BUILD_LIMIT_S: f64 = 60.0;

/// Figures of one (scene, planner) run, with the keys of `docs/bench-formats.md`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PlanBenchmark {
    /// Scene name.
    pub scene: String,
    /// Planner name.
    pub planner: String,
    /// Queries in the scene.
    pub n_queries: usize,
    /// Fraction solved within the scene's `time_limit_s`.
    pub success_rate: f64,
    /// Median wall-clock planning time per query (failures count with the
    /// time they took).
    pub solve_time_s_median: f64,
    /// 95th percentile (nearest rank) of the planning time.
    pub solve_time_s_p95: f64,
    /// Median joint-space length of the planner's paths (solved queries).
    pub raw_length_median: Option<f64>,
    /// Median length after simplification (solved queries).
    pub simplified_length_median: Option<f64>,
    /// Median state validity checks per query while planning.
    pub checks_per_query_median: f64,
    /// Median simplification time per solved query (not in the solve time).
    pub simplify_time_s_median: Option<f64>,
    /// Median state validity checks of simplification per solved query.
    pub simplify_checks_per_query_median: Option<f64>,
    /// Paths (raw or simplified) that the scene's own in-order motion
    /// validator rejected; 0 when every path is a solution.
    pub invalid_paths: usize,
    /// Per-query time budget of the scene.
    pub time_limit_s: f64,
    /// Seed of the run.
    pub seed: u64,
    /// Seconds spent building the roadmap before the first query
    /// (multi-query planners).
    #[serde(skip_serializing_if = "Option::is_none", default)]
    pub roadmap_build_s: Option<f64>,
    /// Milestones in the roadmap after building it.
    #[serde(skip_serializing_if = "Option::is_none", default)]
    pub roadmap_milestones: Option<usize>,
    /// State validity checks spent building the roadmap.
    #[serde(skip_serializing_if = "Option::is_none", default)]
    pub roadmap_checks: Option<u64>,
}

/// A planner for the benchmark: a PRM is kept concrete so that its roadmap
/// can be built up-front.
enum BenchPlanner {
    Roadmap(Box<Prm>, usize),
    Other(Box<dyn Planner>),
}

impl BenchPlanner {
    fn planner(&mut self) -> &mut dyn Planner {
        match self {
            BenchPlanner::Roadmap(p, _) => p.as_mut(),
            BenchPlanner::Other(p) => p.as_mut(),
        }
    }
}

/// The default configuration of a named planner: `rrt_connect`, `prm`,
/// `lazy_prm`, `interpolate_first` (around RRT-Connect).
pub fn named_planner_config(name: &str) -> Result<Box<dyn PlannerConfig>> {
    Ok(match name {
        "rrt_connect" => Box::new(RrtConnectConfig::default()),
        "prm" => Box::new(PrmConfig::default()),
        "lazy_prm" => Box::new(LazyPrmConfig::default()),
        "interpolate_first" => Box::new(InterpolateFirstConfig {
            inner: Box::new(RrtConnectConfig::default()),
        }),
        other => {
            return Err(Error::config(
                "--planner",
                "planner",
                format!(
                    "unknown planner {other:?}; expected one of {PLANNER_NAMES:?} or a TOML file with `type = ...`"
                ),
            ))
        }
    })
}

/// A roadmap planner's TOML, read as its concrete config.
#[derive(Deserialize)]
#[serde(tag = "type", rename_all = "snake_case")]
enum RoadmapToml {
    Prm(PrmConfig),
    LazyPrm(LazyPrmConfig),
}

/// Builds the planner named `spec` (see [`named_planner_config`]) or read
/// from the TOML file `spec` (ending in `.toml`). Returns the planner and the
/// name to report.
fn bench_planner(spec: &str) -> Result<(BenchPlanner, String)> {
    if spec.ends_with(".toml") {
        let path = Path::new(spec);
        let text = std::fs::read_to_string(path).map_err(|e| Error::io(path, e))?;
        let value: toml::Value = toml::from_str(&text)
            .map_err(|e| Error::config(spec, "<toml>", e.message().to_string()))?;
        let kind = value
            .get("type")
            .and_then(|t| t.as_str())
            .ok_or_else(|| Error::config(spec, "type", "expected a planner type string"))?
            .to_string();
        let name = path
            .file_stem()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or(kind.clone());
        let planner = match kind.as_str() {
            "prm" | "lazy_prm" => {
                match waymaker::config::from_toml_str::<RoadmapToml>(&text, spec)? {
                    RoadmapToml::Prm(cfg) => {
                        let n = cfg.roadmap_milestones;
                        BenchPlanner::Roadmap(Box::new(Prm::new(cfg)?), n)
                    }
                    RoadmapToml::LazyPrm(cfg) => {
                        let n = cfg.roadmap_milestones;
                        BenchPlanner::Roadmap(Box::new(Prm::lazy(cfg)?), n)
                    }
                }
            }
            _ => {
                let cfg: Box<dyn PlannerConfig> = waymaker::config::from_toml_str(&text, spec)?;
                BenchPlanner::Other(cfg.build()?)
            }
        };
        return Ok((planner, name));
    }
    let planner = match spec {
        "prm" => {
            let cfg = PrmConfig::default();
            let n = cfg.roadmap_milestones;
            BenchPlanner::Roadmap(Box::new(Prm::new(cfg)?), n)
        }
        "lazy_prm" => {
            let cfg = LazyPrmConfig::default();
            let n = cfg.roadmap_milestones;
            BenchPlanner::Roadmap(Box::new(Prm::lazy(cfg)?), n)
        }
        other => BenchPlanner::Other(named_planner_config(other)?.build()?),
    };
    Ok((planner, spec.to_string()))
}

/// One solved (or not) query.
struct QueryResult {
    solve_s: f64,
    checks: u64,
    raw: Option<waymaker::JointPath>,
    simplified: Option<waymaker::JointPath>,
    simplify_s: f64,
    simplify_checks: u64,
}

/// Planner name, per-query results, and (build seconds, milestones, checks)
/// of a roadmap built up-front.
type SceneRun = (String, Vec<QueryResult>, Option<(f64, usize, u64)>);

/// Runs `planner_spec` on every query of `scene`; the roadmap of a PRM is
/// built first.
fn run_scene(
    scene: &PlanningScene,
    planner_spec: &str,
    seed: u64,
    simplify: bool,
) -> Result<SceneRun> {
    let (mut planner, name) = bench_planner(planner_spec)?;
    let counter = Arc::new(CountingChecker::new(Arc::new(scene.validity_checker())));
    let validator = DiscreteMotionValidator::new(
        counter.clone() as Arc<dyn StateValidityChecker>,
        scene.motion_resolution,
    );
    let budget = PlanningBudget {
        time_limit_s: Some(scene.time_limit_s),
        max_iterations: None,
    };
    let mut roadmap = None;
    if let BenchPlanner::Roadmap(prm, milestones) = &mut planner {
        let mut rng = SeededRng::seed_from_u64(derive_seed(seed, u64::MAX));
        counter.take();
        let build = PlanningBudget {
            time_limit_s: Some(ROADMAP_BUILD_LIMIT_S),
            max_iterations: None,
        };
        let report = prm.grow_to(&validator, *milestones, &build, &mut rng);
        roadmap = Some((report.time_s, report.milestones, counter.take()));
    }
    let mut simplifier = PathSimplifier::new(SimplifierConfig {
        time_limit_s: scene.time_limit_s,
        ..SimplifierConfig::default()
    })?;
    let mut results = Vec::with_capacity(scene.queries.len());
    for (k, query) in scene.queries.iter().enumerate() {
        let mut rng = SeededRng::seed_from_u64(derive_seed(seed, k as u64));
        let problem = PlanningProblem {
            start: &query.start,
            goal: &query.goal,
            validator: &validator,
        };
        counter.take();
        let t0 = Instant::now();
        let outcome = planner.planner().plan(&problem, &budget, &mut rng);
        let solve_s = t0.elapsed().as_secs_f64();
        let checks = counter.take();
        let solved = outcome.status.is_success() && solve_s <= scene.time_limit_s;
        let raw = outcome.path.filter(|_| solved);
        let (simplified, simplify_s) = match (&raw, simplify) {
            (Some(path), true) => {
                let t1 = Instant::now();
                let s = simplifier.simplify(path, &validator, &mut rng);
                (Some(s), t1.elapsed().as_secs_f64())
            }
            _ => (None, 0.0),
        };
        let simplify_checks = counter.take();
        results.push(QueryResult {
            solve_s,
            checks,
            raw,
            simplified,
            simplify_s,
            simplify_checks,
        });
    }
    Ok((name, results, roadmap))
}

/// Reads a scene file, failing with the file's name.
pub fn load_scene(scene_path: &Path) -> Result<PlanningScene> {
    PlanningScene::from_json_file(scene_path)
}

/// Benchmarks `planner_name` (a name of [`PLANNER_NAMES`] or a TOML planner
/// config file) on every query of the scene file, one thread, and returns
/// the figures of `docs/bench-formats.md`. Solve time is planning only; simplification is
/// timed and counted separately. Every path is verified afterwards with the
/// scene's own in-order motion validator (`invalid_paths`).
pub fn plan_benchmark(scene_path: &Path, planner_name: &str, seed: u64) -> Result<PlanBenchmark> {
    let scene = load_scene(scene_path)?;
    let (name, results, roadmap) = run_scene(&scene, planner_name, seed, true)?;
    let reference = scene.motion_validator();
    let n = results.len();
    let mut invalid_paths = 0;
    for (k, r) in results.iter().enumerate() {
        for path in [&r.raw, &r.simplified].into_iter().flatten() {
            if !path_is_solution(
                path,
                &scene.queries[k].start,
                &scene.queries[k].goal,
                &reference,
            ) {
                invalid_paths += 1;
            }
        }
    }
    let solved: Vec<&QueryResult> = results.iter().filter(|r| r.raw.is_some()).collect();
    let mut times: Vec<f64> = results.iter().map(|r| r.solve_s).collect();
    let mut checks: Vec<f64> = results.iter().map(|r| r.checks as f64).collect();
    let mut raw: Vec<f64> = solved
        .iter()
        .filter_map(|r| r.raw.as_ref().map(|p| p.length()))
        .collect();
    let mut simp: Vec<f64> = solved
        .iter()
        .filter_map(|r| r.simplified.as_ref().map(|p| p.length()))
        .collect();
    let mut simp_t: Vec<f64> = solved.iter().map(|r| r.simplify_s).collect();
    let mut simp_c: Vec<f64> = solved.iter().map(|r| r.simplify_checks as f64).collect();
    Ok(PlanBenchmark {
        scene: scene.name.clone(),
        planner: name,
        n_queries: n,
        success_rate: if n == 0 {
            0.0
        } else {
            solved.len() as f64 / n as f64
        },
        solve_time_s_median: median(&mut times).unwrap_or(0.0),
        solve_time_s_p95: p95(&mut times).unwrap_or(0.0),
        raw_length_median: median(&mut raw),
        simplified_length_median: median(&mut simp),
        checks_per_query_median: median(&mut checks).unwrap_or(0.0),
        simplify_time_s_median: median(&mut simp_t),
        simplify_checks_per_query_median: median(&mut simp_c),
        invalid_paths,
        time_limit_s: scene.time_limit_s,
        seed,
        roadmap_build_s: roadmap.map(|r| r.0),
        roadmap_milestones: roadmap.map(|r| r.1),
        roadmap_checks: roadmap.map(|r| r.2),
    })
}

/// Whether `path` starts at `start`, ends exactly at `goal` and each
/// segment passes `validator`.
pub fn path_is_solution(
    path: &waymaker::JointPath,
    start: &[f64],
    goal: &[f64],
    validator: &dyn MotionValidator,
) -> bool {
    path.start() == Some(start)
        && path.goal() == Some(goal)
        && (path.len() > 1 || validator.state_checker().is_valid(start))
        && path
            .states
            .windows(2)
            .all(|w| validator.check_motion(&w[0], &w[1]).is_valid())
}

/// Solves every query of the scene file with `planner_name` and returns the
/// path file (`states: null` for an unsolved query); paths are simplified
/// when `simplify` is set.
pub fn plan_scene(
    scene_path: &Path,
    planner_name: &str,
    seed: u64,
    simplify: bool,
) -> Result<PathFile> {
    let scene = load_scene(scene_path)?;
    let (name, results, _) = run_scene(&scene, planner_name, seed, simplify)?;
    Ok(PathFile {
        scene: scene.name.clone(),
        planner: name,
        paths: results
            .into_iter()
            .enumerate()
            .map(|(query, r)| PathEntry {
                query,
                states: r.simplified.or(r.raw).map(|p| p.states),
            })
            .collect(),
    })
}
