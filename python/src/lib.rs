//! `waymaker._waymaker`: the planner-augmented environment of a waymaker
//! experiment config, for Python. The Gymnasium classes in
//! `waymaker/__init__.py` wrap [`Env`] and [`VectorEnv`]; this module only
//! moves numbers between NumPy and the Rust environment.
//!
//! Errors never panic across the boundary: a bad config or input is a
//! `ValueError` whose message names the file and the field, anything that
//! fails inside the simulation a `RuntimeError`.

use std::path::Path;
use std::sync::Mutex;

use numpy::ndarray::{Array2, ArrayView1, Axis};
use numpy::{
    PyArray1, PyArray2, PyArrayMethods, PyReadonlyArray1, PyReadonlyArray2, PyReadonlyArray3,
};
use pyo3::exceptions::{PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use rand::{Rng, SeedableRng};
use waymaker::{AugmentedEnv, AugmentedStep, Error, PlannerStatus, Route, SeededRng};
use waymaker_experiment::{presets, EnvConfig};
use waymaker_threads::HelperThreads;

/// A waymaker error as the Python exception a user expects.
fn py_err(e: Error) -> PyErr {
    match e {
        Error::Config { .. }
        | Error::InvalidInput(_)
        | Error::Io { .. }
        | Error::Dimension { .. } => PyValueError::new_err(e.to_string()),
        other => PyRuntimeError::new_err(other.to_string()),
    }
}

/// The text of `config` and where it came from: a preset name, a TOML file
/// or TOML text.
fn config_text(config: &str) -> PyResult<(String, String)> {
    if let Some(text) = presets::preset_text(config) {
        return Ok((text.to_string(), presets::origin(config)));
    }
    let path = Path::new(config);
    if !config.contains('\n') && path.is_file() {
        let text = std::fs::read_to_string(path).map_err(|e| py_err(Error::io(path, e)))?;
        return Ok((text, path.display().to_string()));
    }
    if config.contains('=') || config.contains('[') {
        return Ok((config.to_string(), "<config string>".to_string()));
    }
    if config.ends_with(".toml") || config.contains('/') {
        let missing = std::io::Error::new(std::io::ErrorKind::NotFound, "no such config file");
        return Err(py_err(Error::io(path, missing)));
    }
    let names: Vec<&str> = presets::names().collect();
    Err(PyValueError::new_err(format!(
        "config '{config}' is neither a preset, a TOML file nor TOML text; presets: {}",
        names.join(", ")
    )))
}

/// Builds the environment of `config`, with every executed step recorded
/// so that the per-step rewards of a planner action can be reported.
fn build_env(config: &str) -> PyResult<AugmentedEnv> {
    waymaker_plugins::link();
    let (text, origin) = config_text(config)?;
    let mut env_config = EnvConfig::from_toml_str(&text, &origin).map_err(py_err)?;
    env_config.settings.record_samples = true;
    env_config.build().map_err(py_err)
}

/// One environment with its stream of episode seeds.
struct Seeded {
    env: AugmentedEnv,
    episodes: Option<SeededRng>,
}

impl Seeded {
    /// Starts an episode; `seed` restarts the stream of episode seeds.
    fn reset(&mut self, seed: Option<u64>) -> PyResult<Vec<f64>> {
        if let Some(s) = seed {
            self.episodes = Some(SeededRng::seed_from_u64(s));
        }
        let rng = self.episodes.as_mut().ok_or_else(|| {
            PyValueError::new_err("the first reset needs a seed (reset(seed=...))")
        })?;
        let episode_seed: u64 = rng.random();
        Ok(self.env.reset(episode_seed))
    }

    /// Steps every action of `actions` in turn, resetting where an episode
    /// ends; returns the env steps taken (the Rust reference loop of the
    /// throughput benchmark, no Python per step).
    fn run_actions<'a>(
        &mut self,
        actions: impl Iterator<Item = ArrayView1<'a, f64>>,
    ) -> PyResult<u64> {
        let mut env_steps = 0u64;
        for row in actions {
            let step = self.env.step(&row.to_vec()).map_err(py_err)?;
            env_steps += step.duration as u64;
            if step.terminated || step.truncated {
                self.reset(None)?;
            }
        }
        Ok(env_steps)
    }
}

