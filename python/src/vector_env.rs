//! `VectorEnv`: several environments of one config, stepped on Rust threads
//! with the GIL released, in lock-step (`step`, as `gymnasium.vector`) or
//! asynchronously (`async_reset`/`send`/`recv`, as EnvPool).

use std::sync::{Arc, Mutex};

use numpy::ndarray::{ArrayView2, Axis};
use numpy::{Element, PyArray1, PyArray2, PyReadonlyArray1, PyReadonlyArray2, PyReadonlyArray3};
use pyo3::exceptions::{PyRuntimeError, PyValueError};
use pyo3::intern;
use pyo3::prelude::*;
use pyo3::types::PyDict;
use waymaker::Route;
use waymaker_threads::HelperThreads;

use crate::env_pool::{EnvPool, Finished};
use crate::{build_env, discounted_sum, py_err, shared, step_rewards, Seeded};

/// One environment of a vector env and whether its next step resets it.
pub(crate) struct SubEnv {
    seeded: Seeded,
    /// The last step ended the episode: the next step resets instead
    /// (Gymnasium's next-step autoreset).
    needs_reset: bool,
}

/// What one environment's step (or autoreset) produced.
#[derive(Default)]
pub(crate) struct SubStep {
    observation: Vec<f64>,
    reward: f64,
    terminated: bool,
    truncated: bool,
    duration: usize,
    planned: bool,
    planner_failed: bool,
    success: bool,
    discounted_reward: f64,
    /// This step reset the environment and ignored its action.
    autoreset: bool,
}

/// Steps `sub` with `action`, or resets it if its last step ended an
/// episode.
pub(crate) fn advance(sub: &mut SubEnv, action: &[f64]) -> PyResult<SubStep> {
    if sub.needs_reset {
        let observation = sub.seeded.reset(None)?;
        sub.needs_reset = false;
        return Ok(SubStep {
            observation,
            autoreset: true,
            ..SubStep::default()
        });
    }
    let env = &mut sub.seeded.env;
    let step = env.step(action).map_err(py_err)?;
    sub.needs_reset = step.terminated || step.truncated;
    Ok(SubStep {
        discounted_reward: discounted_sum(&step_rewards(&step), env.settings().gamma),
        reward: step.reward,
        terminated: step.terminated,
        truncated: step.truncated,
        duration: step.duration,
        planned: step.info.planned,
        planner_failed: step.info.planner_failed,
        success: step.info.success,
        observation: step.observation,
        autoreset: false,
    })
}

/// The batch a `step` or `recv` returns: `(observations, rewards,
/// terminated, truncated, info)`, every value an array with a row per
/// result, `info` also holding `env_id` when given.
type Batch<'py> = (
    Bound<'py, PyArray2<f32>>,
    Bound<'py, PyArray1<f64>>,
    Bound<'py, PyArray1<bool>>,
    Bound<'py, PyArray1<bool>>,
    Bound<'py, PyDict>,
);

/// One value of every result, as an array that owns its memory (filled
/// from a slice: one Python object, where `from_vec` adds a container
/// object per array).
fn column<'py, T: Element>(
    py: Python<'py>,
    results: &[SubStep],
    f: impl Fn(&SubStep) -> T,
) -> Bound<'py, PyArray1<T>> {
    PyArray1::from_slice(py, &results.iter().map(f).collect::<Vec<_>>())
}

/// The observations `rows`, each `obs_dim` long, as one float32 array
/// with a row each.
fn observation_rows<'py, 'a>(
    py: Python<'py>,
    rows: impl ExactSizeIterator<Item = &'a [f64]>,
    obs_dim: usize,
) -> PyResult<Bound<'py, PyArray2<f32>>> {
    let n = rows.len();
    let obs: Vec<f32> = rows.flat_map(|r| r.iter().map(|&x| x as f32)).collect();
    let obs = ArrayView2::from_shape((n, obs_dim), &obs[..])
        .map_err(|e| PyRuntimeError::new_err(format!("observations: {e}")))?;
    Ok(PyArray2::from_array(py, &obs))
}

