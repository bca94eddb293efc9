//! One gradient update of SAC, written as the algorithm box of Haarnoja et
//! al. (2018) with the paper's semi-MDP target: sample a minibatch, form the
//! target with `γ^H`, the critic, actor and temperature losses' gradients,
//! one Adam step and the Polyak update of the target critics.
//!
//! The gradients are computed by hand-written backward passes over
//! preallocated buffers ([`Workspace`]): fused, with no autograd graph, and
//! checked against the autograd version in `reference.rs`.

use rand::Rng;
use tch::{Kind, Tensor};

use waymaker::{Error, Metrics, Result, Transition};

use super::workspace::Workspace;
use super::{host, Sac, ACTOR_GROUP, ALPHA_GROUP, CRITIC_GROUP};
use crate::networks::{self, Activations, Linear};
use crate::squashed_gaussian::{self, Squashed};
use waymaker_threads::HelperThreads;

/// One minibatch on the device: the gathered rows and the policy noise for
/// `s` (rows `0..B`) and `s'` (rows `B..2B`).
pub(crate) struct Minibatch {
    pub rows: Tensor,
    pub noise: Tensor,
}

/// Scalars of one update, as tensors (read back only when asked for).
pub(crate) struct UpdateStats {
    values: Tensor,
}

const STAT_NAMES: [&str; 6] = [
    "critic_loss",
    "actor_loss",
    "alpha_loss",
    "alpha",
    "entropy",
    "q_mean",
];

/// Views of a minibatch's columns.
struct Columns {
    obs: Tensor,
    obs_action: Tensor,
    reward: Tensor,
    discount: Tensor,
    next_obs: Tensor,
}

/// The twin critics' outputs of one update.
struct CriticOutputs {
    /// `Q_i(s, a)`, `[B, 1]` each.
    q_data: [Tensor; 2],
    /// `Q_i(s, a~)`, `[B, 1]` each.
    q_pi: [Tensor; 2],
    /// `Q_i(s, a) − y`.
    td: [Tensor; 2],
}

impl Sac {
    /// Runs `n` gradient updates now, whatever the schedule (the replay
    /// buffer must not be empty); returns the metrics of the last one, and
    /// `n` under [`waymaker::GRADIENT_STEPS`].
    pub fn train_steps(&mut self, n: usize) -> Result<Option<Metrics>> {
        if self.buffer.is_empty() {
            return Err(Error::InvalidInput(
                "SAC: cannot train on an empty replay buffer".into(),
            ));
        }
        let mut last = None;
        for i in 0..n {
            last = self.train_step(i + 1 == n);
        }
        match last {
            None => Ok(None),
            Some(stats) => {
                let values = host(&stats.values);
                let mut metrics: Metrics = STAT_NAMES
                    .iter()
                    .zip(values)
                    .map(|(k, v)| (k.to_string(), f64::from(v)))
                    .collect();
                if metrics.values().any(|v| !v.is_finite()) {
                    return Err(Error::Backend(format!("SAC update diverged: {metrics:?}")));
                }
                metrics.insert(waymaker::GRADIENT_STEPS.to_string(), n as f64);
                Ok(Some(metrics))
            }
        }
    }

    /// One SAC update; the losses' scalars when `with_stats`.
    pub(crate) fn train_step(&mut self, with_stats: bool) -> Option<UpdateStats> {
        // A minibatch (s, a, r, s', γ^H) from the replay buffer, and the
        // policy noise for s and s'.
        let batch = self.sample_minibatch();
        // The gradients of the critic, actor and temperature losses.
        let stats = self.compute_gradients(&batch, with_stats);
        // One Adam step on all parameters, then the target critics' Polyak
        // average.
        self.apply_gradients();
        stats
    }

    /// Draws a minibatch: `B` indices uniformly with replacement and the
    /// policy noise, both from the agent's seeded generator, uploaded once;
    /// with `normalize_observations`, `s` and `s'` normalized by the
    /// statistics of this moment.
    pub(crate) fn sample_minibatch(&mut self) -> Minibatch {
        let b = self.config.batch_size;
        let len = self.buffer.len();
        self.index_scratch.clear();
        for _ in 0..b {
            self.index_scratch
                .push(self.rng.random_range(0..len) as i64);
        }
        squashed_gaussian::fill_noise(
            &mut self.rng,
            2 * b,
            self.action_dim,
            &mut self.noise_scratch,
        );
        let indices = Tensor::from_slice(&self.index_scratch).to_device(self.device);
        let noise = Tensor::from_slice(&self.noise_scratch)
            .view([2 * b as i64, self.action_dim as i64 + 1])
            .to_device(self.device);
        let rows = self.buffer.gather(&indices);
        let cols = self.buffer.columns();
        let ds = self.obs_dim as i64;
        self.normalize_in_place(&[
            rows.narrow(1, cols.observation, ds),
            rows.narrow(1, cols.next_observation, ds),
        ]);
        Minibatch { rows, noise }
    }

