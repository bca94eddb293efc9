//! A second CPU thread for the independent halves of a gradient update.
//!
//! One update of SAC is a chain of small dense products (256 rows, 256
//! columns), too small for libtorch's own intra-op threads to split well:
//! on 2 cores they gain about a third over 1 thread. The update has
//! independent halves instead (the two halves of the actor's rows, critic 0
//! and critic 1, a layer's weight and input gradients, the critics' and the
//! actor's Adam steps); [`HelperThread::join`] runs one half here and the
//! other on a long-lived helper thread, each with its own libtorch threads.
//! Every product keeps its shape and inputs, so the result is the same bit
//! for bit as running both halves one after the other.
//!
//! A hand-over costs microseconds: each side spins briefly before it
//! sleeps, because the halves are short (a fraction of a millisecond) and
//! the update calls `join` a handful of times in a row.

use std::panic::{self, AssertUnwindSafe};
use std::sync::atomic::{AtomicU8, Ordering};
use std::sync::{Arc, Condvar, Mutex};
use std::thread::{self, JoinHandle};
use std::time::{Duration, Instant};

/// A job handed to the helper, its lifetime erased (see [`HelperThread::join`]).
type Job = Box<dyn FnOnce() + Send + 'static>;

/// How long a side spins for the other before it sleeps.
const SPIN: Duration = Duration::from_micros(200);

const IDLE: u8 = 0;
const QUEUED: u8 = 1;
const DONE: u8 = 2;
const PANICKED: u8 = 3;
const SHUTDOWN: u8 = 4;

/// The hand-over slot between the caller and the helper.
struct Slot {
    state: AtomicU8,
    job: Mutex<Option<Job>>,
    wake: Condvar,
    /// Guards the condition variable's sleeps (the state itself is atomic).
    sleep: Mutex<()>,
}

impl Slot {
    fn set(&self, state: u8) {
        self.state.store(state, Ordering::Release);
        let _guard = self.sleep.lock().unwrap_or_else(|e| e.into_inner());
        self.wake.notify_all();
    }

    /// Waits until `done(state)`, spinning for [`SPIN`] first.
    fn wait(&self, done: impl Fn(u8) -> bool) -> u8 {
        let start = Instant::now();
        loop {
            let s = self.state.load(Ordering::Acquire);
            if done(s) {
                return s;
            }
            if start.elapsed() < SPIN {
                std::hint::spin_loop();
                continue;
            }
            let guard = self.sleep.lock().unwrap_or_else(|e| e.into_inner());
            let s = self.state.load(Ordering::Acquire);
            if done(s) {
                return s;
            }
            drop(
                self.wake
                    .wait_timeout(guard, Duration::from_millis(1))
                    .unwrap_or_else(|e| e.into_inner()),
            );
        }
    }
}

/// A long-lived second thread that runs one side of [`HelperThread::join`].
pub(crate) struct HelperThread {
    slot: Arc<Slot>,
    thread: Option<JoinHandle<()>>,
}

impl std::fmt::Debug for HelperThread {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("HelperThread").finish_non_exhaustive()
    }
}

impl HelperThread {
    /// Starts the helper with `libtorch_threads` intra-op threads of its own.
    pub fn new(libtorch_threads: usize) -> std::io::Result<Self> {
        let slot = Arc::new(Slot {
            state: AtomicU8::new(IDLE),
            job: Mutex::new(None),
            wake: Condvar::new(),
            sleep: Mutex::new(()),
        });
        let helper_slot = Arc::clone(&slot);
        let thread = thread::Builder::new()
            .name("waymaker-sac-helper".into())
            .spawn(move || {
                tch::set_num_threads(libtorch_threads as i32);
                loop {
                    let state = helper_slot.wait(|s| s == QUEUED || s == SHUTDOWN);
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

    /// Runs `here` on the calling thread and `there` on the helper at the
    /// same time, and returns both results once both are done.
    ///
    /// # Panics
    /// If either side panics (after both have finished).
    pub fn join<A, B, RA, RB>(&self, here: A, there: B) -> (RA, RB)
    where
        A: FnOnce() -> RA,
        B: FnOnce() -> RB + Send,
        RB: Send,
    {
        let mut result: Option<RB> = None;
        let out = &mut result;
        let job: Box<dyn FnOnce() + Send + '_> = Box::new(move || *out = Some(there()));
        // SAFETY: the job borrows from this stack frame; the guard below
        // waits for the helper to finish it before the frame is left, also
        // when `here` panics, so no borrow outlives its owner.
        let job: Job = unsafe { std::mem::transmute(job) };
        *self.slot.job.lock().unwrap_or_else(|e| e.into_inner()) = Some(job);
        self.slot.set(QUEUED);
        let guard = WaitForHelper(&self.slot);
        let mine = here();
        if guard.finish() == PANICKED {
            panic!("the SAC helper thread panicked during an update");
        }
        let theirs = result.expect("the helper ran its job");
        (mine, theirs)
    }
}

/// Waits for the helper's job when dropped (on unwinding too).
struct WaitForHelper<'a>(&'a Slot);

impl WaitForHelper<'_> {
    fn finish(self) -> u8 {
        let state = self.0.wait(|s| s == DONE || s == PANICKED);
        self.0.state.store(IDLE, Ordering::Release);
        std::mem::forget(self);
        state
    }
}

impl Drop for WaitForHelper<'_> {
    fn drop(&mut self) {
        self.0.wait(|s| s == DONE || s == PANICKED);
        self.0.state.store(IDLE, Ordering::Release);
    }
}

impl Drop for HelperThread {
    fn drop(&mut self) {
        self.slot.set(SHUTDOWN);
        if let Some(thread) = self.thread.take() {
            let _ = thread.join();
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn both_sides_run_and_return() {
        let helper = HelperThread::new(1).unwrap();
        let mut left = vec![0u64; 1000];
        let mut right = vec![0u64; 1000];
        for round in 0..200u64 {
            let (a, b) = helper.join(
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
            assert_eq!(b.as_deref(), Some("waymaker-sac-helper"));
        }
        assert!(right.iter().all(|&x| x == 2 * (0..200u64).sum::<u64>()));
    }

    #[test]
    fn a_panic_on_either_side_is_reported_after_both_finish() {
        let helper = HelperThread::new(1).unwrap();
        let finished = std::sync::atomic::AtomicBool::new(false);
        let caught = panic::catch_unwind(AssertUnwindSafe(|| {
            helper.join(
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
            panic::catch_unwind(AssertUnwindSafe(|| helper.join(|| (), || panic!("there"))));
        assert!(caught.is_err());
        // The helper still works afterwards.
        assert_eq!(helper.join(|| 1, || 2), (1, 2));
    }
}