/// The arrays of a `step` or `recv` batch from its results.
fn to_python<'py>(
    py: Python<'py>,
    results: &[SubStep],
    obs_dim: usize,
    env_ids: Option<&[i64]>,
) -> PyResult<Batch<'py>> {
    let info = PyDict::new(py);
    info.set_item(
        intern!(py, "duration"),
        column(py, results, |r| r.duration as i64),
    )?;
    info.set_item(intern!(py, "planned"), column(py, results, |r| r.planned))?;
    info.set_item(
        intern!(py, "planner_failed"),
        column(py, results, |r| r.planner_failed),
    )?;
    info.set_item(intern!(py, "success"), column(py, results, |r| r.success))?;
    info.set_item(
        intern!(py, "discounted_reward"),
        column(py, results, |r| r.discounted_reward),
    )?;
    info.set_item(
        intern!(py, "autoreset"),
        column(py, results, |r| r.autoreset),
    )?;
    if let Some(ids) = env_ids {
        info.set_item(intern!(py, "env_id"), PyArray1::from_slice(py, ids))?;
    }
    let observations = results.iter().map(|r| r.observation.as_slice());
    Ok((
        observation_rows(py, observations, obs_dim)?,
        column(py, results, |r| r.reward),
        column(py, results, |r| r.terminated),
        column(py, results, |r| r.truncated),
        info,
    ))
}

/// `num_envs` environments of one config, stepped on Rust threads with the
/// GIL released. An environment whose episode ended is reset by its next
/// step (Gymnasium's next-step autoreset): that step ignores its action
/// and returns the new first observation with reward 0.
///
/// `step` steps them all together and returns when the slowest is done.
/// `async_reset`, `send` and `recv` step each as its action arrives and
/// hand back the first results to finish (EnvPool's asynchronous API), so
/// that a short direct step does not wait for a long planned motion.
/// They use `num_threads` threads too: all of them workers when the action
/// space may plan, else the caller of `recv` and `num_threads - 1` workers
/// (see `env_pool`).
#[pyclass(module = "waymaker._waymaker")]
pub(crate) struct VectorEnv {
    envs: Arc<[Mutex<SubEnv>]>,
    obs_dim: usize,
    action_dim: usize,
    num_threads: usize,
    /// The threads that step the environments beside the caller of `step`.
    threads: HelperThreads,
    /// The workers of the asynchronous API, started by its first use.
    pool: Option<EnvPool>,
}

impl VectorEnv {
    /// The order in which the threads take the environments of one step:
    /// planner actions first, the longest displacement first, then direct
    /// steps and resets. Each thread takes its own environments in this
    /// order, then what is left of the others'
    /// (`HelperThreads::for_each_index_homed`), and every environment
    /// writes its own slot, so the order changes no result; longest first
    /// leaves the shortest work for the end of the step, when threads would
    /// otherwise wait for the slowest.
    fn longest_first(&self, actions: ArrayView2<'_, f64>) -> Vec<usize> {
        let cost: Vec<f64> = actions
            .rows()
            .into_iter()
            .zip(self.envs.iter())
            .map(|(row, env)| {
                shared(env, |sub| {
                    let space = sub.seeded.env.action_space();
                    let dof = sub.seeded.env.simulator().dof();
                    match space.decode(&row.to_vec(), dof) {
                        _ if sub.needs_reset => 0.0,
                        (Route::Plan, d) => 1.0 + waymaker::space::linf_norm(&d),
                        (Route::Direct, _) => 0.5,
                    }
                })
            })
            .collect();
        let mut order: Vec<usize> = (0..cost.len()).collect();
        order.sort_by(|&a, &b| cost[b].total_cmp(&cost[a]).then(a.cmp(&b)));
        order
    }

    /// Advances every environment with its row of `actions` on the
    /// threads; the results in the environments' order.
    fn step_all(&self, actions: ArrayView2<'_, f64>) -> PyResult<Vec<SubStep>> {
        let n = self.envs.len();
        let slots: Vec<Mutex<Option<PyResult<SubStep>>>> =
            self.envs.iter().map(|_| Mutex::new(None)).collect();
        let run = |i: usize| {
            let mut sub = self.envs[i].lock().unwrap_or_else(|p| p.into_inner());
            let result = advance(&mut sub, &actions.row(i).to_vec());
            *slots[i].lock().unwrap_or_else(|p| p.into_inner()) = Some(result);
        };
        // Each environment has a home thread, so that it stays in that
        // core's caches from step to step; with more environments than
        // threads each thread takes its own longest first, then helps the
        // others.
        if n <= self.threads.len() + 1 {
            self.threads.for_each_index_pinned(n, run);
        } else {
            self.threads
                .for_each_index_homed(&self.longest_first(actions), run);
        }
        slots
            .into_iter()
            .map(|slot| {
                let slot = slot.into_inner().unwrap_or_else(|p| p.into_inner());
                slot.expect("every environment was stepped")
            })
            .collect()
    }