    /// Normalizes blocks of observations `[n, obs_dim]` on the device in
    /// place with the current statistics (uploaded once for all blocks),
    /// when the agent normalizes them.
    fn normalize_in_place(&self, blocks: &[Tensor]) {
        let Some(norm) = &self.normalizer else {
            return;
        };
        let (shift, scale) = norm.shift_and_scale();
        let row = |v: &[f32]| {
            Tensor::from_slice(v)
                .view([1, self.obs_dim as i64])
                .to_device(self.device)
        };
        let (shift, scale) = (row(&shift), row(&scale));
        let clip = crate::observation_normalizer::OBSERVATION_CLIP;
        for block in blocks {
            let mut x = block.shallow_clone();
            let _ = x.g_sub_(&shift).g_mul_(&scale).clamp_(-clip, clip);
        }
    }

    /// Computes the gradients of the three SAC losses at the current
    /// parameters into the flat gradient buffer:
    ///
    /// * critics: `J_Q = 1/2 sum_i mean_b (Q_i(s, a) - y)^2`;
    /// * actor: `J_pi = mean_b (alpha log pi(a~|s) - min_i Q_i(s, a~))`,
    ///   `a~ = tanh(mu + sigma eps)` (reparameterized);
    /// * temperature: `J_alpha = -mean_b log alpha (log pi(a~|s) + H_target)`.
    ///
    /// All three use the same parameters (as in MoPA-RL's and softlearning's
    /// SAC) and [`Sac::apply_gradients`] applies them together.
    pub(crate) fn compute_gradients(
        &mut self,
        batch: &Minibatch,
        with_stats: bool,
    ) -> Option<UpdateStats> {
        let helper = self.helper.clone();
        let helper = &*helper;
        let columns = self.columns(batch);
        // a~ ~ pi(.|s) and a' ~ pi(.|s'): the actor on s beside the actor on s'.
        let (pi, next) = self.sample_actions(&columns, &batch.noise, helper);
        let alpha = self.log_alpha.exp();
        // Q'_i(s', a') and Q_i on [(s, a); (s, a~)], critic 0 beside critic 1.
        self.critic_forward(&columns, &pi, &next, helper);
        // y = scale r + γ^H (min_i Q'_i(s', a') - alpha log pi(a'|s')).
        let y = soft_target(
            &self.workspace.targets,
            &columns.reward,
            &columns.discount,
            &next,
            &alpha,
            self.config.reward_scale,
        );
        // J_Q, and the part of dJ_pi / da~ that passes through the critics.
        let critics = self.critic_gradients(&y, helper);
        // J_pi, through a~ = tanh(u) and the alpha log pi term.
        self.actor_gradient(&pi, &alpha, helper);
        // J_alpha.
        let mean_log_prob = pi.log_prob.mean(Kind::Float);
        self.temperature_gradient(&mean_log_prob);
        with_stats.then(|| self.update_stats(&critics, &pi, &alpha, &mean_log_prob))
    }

    /// The minibatch's columns.
    fn columns(&self, batch: &Minibatch) -> Columns {
        let (ds, da) = (self.obs_dim as i64, self.action_dim as i64);
        let cols = self.buffer.columns();
        let rows = &batch.rows;
        Columns {
            obs: rows.narrow(1, cols.observation, ds),
            obs_action: rows.narrow(1, cols.observation, ds + da),
            reward: rows.narrow(1, cols.reward, 1),
            discount: rows.narrow(1, cols.discount, 1),
            next_obs: rows.narrow(1, cols.next_observation, ds),
        }
    }

    /// The actor on `s` and on `s'` (into one buffer of `2B` rows), and the
    /// reparameterized samples `(a~, a')` from the minibatch's noise.
    fn sample_actions(
        &mut self,
        columns: &Columns,
        noise: &Tensor,
        helper: &HelperThreads,
    ) -> (Squashed, Squashed) {
        let b = self.config.batch_size as i64;
        let da = self.action_dim as i64;
        let actor = &self.actor;
        let ws = &mut self.workspace;
        let _ = Tensor::cat_out(&ws.actor.inputs[0], &[&columns.obs, &columns.next_obs], 0);
        let [on_s, on_next] = &mut ws.actor_halves;
        let second_actor = &mut ws.second.actor;
        helper.join(
            || on_s.forward(actor),
            move || on_next.forward(second_actor),
        );
        let (lo, hi) = (self.config.log_std_min, self.config.log_std_max);
        let policy = squashed_gaussian::sample(&ws.actor.out, noise, da, lo, hi);
        (policy.head(b), policy.tail(b))
    }

