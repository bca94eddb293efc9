//! The asynchronous side of the vector env: environments stepped by worker
//! threads as their actions arrive, their results handed back in the order
//! they finish (EnvPool's `send`/`recv`), so that no environment waits for
//! the slowest one of a batch.
//!
//! A semi-MDP step takes from one env step (a direct step) to dozens (a
//! planned motion), so a lock-step `step` of several environments waits for
//! its longest one. Here a caller sends actions for some environments,
//! receives the first `batch_size` results to finish, and sends those
//! environments their next actions while the others are still stepping.
//! Each environment's trajectory depends only on its own actions, so only
//! the order of the results depends on timing.
//!
//! Who steps depends on how long a step can last:
//! - **Environments that may plan** (a planned motion lasts up to dozens
//!   of env steps): as many workers as the vector env's threads, and the
//!   caller of [`EnvPool::recv`] only waits, spinning briefly so as not to
//!   take a core from them. A caller that stepped a planned motion itself
//!   could not hand back the results that finish meanwhile, and with as
//!   many environments as threads every worker would wait for it.
//! - **Environments that only take direct steps** (one env step, tens of
//!   microseconds): one worker fewer, and the caller steps queued
//!   environments itself while it waits. A step is then too short to hold
//!   back other results for long, and a third busy thread on the cores
//!   would cost more: each time the system parks a worker to run the
//!   caller's Python, that worker's environments wait a scheduler slice.
//!
//! Idle workers (and a stepping caller) spin for a while before they
//! sleep, so a hand-over of back-to-back jobs costs microseconds rather
//! than a thread wake-up.

use std::collections::VecDeque;
use std::panic::{self, AssertUnwindSafe};
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::{Arc, Condvar, Mutex, MutexGuard};
use std::thread::{self, JoinHandle};
use std::time::{Duration, Instant};

use pyo3::exceptions::PyRuntimeError;
use pyo3::PyResult;

use crate::vector_env::{advance, SubEnv, SubStep};

/// How long an idle worker spins before it sleeps: longer than the Python
/// work between two calls of a tight loop, short enough not to hold a core
/// through an agent's update.
const WORKER_SPIN: Duration = Duration::from_micros(200);

/// How long a caller that does not step waits in [`EnvPool::recv`],
/// spinning, before it sleeps: short, since it spins on a core the
/// workers could use.
const CALLER_SPIN: Duration = Duration::from_micros(10);

/// The longest sleep before a sleeper looks again (a bound on a missed
/// wake-up, which the counters below make unlikely).
const NAP: Duration = Duration::from_millis(1);

/// An environment's step result, by environment index.
pub(crate) type Finished = (usize, PyResult<SubStep>);

/// Work and results, behind one lock.
struct Queue {
    /// Environments to step and their actions, first sent first.
    jobs: VecDeque<(usize, Vec<f64>)>,
    /// Results not yet received, first finished first.
    results: VecDeque<Finished>,
    /// Environments sent (or reset) and not yet received.
    in_flight: Vec<bool>,
}

/// What the workers and the caller share.
struct Shared {
    envs: Arc<[Mutex<SubEnv>]>,
    queue: Mutex<Queue>,
    /// Jobs in the queue, for spinning without the lock.
    queued: AtomicUsize,
    /// Results in the queue, for spinning without the lock.
    finished: AtomicUsize,
    /// Workers asleep on `work`, and callers asleep on `done`: a notify is
    /// a system call, made only when someone sleeps.
    sleeping_workers: AtomicUsize,
    sleeping_callers: AtomicUsize,
    work: Condvar,
    done: Condvar,
    shutdown: AtomicBool,
}