/// The rewards of the env steps one action took, in order.
fn step_rewards(step: &AugmentedStep) -> Vec<f64> {
    if step.info.samples.len() == step.duration {
        step.info.samples.iter().map(|s| s.reward).collect()
    } else {
        // A direct step or a failed planner action: one env step.
        vec![step.undiscounted_reward]
    }
}

fn discounted_sum(rewards: &[f64], gamma: f64) -> f64 {
    rewards.iter().rev().fold(0.0, |acc, r| r + gamma * acc)
}

fn status_name(status: PlannerStatus) -> &'static str {
    match status {
        PlannerStatus::ExactSolution => "exact_solution",
        PlannerStatus::InvalidStart => "invalid_start",
        PlannerStatus::InvalidGoal => "invalid_goal",
        PlannerStatus::Timeout => "timeout",
        PlannerStatus::NoSolution => "no_solution",
    }
}

fn to_f32(v: &[f64]) -> Vec<f32> {
    v.iter().map(|&x| x as f32).collect()
}

/// One planner-augmented environment (one semi-MDP transition per step).
#[pyclass(module = "waymaker._waymaker")]
struct Env {
    // A Python object may be shared between threads; `&mut self` methods
    // reach the environment through `get_mut`, which takes no lock.
    inner: Mutex<Seeded>,
}

/// The value of a mutex that only `&mut` access reaches.
fn exclusive<T>(m: &mut Mutex<T>) -> &mut T {
    m.get_mut().unwrap_or_else(|poisoned| poisoned.into_inner())
}

/// The value of a mutex for reading.
fn shared<T, R>(m: &Mutex<T>, f: impl FnOnce(&T) -> R) -> R {
    f(&m.lock().unwrap_or_else(|poisoned| poisoned.into_inner()))
}

#[pymethods]
impl Env {
    /// `config`: a preset name (`"pusher-4obs-mp-sac"`), a TOML file or TOML
    /// text, in the format `waymaker train` reads.
    #[new]
    fn new(config: &str) -> PyResult<Self> {
        Ok(Self {
            inner: Mutex::new(Seeded {
                env: build_env(config)?,
                episodes: None,
            }),
        })
    }

    /// Length of the observation vector.
    #[getter]
    fn observation_dim(&self) -> usize {
        shared(&self.inner, |s| s.env.observation_dim())
    }

    /// Length of the action vector (joints, plus any router dimensions).
    #[getter]
    fn action_dim(&self) -> usize {
        shared(&self.inner, |s| s.env.action_dim())
    }

    /// The discount `gamma` of the semi-MDP (`[env] gamma`).
    #[getter]
    fn gamma(&self) -> f64 {
        shared(&self.inner, |s| s.env.settings().gamma)
    }

    /// The task's name.
    #[getter]
    fn task(&self) -> String {
        shared(&self.inner, |s| s.env.simulator().name().to_string())
    }

    /// Starts an episode and returns its first observation (float32);
    /// `seed` restarts the stream of episode seeds.
    #[pyo3(signature = (seed=None))]
    fn reset<'py>(
        &mut self,
        py: Python<'py>,
        seed: Option<u64>,
    ) -> PyResult<Bound<'py, PyArray1<f32>>> {
        let obs = exclusive(&mut self.inner).reset(seed)?;
        Ok(PyArray1::from_vec(py, to_f32(&obs)))
    }

    /// Executes one policy action in `[-1, 1]`: `(observation, reward,
    /// terminated, truncated, info)`, the reward being the semi-MDP reward
    /// of `[env] reward_aggregation`.
    #[allow(clippy::type_complexity)]
    fn step<'py>(
        &mut self,
        py: Python<'py>,
        action: PyReadonlyArray1<'py, f64>,
    ) -> PyResult<(
        Bound<'py, PyArray1<f32>>,
        f64,
        bool,
        bool,
        Bound<'py, PyDict>,
    )> {
        let action = action.as_slice()?.to_vec();
        let env = &mut exclusive(&mut self.inner).env;
        let step = py.detach(|| env.step(&action)).map_err(py_err)?;
        let gamma = env.settings().gamma;
        let info = PyDict::new(py);
        let rewards = step_rewards(&step);
        info.set_item("duration", step.duration)?;
        info.set_item(
            "route",
            match step.info.route {
                Route::Direct => "direct",
                Route::Plan => "plan",
            },
        )?;
        info.set_item("planner_status", step.info.planner_status.map(status_name))?;
        info.set_item("straight_line", step.info.straight_line)?;
        info.set_item("planner_failed", step.info.planner_failed)?;
        info.set_item("target_adjusted", step.info.target_adjusted)?;
        info.set_item("start_escaped", step.info.start_escaped)?;
        info.set_item("success", step.info.success)?;
        info.set_item("discounted_reward", discounted_sum(&rewards, gamma))?;
        info.set_item("undiscounted_reward", step.undiscounted_reward)?;
        info.set_item("rewards", PyArray1::from_vec(py, rewards))?;
        info.set_item(
            "target",
            step.info.target.map(|t| PyArray1::from_vec(py, t)),
        )?;
        Ok((
            PyArray1::from_vec(py, to_f32(&step.observation)),
            step.reward,
            step.terminated,
            step.truncated,
            info,
        ))
    }

    /// Steps through the rows of `actions` entirely in Rust, resetting
    /// (next episode seed) whenever an episode ends: the reference for the
    /// Python-side speed. Returns `(env_steps, seconds)`.
    fn run_actions(
        &mut self,
        py: Python<'_>,
        actions: PyReadonlyArray2<'_, f64>,
    ) -> PyResult<(u64, f64)> {
        let actions = actions.as_array().to_owned();
        let inner = exclusive(&mut self.inner);
        py.detach(|| {
            let started = std::time::Instant::now();
            let env_steps = inner.run_actions(actions.rows().into_iter())?;
            Ok((env_steps, started.elapsed().as_secs_f64()))
        })
    }

    /// The measured joint positions (rad).
    fn joint_positions<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_vec(py, shared(&self.inner, |s| s.env.joint_positions()))
    }
}

