//! Long-lived helper threads for parallel work that is too short for a
//! sleeping thread pool.
//!
//! Handing a job to a pool thread that sleeps, and sleeping until it is
//! done, costs two wake-ups: tens of microseconds on a virtual machine, as
//! long as the job itself when the job is one physics step or one small
//! matrix product. [`HelperThreads`] keeps its threads and the caller
//! spinning for a while before they sleep ([`DEFAULT_SPIN`], or the spin
//! given to [`HelperThreads::with_spin`]), and the caller always does a
//! share of the work itself, so a hand-over in a tight loop costs
//! microseconds. A user whose hand-overs are separated by longer serial
//! work (SAC's update, whose serial parts and the env step between two
//! updates each outlast the default) gives a spin longer than those gaps:
//! a hand-over to a thread that has gone to sleep costs a wake-up, 60–140 µs
//! on a virtual machine (`cargo run --release -p waymaker-threads --example
//! wake_latency`).
//!
//! - [`HelperThreads::join`] runs two closures side by side (the caller's
//!   and helper 0's), as `rayon::join` does;
//! - [`HelperThreads::for_each_index`] calls a closure for every index
//!   `0..n`, the caller and every helper taking the next index in turn until
//!   none is left, so uneven items balance themselves;
//! - [`HelperThreads::for_each_index_pinned`] and
//!   [`HelperThreads::for_each_index_homed`] keep each index on the same
//!   thread from call to call (strictly, or until that thread falls behind
//!   and another takes its remaining indices), for work whose data should
//!   stay in one core's caches.
//!
//! ```
//! use std::sync::atomic::{AtomicU64, Ordering};
//! use waymaker_threads::HelperThreads;
//!
//! let threads = HelperThreads::new(1, "example", || {}).unwrap();
//! let (a, b) = threads.join(|| 1 + 1, || 2 + 2);
//! assert_eq!((a, b), (2, 4));
//!
//! let sum = AtomicU64::new(0);
//! threads.for_each_index(100, |i| {
//!     sum.fetch_add(i as u64, Ordering::Relaxed);
//! });
//! assert_eq!(sum.into_inner(), 4950);
//! ```

use std::panic::{self, AssertUnwindSafe};
use std::sync::atomic::{AtomicU8, AtomicUsize, Ordering};
use std::sync::{Arc, Condvar, Mutex};
use std::thread::{self, JoinHandle};
use std::time::{Duration, Instant};

/// A job handed to a helper, its lifetime erased (see [`HelperThreads::join`]).
type Job = Box<dyn FnOnce() + Send + 'static>;

/// How long a side spins for the other before it sleeps, unless
/// [`HelperThreads::with_spin`] says otherwise: long enough for back-to-back
/// hand-overs, short enough not to hold a core through a caller's pause.
pub const DEFAULT_SPIN: Duration = Duration::from_micros(200);

const IDLE: u8 = 0;
const QUEUED: u8 = 1;
const DONE: u8 = 2;
const PANICKED: u8 = 3;
const SHUTDOWN: u8 = 4;

/// The hand-over slot between the caller and one helper.
struct Slot {
    state: AtomicU8,
    /// How long [`Slot::wait`] spins before it sleeps.
    spin: Duration,
    /// How many times the helper has gone to sleep waiting for a job.
    helper_sleeps: AtomicUsize,
    job: Mutex<Option<Job>>,
    wake: Condvar,
    /// Guards the condition variable's sleeps (the state itself is atomic).
    sleep: Mutex<()>,
    /// How many sides are asleep on `wake` (or about to be): a change of
    /// state wakes them only then, since a notification is a system call,
    /// about a microsecond on a virtual machine, on every hand-over.
    sleepers: AtomicUsize,
}

impl Slot {
    fn set(&self, state: u8) {
        // Sequentially consistent with the sleeper's count and re-check in
        // `wait`: either this load sees the sleeper counted, and the lock
        // waits until it is waiting to be notified, or its re-check sees
        // the new state and it does not sleep.
        self.state.store(state, Ordering::SeqCst);
        if self.sleepers.load(Ordering::SeqCst) > 0 {
            let _guard = self.sleep.lock().unwrap_or_else(|e| e.into_inner());
            self.wake.notify_all();
        }
    }