impl Shared {
    fn lock(&self) -> MutexGuard<'_, Queue> {
        self.queue.lock().unwrap_or_else(|p| p.into_inner())
    }

    /// The next queued job, if any.
    fn take_job(&self) -> Option<(usize, Vec<f64>)> {
        if self.queued.load(Ordering::SeqCst) == 0 {
            return None;
        }
        let job = self.lock().jobs.pop_front();
        if job.is_some() {
            self.queued.fetch_sub(1, Ordering::SeqCst);
        }
        job
    }

    /// Steps environment `i` and queues its result; a panic inside the
    /// environment becomes an error result rather than a lost job.
    fn run(&self, (i, action): (usize, Vec<f64>)) {
        let result = panic::catch_unwind(AssertUnwindSafe(|| {
            let mut env = self.envs[i].lock().unwrap_or_else(|p| p.into_inner());
            advance(&mut env, &action)
        }))
        .unwrap_or_else(|_| {
            Err(PyRuntimeError::new_err(format!(
                "environment {i} panicked while stepping"
            )))
        });
        self.lock().results.push_back((i, result));
        self.finished.fetch_add(1, Ordering::SeqCst);
        if self.sleeping_callers.load(Ordering::SeqCst) > 0 {
            let _queue = self.lock();
            self.done.notify_all();
        }
    }

    /// One round of waiting: spins until `spin` has passed since `since`,
    /// then sleeps on `wake` (counted in `sleepers`) for at most [`NAP`],
    /// if `still_waiting` says so once the lock is held.
    fn wait(
        &self,
        since: Instant,
        spin: Duration,
        sleepers: &AtomicUsize,
        wake: &Condvar,
        still_waiting: impl Fn(&Queue) -> bool,
    ) {
        if since.elapsed() < spin {
            std::hint::spin_loop();
        } else {
            let queue = self.lock();
            sleepers.fetch_add(1, Ordering::SeqCst);
            if still_waiting(&queue) {
                drop(
                    wake.wait_timeout(queue, NAP)
                        .unwrap_or_else(|p| p.into_inner()),
                );
            }
            sleepers.fetch_sub(1, Ordering::SeqCst);
        }
    }

    /// Steps the next queued job, if any; true if there was one.
    fn run_next(&self) -> bool {
        match self.take_job() {
            Some(job) => {
                self.run(job);
                true
            }
            None => false,
        }
    }

    /// A worker's life: take jobs until shutdown.
    fn work(&self) {
        let mut since = Instant::now();
        while !self.shutdown.load(Ordering::SeqCst) {
            if self.run_next() {
                since = Instant::now();
                continue;
            }
            let sleepers = &self.sleeping_workers;
            self.wait(since, WORKER_SPIN, sleepers, &self.work, |queue| {
                queue.jobs.is_empty() && !self.shutdown.load(Ordering::SeqCst)
            });
        }
    }
}

/// Worker threads stepping the environments of a vector env as their
/// actions are sent (see the [module](self) documentation).
pub(crate) struct EnvPool {
    shared: Arc<Shared>,
    workers: Vec<JoinHandle<()>>,
    /// The caller of `recv` steps queued environments while it waits.
    caller_steps: bool,
}

impl EnvPool {
    /// A pool over `envs` on `threads` threads (at least one): all of
    /// them workers when `may_plan` (their environments may take planned
    /// motions), else the caller of `recv` and `threads - 1` workers (see
    /// the [module](self) documentation).
    pub(crate) fn new(
        envs: Arc<[Mutex<SubEnv>]>,
        threads: usize,
        may_plan: bool,
    ) -> std::io::Result<Self> {
        let workers = if may_plan { threads } else { threads - 1 };
        let n = envs.len();
        let shared = Arc::new(Shared {
            envs,
            queue: Mutex::new(Queue {
                jobs: VecDeque::new(),
                results: VecDeque::new(),
                in_flight: vec![false; n],
            }),
            queued: AtomicUsize::new(0),
            finished: AtomicUsize::new(0),
            sleeping_workers: AtomicUsize::new(0),
            sleeping_callers: AtomicUsize::new(0),
            work: Condvar::new(),
            done: Condvar::new(),
            shutdown: AtomicBool::new(false),
        });
        let mut pool = Self {
            shared,
            workers: Vec::with_capacity(workers),
            caller_steps: !may_plan,
        };
        for k in 0..workers {
            let shared = Arc::clone(&pool.shared);
            let handle = thread::Builder::new()
                .name(format!("waymaker-env-pool-{k}"))
                .spawn(move || shared.work())?;
            pool.workers.push(handle);
        }
        Ok(pool)
    }