/// `num_envs` environments of one config, stepped together on Rust threads
/// with the GIL released. An environment whose episode ended is reset by
/// the next `step` (Gymnasium's next-step autoreset): that step ignores its
/// action and returns the new first observation with reward 0.
#[pyclass(module = "waymaker._waymaker")]
struct VectorEnv {
    envs: Vec<Mutex<Seeded>>,
    needs_reset: Vec<bool>,
    obs_dim: usize,
    action_dim: usize,
    /// The threads that step the environments beside the caller.
    threads: HelperThreads,
}

/// What one sub-environment's step produced.
#[derive(Default)]
struct SubStep {
    observation: Vec<f64>,
    reward: f64,
    terminated: bool,
    truncated: bool,
    duration: usize,
    planned: bool,
    planner_failed: bool,
    success: bool,
    discounted_reward: f64,
}

impl VectorEnv {
    /// The order in which the threads take the environments of one step:
    /// planner actions first, the longest displacement first, then direct
    /// steps and resets. The threads take the next environment as they
    /// finish one, and every environment writes its own slot, so the order
    /// changes no result; longest first leaves the shortest work for the
    /// end of the step, when threads would otherwise wait for the slowest.
    fn longest_first(&self, actions: &Array2<f64>) -> Vec<usize> {
        let cost: Vec<f64> = shared(&self.envs[0], |s| {
            let space = s.env.action_space();
            let dof = s.env.simulator().dof();
            actions
                .rows()
                .into_iter()
                .zip(&self.needs_reset)
                .map(|(row, &reset)| {
                    let action = row.to_vec();
                    match space.decode(&action, dof) {
                        _ if reset => 0.0,
                        (Route::Plan, d) => 1.0 + waymaker::space::linf_norm(&d),
                        (Route::Direct, _) => 0.5,
                    }
                })
                .collect()
        });
        let mut order: Vec<usize> = (0..cost.len()).collect();
        order.sort_by(|&a, &b| cost[b].total_cmp(&cost[a]).then(a.cmp(&b)));
        order
    }
}

/// One sub-environment's step of `action`.
fn sub_step(e: &mut Seeded, action: &[f64]) -> PyResult<SubStep> {
    let step = e.env.step(action).map_err(py_err)?;
    let gamma = e.env.settings().gamma;
    Ok(SubStep {
        discounted_reward: discounted_sum(&step_rewards(&step), gamma),
        reward: step.reward,
        terminated: step.terminated,
        truncated: step.truncated,
        duration: step.duration,
        planned: step.info.planned,
        planner_failed: step.info.planner_failed,
        success: step.info.success,
        observation: step.observation,
    })
}