    /// Waits until `done(state)`, spinning for `self.spin` first; with
    /// `count_sleep`, a wait that goes to sleep adds one to `helper_sleeps`.
    fn wait(&self, done: impl Fn(u8) -> bool, count_sleep: bool) -> u8 {
        let start = Instant::now();
        let mut asleep = false;
        loop {
            let s = self.state.load(Ordering::Acquire);
            if done(s) {
                return s;
            }
            if start.elapsed() < self.spin {
                std::hint::spin_loop();
                continue;
            }
            let guard = self.sleep.lock().unwrap_or_else(|e| e.into_inner());
            self.sleepers.fetch_add(1, Ordering::SeqCst);
            let s = self.state.load(Ordering::SeqCst);
            if done(s) {
                self.sleepers.fetch_sub(1, Ordering::SeqCst);
                return s;
            }
            if count_sleep && !asleep {
                asleep = true;
                self.helper_sleeps.fetch_add(1, Ordering::Relaxed);
            }
            let guard = self
                .wake
                .wait_timeout(guard, Duration::from_millis(1))
                .unwrap_or_else(|e| e.into_inner())
                .0;
            self.sleepers.fetch_sub(1, Ordering::SeqCst);
            drop(guard);
        }
    }

    /// Queues `job` for the helper; the returned guard waits for it.
    fn submit<'a>(&'a self, job: Box<dyn FnOnce() + Send + '_>) -> Pending<'a> {
        // SAFETY: the job may borrow from the caller's stack frame. Every
        // caller keeps the returned `Pending` in that frame, and `Pending`
        // waits for the helper to finish the job when it is finished or
        // dropped (on unwinding too), so no borrow outlives its owner.
        let job: Job = unsafe { std::mem::transmute(job) };
        *self.job.lock().unwrap_or_else(|e| e.into_inner()) = Some(job);
        self.set(QUEUED);
        Pending(self)
    }
}

/// A queued job: waits for the helper to finish it when finished or dropped.
struct Pending<'a>(&'a Slot);

impl Pending<'_> {
    /// Waits for the job; true if it panicked.
    fn finish(self) -> bool {
        let state = self.0.wait(|s| s == DONE || s == PANICKED, false);
        self.0.state.store(IDLE, Ordering::Release);
        std::mem::forget(self);
        state == PANICKED
    }
}

impl Drop for Pending<'_> {
    fn drop(&mut self) {
        self.0.wait(|s| s == DONE || s == PANICKED, false);
        self.0.state.store(IDLE, Ordering::Release);
    }
}

/// Waits for every queued job.
///
/// # Panics
/// If one of them panicked (after all have finished).
fn finish_all(pending: Vec<Pending<'_>>) {
    let panicked = pending
        .into_iter()
        .map(Pending::finish)
        .fold(false, |any, p| any | p);
    if panicked {
        panic!("a helper thread panicked");
    }
}

/// One helper thread and its slot.
struct Helper {
    slot: Arc<Slot>,
    thread: Option<JoinHandle<()>>,
}

impl Helper {
    fn start(
        name: String,
        spin: Duration,
        on_start: Arc<dyn Fn() + Send + Sync>,
    ) -> std::io::Result<Self> {
        let slot = Arc::new(Slot {
            state: AtomicU8::new(IDLE),
            spin,
            helper_sleeps: AtomicUsize::new(0),
            job: Mutex::new(None),
            wake: Condvar::new(),
            sleep: Mutex::new(()),
            sleepers: AtomicUsize::new(0),
        });
        let helper_slot = Arc::clone(&slot);
        let thread = thread::Builder::new().name(name).spawn(move || {
            on_start();
            loop {
                let state = helper_slot.wait(|s| s == QUEUED || s == SHUTDOWN, true);
                if state == SHUTDOWN {
                    return;
                }
                let job = helper_slot
                    .job
                    .lock()
                    .unwrap_or_else(|e| e.into_inner())
                    .take();
                let outcome = match job {
                    Some(job) => panic::catch_unwind(AssertUnwindSafe(job)),
                    None => Ok(()),
                };
                helper_slot.set(if outcome.is_ok() { DONE } else { PANICKED });
            }
        })?;
        Ok(Self {
            slot,
            thread: Some(thread),
        })
    }
}

impl Drop for Helper {
    fn drop(&mut self) {
        self.slot.set(SHUTDOWN);
        if let Some(thread) = self.thread.take() {
            let _ = thread.join();
        }
    }
}