    /// The target critics on `(s', a')` and the critics on `[(s, a); (s,
    /// a~)]`, critic 0 and its target beside critic 1 and its target.
    fn critic_forward(
        &mut self,
        columns: &Columns,
        pi: &Squashed,
        next: &Squashed,
        helper: &HelperThreads,
    ) {
        let b = self.config.batch_size as i64;
        let ws = &mut self.workspace;
        let _ = Tensor::cat_out(
            &ws.targets[0].inputs[0],
            &[&columns.next_obs, &next.action],
            1,
        );
        let input = &ws.critics[0].inputs[0];
        input.narrow(0, 0, b).copy_(&columns.obs_action);
        let _ = Tensor::cat_out(&input.narrow(0, b, b), &[&columns.obs, &pi.action], 1);
        let [target0, target1] = &mut ws.targets;
        let [critic0, critic1] = &mut ws.critics;
        let [target_layers0, target_layers1] = &mut self.target_critics;
        let [layers0, layers1] = &mut self.critics;
        helper.join(
            || {
                target0.forward(target_layers0);
                critic0.forward(layers0);
            },
            move || {
                target1.forward(target_layers1);
                critic1.forward(layers1);
            },
        );
    }

    /// The twins' backward passes, critic 0 beside critic 1: the gradient of
    /// `J_Q` into the critics' weights and the critics' part of `dJ_pi /
    /// da~` into the workspace's `d_action`.
    fn critic_gradients(&mut self, y: &Tensor, helper: &HelperThreads) -> CriticOutputs {
        let b = self.config.batch_size as i64;
        let ws = &mut self.workspace;
        let q = [0, 1].map(|c| &ws.critics[c].out);
        let q_data = q.map(|q| q.narrow(0, 0, b));
        let q_pi = q.map(|q| q.narrow(0, b, b));

        // dJ_Q/dQ_i(s, a) = (Q_i - y) / B on every (s, a) row; dJ_pi/dQ_i(s,
        // a~) = -1/B on the (s, a~) rows where critic i is the smaller one
        // (critic 0 on ties) and 0 on the others, so each critic's backward
        // pass runs on the (s, a) rows (its weight gradients) and only its
        // own (s, a~) rows (its part of dJ_pi/da~, through the action
        // columns of its first layer).
        let td = q_data.each_ref().map(|q| q - y);
        let first_is_min = q_pi[0].le_tensor(&q_pi[1]).view([-1]);
        let [rows0, rows1] =
            [&first_is_min, &first_is_min.logical_not()].map(|m| m.nonzero().view([-1]));
        let [acts0, acts1] = &mut ws.critics;
        let [buffers0, buffers1] = &mut ws.critic_backward;
        let [layers0, layers1] = &mut self.critics;
        let [grads0, grads1] = &mut self.critic_grads;
        let d_action1 = &mut ws.second.d_action;
        let td1 = td[1].shallow_clone();
        let obs_dim = self.obs_dim as i64;
        helper.join(
            || {
                critic_backward(
                    acts0,
                    layers0,
                    grads0,
                    buffers0,
                    &ws.d_action,
                    &td[0],
                    &rows0,
                    b,
                    obs_dim,
                )
            },
            move || {
                critic_backward(
                    acts1, layers1, grads1, buffers1, d_action1, &td1, &rows1, b, obs_dim,
                )
            },
        );
        CriticOutputs { q_data, q_pi, td }
    }

    /// The actor's backward pass from `dJ_pi / da~` (in the workspace) and
    /// the `alpha log pi` term; at each layer its weight gradient beside the
    /// gradient it passes down.
    fn actor_gradient(&mut self, pi: &Squashed, alpha: &Tensor, helper: &HelperThreads) {
        let b = self.config.batch_size as i64;
        let Workspace {
            actor_halves,
            d_action,
            second,
            ..
        } = &mut self.workspace;
        let d_log_prob = alpha * (1.0 / b as f64);
        let mut dz = pi.backward(d_action, &d_log_prob);
        let inputs = &actor_halves[0].inputs;
        for k in (0..self.actor.len()).rev() {
            if k == 0 {
                networks::weight_gradient(&self.actor_grad[0], &inputs[0], &dz, b);
                break;
            }
            let s = &mut *second;
            let dz_second = dz.shallow_clone();
            let (_, below) = helper.join(
                || networks::weight_gradient(&self.actor_grad[k], &inputs[k], &dz, b),
                move || {
                    networks::input_gradient(
                        &s.actor[k],
                        &s.actor_inputs[k],
                        &dz_second,
                        &s.actor_backward[k - 1],
                        b,
                    )
                },
            );
            dz = below;
        }
    }