#[pymethods]
impl VectorEnv {
    /// `num_envs` copies of the environment of `config` (see [`Env`]),
    /// stepped on `num_threads` threads, the calling one included (default:
    /// the cores, at most one per environment).
    #[new]
    #[pyo3(signature = (config, num_envs, num_threads=None))]
    fn new(config: &str, num_envs: usize, num_threads: Option<usize>) -> PyResult<Self> {
        if num_envs == 0 {
            return Err(PyValueError::new_err("num_envs: expected at least 1"));
        }
        let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
        let num_threads = match num_threads {
            Some(0) => return Err(PyValueError::new_err("num_threads: expected at least 1")),
            Some(t) => t,
            None => cores.min(num_envs),
        };
        let threads = HelperThreads::new(num_threads - 1, "waymaker-vector-env", || {})
            .map_err(|e| PyRuntimeError::new_err(format!("cannot start the env threads: {e}")))?;
        let envs = (0..num_envs)
            .map(|_| {
                Ok(Mutex::new(Seeded {
                    env: build_env(config)?,
                    episodes: None,
                }))
            })
            .collect::<PyResult<Vec<_>>>()?;
        let (obs_dim, action_dim) =
            shared(&envs[0], |s| (s.env.observation_dim(), s.env.action_dim()));
        Ok(Self {
            needs_reset: vec![false; num_envs],
            envs,
            obs_dim,
            action_dim,
            threads,
        })
    }

    /// Number of environments.
    #[getter]
    fn num_envs(&self) -> usize {
        self.envs.len()
    }

    /// Length of one observation.
    #[getter]
    fn observation_dim(&self) -> usize {
        self.obs_dim
    }

    /// Length of one action.
    #[getter]
    fn action_dim(&self) -> usize {
        self.action_dim
    }

    /// The discount `gamma` of the semi-MDP.
    #[getter]
    fn gamma(&self) -> f64 {
        shared(&self.envs[0], |s| s.env.settings().gamma)
    }

