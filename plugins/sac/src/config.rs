//! [`SacConfig`]: every SAC hyperparameter, with the paper's names and
//! defaults, selectable in TOML as `type = "sac"`.

use serde::{Deserialize, Serialize};
use waymaker::error::require_positive;
use waymaker::{Agent, AgentConfig, AgentContext, Error, Result};

/// Where the networks and the replay buffer live.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum DeviceChoice {
    /// The CPU (the default: SAC's small MLPs are fast there, and results are
    /// reproducible).
    #[default]
    Cpu,
    /// The first CUDA device; an error when none is available.
    Cuda,
    /// CUDA when available, the CPU otherwise.
    Auto,
}

impl DeviceChoice {
    /// The libtorch device this choice resolves to on this machine.
    pub fn resolve(self) -> Result<tch::Device> {
        match self {
            DeviceChoice::Cpu => Ok(tch::Device::Cpu),
            DeviceChoice::Cuda if tch::Cuda::is_available() => Ok(tch::Device::Cuda(0)),
            DeviceChoice::Cuda => Err(Error::config(
                "<config>",
                "agent.device",
                "\"cuda\" was asked for but libtorch reports no CUDA device; use \"cpu\" or \"auto\"",
            )),
            DeviceChoice::Auto => Ok(tch::Device::cuda_if_available()),
        }
    }
}

/// Soft Actor-Critic with a learned temperature (Haarnoja et al. 2018,
/// "Soft Actor-Critic Algorithms and Applications"), with semi-MDP targets
/// `y = r + (1 - terminated) gamma^H (min Q'(s', a') - alpha log pi(a'|s'))`.
///
/// Defaults are those of SAC and MoPA-RL. In TOML (`no_run`: doctest
/// binaries do not get libtorch's rpath; `tests/config.rs` runs this):
///
/// ```no_run
/// # waymaker_sac::SacConfig::default(); // links the typetag registration
/// let cfg: Box<dyn waymaker::AgentConfig> = toml::from_str(r#"
///     type = "sac"
///     batch_size = 128
///     actor_hidden = [64, 64]
/// "#).unwrap();
/// # let _ = cfg;
/// ```
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct SacConfig {
    /// Hidden layer widths of the actor MLP (ReLU).
    pub actor_hidden: Vec<usize>,
    /// Hidden layer widths of each of the twin critic MLPs (ReLU).
    pub critic_hidden: Vec<usize>,
    /// Adam learning rate of the actor.
    pub actor_lr: f64,
    /// Adam learning rate of the critics.
    pub critic_lr: f64,
    /// Adam learning rate of `log alpha`.
    pub alpha_lr: f64,
    /// Adam `beta1`.
    pub adam_beta1: f64,
    /// Adam `beta2`.
    pub adam_beta2: f64,
    /// Adam `epsilon`.
    pub adam_eps: f64,
    /// Minibatch size.
    pub batch_size: usize,
    /// Replay buffer capacity (transitions).
    pub buffer_size: usize,
    /// Discount per environment step; a transition of duration `H` is
    /// discounted by `gamma^H`. `None` means the semi-MDP's: built from an
    /// experiment config, the agent takes `[env] gamma` (written once there;
    /// a value given here must equal it), and [`crate::Sac::new`] on its own
    /// uses 0.99.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub gamma: Option<f64>,
    /// Polyak coefficient of the target critics (`target <- (1 - tau) target + tau critic`).
    pub tau: f64,
    /// Environment transitions taken with uniform-random actions before
    /// learning starts.
    pub learning_starts: usize,
    /// Gradient updates per stored environment transition (the update-to-data ratio).
    pub updates_per_step: f64,
    /// Initial temperature `alpha`.
    pub initial_alpha: f64,
    /// Learn `alpha` toward the target entropy (otherwise it stays fixed).
    pub learn_alpha: bool,
    /// Target entropy; `None` means `-dim(A)`.
    pub target_entropy: Option<f64>,
    /// Lower clamp of the actor's log standard deviation (MoPA-RL: -10;
    /// Stable-Baselines3 uses -20).
    pub log_std_min: f64,
    /// Upper clamp of the actor's log standard deviation.
    pub log_std_max: f64,
    /// Rewards are multiplied by this in the critic target (MoPA-RL: 0.2 with
    /// the planner, 10 for plain SAC).
    pub reward_scale: f64,
    /// Normalize what the networks see by the running mean and standard
    /// deviation of the stored observations, clipped to ±10
    /// (Stable-Baselines3's `VecNormalize`; [`crate::ObservationNormalizer`]).
    /// Off by default, as in MoPA-RL and Stable-Baselines3's SAC.
    pub normalize_observations: bool,
    /// `cpu` (default), `cuda` or `auto`.
    pub device: DeviceChoice,
    /// Threads of a gradient update on the CPU. With 2 or more, the
    /// update's independent halves run side by side on two threads (each
    /// with half of the libtorch intra-op threads), which gives the same
    /// result bit for bit as 1 thread when each half has one. `None` takes
    /// `OMP_NUM_THREADS` when it is set (libtorch's own convention; `waymaker
    /// compare` sets it for runs that share the machine), otherwise the
    /// cores up to 4 (small MLPs gain nothing from more).
    pub num_threads: Option<usize>,
}