/// A fixed set of long-lived helper threads; the calling thread works beside
/// them (see the [crate] documentation).
///
/// Calls from one `HelperThreads` must not overlap: it is `Sync` so that it
/// can be shared, but a second call while one is running would queue a job
/// on a busy helper. Each user keeps its own.
pub struct HelperThreads {
    helpers: Vec<Helper>,
}

impl std::fmt::Debug for HelperThreads {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("HelperThreads")
            .field("helpers", &self.helpers.len())
            .finish()
    }
}

impl HelperThreads {
    /// Starts `count` helper threads named `name-0`, `name-1`, …, each
    /// calling `on_start` once before it takes work (e.g. to set a
    /// library's per-thread settings). `count = 0` gives no threads: every
    /// call then runs all its work on the caller.
    pub fn new(
        count: usize,
        name: &str,
        on_start: impl Fn() + Send + Sync + 'static,
    ) -> std::io::Result<Self> {
        Self::with_spin(count, name, DEFAULT_SPIN, on_start)
    }

    /// As [`HelperThreads::new`], with the helpers (waiting for work) and
    /// the caller (waiting for a helper) spinning for `spin` before they
    /// sleep. Give a spin longer than the gaps between the hand-overs that
    /// follow one another, so that a helper is awake when its next job
    /// comes; it holds its core for that long after each job.
    ///
    /// ```
    /// use std::time::Duration;
    /// use waymaker_threads::HelperThreads;
    ///
    /// let threads = HelperThreads::with_spin(1, "example", Duration::from_millis(5), || {}).unwrap();
    /// assert_eq!(threads.join(|| 1, || 2), (1, 2));
    /// ```
    pub fn with_spin(
        count: usize,
        name: &str,
        spin: Duration,
        on_start: impl Fn() + Send + Sync + 'static,
    ) -> std::io::Result<Self> {
        let on_start: Arc<dyn Fn() + Send + Sync> = Arc::new(on_start);
        let helpers = (0..count)
            .map(|i| Helper::start(format!("{name}-{i}"), spin, Arc::clone(&on_start)))
            .collect::<std::io::Result<Vec<_>>>()?;
        Ok(Self { helpers })
    }

    /// How many times the helpers have gone to sleep waiting for work, in
    /// all (a diagnostic of the spin: each sleep makes the next hand-over
    /// to that helper pay a wake-up).
    pub fn helper_sleeps(&self) -> usize {
        self.helpers
            .iter()
            .map(|h| h.slot.helper_sleeps.load(Ordering::Relaxed))
            .sum()
    }

    /// The number of helper threads (the caller not counted).
    pub fn len(&self) -> usize {
        self.helpers.len()
    }

    /// True without helper threads.
    pub fn is_empty(&self) -> bool {
        self.helpers.is_empty()
    }

    /// Runs `here` on the calling thread and `there` on helper 0 at the same
    /// time (both on the caller, one after the other, without helpers), and
    /// returns both results once both are done.
    ///
    /// # Panics
    /// If either side panics (after both have finished).
    pub fn join<A, B, RA, RB>(&self, here: A, there: B) -> (RA, RB)
    where
        A: FnOnce() -> RA,
        B: FnOnce() -> RB + Send,
        RB: Send,
    {
        let Some(helper) = self.helpers.first() else {
            return (here(), there());
        };
        let mut result: Option<RB> = None;
        let out = &mut result;
        let pending = helper.slot.submit(Box::new(move || *out = Some(there())));
        let mine = here();
        if pending.finish() {
            panic!("a helper thread panicked");
        }
        let theirs = result.expect("the helper ran its job");
        (mine, theirs)
    }

    /// Calls `f(i)` once for every `i` in `0..n`, on the caller and every
    /// helper at the same time, each taking the next index until none is
    /// left; returns when all calls are done. With `n <= 1` or no helpers
    /// everything runs on the caller.
    ///
    /// # Panics
    /// If a call panics (after every thread has stopped taking indices).
    pub fn for_each_index<F>(&self, n: usize, f: F)
    where
        F: Fn(usize) + Sync,
    {
        let helpers = self.helpers.len().min(n.saturating_sub(1));
        if helpers == 0 {
            (0..n).for_each(f);
            return;
        }
        let next = AtomicUsize::new(0);
        let work = || loop {
            let i = next.fetch_add(1, Ordering::Relaxed);
            if i >= n {
                return;
            }
            f(i);
        };
        let work = &work;
        let pending: Vec<Pending<'_>> = self.helpers[..helpers]
            .iter()
            .map(|h| h.slot.submit(Box::new(work)))
            .collect();
        // A panic here stops the caller taking indices; `pending`'s drop
        // then waits for the helpers before the borrows above go away.
        work();
        finish_all(pending);
    }