    /// Resets every environment; with `seed`, environment `i` restarts its
    /// episode seeds from `seed + i` (as `gymnasium.vector` seeds).
    /// Returns the observations, `[num_envs, observation_dim]` float32.
    #[pyo3(signature = (seed=None))]
    fn reset<'py>(
        &mut self,
        py: Python<'py>,
        seed: Option<u64>,
    ) -> PyResult<Bound<'py, PyArray2<f32>>> {
        let mut obs = Vec::with_capacity(self.envs.len() * self.obs_dim);
        for (i, e) in self.envs.iter_mut().enumerate() {
            let e = exclusive(e);
            obs.extend(to_f32(&e.reset(seed.map(|s| s.wrapping_add(i as u64)))?));
        }
        self.needs_reset.fill(false);
        PyArray1::from_vec(py, obs).reshape([self.envs.len(), self.obs_dim])
    }

    /// Steps every environment with its row of `actions`
    /// (`[num_envs, action_dim]`): `(observations, rewards, terminated,
    /// truncated, info)`, `info` holding arrays `duration`, `planned`,
    /// `planner_failed`, `success`, `discounted_reward` and `autoreset` (the
    /// rows that were reset instead of stepped).
    #[allow(clippy::type_complexity)]
    fn step<'py>(
        &mut self,
        py: Python<'py>,
        actions: PyReadonlyArray2<'py, f64>,
    ) -> PyResult<(
        Bound<'py, PyArray2<f32>>,
        Bound<'py, PyArray1<f64>>,
        Bound<'py, PyArray1<bool>>,
        Bound<'py, PyArray1<bool>>,
        Bound<'py, PyDict>,
    )> {
        let n = self.envs.len();
        let actions = actions.as_array().to_owned();
        let shape = actions.shape().to_vec();
        if shape != [n, self.action_dim] {
            return Err(PyValueError::new_err(format!(
                "actions: shape {shape:?}; expected [{n}, {}]",
                self.action_dim
            )));
        }
        let order = self.longest_first(&actions);
        let (envs, needs_reset, threads) = (&self.envs, &self.needs_reset, &self.threads);
        let slots: Vec<Mutex<Option<PyResult<SubStep>>>> =
            envs.iter().map(|_| Mutex::new(None)).collect();
        py.detach(|| {
            threads.for_each_index(n, |k| {
                let i = order[k];
                let mut e = envs[i].lock().unwrap_or_else(|p| p.into_inner());
                let result = if needs_reset[i] {
                    e.reset(None).map(|observation| SubStep {
                        observation,
                        ..SubStep::default()
                    })
                } else {
                    sub_step(&mut e, &actions.row(i).to_vec())
                };
                *slots[i].lock().unwrap_or_else(|p| p.into_inner()) = Some(result);
            })
        });
        let results: Vec<PyResult<SubStep>> = slots
            .into_iter()
            .map(|slot| {
                let slot = slot.into_inner().unwrap_or_else(|p| p.into_inner());
                slot.expect("every environment was stepped")
            })
            .collect();
        let results = results.into_iter().collect::<PyResult<Vec<_>>>()?;
        let autoreset = self.needs_reset.clone();
        for (flag, r) in self.needs_reset.iter_mut().zip(&results) {
            *flag = r.terminated || r.truncated;
        }
        // Arrays that own their memory (one Python object each, no
        // container object behind them): cheaper than `from_vec` for the
        // few numbers of one step.
        let obs =
            Array2::from_shape_fn((n, self.obs_dim), |(i, j)| results[i].observation[j] as f32);
        let column = |f: fn(&SubStep) -> bool| PyArray1::from_iter(py, results.iter().map(f));
        let info = PyDict::new(py);
        info.set_item(
            "duration",
            PyArray1::from_iter(py, results.iter().map(|r| r.duration as i64)),
        )?;
        info.set_item("planned", column(|r| r.planned))?;
        info.set_item("planner_failed", column(|r| r.planner_failed))?;
        info.set_item("success", column(|r| r.success))?;
        info.set_item(
            "discounted_reward",
            PyArray1::from_iter(py, results.iter().map(|r| r.discounted_reward)),
        )?;
        info.set_item("autoreset", PyArray1::from_slice(py, &autoreset))?;
        Ok((
            PyArray2::from_array(py, &obs),
            PyArray1::from_iter(py, results.iter().map(|r| r.reward)),
            column(|r| r.terminated),
            column(|r| r.truncated),
            info,
        ))
    }

    /// Steps environment `i` through `actions[:, i]` (`[rows, num_envs,
    /// action_dim]`), every environment on its own thread with no Python
    /// and no step-by-step barrier between them, resetting where an episode
    /// ends; returns `(env_steps, seconds)`. The Rust reference at full
    /// parallelism for the throughput benchmark.
    fn run_actions(
        &mut self,
        py: Python<'_>,
        actions: PyReadonlyArray3<'_, f64>,
    ) -> PyResult<(u64, f64)> {
        let actions = actions.as_array().to_owned();
        let n = self.envs.len();
        if actions.shape()[1..] != [n, self.action_dim] {
            return Err(PyValueError::new_err(format!(
                "actions: shape {:?}; expected [rows, {n}, {}]",
                actions.shape(),
                self.action_dim
            )));
        }
        let (envs, threads) = (&self.envs, &self.threads);
        let steps: Vec<Mutex<PyResult<u64>>> = envs.iter().map(|_| Mutex::new(Ok(0))).collect();
        let seconds = py.detach(|| {
            let started = std::time::Instant::now();
            threads.for_each_index(n, |i| {
                let mut e = envs[i].lock().unwrap_or_else(|p| p.into_inner());
                let rows = actions
                    .axis_iter(Axis(0))
                    .map(|r| r.index_axis_move(Axis(0), i));
                *steps[i].lock().unwrap_or_else(|p| p.into_inner()) = e.run_actions(rows);
            });
            started.elapsed().as_secs_f64()
        });
        self.needs_reset.fill(false);
        let mut total = 0;
        for s in steps {
            total += s.into_inner().unwrap_or_else(|p| p.into_inner())?;
        }
        Ok((total, seconds))
    }
}

/// The preset names, as `waymaker config list` prints them.
#[pyfunction]
fn preset_names() -> Vec<&'static str> {
    presets::names().collect()
}

/// The TOML text of a preset.
#[pyfunction]
fn preset_text(name: &str) -> PyResult<&'static str> {
    presets::preset_text(name).ok_or_else(|| {
        let names: Vec<&str> = presets::names().collect();
        PyValueError::new_err(format!("no preset '{name}'; presets: {}", names.join(", ")))
    })
}

#[pymodule]
fn _waymaker(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<Env>()?;
    m.add_class::<VectorEnv>()?;
    m.add_function(wrap_pyfunction!(preset_names, m)?)?;
    m.add_function(wrap_pyfunction!(preset_text, m)?)?;
    Ok(())
}
