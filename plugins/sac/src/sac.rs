//! The SAC agent: its parameters, acting and storing transitions. The
//! gradient update is in `sac/update.rs`.

mod update;
mod workspace;

use std::path::Path;
use std::sync::Arc;
use std::time::Duration;

use rand::{Rng, SeedableRng};
use serde::{Deserialize, Serialize};
use tch::{Device, Kind, Tensor};

use waymaker::{Agent, Error, Metrics, Result, SeededRng, Transition};

use crate::adam::{FlatAdam, Group};
use crate::networks::{self, Linear};
use crate::observation_normalizer::ObservationNormalizer;
use crate::replay_buffer::ReplayBuffer;
use crate::squashed_gaussian;
use crate::SacConfig;
pub(crate) use update::Minibatch;
use waymaker_threads::HelperThreads;
use workspace::Workspace;

/// How long the update's helper thread spins for its next half before it
/// sleeps. Between two hand-overs of one update the caller runs the serial
/// parts (sampling the squashed Gaussian, the target, the temperature), and
/// between two updates an env step: both outlast the threads' default
/// spin, and waking a thread that has gone to sleep costs 60–140 µs on a
/// virtual machine, more than some halves take (`docs/results.md`, "Two
/// threads on a virtual machine"). The helper holds its core for this long
/// after each half, which a run given two threads has reserved.
const UPDATE_HELPER_SPIN: Duration = Duration::from_millis(5);

/// The Adam groups of the flat parameters: the critics, the actor, `log alpha`.
pub(crate) const CRITIC_GROUP: usize = 0;
pub(crate) const ACTOR_GROUP: usize = 1;
pub(crate) const ALPHA_GROUP: usize = 2;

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
    /// The running statistics of stored observations, with
    /// `normalize_observations`.
    pub(crate) normalizer: Option<ObservationNormalizer>,
    pub(crate) rng: SeededRng,
    pub(crate) counters: SacCounters,
    target_entropy: f64,
    workspace: Workspace,
    /// The second thread of an update on the CPU with 2 or more threads.
    helper: Arc<HelperThreads>,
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
        // On the CPU with 2 or more threads, an update's independent halves
        // run side by side, each half with its share of libtorch threads.
        let threads = config.threads();
        let helpers = usize::from(device == Device::Cpu && threads >= 2);
        let helper_threads = threads / 2;
        let helper = HelperThreads::with_spin(
            helpers,
            "waymaker-sac-helper",
            UPDATE_HELPER_SPIN,
            move || tch::set_num_threads(helper_threads as i32),
        )
        .map_err(|e| Error::Backend(format!("SAC: cannot start its helper thread: {e}")))?;
        let helper = Arc::new(helper);
        let own_threads = if helper.is_empty() {
            threads
        } else {
            threads - threads / 2
        };
        tch::set_num_threads(own_threads as i32);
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
        let workspace = Workspace::new(
            &actor,
            &actor_dims,
            &critic_dims,
            config.batch_size,
            &target,
            &params.narrow(0, 0, critic_numel as i64),
        );

        let groups = vec![
            // CRITIC_GROUP, ACTOR_GROUP, ALPHA_GROUP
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
        let normalizer = config
            .normalize_observations
            .then(|| ObservationNormalizer::new(obs_dim));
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
            normalizer,
            rng,
            counters: SacCounters::default(),
            target_entropy,
            workspace,
            helper,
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

    /// The running observation statistics, with `normalize_observations`.
    pub fn observation_normalizer(&self) -> Option<&ObservationNormalizer> {
        self.normalizer.as_ref()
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

    /// How many of Adam's first and second moments are subnormal floats
    /// (nonzero, below `f32::MIN_POSITIVE`): zero for this build's updates,
    /// which flush them, and a diagnostic of older checkpoints, where they
    /// slowed every update.
    pub fn subnormal_adam_moments(&self) -> usize {
        [&self.adam.m, &self.adam.v]
            .iter()
            .flat_map(|t| host(t))
            .filter(|x| x.is_subnormal())
            .count()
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
        match &self.normalizer {
            Some(norm) => self.obs_scratch.extend(norm.normalize(observation)),
            None => self
                .obs_scratch
                .extend(observation.iter().map(|&x| x as f32)),
        }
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
        if let Some(norm) = &mut self.normalizer {
            norm.update(&t.observation);
        }
        self.counters.env_transitions += 1;
        if self.counters.env_transitions > self.config.learning_starts as u64 {
            self.counters.pending_updates += self.config.updates_per_step;
        }
        Ok(())
    }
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
