//! The SAC agent: acting, storing transitions, the gradient update.

use std::path::Path;

use rand::{Rng, SeedableRng};
use serde::{Deserialize, Serialize};
use tch::{Device, Kind, Tensor};

use waymaker::{Agent, Error, Metrics, Result, SeededRng, Transition};

use crate::adam::{FlatAdam, Group};
use crate::networks::{self, Activations, Linear};
use crate::replay_buffer::ReplayBuffer;
use crate::squashed_gaussian::{self, Squashed};
use crate::SacConfig;

/// Progress counters, saved with the agent.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct SacCounters {
    /// Transitions observed (including trajectory-reuse extras).
    pub env_transitions: u64,
    /// Gradient updates performed.
    pub gradient_steps: u64,
    /// Updates scheduled but not yet performed (fractional with
    /// `updates_per_step < 1`).
    pub pending_updates: f64,
}

/// One minibatch on the device: the gathered rows and the policy noise for
/// `s` (rows `0..B`) and `s'` (rows `B..2B`).
pub(crate) struct Minibatch {
    pub rows: Tensor,
    pub noise: Tensor,
}

/// Preallocated buffers of one update for the configured batch size `B`,
/// so that an update allocates no large tensor (on the CPU, freeing and
/// re-faulting large activations cost more than the elementwise work).
struct Workspace {
    /// The actor on `[s; s']` (`2B` rows).
    actor: Activations,
    /// Critic 0 and critic 1 on `[(s, a); (s, a~)]` (`2B` rows, one input).
    critics: [Activations; 2],
    /// Target critics 0 and 1 on `(s', a')` (`B` rows, one input).
    targets: [Activations; 2],
    /// Backward-pass buffers of the actor (`B` rows) and of a critic (`2B`
    /// rows, used by one critic after the other).
    actor_backward: Vec<Tensor>,
    critic_backward: Vec<Tensor>,
    /// `dJ_pi / d a~` summed over both critics, `[B, action_dim]`.
    d_action: Tensor,
}

impl Workspace {
    fn new(actor_dims: &[usize], critic_dims: &[usize], batch: usize, device: Device) -> Self {
        let b = batch as i64;
        let empty =
            |rows: i64, cols: usize| Tensor::empty([rows, cols as i64], (Kind::Float, device));
        let actor_input = empty(2 * b, actor_dims[0]);
        let critic_input = empty(2 * b, critic_dims[0]);
        let target_input = empty(b, critic_dims[0]);
        Self {
            actor: Activations::new(&actor_input, actor_dims),
            critics: [0, 1].map(|_| Activations::new(&critic_input, critic_dims)),
            targets: [0, 1].map(|_| Activations::new(&target_input, critic_dims)),
            actor_backward: networks::backward_buffers(actor_dims, b, device),
            critic_backward: networks::backward_buffers(critic_dims, 2 * b, device),
            d_action: empty(b, *actor_dims.last().expect("actor output") / 2),
        }
    }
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

/// Soft Actor-Critic. See [`SacConfig`] for the hyperparameters and the crate
/// documentation for the update.
pub struct Sac {
    pub(crate) config: SacConfig,
    pub(crate) obs_dim: usize,
    pub(crate) action_dim: usize,
    pub(crate) device: Device,
    /// `[critic | actor | log_alpha]`.
    pub(crate) params: Tensor,
    pub(crate) grads: Tensor,
    /// Target critics, laid out as the critic part of `params`.
    pub(crate) target: Tensor,
    pub(crate) adam: FlatAdam,
    /// The twin critics' layers, stacked (`w` `[2, in, out]`).
    pub(crate) critic: Vec<Linear>,
    /// Critic 0 and critic 1, and their gradients, as single networks.
    critics: [Vec<Linear>; 2],
    critic_grads: [Vec<Linear>; 2],
    pub(crate) actor: Vec<Linear>,
    pub(crate) log_alpha: Tensor,
    actor_grad: Vec<Linear>,
    log_alpha_grad: Tensor,
    /// Target critics 0 and 1.
    target_critics: [Vec<Linear>; 2],
    pub(crate) critic_numel: usize,
    pub(crate) actor_numel: usize,
    pub(crate) buffer: ReplayBuffer,
    pub(crate) rng: SeededRng,
    pub(crate) counters: SacCounters,
    target_entropy: f64,
    workspace: Workspace,
    index_scratch: Vec<i64>,
    noise_scratch: Vec<f32>,
    obs_scratch: Vec<f32>,
}

impl std::fmt::Debug for Sac {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Sac")
            .field("observation_dim", &self.obs_dim)
            .field("action_dim", &self.action_dim)
            .field("device", &self.device)
            .field("counters", &self.counters)
            .field("buffer", &self.buffer)
            .finish()
    }
}

