//! Leaving a contact the physics allows before planning.
//!
//! A position-controlled arm pressed against an obstacle (or folded onto
//! itself) rests a few millimetres inside it, deeper than the planner's
//! tolerance, so its measured state is invalid for the planner. Refusing
//! every plan from there would freeze the arm under a deterministic policy.
//! Instead the planner action first moves to a valid state nearby through
//! states that are valid under the simulator's contact-tolerant checker,
//! and plans from there.

use crate::augmented_env::valid_goal::nearest_valid;
use crate::space::linf_norm;
use crate::{
    DiscreteMotionValidator, JointLimits, MotionValidator, SeededRng, StateValidityChecker,
};

/// Rings and samples of the fallback search around the start.
const ESCAPE_RINGS: usize = 6;
const ESCAPE_SAMPLES_PER_RING: usize = 32;

/// A valid state at most `max_distance` (L-infinity, rad) from the invalid
/// start `q`, reached from `q` by a straight motion that `tolerant` accepts:
/// first along the line toward `goal` (the direction the policy asked for),
/// else the nearest such state around `q`. `None` when `q` is invalid even
/// for `tolerant` or no escape exists.
pub(crate) fn escape_start(
    strict: &dyn StateValidityChecker,
    tolerant: &DiscreteMotionValidator,
    limits: &JointLimits,
    q: &[f64],
    goal: &[f64],
    max_distance: f64,
    rng: &mut SeededRng,
) -> Option<Vec<f64>> {
    if !tolerant.state_checker().is_valid(q) {
        return None;
    }
    let delta: Vec<f64> = goal.iter().zip(q).map(|(g, s)| g - s).collect();
    let length = crate::space::distance(goal, q);
    let span = linf_norm(&delta);
    if length > 0.0 {
        let step = tolerant.resolution() / length;
        let last = (max_distance / span).min(1.0);
        let mut state = vec![0.0; q.len()];
        let mut t = step.min(last);
        loop {
            for ((x, s), d) in state.iter_mut().zip(q).zip(&delta) {
                *x = s + t * d;
            }
            if !tolerant.state_checker().is_valid(&state) {
                break;
            }
            if strict.is_valid(&state) {
                return Some(state);
            }
            if t >= last {
                break;
            }
            t = (t + step).min(last);
        }
    }
    nearest_valid(
        strict,
        limits,
        q,
        None,
        max_distance,
        ESCAPE_RINGS,
        ESCAPE_SAMPLES_PER_RING,
        |c| tolerant.is_motion_valid(q, c),
        rng,
    )
    .0
}