    /// Checks the shape of `actions` (`[.., num_envs, action_dim]` with
    /// `lead` leading axes).
    fn check_shape(&self, shape: &[usize], lead: usize) -> PyResult<()> {
        let n = self.envs.len();
        if shape.len() != lead + 2 || shape[lead..] != [n, self.action_dim] {
            let expected = if lead == 0 { "" } else { "rows, " };
            return Err(PyValueError::new_err(format!(
                "actions: shape {shape:?}; expected [{expected}{n}, {}]",
                self.action_dim
            )));
        }
        Ok(())
    }

    /// Refuses `what` while environments sent with `send` have not been
    /// received.
    fn check_nothing_in_flight(&self, what: &str) -> PyResult<()> {
        match self.pool.as_ref().map_or(0, EnvPool::in_flight) {
            0 => Ok(()),
            k => Err(PyValueError::new_err(format!(
                "{what}: {k} environments sent with send() have not been received; \
                 recv() them first"
            ))),
        }
    }

    /// Resets every environment, environment `i` restarting its episode
    /// seeds from `seed + i`; their first observations in order.
    fn reset_all(&self, seed: Option<u64>) -> PyResult<Vec<Vec<f64>>> {
        self.envs
            .iter()
            .enumerate()
            .map(|(i, env)| {
                let mut sub = env.lock().unwrap_or_else(|p| p.into_inner());
                sub.needs_reset = false;
                sub.seeded.reset(seed.map(|s| s.wrapping_add(i as u64)))
            })
            .collect()
    }
}