impl Sac {
    /// A new agent with freshly initialized networks (seeded) and an empty
    /// replay buffer.
    pub fn new(config: SacConfig, obs_dim: usize, action_dim: usize, seed: u64) -> Result<Self> {
        config.validate()?;
        if obs_dim == 0 || action_dim == 0 {
            return Err(Error::InvalidInput(format!(
                "SAC needs observation and action dimensions >= 1, got {obs_dim} and {action_dim}"
            )));
        }
        let device = config.device.resolve()?;
        tch::set_num_threads(config.threads() as i32);
        let actor_dims = networks::actor_dims(obs_dim, action_dim, &config.actor_hidden);
        let critic_dims = networks::critic_dims(obs_dim, action_dim, &config.critic_hidden);
        let critic_numel = networks::mlp_numel(&critic_dims, 2);
        let actor_numel = networks::mlp_numel(&actor_dims, 1);
        let total = critic_numel + actor_numel + 1;

        let mut rng = SeededRng::seed_from_u64(seed);
        let mut init = Vec::with_capacity(total);
        networks::init_mlp(&mut rng, &critic_dims, 2, &mut init);
        networks::init_mlp(&mut rng, &actor_dims, 1, &mut init);
        init.push(config.initial_alpha.ln() as f32);
        let mut params = Tensor::from_slice(&init).to_device(device);
        if device == Device::Cpu {
            // from_slice already copied; keep one owned contiguous buffer
            params = params.contiguous();
        }
        let grads = params.zeros_like();
        let target = params.narrow(0, 0, critic_numel as i64).copy();

        let critic = networks::layer_views(&params, 0, &critic_dims, 2);
        let actor = networks::layer_views(&params, critic_numel, &actor_dims, 1);
        let log_alpha = params.narrow(0, (critic_numel + actor_numel) as i64, 1);
        let critic_grad = networks::layer_views(&grads, 0, &critic_dims, 2);
        let actor_grad = networks::layer_views(&grads, critic_numel, &actor_dims, 1);
        let log_alpha_grad = grads.narrow(0, (critic_numel + actor_numel) as i64, 1);
        let target_critic = networks::layer_views(&target, 0, &critic_dims, 2);
        let twins = |stacked: &[Linear]| [0, 1].map(|c| networks::select(stacked, c));
        let workspace = Workspace::new(&actor_dims, &critic_dims, config.batch_size, device);

        let groups = vec![
            Group {
                start: 0,
                len: critic_numel as i64,
                lr: config.critic_lr,
            },
            Group {
                start: critic_numel as i64,
                len: actor_numel as i64,
                lr: config.actor_lr,
            },
            Group {
                start: (critic_numel + actor_numel) as i64,
                len: 1,
                lr: config.alpha_lr,
            },
        ];
        let adam = FlatAdam::new(
            &params,
            groups,
            config.adam_beta1,
            config.adam_beta2,
            config.adam_eps,
        );
        let buffer = ReplayBuffer::new(config.buffer_size, obs_dim, action_dim, device);
        let target_entropy = config.target_entropy_for(action_dim);
        Ok(Self {
            config,
            obs_dim,
            action_dim,
            device,
            params,
            grads,
            target,
            adam,
            critics: twins(&critic),
            critic_grads: twins(&critic_grad),
            critic,
            actor,
            log_alpha,
            actor_grad,
            log_alpha_grad,
            target_critics: twins(&target_critic),
            critic_numel,
            actor_numel,
            buffer,
            rng,
            counters: SacCounters::default(),
            target_entropy,
            workspace,
            index_scratch: Vec::new(),
            noise_scratch: Vec::new(),
            obs_scratch: Vec::new(),
        })
    }

