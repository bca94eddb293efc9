//! A state checker that counts its calls, for benchmarks.

use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::Arc;

use waymaker::{JointLimits, StateValidityChecker};

/// Wraps a checker and counts every state it checks, one by one
/// ([`StateValidityChecker::is_valid`]) or in batches
/// ([`StateValidityChecker::all_valid`]).
///
/// ```
/// use std::sync::Arc;
/// use waymaker::StateValidityChecker;
/// use waymaker_planners::counting::CountingChecker;
/// let c = CountingChecker::new(Arc::new(waymaker::testing::BoxWorld::default()));
/// c.is_valid(&[0.9, 0.9]);
/// assert_eq!(c.take(), 1);
/// assert_eq!(c.count(), 0);
/// ```
pub struct CountingChecker {
    inner: Arc<dyn StateValidityChecker>,
    count: AtomicU64,
}

impl CountingChecker {
    /// Counts the calls to `inner`.
    pub fn new(inner: Arc<dyn StateValidityChecker>) -> Self {
        Self {
            inner,
            count: AtomicU64::new(0),
        }
    }

    /// States checked so far.
    pub fn count(&self) -> u64 {
        self.count.load(Ordering::Relaxed)
    }

    /// Counts the states of a batch (flat, `dof` values each).
    fn count_states(&self, states: &[f64]) {
        let n = states.len() / self.inner.dof().max(1);
        self.count.fetch_add(n as u64, Ordering::Relaxed);
    }

    /// Returns the states checked so far and resets the count.
    pub fn take(&self) -> u64 {
        self.count.swap(0, Ordering::Relaxed)
    }
}

impl StateValidityChecker for CountingChecker {
    fn dof(&self) -> usize {
        self.inner.dof()
    }
    fn joint_limits(&self) -> &JointLimits {
        self.inner.joint_limits()
    }
    #[inline]
    fn is_valid(&self, q: &[f64]) -> bool {
        self.count.fetch_add(1, Ordering::Relaxed);
        self.inner.is_valid(q)
    }
    /// Counts every state of the batch (the inner checker may test them
    /// all at once).
    #[inline]
    fn all_valid(&self, states: &[f64]) -> bool {
        self.count_states(states);
        self.inner.all_valid(states)
    }
    /// Counts every state of the batch.
    #[inline]
    fn validity_of_each(&self, states: &[f64], valid: &mut [bool]) {
        self.count_states(states);
        self.inner.validity_of_each(states, valid)
    }
}
