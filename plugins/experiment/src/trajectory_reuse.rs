//! MoPA-RL's trajectory reuse: sub-segments of an executed planner path
//! become extra transitions.

use rand::seq::index::sample;
use serde::{Deserialize, Serialize};

use waymaker::{
    AugmentedEnv, AugmentedEnvSettings, Error, ExecutedSample, Result, RewardAggregation,
    SeededRng, Transition,
};

/// Settings of trajectory reuse.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TrajectoryReuse {
    /// Largest number of extra transitions per planner action (MoPA-RL: 30
    /// in 2-D).
    pub max_segments: usize,
    /// Accepted from configs written before the discount moved to `[env]`,
    /// where it must equal `env.gamma`: segments aggregate their rewards
    /// as the environment does (`[env] gamma` and `reward_aggregation`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub gamma: Option<f64>,
}

impl TrajectoryReuse {
    /// Checks the parameters against the environment's settings.
    pub fn validate(&self, env: &AugmentedEnvSettings) -> Result<()> {
        match self.gamma {
            Some(g) if g != env.gamma => Err(Error::config(
                "<config>",
                "trajectory_reuse.gamma",
                format!(
                    "gamma = {g} contradicts env.gamma = {}: reused segments discount as \
                     the environment does, with the discount written once in [env]; remove \
                     trajectory_reuse.gamma",
                    env.gamma
                ),
            )),
            _ => Ok(()),
        }
    }
}

/// Planner actions of at most this many executed steps are not reused
/// (MoPA-RL reuses only paths of more than 3 steps).
pub const MIN_REUSED_DURATION: usize = 4;