    /// Calls `f(i)` once for every `i` in `0..n`, each index on its own
    /// thread: index 0 on the caller, index `k` on helper `k - 1`, the same
    /// thread for the same index at every call, so that work touching the
    /// same data at every call finds it in that thread's caches (an
    /// environment stepped by whichever thread came first would move
    /// between cores at every step). With more indices than threads it is
    /// [`for_each_index`](Self::for_each_index).
    ///
    /// # Panics
    /// If a call panics (after every thread has finished).
    pub fn for_each_index_pinned<F>(&self, n: usize, f: F)
    where
        F: Fn(usize) + Sync,
    {
        if n > self.helpers.len() + 1 {
            return self.for_each_index(n, f);
        }
        if n == 0 {
            return;
        }
        let f = &f;
        let pending: Vec<Pending<'_>> = self.helpers[..n - 1]
            .iter()
            .enumerate()
            .map(|(k, h)| h.slot.submit(Box::new(move || f(k + 1))))
            .collect();
        // A panic here leaves `pending`'s drop to wait for the helpers.
        f(0);
        finish_all(pending);
    }

    /// Calls `f(i)` once for every index in `order` (a permutation of
    /// `0..order.len()`), each index `i` at home on thread `i % threads`
    /// (thread 0 the caller, thread `k` helper `k - 1`): every thread takes
    /// its own indices in the order `order` lists them, then takes what is
    /// left of the others' in the same order. Work touching the same data
    /// at every call then stays on the same core while the threads are
    /// evenly loaded, and a thread that finishes early still relieves one
    /// that has more to do. With no more indices than threads it is
    /// [`for_each_index_pinned`](Self::for_each_index_pinned) (nothing to
    /// take from another thread before it starts its own).
    ///
    /// ```
    /// use std::sync::atomic::{AtomicUsize, Ordering};
    /// use waymaker_threads::HelperThreads;
    ///
    /// let threads = HelperThreads::new(1, "example", || {}).unwrap();
    /// let calls: Vec<AtomicUsize> = (0..5).map(|_| AtomicUsize::new(0)).collect();
    /// threads.for_each_index_homed(&[4, 2, 0, 1, 3], |i| {
    ///     calls[i].fetch_add(1, Ordering::Relaxed);
    /// });
    /// assert!(calls.iter().all(|c| c.load(Ordering::Relaxed) == 1));
    /// ```
    ///
    /// # Panics
    /// If `order` is not a permutation of `0..order.len()`, or if a call
    /// panics (after every thread has finished).
    pub fn for_each_index_homed<F>(&self, order: &[usize], f: F)
    where
        F: Fn(usize) + Sync,
    {
        let n = order.len();
        let mut seen = vec![false; n];
        for &i in order {
            assert!(
                i < n && !std::mem::replace(&mut seen[i], true),
                "order must be a permutation of 0..{n}"
            );
        }
        let threads = self.helpers.len() + 1;
        if n <= threads {
            return self.for_each_index_pinned(n, f);
        }
        let homes: Vec<Vec<usize>> = (0..threads)
            .map(|t| order.iter().copied().filter(|i| i % threads == t).collect())
            .collect();
        let taken: Vec<AtomicUsize> = homes.iter().map(|_| AtomicUsize::new(0)).collect();
        let (homes, taken, f) = (&homes, &taken, &f);
        let work = move |t: usize| {
            for home in (t..threads).chain(0..t) {
                loop {
                    let k = taken[home].fetch_add(1, Ordering::Relaxed);
                    let Some(&i) = homes[home].get(k) else { break };
                    f(i);
                }
            }
        };
        let pending: Vec<Pending<'_>> = self
            .helpers
            .iter()
            .enumerate()
            .map(|(k, h)| h.slot.submit(Box::new(move || work(k + 1))))
            .collect();
        // A panic here leaves `pending`'s drop to wait for the helpers.
        work(0);
        finish_all(pending);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::sync::atomic::AtomicBool;

    #[test]
    fn join_runs_both_sides_and_returns_their_results() {
        let threads = HelperThreads::new(1, "test-join", || {}).unwrap();
        let mut left = vec![0u64; 1000];
        let mut right = vec![0u64; 1000];
        for round in 0..200u64 {
            let (a, b) = threads.join(
                || {
                    left.iter_mut().for_each(|x| *x += round);
                    left[0]
                },
                || {
                    right.iter_mut().for_each(|x| *x += 2 * round);
                    thread::current().name().map(str::to_owned)
                },
            );
            assert_eq!(a, (0..=round).sum::<u64>());
            assert_eq!(b.as_deref(), Some("test-join-0"));
        }
        assert!(right.iter().all(|&x| x == 2 * (0..200u64).sum::<u64>()));
    }

    #[test]
    fn a_helper_stays_awake_through_pauses_shorter_than_its_spin() {
        let pause = Duration::from_millis(2);
        let joins_after_pauses = |threads: &HelperThreads| {
            threads.join(|| (), || ());
            let before = threads.helper_sleeps();
            for _ in 0..10 {
                let start = Instant::now();
                while start.elapsed() < pause {
                    std::hint::spin_loop();
                }
                threads.join(|| (), || ());
            }
            threads.helper_sleeps() - before
        };
        let long =
            HelperThreads::with_spin(1, "test-long-spin", Duration::from_secs(5), || {}).unwrap();
        assert_eq!(
            joins_after_pauses(&long),
            0,
            "a 5 s spin outlasts 2 ms pauses"
        );
        let short = HelperThreads::with_spin(1, "test-short-spin", Duration::ZERO, || {}).unwrap();
        assert!(
            joins_after_pauses(&short) >= 5,
            "without a spin the helper sleeps in (nearly) every pause"
        );
    }

    #[test]
    fn on_start_runs_on_every_helper() {
        let started = Arc::new(AtomicUsize::new(0));
        let counter = Arc::clone(&started);
        let threads = HelperThreads::new(3, "test-start", move || {
            counter.fetch_add(1, Ordering::SeqCst);
        })
        .unwrap();
        // Every helper has started once it has run a job.
        threads.for_each_index(64, |_| thread::sleep(Duration::from_micros(100)));
        drop(threads);
        assert_eq!(started.load(Ordering::SeqCst), 3);
    }

    #[test]
    fn without_helpers_everything_runs_on_the_caller() {
        let threads = HelperThreads::new(0, "test-none", || {}).unwrap();
        assert!(threads.is_empty());
        let me = thread::current().id();
        assert_eq!(threads.join(|| 1, || thread::current().id()), (1, me));
        let calls = Mutex::new(Vec::new());
        threads.for_each_index(5, |i| {
            assert_eq!(thread::current().id(), me);
            calls.lock().unwrap().push(i);
        });
        assert_eq!(calls.into_inner().unwrap(), vec![0, 1, 2, 3, 4]);
    }

    #[test]
    fn for_each_index_pinned_runs_each_index_on_the_same_thread_every_call() {
        let threads = HelperThreads::new(2, "test-pinned", || {}).unwrap();
        let caller = thread::current().id();
        let mut first: Option<Vec<thread::ThreadId>> = None;
        for _ in 0..50 {
            let ids: Vec<Mutex<Option<thread::ThreadId>>> =
                (0..3).map(|_| Mutex::new(None)).collect();
            threads.for_each_index_pinned(3, |i| {
                *ids[i].lock().unwrap() = Some(thread::current().id());
            });
            let ids: Vec<thread::ThreadId> = ids
                .into_iter()
                .map(|m| m.into_inner().unwrap().unwrap())
                .collect();
            assert_eq!(ids[0], caller);
            assert!(ids[1] != ids[0] && ids[2] != ids[0] && ids[1] != ids[2]);
            match &first {
                None => first = Some(ids),
                Some(f) => assert_eq!(f, &ids),
            }
        }
        // More indices than threads: every index once, as for_each_index.
        let seen: Vec<AtomicUsize> = (0..7).map(|_| AtomicUsize::new(0)).collect();
        threads.for_each_index_pinned(7, |i| {
            seen[i].fetch_add(1, Ordering::Relaxed);
        });
        assert!(seen.iter().all(|c| c.load(Ordering::Relaxed) == 1));
    }

    #[test]
    fn for_each_index_homed_keeps_indices_home_and_lets_an_idle_thread_help() {
        let threads = HelperThreads::new(1, "test-homed", || {}).unwrap();
        let caller = thread::current().id();
        let order = [5, 3, 1, 4, 2, 0];
        // Evenly loaded threads: each takes its own indices, in `order`.
        // Sleeps, not spins, so that a busy CI core cannot starve a thread
        // of its share; a few calls may still see a late helper.
        let mut at_home = 0;
        for _ in 0..20 {
            let ran: Vec<Mutex<Option<(thread::ThreadId, Instant)>>> =
                (0..6).map(|_| Mutex::new(None)).collect();
            threads.for_each_index_homed(&order, |i| {
                *ran[i].lock().unwrap() = Some((thread::current().id(), Instant::now()));
                thread::sleep(Duration::from_millis(3));
            });
            let ran: Vec<(thread::ThreadId, Instant)> = ran
                .into_iter()
                .map(|m| m.into_inner().unwrap().expect("every index ran"))
                .collect();
            let home = |i: usize| (ran[i].0 == caller) == (i % 2 == 0);
            if (0..6).all(home) {
                at_home += 1;
                // Each thread took its own indices in the order given.
                assert!(ran[4].1 < ran[2].1 && ran[2].1 < ran[0].1);
                assert!(ran[5].1 < ran[3].1 && ran[3].1 < ran[1].1);
            }
        }
        assert!(at_home >= 15, "{at_home} of 20 calls kept every index home");

        // One long index: the other thread takes the rest of its home's.
        let ran: Vec<Mutex<Option<thread::ThreadId>>> = (0..6).map(|_| Mutex::new(None)).collect();
        threads.for_each_index_homed(&[0, 1, 2, 3, 4, 5], |i| {
            *ran[i].lock().unwrap() = Some(thread::current().id());
            if i == 0 {
                thread::sleep(Duration::from_millis(200));
            }
        });
        let ran: Vec<thread::ThreadId> = ran
            .into_iter()
            .map(|m| m.into_inner().unwrap().unwrap())
            .collect();
        assert!(
            ran[2] != ran[0] && ran[4] != ran[0],
            "indices 2 and 4 waited behind index 0's thread"
        );
    }

    #[test]
    #[should_panic(expected = "permutation")]
    fn for_each_index_homed_refuses_an_order_that_is_not_a_permutation() {
        let threads = HelperThreads::new(1, "test-homed-bad", || {}).unwrap();
        threads.for_each_index_homed(&[0, 1, 1, 3], |_| {});
    }

    #[test]
    fn for_each_index_visits_every_index_once_and_uses_the_helpers() {
        let threads = HelperThreads::new(2, "test-each", || {}).unwrap();
        for n in [0, 1, 2, 3, 17, 200] {
            let seen: Vec<AtomicUsize> = (0..n).map(|_| AtomicUsize::new(0)).collect();
            let names = Mutex::new(std::collections::BTreeSet::new());
            threads.for_each_index(n, |i| {
                seen[i].fetch_add(1, Ordering::SeqCst);
                thread::sleep(Duration::from_micros(200));
                let name = thread::current().name().unwrap_or("caller").to_owned();
                names.lock().unwrap().insert(name);
            });
            assert!(
                seen.iter().all(|c| c.load(Ordering::SeqCst) == 1),
                "n = {n}"
            );
            if n >= 17 {
                assert!(names.lock().unwrap().len() >= 2, "n = {n}: {names:?}");
            }
        }
    }

    #[test]
    fn a_panic_on_either_side_is_reported_after_both_finish() {
        let threads = HelperThreads::new(1, "test-panic", || {}).unwrap();
        let finished = AtomicBool::new(false);
        let caught = panic::catch_unwind(AssertUnwindSafe(|| {
            threads.join(
                || panic!("here"),
                || {
                    thread::sleep(Duration::from_millis(20));
                    finished.store(true, Ordering::SeqCst);
                },
            )
        }));
        assert!(caught.is_err());
        assert!(
            finished.load(Ordering::SeqCst),
            "the helper's side finished first"
        );
        let caught =
            panic::catch_unwind(AssertUnwindSafe(|| threads.join(|| (), || panic!("there"))));
        assert!(caught.is_err());
        let caught = panic::catch_unwind(AssertUnwindSafe(|| {
            threads.for_each_index(10, |i| {
                if i == 9 {
                    panic!("item {i}");
                }
            })
        }));
        assert!(caught.is_err());
        // The helper still works afterwards.
        assert_eq!(threads.join(|| 1, || 2), (1, 2));
    }
}