    /// How many environments were sent or reset and not yet received.
    pub(crate) fn in_flight(&self) -> usize {
        self.shared.lock().in_flight.iter().filter(|&&f| f).count()
    }

    /// Queues a step of each environment of `jobs` with its action. Refused
    /// (nothing queued) for an index out of range or an environment whose
    /// last result has not been received.
    pub(crate) fn send(&self, jobs: Vec<(usize, Vec<f64>)>) -> Result<(), String> {
        let mut queue = self.shared.lock();
        let n = queue.in_flight.len();
        let mut seen = vec![false; n];
        for &(i, _) in &jobs {
            if i >= n {
                return Err(format!("env_id: {i} out of range; expected 0..{n}"));
            }
            if queue.in_flight[i] || seen[i] {
                return Err(format!(
                    "env_id: environment {i} is still stepping or its result \
                     has not been received (recv it before sending it again)"
                ));
            }
            seen[i] = true;
        }
        let count = jobs.len();
        for (i, action) in jobs {
            queue.in_flight[i] = true;
            queue.jobs.push_back((i, action));
        }
        self.shared.queued.fetch_add(count, Ordering::SeqCst);
        drop(queue);
        if self.shared.sleeping_workers.load(Ordering::SeqCst) > 0 {
            let _queue = self.shared.lock();
            self.shared.work.notify_all();
        }
        Ok(())
    }

    /// Queues results that are already known (the first observations of
    /// a reset), as if their environments had been sent and had finished.
    /// The caller makes sure none of them is in flight.
    pub(crate) fn push_finished(&self, finished: Vec<Finished>) {
        let mut queue = self.shared.lock();
        let count = finished.len();
        for (i, result) in finished {
            queue.in_flight[i] = true;
            queue.results.push_back((i, result));
        }
        self.shared.finished.fetch_add(count, Ordering::SeqCst);
    }

    /// The first `batch_size` results to finish, stepping queued
    /// environments meanwhile where the caller steps. Refused when fewer
    /// than `batch_size` environments are in flight (it would wait
    /// forever).
    pub(crate) fn recv(&self, batch_size: usize) -> Result<Vec<Finished>, String> {
        let shared = &self.shared;
        let in_flight = self.in_flight();
        if batch_size == 0 || batch_size > in_flight {
            return Err(format!(
                "batch_size: {batch_size} results asked for, {in_flight} environments \
                 sent and not yet received; expected 1..={in_flight}"
            ));
        }
        let spin = if self.caller_steps {
            WORKER_SPIN
        } else {
            CALLER_SPIN
        };
        let mut waiting_since = Instant::now();
        loop {
            if shared.finished.load(Ordering::SeqCst) >= batch_size {
                let mut queue = shared.lock();
                let batch: Vec<Finished> = queue.results.drain(..batch_size).collect();
                for (i, _) in &batch {
                    queue.in_flight[*i] = false;
                }
                shared.finished.fetch_sub(batch_size, Ordering::SeqCst);
                return Ok(batch);
            }
            if self.caller_steps && shared.run_next() {
                waiting_since = Instant::now();
                continue;
            }
            let caller_steps = self.caller_steps;
            shared.wait(
                waiting_since,
                spin,
                &shared.sleeping_callers,
                &shared.done,
                |queue| {
                    queue.results.len() < batch_size && (!caller_steps || queue.jobs.is_empty())
                },
            );
        }
    }
}

impl Drop for EnvPool {
    fn drop(&mut self) {
        self.shared.shutdown.store(true, Ordering::SeqCst);
        {
            let _queue = self.shared.lock();
            self.shared.work.notify_all();
        }
        for worker in self.workers.drain(..) {
            let _ = worker.join();
        }
    }
}