impl Default for SacConfig {
    fn default() -> Self {
        Self {
            actor_hidden: vec![256, 256],
            critic_hidden: vec![256, 256],
            actor_lr: 3e-4,
            critic_lr: 3e-4,
            alpha_lr: 3e-4,
            adam_beta1: 0.9,
            adam_beta2: 0.999,
            adam_eps: 1e-8,
            batch_size: 256,
            buffer_size: 1_000_000,
            gamma: None,
            tau: 0.005,
            learning_starts: 10_000,
            updates_per_step: 1.0,
            initial_alpha: 1.0,
            learn_alpha: true,
            target_entropy: None,
            log_std_min: -10.0,
            log_std_max: 2.0,
            reward_scale: 1.0,
            normalize_observations: false,
            device: DeviceChoice::Cpu,
            num_threads: None,
        }
    }
}

impl SacConfig {
    /// Checks value ranges; an error names the field and what was expected.
    pub fn validate(&self) -> Result<()> {
        let bad =
            |field: &str, msg: &str| Err(Error::config("<config>", format!("agent.{field}"), msg));
        if self.actor_hidden.is_empty() || self.actor_hidden.contains(&0) {
            return bad(
                "actor_hidden",
                "expected at least one layer, every width >= 1",
            );
        }
        if self.critic_hidden.is_empty() || self.critic_hidden.contains(&0) {
            return bad(
                "critic_hidden",
                "expected at least one layer, every width >= 1",
            );
        }
        for (name, v) in [
            ("actor_lr", self.actor_lr),
            ("critic_lr", self.critic_lr),
            ("alpha_lr", self.alpha_lr),
            ("adam_eps", self.adam_eps),
            ("initial_alpha", self.initial_alpha),
        ] {
            require_positive("<config>", format!("agent.{name}"), v)?;
        }
        if !(0.0..1.0).contains(&self.adam_beta1) {
            return bad("adam_beta1", "expected 0 <= beta1 < 1");
        }
        if !(0.0..1.0).contains(&self.adam_beta2) {
            return bad("adam_beta2", "expected 0 <= beta2 < 1");
        }
        if self.batch_size == 0 {
            return bad("batch_size", "expected a value >= 1");
        }
        if self.buffer_size == 0 {
            return bad("buffer_size", "expected a value >= 1");
        }
        if !(self.discount() > 0.0 && self.discount() <= 1.0) {
            return bad("gamma", "expected 0 < gamma <= 1");
        }
        if !(self.tau > 0.0 && self.tau <= 1.0) {
            return bad("tau", "expected 0 < tau <= 1");
        }
        waymaker::error::require_non_negative(
            "<config>",
            "agent.updates_per_step",
            self.updates_per_step,
        )?;
        if let Some(h) = self.target_entropy {
            if !h.is_finite() {
                return bad("target_entropy", "expected a finite value");
            }
        }
        if !(self.log_std_min.is_finite()
            && self.log_std_max.is_finite()
            && self.log_std_min < self.log_std_max)
        {
            return bad("log_std_min", "expected finite log_std_min < log_std_max");
        }
        if !self.reward_scale.is_finite() {
            return bad("reward_scale", "expected a finite value");
        }
        if self.num_threads == Some(0) {
            return bad(
                "num_threads",
                "expected a value >= 1 (or leave it out for automatic)",
            );
        }
        if self.num_threads.is_none() {
            if let Some(Err(v)) = threads_from_env() {
                return bad(
                    "num_threads",
                    &format!(
                        "left out, so the environment variable OMP_NUM_THREADS decides, \
                         but it is {v:?}: expected an integer >= 1 (or set num_threads)"
                    ),
                );
            }
        }
        Ok(())
    }

