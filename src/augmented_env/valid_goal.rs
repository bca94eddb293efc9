//! Making a planner target usable: an invalid target `g = q + a` is
//! replaced by a valid goal near it, or the action is reported as a failure.

use rand::Rng;
use serde::{Deserialize, Serialize};

use crate::error::require_positive;
use crate::space::{distance, linf_norm};
use crate::{JointLimits, Result, SeededRng, StateValidityChecker};

/// What to do when the goal `g = q + a` is not a valid state.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "type", rename_all = "snake_case", deny_unknown_fields)]
pub enum InvalidTargetHandling {
    /// The valid state nearest `g` (Euclidean, in joint space) found among
    /// candidates in growing L-infinity balls around `g`: ring `k` of
    /// `rings` has radius `k · max_distance / rings` and holds the point of
    /// the line from `g` back toward `q` at that distance plus
    /// `samples_per_ring` uniform samples (clamped into the joint limits);
    /// the first ring with a valid candidate gives its nearest one. Unlike
    /// a back-off, this finds a goal when the action pushes into an obstacle
    /// that `q` already touches, which the line back toward `q` never
    /// leaves.
    Project {
        /// Largest L-infinity distance of the goal from `g` (rad).
        max_distance: f64,
        /// Number of balls searched, smallest first.
        rings: usize,
        /// Random candidates per ball.
        samples_per_ring: usize,
        /// When no candidate in any ball is valid, fall back to MoPA-RL's
        /// back-off: the valid state on the line from `g` toward `q`
        /// nearest `g`, in steps of `max_distance / rings`, so that a
        /// target deep inside an obstacle region still moves the arm as far
        /// toward it as the line allows. Off by default.
        #[serde(default)]
        then_back_off: bool,
    },
    /// Move `g` back toward `q` by `step` (L-infinity, rad) per try, up to
    /// `max_tries` tries, as MoPA-RL does (0.04 rad, 100 tries in 2-D).
    BackOff {
        /// Back-off per try (rad, L-infinity).
        step: f64,
        /// Largest number of tries.
        max_tries: usize,
    },
    /// Report the action as a planner failure at once.
    Fail,
}

impl Default for InvalidTargetHandling {
    /// Projection within 0.6 rad, at 0.05 rad resolution.
    fn default() -> Self {
        InvalidTargetHandling::Project {
            max_distance: 0.6,
            rings: 12,
            samples_per_ring: 32,
            then_back_off: false,
        }
    }
}

impl InvalidTargetHandling {
    /// Checks value ranges; errors name the field.
    pub fn validate(&self) -> Result<()> {
        let err = |f: &str, m: &str| {
            Err(crate::Error::config(
                "<config>",
                format!("env.invalid_target.{f}"),
                m,
            ))
        };
        match *self {
            InvalidTargetHandling::Project {
                max_distance,
                rings,
                samples_per_ring,
                ..
            } => {
                require_positive("<config>", "env.invalid_target.max_distance", max_distance)?;
                if rings == 0 {
                    return err("rings", "expected at least 1");
                }
                if samples_per_ring == 0 {
                    return err("samples_per_ring", "expected at least 1");
                }
                Ok(())
            }
            InvalidTargetHandling::BackOff { step, max_tries } => {
                require_positive("<config>", "env.invalid_target.step", step)?;
                if max_tries == 0 {
                    return err("max_tries", "expected at least 1");
                }
                Ok(())
            }
            InvalidTargetHandling::Fail => Ok(()),
        }
    }