    /// The configuration.
    pub fn config(&self) -> &SacConfig {
        &self.config
    }

    /// Observation dimension.
    pub fn observation_dim(&self) -> usize {
        self.obs_dim
    }

    /// The libtorch device in use.
    pub fn device(&self) -> Device {
        self.device
    }

    /// Progress counters.
    pub fn counters(&self) -> SacCounters {
        self.counters
    }

    /// The replay buffer.
    pub fn replay_buffer(&self) -> &ReplayBuffer {
        &self.buffer
    }

    /// The stored transitions as host floats, row-major in the layout of
    /// [`crate::replay_buffer::Columns`] (oldest first until the buffer wraps).
    pub fn replay_buffer_rows(&self) -> Vec<f32> {
        self.buffer.export().0
    }

    /// The current temperature `alpha`.
    pub fn alpha(&self) -> f64 {
        self.log_alpha.exp().double_value(&[0])
    }

    /// All trainable parameters, flat: `[critic 0 and 1 | actor | log alpha]`
    /// (per layer: weights `[in, out]` row-major, then biases; the critics'
    /// layers stacked).
    pub fn parameters(&self) -> Vec<f32> {
        host(&self.params)
    }

    /// The target critics' parameters, laid out like the critic part of
    /// [`Sac::parameters`].
    pub fn target_parameters(&self) -> Vec<f32> {
        host(&self.target)
    }

    /// Chooses an action, or reports a wrong observation length.
    fn choose_action(&mut self, observation: &[f64], explore: bool) -> Result<Vec<f64>> {
        Error::check_dim("SAC observation", self.obs_dim, observation.len())?;
        if explore && self.counters.env_transitions < self.config.learning_starts as u64 {
            return Ok((0..self.action_dim)
                .map(|_| self.rng.random_range(-1.0..=1.0))
                .collect());
        }
        self.obs_scratch.clear();
        self.obs_scratch
            .extend(observation.iter().map(|&x| x as f32));
        let x = Tensor::from_slice(&self.obs_scratch)
            .view([1, self.obs_dim as i64])
            .to_device(self.device);
        let out = networks::forward(&self.actor, &x);
        let da = self.action_dim as i64;
        let action = if explore {
            squashed_gaussian::fill_noise(
                &mut self.rng,
                1,
                self.action_dim,
                &mut self.noise_scratch,
            );
            let noise = Tensor::from_slice(&self.noise_scratch)
                .view([1, da + 1])
                .to_device(self.device);
            let (lo, hi) = (self.config.log_std_min, self.config.log_std_max);
            squashed_gaussian::sample(&out, &noise, da, lo, hi).action
        } else {
            out.narrow(1, 0, da).tanh()
        };
        Ok(host(&action).into_iter().map(f64::from).collect())
    }

    /// Stores a transition, or reports what is wrong with it.
    fn store(&mut self, t: &Transition) -> Result<()> {
        self.buffer.push(
            &t.observation,
            &t.action,
            t.reward,
            &t.next_observation,
            t.terminated,
            t.duration,
            self.config.discount(),
        )?;
        self.counters.env_transitions += 1;
        if self.counters.env_transitions > self.config.learning_starts as u64 {
            self.counters.pending_updates += self.config.updates_per_step;
        }
        Ok(())
    }

    /// Runs `n` gradient updates now, whatever the schedule (the replay
    /// buffer must not be empty); returns the metrics of the last one.
    pub fn train_steps(&mut self, n: usize) -> Result<Option<Metrics>> {
        if self.buffer.is_empty() {
            return Err(Error::InvalidInput(
                "SAC: cannot train on an empty replay buffer".into(),
            ));
        }
        let mut last = None;
        for i in 0..n {
            let batch = self.sample_minibatch();
            let stats = self.compute_gradients(&batch, i + 1 == n);
            self.apply_gradients();
            last = stats;
        }
        match last {
            None => Ok(None),
            Some(stats) => {
                let values = host(&stats.values);
                let metrics: Metrics = STAT_NAMES
                    .iter()
                    .zip(values)
                    .map(|(k, v)| (k.to_string(), f64::from(v)))
                    .collect();
                if metrics.values().any(|v| !v.is_finite()) {
                    return Err(Error::Backend(format!("SAC update diverged: {metrics:?}")));
                }
                Ok(Some(metrics))
            }
        }
    }