#[pymethods]
impl VectorEnv {
    /// `num_envs` copies of the environment of `config` (see `Env`),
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
                Ok(Mutex::new(SubEnv {
                    seeded: Seeded {
                        env: build_env(config)?,
                        episodes: None,
                    },
                    needs_reset: false,
                }))
            })
            .collect::<PyResult<Arc<[_]>>>()?;
        let (obs_dim, action_dim) = shared(&envs[0], |s| {
            (s.seeded.env.observation_dim(), s.seeded.env.action_dim())
        });
        Ok(Self {
            envs,
            obs_dim,
            action_dim,
            num_threads,
            threads,
            pool: None,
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
        shared(&self.envs[0], |s| s.seeded.env.settings().gamma)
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
        self.check_nothing_in_flight("reset")?;
        let first = self.reset_all(seed)?;
        observation_rows(py, first.iter().map(Vec::as_slice), self.obs_dim)
    }

    /// Steps every environment with its row of `actions`
    /// (`[num_envs, action_dim]`) and returns when all are done:
    /// `(observations, rewards, terminated, truncated, info)`, `info`
    /// holding arrays `duration`, `planned`, `planner_failed`, `success`,
    /// `discounted_reward` and `autoreset` (the rows that were reset
    /// instead of stepped).
    fn step<'py>(
        &mut self,
        py: Python<'py>,
        actions: PyReadonlyArray2<'py, f64>,
    ) -> PyResult<Batch<'py>> {
        self.check_nothing_in_flight("step")?;
        let actions = actions.as_array();
        self.check_shape(actions.shape(), 0)?;
        let results = py.detach(|| self.step_all(actions))?;
        to_python(py, &results, self.obs_dim, None)
    }

    /// Resets every environment as `reset` does and queues their first
    /// observations for `recv` (EnvPool's `async_reset`): the next `recv`
    /// calls return them, with `info["env_id"]`, before any step result.
    #[pyo3(signature = (seed=None))]
    fn async_reset(&mut self, seed: Option<u64>) -> PyResult<()> {
        self.check_nothing_in_flight("async_reset")?;
        let first = self.reset_all(seed)?;
        if self.pool.is_none() {
            let may_plan = shared(&self.envs[0], |s| s.seeded.env.action_space().may_plan());
            let pool =
                EnvPool::new(Arc::clone(&self.envs), self.num_threads, may_plan).map_err(|e| {
                    PyRuntimeError::new_err(format!("cannot start the env threads: {e}"))
                })?;
            self.pool = Some(pool);
        }
        let finished: Vec<Finished> = first
            .into_iter()
            .enumerate()
            .map(|(i, observation)| {
                let first = SubStep {
                    observation,
                    ..SubStep::default()
                };
                (i, Ok(first))
            })
            .collect();
        if let Some(pool) = &self.pool {
            pool.push_finished(finished);
        }
        Ok(())
    }

    /// Queues one step of environment `env_ids[k]` with `actions[k]`
    /// (`[len(env_ids), action_dim]`) and returns at once; the workers
    /// start on them while the caller goes on. Every environment sent must
    /// have been received since it was last sent.
    fn send(
        &mut self,
        actions: PyReadonlyArray2<'_, f64>,
        env_ids: PyReadonlyArray1<'_, i64>,
    ) -> PyResult<()> {
        let pool = self.pool.as_ref().ok_or_else(|| {
            PyValueError::new_err("send: call async_reset() before the first send()")
        })?;
        let (actions, ids) = (actions.as_array(), env_ids.as_array());
        if actions.shape() != [ids.len(), self.action_dim] {
            return Err(PyValueError::new_err(format!(
                "actions: shape {:?}; expected [{}, {}] (one row per env_id)",
                actions.shape(),
                ids.len(),
                self.action_dim
            )));
        }
        let jobs = ids
            .iter()
            .zip(actions.axis_iter(Axis(0)))
            .map(|(&i, row)| {
                let i = usize::try_from(i)
                    .map_err(|_| PyValueError::new_err(format!("env_id: {i} is negative")))?;
                Ok((i, row.to_vec()))
            })
            .collect::<PyResult<Vec<_>>>()?;
        pool.send(jobs).map_err(PyValueError::new_err)
    }

    /// Waits for the first `batch_size` environments sent (or reset by
    /// `async_reset`) to finish, stepping queued ones on this thread
    /// meanwhile, and returns their results as `step` does, in the order
    /// they finished, with `info["env_id"]` naming each row's environment.
    fn recv<'py>(&mut self, py: Python<'py>, batch_size: usize) -> PyResult<Batch<'py>> {
        let pool = self.pool.as_ref().ok_or_else(|| {
            PyValueError::new_err("recv: call async_reset() before the first recv()")
        })?;
        let finished = py
            .detach(|| pool.recv(batch_size))
            .map_err(PyValueError::new_err)?;
        let mut ids = Vec::with_capacity(finished.len());
        let mut results = Vec::with_capacity(finished.len());
        for (i, result) in finished {
            ids.push(i as i64);
            results.push(result?);
        }
        to_python(py, &results, self.obs_dim, Some(&ids))
    }

    /// Steps the environments through the rows of `actions` (`[rows,
    /// num_envs, action_dim]`) together, one row at a time as `step`
    /// does, waiting for the slowest environment after each row, but with
    /// no Python between the rows; returns `(env_steps, seconds)`. The
    /// Rust reference of lock-step stepping for the throughput benchmark.
    fn run_actions_lockstep(
        &mut self,
        py: Python<'_>,
        actions: PyReadonlyArray3<'_, f64>,
    ) -> PyResult<(u64, f64)> {
        self.check_nothing_in_flight("run_actions_lockstep")?;
        let actions = actions.as_array();
        self.check_shape(actions.shape(), 1)?;
        py.detach(|| {
            let started = std::time::Instant::now();
            let mut env_steps = 0u64;
            for row in actions.axis_iter(Axis(0)) {
                let results = self.step_all(row)?;
                env_steps += results.iter().map(|r| r.duration as u64).sum::<u64>();
            }
            Ok((env_steps, started.elapsed().as_secs_f64()))
        })
    }

    /// Steps environment `i` through `actions[:, i]` (`[rows, num_envs,
    /// action_dim]`), every environment on its own thread with no Python
    /// and no step-by-step barrier between them, each row as `step` takes
    /// it (an ended episode is reset by the next row, which that reset
    /// consumes), so that every environment follows the trajectory `step`
    /// and the asynchronous API give it; returns `(env_steps, seconds)`.
    /// The Rust reference at full parallelism for the throughput
    /// benchmark.
    fn run_actions(
        &mut self,
        py: Python<'_>,
        actions: PyReadonlyArray3<'_, f64>,
    ) -> PyResult<(u64, f64)> {
        self.check_nothing_in_flight("run_actions")?;
        let actions = actions.as_array();
        self.check_shape(actions.shape(), 1)?;
        let n = self.envs.len();
        let (envs, threads) = (&self.envs, &self.threads);
        let steps: Vec<Mutex<PyResult<u64>>> = envs.iter().map(|_| Mutex::new(Ok(0))).collect();
        let seconds = py.detach(|| {
            let started = std::time::Instant::now();
            threads.for_each_index(n, |i| {
                let mut sub = envs[i].lock().unwrap_or_else(|p| p.into_inner());
                let taken = actions.axis_iter(Axis(0)).try_fold(0u64, |total, row| {
                    let action = row.index_axis_move(Axis(0), i).to_vec();
                    Ok::<_, PyErr>(total + advance(&mut sub, &action)?.duration as u64)
                });
                *steps[i].lock().unwrap_or_else(|p| p.into_inner()) = taken;
            });
            started.elapsed().as_secs_f64()
        });
        let mut total = 0;
        for s in steps {
            total += s.into_inner().unwrap_or_else(|p| p.into_inner())?;
        }
        Ok((total, seconds))
    }
}