    /// The discount per env step: `gamma`, or 0.99 when it is left to the
    /// environment and none was given.
    pub fn discount(&self) -> f64 {
        self.gamma.unwrap_or(DEFAULT_GAMMA)
    }

    /// The target entropy for an action space of `action_dim` dimensions.
    pub fn target_entropy_for(&self, action_dim: usize) -> f64 {
        self.target_entropy.unwrap_or(-(action_dim as f64))
    }

    /// The thread count this config asks for (see `num_threads`).
    pub fn threads(&self) -> usize {
        self.num_threads
            .unwrap_or_else(|| match threads_from_env() {
                Some(Ok(n)) => n,
                _ => std::thread::available_parallelism()
                    .map(|n| n.get())
                    .unwrap_or(1)
                    .min(4),
            })
    }
}

/// The discount of an agent built outside an experiment with no `gamma`.
const DEFAULT_GAMMA: f64 = 0.99;

#[typetag::serde(name = "sac")]
impl AgentConfig for SacConfig {
    fn build(&self, context: &AgentContext) -> Result<Box<dyn Agent>> {
        let config = self.for_context(context)?;
        Ok(Box::new(crate::Sac::new(
            config,
            context.observation_dim,
            context.action_dim,
            context.seed,
        )?))
    }
}

impl SacConfig {
    /// The configuration an agent for `context` is built with: `gamma` is
    /// the context's (the semi-MDP's `[env] gamma`); a `gamma` given here
    /// that differs is an error naming `agent.gamma`.
    ///
    /// ```
    /// use waymaker::AgentContext;
    /// use waymaker_sac::SacConfig;
    /// let context = AgentContext { observation_dim: 3, action_dim: 2, gamma: 0.9, seed: 0 };
    /// assert_eq!(SacConfig::default().for_context(&context).unwrap().discount(), 0.9);
    /// let other = SacConfig { gamma: Some(0.99), ..SacConfig::default() };
    /// assert!(other.for_context(&context).unwrap_err().to_string().contains("agent.gamma"));
    /// ```
    pub fn for_context(&self, context: &AgentContext) -> Result<SacConfig> {
        if let Some(g) = self.gamma {
            if g != context.gamma {
                return Err(Error::config(
                    "<config>",
                    "agent.gamma",
                    format!(
                        "gamma = {g} contradicts env.gamma = {}: the agent discounts with the \
                         semi-MDP's discount, written once in [env]; remove agent.gamma",
                        context.gamma
                    ),
                ));
            }
        }
        Ok(SacConfig {
            gamma: Some(context.gamma),
            ..self.clone()
        })
    }
}

/// `OMP_NUM_THREADS`: `None` when unset, its value when an integer >= 1,
/// else the text it holds (which `validate` reports).
fn threads_from_env() -> Option<std::result::Result<usize, String>> {
    let v = std::env::var("OMP_NUM_THREADS").ok()?;
    Some(v.trim().parse::<usize>().ok().filter(|&n| n >= 1).ok_or(v))
}