    /// Draws a minibatch: `B` indices uniformly with replacement and the
    /// policy noise, both from the agent's seeded generator, uploaded once.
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
        Minibatch {
            rows: self.buffer.gather(&indices),
            noise,
        }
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
        let b = self.config.batch_size as i64;
        let (ds, da) = (self.obs_dim as i64, self.action_dim as i64);
        let cols = self.buffer.columns();
        let rows = &batch.rows;
        let obs = rows.narrow(1, cols.observation, ds);
        let obs_action = rows.narrow(1, cols.observation, ds + da);
        let reward = rows.narrow(1, cols.reward, 1);
        let discount = rows.narrow(1, cols.discount, 1);
        let next_obs = rows.narrow(1, cols.next_observation, ds);
        let ws = &mut self.workspace;

        // Actor on s and s' in one pass: a~ ~ pi(.|s), a' ~ pi(.|s').
        let _ = Tensor::cat_out(&ws.actor.inputs[0], &[&obs, &next_obs], 0);
        ws.actor.forward(&self.actor);
        let (lo, hi) = (self.config.log_std_min, self.config.log_std_max);
        let policy = squashed_gaussian::sample(&ws.actor.out, &batch.noise, da, lo, hi);
        let (pi, next) = (policy.head(b), policy.tail(b));
        let alpha = self.log_alpha.exp();

        // Critic target (the target critics get no gradient).
        let y = critic_target(
            &self.target_critics,
            &mut ws.targets,
            &reward,
            &discount,
            &next_obs,
            &next,
            &alpha,
            self.config.reward_scale,
        );

        // Twin critics on (s, a) and (s, a~) in one pass each.
        let input = &ws.critics[0].inputs[0];
        input.narrow(0, 0, b).copy_(&obs_action);
        let _ = Tensor::cat_out(&input.narrow(0, b, b), &[&obs, &pi.action], 1);
        for (acts, layers) in ws.critics.iter_mut().zip(&self.critics) {
            acts.forward(layers);
        }
        let q = [0, 1].map(|c| &ws.critics[c].out);
        let q_data = q.map(|q| q.narrow(0, 0, b));
        let q_pi = q.map(|q| q.narrow(0, b, b));

        // dJ_Q/dQ_i(s, a) = (Q_i - y) / B on every (s, a) row; dJ_pi/dQ_i(s,
        // a~) = -1/B on the (s, a~) rows where critic i is the smaller one
        // (critic 0 on ties) and 0 on the others, so each critic's backward
        // pass runs on the (s, a) rows (its weight gradients) and only its
        // own (s, a~) rows (its part of dJ_pi/da~, through the action
        // columns of its first layer).
        let inv_b = 1.0 / b as f64;
        let td = q_data.each_ref().map(|q| q - &y);
        let first_is_min = q_pi[0].le_tensor(&q_pi[1]).view([-1]);
        let smaller = [&first_is_min, &first_is_min.logical_not()].map(|m| m.nonzero().view([-1]));
        for c in 0..2 {
            let rows = &smaller[c];
            let n = rows.size()[0];
            ws.critics[c].keep_rows(b, rows);
            let d_q_pi = Tensor::full([n, 1], -inv_b, (Kind::Float, self.device));
            let dq = Tensor::cat(&[&td[c] * inv_b, d_q_pi], 0);
            let dz = networks::backward(
                &self.critics[c],
                &self.critic_grads[c],
                &ws.critics[c],
                &dq,
                &ws.critic_backward,
                b + n,
                b,
            );
            let w_action = self.critics[c][0].w.narrow(0, ds, da).tr();
            let d_action = dz.narrow(0, b, n).mm(&w_action);
            let _ = ws.d_action.index_copy_(0, rows, &d_action);
        }