    /// `dJ_alpha / d log alpha = -(mean log pi(a~|s) + H_target)` (0 with a
    /// fixed temperature).
    fn temperature_gradient(&mut self, mean_log_prob: &Tensor) {
        if self.config.learn_alpha {
            self.log_alpha_grad
                .copy_(&(-(mean_log_prob + self.target_entropy)).view([1]));
        } else {
            let _ = self.log_alpha_grad.zero_();
        }
    }

    /// The scalars of [`STAT_NAMES`], as one tensor.
    fn update_stats(
        &self,
        critics: &CriticOutputs,
        pi: &Squashed,
        alpha: &Tensor,
        mean_log_prob: &Tensor,
    ) -> UpdateStats {
        let (q_data, q_pi, td) = (&critics.q_data, &critics.q_pi, &critics.td);
        let min_q_pi = q_pi[0].minimum(&q_pi[1]);
        let critic_loss =
            (td[0].square().mean(Kind::Float) + td[1].square().mean(Kind::Float)) * 0.5;
        let actor_loss = (alpha * &pi.log_prob - &min_q_pi).mean(Kind::Float);
        let alpha_loss =
            -(&self.log_alpha * (mean_log_prob + self.target_entropy)).sum(Kind::Float);
        let values = Tensor::stack(
            &[
                critic_loss.view([1]),
                actor_loss.view([1]),
                alpha_loss.view([1]),
                alpha.view([1]),
                (-mean_log_prob).view([1]),
                ((q_data[0].mean(Kind::Float) + q_data[1].mean(Kind::Float)) * 0.5).view([1]),
            ],
            0,
        );
        UpdateStats { values }
    }

    /// One Adam step on all parameters, then the Polyak update of the target
    /// critics: the critics' step and the Polyak update beside the actor's
    /// and the temperature's step.
    pub(crate) fn apply_gradients(&mut self) {
        let tau = self.config.tau;
        let second = &mut self.workspace.second;
        match self.adam.host_step(&self.params, &self.grads) {
            Some(step) => {
                let helper = self.helper.clone();
                let step = &step;
                helper.join(
                    // SAFETY: the two sides step different groups.
                    || unsafe {
                        step.apply(ACTOR_GROUP);
                        step.apply(ALPHA_GROUP);
                    },
                    move || {
                        unsafe { step.apply(CRITIC_GROUP) };
                        polyak(&second.target, &second.critic_params, tau);
                    },
                );
            }
            None => {
                self.adam.step(&mut self.params, &self.grads);
                polyak(&second.target, &second.critic_params, tau);
            }
        }
        self.counters.gradient_steps += 1;
    }

    /// Layer widths of one critic.
    fn critic_dims(&self) -> Vec<usize> {
        networks::critic_dims(self.obs_dim, self.action_dim, &self.config.critic_hidden)
    }

    /// The flat gradient of the last [`Sac::compute_gradients`] (tests).
    pub(crate) fn gradients(&self) -> Vec<f32> {
        host(&self.grads)
    }

