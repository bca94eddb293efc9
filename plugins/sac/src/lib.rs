//! # waymaker-sac
//!
//! Soft Actor-Critic (Haarnoja et al. 2018, with the learned temperature of
//! "Soft Actor-Critic Algorithms and Applications") on libtorch through
//! [`tch`], for waymaker's semi-MDP transitions.
//!
//! The update, per minibatch of `B` transitions `(s, a, r, s', terminated, H)`:
//!
//! 1. sample `a~ ~ pi(.|s)` and `a' ~ pi(.|s')` from the tanh-squashed
//!    Gaussian actor (log-std clamped to `[log_std_min, log_std_max]`,
//!    MoPA-RL's `[-10, 2]` by default; Stable-Baselines3 uses `[-20, 2]`);
//! 2. critic target `y = reward_scale r + (1 - terminated) gamma^H (min_i
//!    Q'_i(s', a') - alpha log pi(a'|s'))` with each transition's own
//!    duration `H`; a truncated transition still bootstraps;
//! 3. losses `J_Q = 1/2 sum_i mean (Q_i(s, a) - y)^2`,
//!    `J_pi = mean(alpha log pi(a~|s) - min_i Q_i(s, a~))`,
//!    `J_alpha = -mean(log alpha (log pi(a~|s) + H_target))`,
//!    `H_target = -dim(A)`;
//! 4. one Adam step on all parameters (each loss moves only its own: critic,
//!    actor, `log alpha`), then Polyak averaging of the target critics with
//!    `tau`.
//!
//! All three losses are evaluated at the same parameters, as in MoPA-RL's
//! and the original softlearning implementation (Stable-Baselines3 instead
//! steps the critics before evaluating the actor loss).
//!
//! Speed comes from hand-written forward and backward passes over weights
//! that live in one flat buffer (every gradient is tested against libtorch
//! autograd, see [`Sac::gradient_check`] and [`reference`]): the actor runs
//! once on `[s; s']`, each critic once on `[(s, a); (s, a~)]`, no critic
//! weight gradient is computed for the actor loss, the actor-loss gradient
//! goes back only through the smaller critic of each row, activations live
//! in preallocated buffers, and one fused Adam step covers every parameter.
//! On the CPU with `num_threads >= 2` the update's independent halves (the
//! actor on `s` and on `s'`, critic 0 and critic 1, a layer's weight and
//! input gradients, the critics' and the actor's Adam steps) run side by
//! side on a second thread, with the same result bit for bit.
//!
//! ```no_run
//! use waymaker::{Agent, AgentConfig, AgentContext};
//! let config: Box<dyn AgentConfig> = toml::from_str("type = \"sac\"\nlearning_starts = 1000").unwrap();
//! let context = AgentContext { observation_dim: 4, action_dim: 2, gamma: 0.99, seed: 7 };
//! let mut agent = config.build(&context).unwrap();
//! let action = agent.act(&[0.0, 0.0, 0.5, 0.5], true).unwrap();
//! assert_eq!(action.len(), 2);
//! ```
#![warn(missing_docs)]

mod adam;
pub mod checkpoint;
mod config;
mod networks;
pub mod observation_normalizer;
pub mod reference;
pub mod replay_buffer;
mod sac;
pub mod squashed_gaussian;

pub use config::{DeviceChoice, SacConfig};
pub use networks::flops_per_update;
pub use observation_normalizer::ObservationNormalizer;
pub use replay_buffer::ReplayBuffer;
pub use sac::{Sac, SacCounters};
