//! The extension step that RRT-Connect's trees and the PRM expansion
//! share: steer from the nearest state toward a target by at most `range`,
//! halving the step while the end state is invalid, and the [`Grow`]
//! result of a step. How the segment to the end state is checked and where
//! the end state is stored stay with the callers.

/// Result of one extension step.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Grow {
    /// The segment was blocked.
    Trapped,
    /// A state one range away was added (index).
    Advanced(u32),
    /// The target is reached (its index).
    Reached(u32),
}

impl Grow {
    /// A step that ended at `index`: [`Grow::Reached`] when `reached` (the
    /// end state is the target), else [`Grow::Advanced`].
    pub(crate) fn at(index: u32, reached: bool) -> Self {
        if reached {
            Grow::Reached(index)
        } else {
            Grow::Advanced(index)
        }
    }
}

/// Where [`steer`] ended.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Steer {
    /// The nearest state is the target itself (squared distance 0):
    /// nothing to add, no state checked.
    AtNearest,
    /// The end state in `new_state` passed the check; `reached`: it is the
    /// target itself, otherwise a state one step toward it.
    Valid {
        /// Whether the end state is the target.
        reached: bool,
    },
    /// Every end state tried failed the check.
    Blocked,
}

/// Steers from `near` (at squared distance `d2` from `target`) toward
/// `target` by at most `range`, writing the end state into `new_state`:
/// the target itself when it is within `range`, else `near + t * (target -
/// near)` with `t = step / d`. An end state that fails `end_state_valid`
/// (called with the state and whether it is the target) is retried closer
/// to `near`, at `0.5 * step.min(d)` (never the target), up to `backoff`
/// times: near a valid node the space is more often free, and the
/// nearest-neighbour query is reused.
pub(crate) fn steer(
    near: &[f64],
    target: &[f64],
    d2: f64,
    range: f64,
    backoff: usize,
    new_state: &mut Vec<f64>,
    mut end_state_valid: impl FnMut(&[f64], bool) -> bool,
) -> Steer {
    if d2 == 0.0 {
        return Steer::AtNearest;
    }
    let d = d2.sqrt();
    let mut step = range;
    let mut reach = d <= step;
    for attempt in 0..=backoff {
        if attempt > 0 {
            step = 0.5 * step.min(d);
            reach = false;
        }
        new_state.clear();
        if reach {
            new_state.extend_from_slice(target);
        } else {
            let t = step / d;
            new_state.extend(near.iter().zip(target).map(|(a, b)| a + t * (b - a)));
        }
        if end_state_valid(new_state, reach) {
            return Steer::Valid { reached: reach };
        }
    }
    Steer::Blocked
}