    /// Critic targets for host transitions with the given next-state policy
    /// noise (`transitions.len() * action_dim` values), computed by the code
    /// path of the update. For tests and diagnostics.
    pub fn critic_targets(
        &self,
        transitions: &[Transition],
        next_noise: &[f64],
    ) -> Result<Vec<f64>> {
        let n = transitions.len();
        Error::check_dim(
            "SAC critic_targets noise",
            n * self.action_dim,
            next_noise.len(),
        )?;
        let mut next_obs = Vec::with_capacity(n * self.obs_dim);
        let mut reward = Vec::with_capacity(n);
        let mut discount = Vec::with_capacity(n);
        let mut noise = Vec::with_capacity(n * (self.action_dim + 1));
        for (t, eps) in transitions.iter().zip(next_noise.chunks(self.action_dim)) {
            Error::check_dim(
                "SAC transition next_observation",
                self.obs_dim,
                t.next_observation.len(),
            )?;
            next_obs.extend(t.next_observation.iter().map(|&x| x as f32));
            reward.push(t.reward as f32);
            let d = if t.terminated {
                0.0
            } else {
                self.config.discount().powi(t.duration as i32)
            };
            discount.push(d as f32);
            let eps: Vec<f32> = eps.iter().map(|&e| e as f32).collect();
            noise.extend_from_slice(&eps);
            noise.push(squashed_gaussian::noise_constant(&eps));
        }
        let (n, ds, da) = (n as i64, self.obs_dim as i64, self.action_dim as i64);
        let dev = self.device;
        let next_obs = Tensor::from_slice(&next_obs).view([n, ds]).to_device(dev);
        self.normalize_in_place(std::slice::from_ref(&next_obs));
        let noise = Tensor::from_slice(&noise).view([n, da + 1]).to_device(dev);
        let out = networks::forward(&self.actor, &next_obs);
        let next = squashed_gaussian::sample(
            &out,
            &noise,
            da,
            self.config.log_std_min,
            self.config.log_std_max,
        );
        let target_input = Tensor::empty([n, ds + da], (Kind::Float, dev));
        let mut targets = [0, 1].map(|_| Activations::new(&target_input, &self.critic_dims()));
        let y = critic_target(
            &self.target_critics,
            &mut targets,
            &Tensor::from_slice(&reward).view([n, 1]).to_device(dev),
            &Tensor::from_slice(&discount).view([n, 1]).to_device(dev),
            &next_obs,
            &next,
            &self.log_alpha.exp(),
            self.config.reward_scale,
        );
        Ok(host(&y).into_iter().map(f64::from).collect())
    }
}

/// The Polyak update `target += tau (params - target)`.
fn polyak(target: &Tensor, params: &Tensor, tau: f64) {
    let _ = target.shallow_clone().lerp_(params, tau);
}

/// One critic's backward pass for a minibatch of `b` rows: the gradient of
/// `J_Q` (from the TD errors `td`) into its weights, and its part of `dJ_pi /
/// da~` (on the `(s, a~)` rows `rows` where it is the smaller critic) into
/// those rows of `d_action`.
#[allow(clippy::too_many_arguments)]
fn critic_backward(
    acts: &mut Activations,
    layers: &[Linear],
    grads: &[Linear],
    buffers: &[Tensor],
    d_action: &Tensor,
    td: &Tensor,
    rows: &Tensor,
    b: i64,
    obs_dim: i64,
) {
    let inv_b = 1.0 / b as f64;
    let n = rows.size()[0];
    let action_dim = d_action.size()[1];
    acts.keep_rows(b, rows);
    let d_q_pi = Tensor::full([n, 1], -inv_b, (Kind::Float, td.device()));
    let dq = Tensor::cat(&[td * inv_b, d_q_pi], 0);
    let dz = networks::backward(layers, grads, acts, &dq, buffers, b + n, b);
    let w_action = layers[0].w.narrow(0, obs_dim, action_dim).tr();
    let d_rows = dz.narrow(0, b, n).mm(&w_action);
    let _ = d_action.shallow_clone().index_copy_(0, rows, &d_rows);
}

/// The critic target `y = scale r + (1 - terminated) gamma^H (min_i
/// Q'_i(s', a') - alpha log pi(a'|s'))`, `[n, 1]`, from the target critics'
/// forward passes `targets` on `(s', a')`, with `discount = (1 - terminated)
/// gamma^H` precomputed per transition.
fn soft_target(
    targets: &[Activations; 2],
    reward: &Tensor,
    discount: &Tensor,
    next: &Squashed,
    alpha: &Tensor,
    reward_scale: f64,
) -> Tensor {
    let q_next = targets[0].out.minimum(&targets[1].out);
    let soft_value = q_next - alpha * &next.log_prob;
    reward * reward_scale + discount * soft_value
}

/// The target critics' forward passes on `(s', a')` (`targets` are their
/// buffers for the `n` rows, one shared input), then [`soft_target`].
#[allow(clippy::too_many_arguments)]
fn critic_target(
    target_critics: &[Vec<Linear>; 2],
    targets: &mut [Activations; 2],
    reward: &Tensor,
    discount: &Tensor,
    next_obs: &Tensor,
    next: &Squashed,
    alpha: &Tensor,
    reward_scale: f64,
) -> Tensor {
    let _ = Tensor::cat_out(&targets[0].inputs[0], &[next_obs, &next.action], 1);
    for (acts, layers) in targets.iter_mut().zip(target_critics) {
        acts.forward(layers);
    }
    soft_target(targets, reward, discount, next, alpha, reward_scale)
}