    /// A valid goal for the target `target` of an action from `q`, and the
    /// number of candidate states tried (0 when `target` itself is valid);
    /// `None` when no valid goal was found.
    pub fn valid_goal(
        &self,
        checker: &dyn StateValidityChecker,
        limits: &JointLimits,
        q: &[f64],
        target: &[f64],
        rng: &mut SeededRng,
    ) -> (Option<Vec<f64>>, usize) {
        if checker.is_valid(target) {
            return (Some(target.to_vec()), 0);
        }
        match *self {
            InvalidTargetHandling::Fail => (None, 0),
            InvalidTargetHandling::BackOff { step, max_tries } => {
                back_off(checker, q, target, step, max_tries)
            }
            InvalidTargetHandling::Project {
                max_distance,
                rings,
                samples_per_ring,
                then_back_off,
            } => {
                let (goal, tried) = nearest_valid(
                    checker,
                    limits,
                    target,
                    Some(q),
                    max_distance,
                    rings,
                    samples_per_ring,
                    |_| true,
                    rng,
                );
                if goal.is_some() || !then_back_off {
                    return (goal, tried);
                }
                let step = max_distance / rings as f64;
                let norm = linf_norm(&target.iter().zip(q).map(|(g, s)| g - s).collect::<Vec<_>>());
                let tries = (norm / step).ceil() as usize;
                let (goal, more) = back_off(checker, q, target, step, tries.max(1));
                (goal, tried + more)
            }
        }
    }
}

/// MoPA-RL's back-off: `g` moved toward `q` by `step` per try.
fn back_off(
    checker: &dyn StateValidityChecker,
    q: &[f64],
    target: &[f64],
    step: f64,
    max_tries: usize,
) -> (Option<Vec<f64>>, usize) {
    let delta: Vec<f64> = target.iter().zip(q).map(|(g, s)| g - s).collect();
    let norm = linf_norm(&delta);
    for k in 1..=max_tries {
        let scale = 1.0 - k as f64 * step / norm;
        if scale <= 0.0 {
            return (None, k);
        }
        let g: Vec<f64> = q.iter().zip(&delta).map(|(s, d)| s + scale * d).collect();
        if checker.is_valid(&g) {
            return (Some(g), k);
        }
    }
    (None, max_tries)
}

/// The valid state nearest `centre` among candidates in growing L-infinity
/// balls (see [`InvalidTargetHandling::Project`]); `toward` adds the point
/// of the line from `centre` toward it in each ball, and `accept` can
/// reject candidates (e.g. ones not reachable from a start). Returns the
/// state and the number of candidates tried.
#[allow(clippy::too_many_arguments)]
pub(crate) fn nearest_valid(
    checker: &dyn StateValidityChecker,
    limits: &JointLimits,
    centre: &[f64],
    toward: Option<&[f64]>,
    max_distance: f64,
    rings: usize,
    samples_per_ring: usize,
    mut accept: impl FnMut(&[f64]) -> bool,
    rng: &mut SeededRng,
) -> (Option<Vec<f64>>, usize) {
    let mut tried = 0;
    let mut candidate = vec![0.0; centre.len()];
    let line = toward.map(|t| {
        let d: Vec<f64> = t.iter().zip(centre).map(|(a, c)| a - c).collect();
        let n = linf_norm(&d);
        (d, n)
    });
    for k in 1..=rings {
        let radius = max_distance * k as f64 / rings as f64;
        let mut best: Option<(f64, Vec<f64>)> = None;
        let mut consider = |c: &[f64], tried: &mut usize| {
            *tried += 1;
            let d = distance(c, centre);
            if best.as_ref().is_some_and(|(bd, _)| *bd <= d) {
                return;
            }
            if checker.is_valid(c) && accept(c) {
                best = Some((d, c.to_vec()));
            }
        };
        if let Some((d, n)) = &line {
            if *n > radius {
                for ((c, x), di) in candidate.iter_mut().zip(centre).zip(d) {
                    *c = x + di * radius / n;
                }
                consider(&candidate, &mut tried);
            }
        }
        for _ in 0..samples_per_ring {
            for ((c, x), &(lo, hi)) in candidate.iter_mut().zip(centre).zip(limits.bounds()) {
                *c = (x + rng.random_range(-radius..=radius)).clamp(lo, hi);
            }
            consider(&candidate, &mut tried);
        }
        if let Some((_, g)) = best {
            return (Some(g), tried);
        }
    }
    (None, tried)
}
