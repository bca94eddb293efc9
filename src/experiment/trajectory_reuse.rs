//! MoPA-RL's trajectory reuse: sub-segments of an executed planner path
//! become extra transitions.

use rand::seq::index::sample;
use serde::{Deserialize, Serialize};

use crate::{
    ActionMapping, ActionRouter, Error, ExecutedSample, Result, Route, SeededRng, Transition,
};

/// Settings of trajectory reuse.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TrajectoryReuse {
    /// Largest number of extra transitions per planner action (MoPA-RL: 30
    /// in 2-D).
    pub max_segments: usize,
    /// Discount used for the rewards inside a segment.
    #[serde(default = "TrajectoryReuse::default_gamma")]
    pub gamma: f64,
}

impl TrajectoryReuse {
    fn default_gamma() -> f64 {
        0.99
    }

    /// Checks the parameters.
    pub fn validate(&self) -> Result<()> {
        if !(self.gamma > 0.0 && self.gamma <= 1.0) {
            return Err(Error::config(
                "<config>",
                "trajectory_reuse.gamma",
                "expected 0 < gamma <= 1",
            ));
        }
        Ok(())
    }
}

/// Extra transitions from the executed samples of one planner action.
///
/// A segment `i -> j` (`i < j`, with `i = 0` the state before the action)
/// becomes the transition whose action is the displacement `q_j - q_i`
/// mapped back by `mapping` (segments whose displacement does not fit the
/// range, or that `router` would not send to the planner, are skipped: they
/// are relabelled as the planner actions they could have been), whose reward is the
/// discounted sum of the step rewards `i+1..=j`, whose duration is `j - i`
/// and which is terminal only when `j` is the final sample of a terminated
/// action. The full segment `0 -> H` is the original transition and is
/// never repeated. `extra_action` is appended to relabelled actions (a gated
/// router's gate value).
#[allow(clippy::too_many_arguments)]
pub fn reuse_transitions(
    reuse: &TrajectoryReuse,
    start_observation: &[f64],
    start_q: &[f64],
    samples: &[ExecutedSample],
    terminated: bool,
    mapping: &ActionMapping,
    router: &dyn ActionRouter,
    extra_action: &[f64],
    rng: &mut SeededRng,
) -> Vec<Transition> {
    let h = samples.len();
    if h < 2 || reuse.max_segments == 0 {
        return Vec::new();
    }
    let range = mapping.action_range();
    let state = |k: usize| -> (&[f64], &[f64]) {
        if k == 0 {
            (start_observation, start_q)
        } else {
            let s = &samples[k - 1];
            (&s.observation, &s.joint_positions)
        }
    };
    // All pairs (i, j), 0 <= i < j <= h, except (0, h).
    let n_pairs = h * (h + 1) / 2 - 1;
    let chosen = sample(rng, n_pairs, reuse.max_segments.min(n_pairs));
    let mut pairs = Vec::with_capacity(n_pairs);
    for i in 0..h {
        for j in (i + 1)..=h {
            if !(i == 0 && j == h) {
                pairs.push((i, j));
            }
        }
    }
    let mut out = Vec::with_capacity(chosen.len());
    for idx in chosen.iter() {
        let (i, j) = pairs[idx];
        let (obs_i, q_i) = state(i);
        let (obs_j, q_j) = state(j);
        let displacement: Vec<f64> = q_j.iter().zip(q_i).map(|(b, a)| b - a).collect();
        if displacement.iter().any(|d| d.abs() > range) {
            continue;
        }
        let mut action = mapping.to_action(&displacement);
        action.extend_from_slice(extra_action);
        if router.route(&action, &displacement) != Route::Plan {
            continue;
        }
        let mut reward = 0.0;
        let mut discount = 1.0;
        for s in &samples[i..j] {
            reward += discount * s.reward;
            discount *= reuse.gamma;
        }
        out.push(Transition {
            observation: obs_i.to_vec(),
            action,
            reward,
            next_observation: obs_j.to_vec(),
            terminated: terminated && j == h,
            truncated: false,
            duration: j - i,
        });
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;

    fn sample_at(x: f64, r: f64) -> ExecutedSample {
        ExecutedSample {
            joint_positions: vec![x],
            observation: vec![x, 1.0],
            reward: r,
            end_effector: None,
        }
    }

    #[test]
    fn segments_are_relabelled_consistently() {
        let samples: Vec<_> = (1..=4)
            .map(|k| sample_at(0.1 * k as f64, -(k as f64)))
            .collect();
        let reuse = TrajectoryReuse {
            max_segments: 100,
            gamma: 0.5,
        };
        let mapping = ActionMapping::Linear { action_range: 1.0 };
        let mut rng = SeededRng::seed_from_u64(0);
        let t = reuse_transitions(
            &reuse,
            &[0.0, 1.0],
            &[0.0],
            &samples,
            true,
            &mapping,
            &crate::AlwaysPlan,
            &[],
            &mut rng,
        );
        assert_eq!(t.len(), 4 * 5 / 2 - 1);
        for tr in &t {
            let i = (tr.observation[0] * 10.0).round() as usize;
            let j = (tr.next_observation[0] * 10.0).round() as usize;
            assert_eq!(tr.duration, j - i);
            assert!((tr.action[0] - 0.1 * (j - i) as f64).abs() < 1e-12);
            let expected: f64 = (i + 1..=j)
                .enumerate()
                .map(|(n, k)| 0.5f64.powi(n as i32) * -(k as f64))
                .sum();
            assert!((tr.reward - expected).abs() < 1e-12);
            assert_eq!(tr.terminated, j == 4);
            assert!(!(i == 0 && j == 4));
        }
    }

    #[test]
    fn at_most_max_segments_and_out_of_range_skipped() {
        let samples: Vec<_> = (1..=10).map(|k| sample_at(0.3 * k as f64, 0.0)).collect();
        let reuse = TrajectoryReuse {
            max_segments: 5,
            gamma: 0.99,
        };
        let mapping = ActionMapping::Linear { action_range: 1.0 };
        let mut rng = SeededRng::seed_from_u64(1);
        let t = reuse_transitions(
            &reuse,
            &[0.0, 1.0],
            &[0.0],
            &samples,
            false,
            &mapping,
            &crate::AlwaysPlan,
            &[],
            &mut rng,
        );
        assert!(t.len() <= 5);
        assert!(t
            .iter()
            .all(|tr| tr.action[0].abs() <= 1.0 && tr.duration <= 3));
    }
}
