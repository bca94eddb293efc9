//! The tanh-squashed Gaussian policy head: `a = tanh(mu + sigma eps)` and its
//! log-density with the change-of-variables correction, SAC's Appendix C:
//!
//! `log pi(a|s) = sum_j [ log N(u_j; mu_j, sigma_j) - log(1 - tanh(u_j)^2) ]`,
//!
//! with `log(1 - tanh(u)^2) = 2 (log 2 - u - softplus(-2u))`, which stays
//! finite where `tanh(u)` rounds to `±1`.

use rand::Rng;
use rand_distr::StandardNormal;
use tch::{Kind, Tensor};

use waymaker::SeededRng;

const LN_2PI_HALF: f64 = 0.918_938_533_204_672_8;
const LN_2: f64 = std::f64::consts::LN_2;

/// Fills `out` (rows of `action_dim + 1`) with standard-normal noise and, in
/// the last column of each row, the noise-only part of the log-density:
/// `0.5 |eps|^2 + action_dim (0.5 ln 2 pi + 2 ln 2)`.
pub(crate) fn fill_noise(rng: &mut SeededRng, rows: usize, action_dim: usize, out: &mut Vec<f32>) {
    out.clear();
    let constant = action_dim as f64 * (LN_2PI_HALF + 2.0 * LN_2);
    for _ in 0..rows {
        let mut sq = 0.0f64;
        for _ in 0..action_dim {
            let e: f32 = rng.sample(StandardNormal);
            sq += f64::from(e) * f64::from(e);
            out.push(e);
        }
        out.push((0.5 * sq + constant) as f32);
    }
}

/// The noise-only log-density term for given noise (see [`fill_noise`]).
pub(crate) fn noise_constant(eps: &[f32]) -> f32 {
    let sq: f64 = eps.iter().map(|&e| f64::from(e) * f64::from(e)).sum();
    (0.5 * sq + eps.len() as f64 * (LN_2PI_HALF + 2.0 * LN_2)) as f32
}

/// A sample of the squashed Gaussian and what its backward pass needs.
pub(crate) struct Squashed {
    /// `tanh(u)`, `[n, action_dim]`.
    pub action: Tensor,
    /// `log pi(action)`, `[n, 1]`.
    pub log_prob: Tensor,
    /// `sigma * eps`, `[n, action_dim]`.
    pub sigma_eps: Tensor,
    /// 1 where the log-std was not clamped (gradient passes), `[n, action_dim]`.
    pub unclamped: Tensor,
}

/// Samples `a = tanh(mu + sigma eps)` for actor outputs `out` `[n, 2 da]`
/// (mean, then raw log-std) and `noise` `[n, da + 1]` from [`fill_noise`].
pub(crate) fn sample(
    out: &Tensor,
    noise: &Tensor,
    action_dim: i64,
    log_std_min: f64,
    log_std_max: f64,
) -> Squashed {
    let mean = out.narrow(1, 0, action_dim);
    let raw_log_std = out.narrow(1, action_dim, action_dim);
    let log_std = raw_log_std.clamp(log_std_min, log_std_max);
    let eps = noise.narrow(1, 0, action_dim);
    let sigma_eps = log_std.exp() * &eps;
    let u = &mean + &sigma_eps;
    let action = u.tanh();
    // sum_j [2 (u + softplus(-2u)) - log_std] - (0.5 |eps|^2 + da (0.5 ln 2pi + 2 ln 2))
    let mut t = (&u * -2.0).softplus();
    let _ = t.g_add_(&u);
    let _ = t.g_mul_scalar_(2.0);
    let _ = t.g_sub_(&log_std);
    let log_prob =
        t.sum_dim_intlist([1i64].as_slice(), true, Kind::Float) - noise.narrow(1, action_dim, 1);
    let unclamped = log_std.eq_tensor(&raw_log_std).to_kind(Kind::Float);
    Squashed {
        action,
        log_prob,
        sigma_eps,
        unclamped,
    }
}

impl Squashed {
    /// The first `rows` rows.
    pub(crate) fn head(&self, rows: i64) -> Squashed {
        Squashed {
            action: self.action.narrow(0, 0, rows),
            log_prob: self.log_prob.narrow(0, 0, rows),
            sigma_eps: self.sigma_eps.narrow(0, 0, rows),
            unclamped: self.unclamped.narrow(0, 0, rows),
        }
    }

    /// Rows `rows..2 rows`.
    pub(crate) fn tail(&self, rows: i64) -> Squashed {
        Squashed {
            action: self.action.narrow(0, rows, rows),
            log_prob: self.log_prob.narrow(0, rows, rows),
            sigma_eps: self.sigma_eps.narrow(0, rows, rows),
            unclamped: self.unclamped.narrow(0, rows, rows),
        }
    }

    /// Gradient with respect to the actor outputs `[mean, raw log-std]` of a
    /// loss with gradient `d_action` with respect to the action and `d_log_prob`
    /// (a one-element tensor, the same for every row) with respect to the
    /// log-probability.
    pub(crate) fn backward(&self, d_action: &Tensor, d_log_prob: &Tensor) -> Tensor {
        // d log pi / du = -d log(1 - tanh(u)^2) / du = 2 tanh(u), so
        // du = d_a (1 - a^2) + d_logp 2 a
        let a = &self.action;
        let mut du = d_action - d_action * a * a;
        let _ = du.g_add_(&(a * (d_log_prob * 2.0)));
        // dlog_std = du sigma eps - d_logp, zero where clamped
        let d_log_std = (&du * &self.sigma_eps - d_log_prob) * &self.unclamped;
        Tensor::cat(&[&du, &d_log_std], 1)
    }
}

/// Runs the training code path of the squashed Gaussian on host data:
/// for `n` rows of `mean`, `log_std` (before clamping) and `eps` (each
/// `n * action_dim`, row-major), returns the actions and the log-densities.
/// Public so that the log-density can be checked numerically.
pub fn squashed_sample(
    mean: &[f32],
    log_std: &[f32],
    eps: &[f32],
    action_dim: usize,
    log_std_range: (f64, f64),
) -> (Vec<f32>, Vec<f32>) {
    let n = eps.len() / action_dim;
    let da = action_dim as i64;
    let m = Tensor::from_slice(mean).view([n as i64, da]);
    let s = Tensor::from_slice(log_std).view([n as i64, da]);
    let out = Tensor::cat(&[&m, &s], 1);
    let mut noise = Vec::with_capacity(n * (action_dim + 1));
    for row in eps.chunks(action_dim) {
        noise.extend_from_slice(row);
        noise.push(noise_constant(row));
    }
    let noise = Tensor::from_slice(&noise).view([n as i64, da + 1]);
    let sq = sample(&out, &noise, da, log_std_range.0, log_std_range.1);
    let actions = Vec::<f32>::try_from(sq.action.contiguous().view([-1])).expect("float tensor");
    let log_probs =
        Vec::<f32>::try_from(sq.log_prob.contiguous().view([-1])).expect("float tensor");
    (actions, log_probs)
}