/// Extra transitions from the executed samples of one planner action, as
/// MoPA-RL draws them.
///
/// Only an action of `H >= MIN_REUSED_DURATION` steps is reused, with at
/// most `min(H, max_segments)` segments drawn without replacement. A
/// segment `i -> j` (`i < j`, with `i = 0` the state before the action)
/// becomes the transition whose action is the planner action that asks
/// for the displacement `q_j - q_i` ([`waymaker::ActionSpace::relabel`]: segments
/// whose displacement does not fit the range, or that the router would not
/// send to the planner, are skipped: they are relabelled as the planner
/// actions they could have been), whose reward aggregates the step rewards `i+1..=j` as
/// the environment does (its `gamma` and `reward_aggregation`), and which is terminal only when `j` is the final sample of a
/// terminated action. Its duration is the number of env steps that the
/// relabelled action takes when executed afresh from rest
/// ([`AugmentedEnv::straight_line_duration`]), not `j - i`: a slice from
/// the middle of a motion was travelled at speed, and labelling it `j - i`
/// would make planner actions look cheaper than they are. The full segment
/// `0 -> H` is the original transition and is never repeated.
/// `extra_action` is appended to relabelled actions (a gated router's gate
/// value).
#[allow(clippy::too_many_arguments)]
pub fn reuse_transitions(
    reuse: &TrajectoryReuse,
    env: &mut AugmentedEnv,
    start_observation: &[f64],
    start_q: &[f64],
    samples: &[ExecutedSample],
    terminated: bool,
    extra_action: &[f64],
    rng: &mut SeededRng,
) -> Result<Vec<Transition>> {
    let h = samples.len();
    if h < MIN_REUSED_DURATION || reuse.max_segments == 0 {
        return Ok(Vec::new());
    }
    let step_discount = match env.settings().reward_aggregation {
        RewardAggregation::Discounted => env.settings().gamma,
        RewardAggregation::Sum => 1.0,
    };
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
    let chosen = sample(rng, n_pairs, reuse.max_segments.min(h).min(n_pairs));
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
        let Some(action) = env.action_space().relabel(&displacement, extra_action) else {
            continue;
        };
        let mut reward = 0.0;
        let mut discount = 1.0;
        for s in &samples[i..j] {
            reward += discount * s.reward;
            discount *= step_discount;
        }
        out.push(Transition {
            observation: obs_i.to_vec(),
            action,
            reward,
            next_observation: obs_j.to_vec(),
            terminated: terminated && j == h,
            truncated: false,
            duration: env.straight_line_duration(q_i, q_j)?,
        });
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;
    use waymaker::testing::{FixedStepParameterizer, PointRobotSim, StraightLinePlanner};
    use waymaker::{ActionMapping, ActionSpace, AlwaysPlan};

    /// A point robot whose planner actions advance 0.1 per env step, with
    /// the semi-MDP's discount and reward aggregation.
    fn env_with(gamma: f64, reward_aggregation: RewardAggregation) -> AugmentedEnv {
        AugmentedEnv::builder(Box::new(PointRobotSim::builder().boxes(vec![]).build()))
            .planner(Box::new(StraightLinePlanner))
            .time_parameterizer(Box::new(FixedStepParameterizer::new(0.1)))
            .action_space(
                ActionSpace::new(
                    ActionMapping::Linear { action_range: 1.0 },
                    Box::new(AlwaysPlan),
                )
                .unwrap(),
            )
            .settings(AugmentedEnvSettings {
                gamma,
                reward_aggregation,
                ..AugmentedEnvSettings::default()
            })
            .build()
            .unwrap()
    }

    fn env() -> AugmentedEnv {
        env_with(0.99, RewardAggregation::Discounted)
    }

    fn sample_at(x: f64, r: f64) -> ExecutedSample {
        ExecutedSample {
            joint_positions: vec![x, 0.0],
            observation: vec![x, 1.0],
            reward: r,
            end_effector: None,
        }
    }

    fn reuse(max_segments: usize) -> TrajectoryReuse {
        TrajectoryReuse {
            max_segments,
            gamma: None,
        }
    }

    /// The reused segments of five steps with rewards -1..-5, under `env`.
    fn five_step_segments(env: &mut AugmentedEnv) -> Vec<Transition> {
        let samples: Vec<_> = (1..=5)
            .map(|k| sample_at(0.1 * k as f64, -(k as f64)))
            .collect();
        let mut rng = SeededRng::seed_from_u64(0);
        reuse_transitions(
            &reuse(100),
            env,
            &[0.0, 1.0],
            &[0.0, 0.0],
            &samples,
            true,
            &[],
            &mut rng,
        )
        .unwrap()
    }

    #[test]
    fn segment_rewards_aggregate_as_the_environment_does() {
        let mut env = env_with(0.9, RewardAggregation::Sum);
        for tr in five_step_segments(&mut env) {
            let i = (tr.observation[0] * 10.0).round() as usize;
            let j = (tr.next_observation[0] * 10.0).round() as usize;
            let plain: f64 = (i + 1..=j).map(|k| -(k as f64)).sum();
            assert!((tr.reward - plain).abs() < 1e-12, "{tr:?}");
        }
    }

    #[test]
    fn a_reuse_discount_that_contradicts_the_environment_is_refused() {
        let env = AugmentedEnvSettings::default();
        let agreeing = TrajectoryReuse {
            max_segments: 30,
            gamma: Some(env.gamma),
        };
        agreeing.validate(&env).unwrap();
        let other = TrajectoryReuse {
            gamma: Some(0.9),
            ..agreeing
        };
        let err = other.validate(&env).unwrap_err().to_string();
        assert!(
            err.contains("trajectory_reuse.gamma") && err.contains("env.gamma"),
            "{err}"
        );
    }

    #[test]
    fn segments_are_relabelled_consistently() {
        let mut env = env_with(0.5, RewardAggregation::Discounted);
        let t = five_step_segments(&mut env);
        // min(H, max_segments) = 5 of the 14 pairs.
        assert_eq!(t.len(), 5);
        for tr in &t {
            let i = (tr.observation[0] * 10.0).round() as usize;
            let j = (tr.next_observation[0] * 10.0).round() as usize;
            assert!((tr.action[0] - 0.1 * (j - i) as f64).abs() < 1e-12);
            let expected: f64 = (i + 1..=j)
                .enumerate()
                .map(|(n, k)| 0.5f64.powi(n as i32) * -(k as f64))
                .sum();
            assert!((tr.reward - expected).abs() < 1e-12);
            assert_eq!(tr.terminated, j == 5);
            assert!(!(i == 0 && j == 5));
        }
    }

    #[test]
    fn a_segment_is_labelled_with_its_duration_when_executed_afresh() {
        // The robot covered 0.6 in 3 steps (0.2 per step, at speed), but a
        // fresh planner action of 0.6 takes 6 steps of 0.1 from rest.
        let samples: Vec<_> = (1..=4).map(|k| sample_at(0.2 * k as f64, 0.0)).collect();
        let mut rng = SeededRng::seed_from_u64(3);
        let mut env = env();
        let t = reuse_transitions(
            &reuse(30),
            &mut env,
            &[0.0, 1.0],
            &[0.0, 0.0],
            &samples,
            false,
            &[],
            &mut rng,
        )
        .unwrap();
        assert_eq!(t.len(), 4);
        for tr in &t {
            let span = tr.next_observation[0] - tr.observation[0];
            assert_eq!(tr.duration, (span / 0.1).ceil() as usize, "{tr:?}");
            let executed = (span / 0.2).round() as usize;
            assert!(
                tr.duration > executed,
                "longer than the slice took mid-motion"
            );
        }
    }

    #[test]
    fn short_actions_are_not_reused_and_out_of_range_segments_skipped() {
        let mut env = env();
        let mut rng = SeededRng::seed_from_u64(1);
        let short: Vec<_> = (1..=3).map(|k| sample_at(0.1 * k as f64, 0.0)).collect();
        let none = reuse_transitions(
            &reuse(30),
            &mut env,
            &[0.0, 1.0],
            &[0.0, 0.0],
            &short,
            false,
            &[],
            &mut rng,
        )
        .unwrap();
        assert!(none.is_empty(), "H = 3 is not reused");
        let long: Vec<_> = (1..=10).map(|k| sample_at(0.3 * k as f64, 0.0)).collect();
        let t = reuse_transitions(
            &reuse(5),
            &mut env,
            &[0.0, 1.0],
            &[0.0, 0.0],
            &long,
            false,
            &[],
            &mut rng,
        )
        .unwrap();
        assert!(t.len() <= 5);
        assert!(t.iter().all(|tr| tr.action[0].abs() <= 1.0));
    }
}
