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

use numpy::ndarray::ArrayView1;
use numpy::{PyArray1, PyReadonlyArray1, PyReadonlyArray2};
use pyo3::exceptions::{PyRuntimeError, PyValueError};
use pyo3::intern;
use pyo3::prelude::*;
use pyo3::types::PyDict;
use rand::{Rng, SeedableRng};
use waymaker::{AugmentedEnv, AugmentedStep, Error, PlannerStatus, Route, SeededRng};
use waymaker_experiment::{presets, EnvConfig};

mod env_pool;
mod vector_env;

use vector_env::VectorEnv;

/// A waymaker error as the Python exception a user expects.
pub(crate) fn py_err(e: Error) -> PyErr {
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
pub(crate) fn build_env(config: &str) -> PyResult<AugmentedEnv> {
    waymaker_plugins::link();
    let (text, origin) = config_text(config)?;
    let mut env_config = EnvConfig::from_toml_str(&text, &origin).map_err(py_err)?;
    env_config.settings.record_samples = true;
    env_config.build().map_err(py_err)
}

/// One environment with its stream of episode seeds.
pub(crate) struct Seeded {
    pub(crate) env: AugmentedEnv,
    pub(crate) episodes: Option<SeededRng>,
}

impl Seeded {
    /// Starts an episode; `seed` restarts the stream of episode seeds.
    pub(crate) fn reset(&mut self, seed: Option<u64>) -> PyResult<Vec<f64>> {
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
    pub(crate) fn run_actions<'a>(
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
pub(crate) fn step_rewards(step: &AugmentedStep) -> Vec<f64> {
    if step.info.samples.len() == step.duration {
        step.info.samples.iter().map(|s| s.reward).collect()
    } else {
        // A direct step or a failed planner action: one env step.
        vec![step.undiscounted_reward]
    }
}

pub(crate) fn discounted_sum(rewards: &[f64], gamma: f64) -> f64 {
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
pub(crate) fn shared<T, R>(m: &Mutex<T>, f: impl FnOnce(&T) -> R) -> R {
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
        info.set_item(intern!(py, "duration"), step.duration)?;
        info.set_item(
            intern!(py, "route"),
            match step.info.route {
                Route::Direct => intern!(py, "direct"),
                Route::Plan => intern!(py, "plan"),
            },
        )?;
        info.set_item(
            intern!(py, "planner_status"),
            step.info.planner_status.map(status_name),
        )?;
        info.set_item(intern!(py, "straight_line"), step.info.straight_line)?;
        info.set_item(intern!(py, "planner_failed"), step.info.planner_failed)?;
        info.set_item(intern!(py, "target_adjusted"), step.info.target_adjusted)?;
        info.set_item(intern!(py, "start_escaped"), step.info.start_escaped)?;
        info.set_item(intern!(py, "success"), step.info.success)?;
        info.set_item(
            intern!(py, "discounted_reward"),
            discounted_sum(&rewards, gamma),
        )?;
        info.set_item(intern!(py, "undiscounted_reward"), step.undiscounted_reward)?;
        info.set_item(intern!(py, "rewards"), PyArray1::from_slice(py, &rewards))?;
        info.set_item(
            intern!(py, "target"),
            step.info.target.map(|t| PyArray1::from_slice(py, &t)),
        )?;
        Ok((
            PyArray1::from_slice(py, &to_f32(&step.observation)),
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