        // Actor: through a~ = tanh(u) and the alpha log pi term.
        let d_log_prob = &alpha * inv_b;
        let d_out = pi.backward(&ws.d_action, &d_log_prob);
        let _ = networks::backward(
            &self.actor,
            &self.actor_grad,
            &ws.actor,
            &d_out,
            &ws.actor_backward,
            b,
            b,
        );

        // Temperature.
        let mean_log_prob = pi.log_prob.mean(Kind::Float);
        if self.config.learn_alpha {
            self.log_alpha_grad
                .copy_(&(-(&mean_log_prob + self.target_entropy)).view([1]));
        } else {
            let _ = self.log_alpha_grad.zero_();
        }

        with_stats.then(|| {
            let min_q_pi = q_pi[0].minimum(&q_pi[1]);
            let critic_loss =
                (td[0].square().mean(Kind::Float) + td[1].square().mean(Kind::Float)) * 0.5;
            let actor_loss = (&alpha * &pi.log_prob - &min_q_pi).mean(Kind::Float);
            let alpha_loss =
                -(&self.log_alpha * (&mean_log_prob + self.target_entropy)).sum(Kind::Float);
            let values = Tensor::stack(
                &[
                    critic_loss.view([1]),
                    actor_loss.view([1]),
                    alpha_loss.view([1]),
                    alpha.view([1]),
                    (-&mean_log_prob).view([1]),
                    ((q_data[0].mean(Kind::Float) + q_data[1].mean(Kind::Float)) * 0.5).view([1]),
                ],
                0,
            );
            UpdateStats { values }
        })
    }

    /// One Adam step on all parameters, then the Polyak update of the target
    /// critics.
    pub(crate) fn apply_gradients(&mut self) {
        self.adam.step(&mut self.params, &self.grads);
        let _ = self.target.lerp_(
            &self.params.narrow(0, 0, self.critic_numel as i64),
            self.config.tau,
        );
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
}

/// The critic target `y = scale r + (1 - terminated) gamma^H (min_i
/// Q'_i(s', a') - alpha log pi(a'|s'))`, `[n, 1]`, with `discount = (1 -
/// terminated) gamma^H` precomputed per transition; `targets` are the target
/// critics' buffers for the `n` rows (one shared input).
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
    let q_next = targets[0].out.minimum(&targets[1].out);
    let soft_value = q_next - alpha * &next.log_prob;
    reward * reward_scale + discount * soft_value
}

/// A tensor's values as host floats.
pub(crate) fn host(t: &Tensor) -> Vec<f32> {
    Vec::<f32>::try_from(
        t.to_device(Device::Cpu)
            .to_kind(Kind::Float)
            .contiguous()
            .view([-1]),
    )
    .expect("float tensor")
}

impl Agent for Sac {
    fn name(&self) -> &str {
        "sac"
    }

    fn action_dim(&self) -> usize {
        self.action_dim
    }

    fn act(&mut self, observation: &[f64], explore: bool) -> Result<Vec<f64>> {
        self.choose_action(observation, explore)
    }

    fn observe(&mut self, transition: Transition) -> Result<()> {
        self.store(&transition)
    }

    fn update(&mut self) -> Result<Option<Metrics>> {
        let due = self.counters.pending_updates.floor();
        if due < 1.0 || self.buffer.is_empty() {
            return Ok(None);
        }
        self.counters.pending_updates -= due;
        self.train_steps(due as usize)
    }

    fn save(&self, dir: &Path) -> Result<()> {
        crate::checkpoint::save(self, dir)
    }

    fn load(&mut self, dir: &Path) -> Result<()> {
        crate::checkpoint::load(self, dir)
    }

    fn save_policy(&self, dir: &Path) -> Result<()> {
        crate::checkpoint::save_policy(self, dir)
    }

    fn load_policy(&mut self, dir: &Path) -> Result<()> {
        crate::checkpoint::load_policy(self, dir)
    }
}
