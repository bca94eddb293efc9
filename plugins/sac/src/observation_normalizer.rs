//! Observation normalization as Stable-Baselines3's `VecNormalize` does it:
//! a running mean and variance of every observation the agent stores, and
//! the map `x -> clip((x - mean) / sqrt(var + 1e-8), -10, 10)` applied to
//! what the networks see, when acting and in every update.
//!
//! The replay buffer keeps the raw observations and a minibatch is
//! normalized with the statistics of the moment it is drawn (as
//! Stable-Baselines3's replay buffer does with `VecNormalize`), so old
//! transitions follow the statistics as they settle.
//!
//! ```
//! use waymaker_sac::ObservationNormalizer;
//! let mut norm = ObservationNormalizer::new(2);
//! for x in [[0.20, 1.0], [0.30, 3.0]] {
//!     norm.update(&x);
//! }
//! assert_eq!(norm.count(), 2);
//! let z = norm.normalize(&[0.25, 2.0]);
//! assert!(z.iter().all(|v| v.abs() < 1e-6));
//! ```

use serde::{Deserialize, Serialize};

/// Normalized observations are clipped to `[-OBSERVATION_CLIP, OBSERVATION_CLIP]`
/// (Stable-Baselines3's `clip_obs`).
pub const OBSERVATION_CLIP: f64 = 10.0;

/// Added to the variance before its square root (Stable-Baselines3's `epsilon`).
pub const VARIANCE_EPSILON: f64 = 1e-8;

/// The running mean and variance of observations (Welford's algorithm in
/// `f64`, so the same observations in the same order give the same
/// statistics bit for bit).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ObservationNormalizer {
    count: u64,
    mean: Vec<f64>,
    /// Sum of squared deviations from the running mean.
    m2: Vec<f64>,
}

impl ObservationNormalizer {
    /// Statistics of `dim`-dimensional observations, before any is seen
    /// (the map is the identity until the first [`ObservationNormalizer::update`]).
    pub fn new(dim: usize) -> Self {
        Self {
            count: 0,
            mean: vec![0.0; dim],
            m2: vec![0.0; dim],
        }
    }

    /// The observation dimension.
    pub fn dim(&self) -> usize {
        self.mean.len()
    }

    /// Observations seen so far.
    pub fn count(&self) -> u64 {
        self.count
    }

    /// The running mean (zeros before the first observation).
    pub fn mean(&self) -> &[f64] {
        &self.mean
    }

    /// The running (population) variance; ones before the first observation.
    pub fn variance(&self) -> Vec<f64> {
        if self.count == 0 {
            return vec![1.0; self.dim()];
        }
        self.m2.iter().map(|m| m / self.count as f64).collect()
    }

    /// Adds one observation (of length [`ObservationNormalizer::dim`]) to
    /// the statistics.
    pub fn update(&mut self, observation: &[f64]) {
        debug_assert_eq!(observation.len(), self.dim());
        self.count += 1;
        let n = self.count as f64;
        for ((mean, m2), &x) in self.mean.iter_mut().zip(&mut self.m2).zip(observation) {
            let delta = x - *mean;
            *mean += delta / n;
            *m2 += delta * (x - *mean);
        }
    }

    /// The affine map as `(shift, scale)`: a normalized component is
    /// `clip((x - shift) * scale)`.
    pub fn shift_and_scale(&self) -> (Vec<f32>, Vec<f32>) {
        let scale = self
            .variance()
            .iter()
            .map(|v| (1.0 / (v + VARIANCE_EPSILON).sqrt()) as f32)
            .collect();
        let shift = self.mean.iter().map(|&m| m as f32).collect();
        (shift, scale)
    }

    /// `observation` normalized and clipped, as the networks see it.
    pub fn normalize(&self, observation: &[f64]) -> Vec<f32> {
        let variance = self.variance();
        observation
            .iter()
            .zip(&self.mean)
            .zip(&variance)
            .map(|((&x, &m), &v)| {
                ((x - m) / (v + VARIANCE_EPSILON).sqrt()).clamp(-OBSERVATION_CLIP, OBSERVATION_CLIP)
                    as f32
            })
            .collect()
    }

    /// Checks that saved statistics fit `dim`-dimensional observations.
    pub(crate) fn fits(&self, dim: usize) -> bool {
        self.mean.len() == dim && self.m2.len() == dim && self.m2.iter().all(|m| *m >= 0.0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn running_statistics_match_the_two_pass_mean_and_population_variance() {
        let xs = [[1.0, -2.0], [4.0, 0.5], [-3.0, 0.25], [10.0, 7.0]];
        let mut norm = ObservationNormalizer::new(2);
        for x in &xs {
            norm.update(x);
        }
        for d in 0..2 {
            let mean = xs.iter().map(|x| x[d]).sum::<f64>() / 4.0;
            let var = xs.iter().map(|x| (x[d] - mean).powi(2)).sum::<f64>() / 4.0;
            assert!((norm.mean()[d] - mean).abs() < 1e-12);
            assert!((norm.variance()[d] - var).abs() < 1e-12);
        }
    }

    #[test]
    fn before_any_observation_the_map_is_the_identity_and_outliers_are_clipped() {
        let norm = ObservationNormalizer::new(3);
        assert_eq!(norm.normalize(&[0.5, -2.0, 3.0]), vec![0.5, -2.0, 3.0]);
        let mut norm = ObservationNormalizer::new(1);
        norm.update(&[1.0]);
        norm.update(&[1.0]);
        // zero variance: any deviation is far outside, clipped to ±10
        assert_eq!(norm.normalize(&[1.5]), vec![OBSERVATION_CLIP as f32]);
        assert_eq!(norm.normalize(&[0.0]), vec![-OBSERVATION_CLIP as f32]);
    }
}
