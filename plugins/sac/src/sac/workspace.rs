//! The preallocated buffers of one SAC update and the tensor handles its
//! second thread works on.

use tch::{Kind, Tensor};

use crate::networks::{self, Activations, Linear};

/// Preallocated buffers of one update for the configured batch size `B`,
/// so that an update allocates no large tensor (on the CPU, freeing and
/// re-faulting large activations cost more than the elementwise work).
pub(super) struct Workspace {
    /// The actor on `[s; s']` (`2B` rows).
    pub(super) actor: Activations,
    /// The same buffers as `actor`, rows `0..B` (`s`) and `B..2B` (`s'`).
    pub(super) actor_halves: [Activations; 2],
    /// Critic 0 and critic 1 on `[(s, a); (s, a~)]` (`2B` rows, one input).
    pub(super) critics: [Activations; 2],
    /// Target critics 0 and 1 on `(s', a')` (`B` rows, one input).
    pub(super) targets: [Activations; 2],
    /// Backward-pass buffers of each critic (`2B` rows; the actor's are the
    /// second side's).
    pub(super) critic_backward: [Vec<Tensor>; 2],
    /// `dJ_pi / d a~` summed over both critics, `[B, action_dim]`.
    pub(super) d_action: Tensor,
    /// What the second side of an update's `join` works on.
    pub(super) second: SecondSide,
}

/// Handles, to the same storage as the workspace's and the agent's, that
/// the second side of an update's `join` uses (a tensor handle belongs to one
/// thread at a time, so each side has its own).
pub(super) struct SecondSide {
    /// The actor's layers.
    pub(super) actor: Vec<Linear>,
    /// The actor's layer inputs on `s` (rows `0..B`).
    pub(super) actor_inputs: Vec<Tensor>,
    /// The actor's backward-pass buffers (`B` rows).
    pub(super) actor_backward: Vec<Tensor>,
    /// `dJ_pi / d a~`.
    pub(super) d_action: Tensor,
    /// The target critics, and the critic part of the parameters.
    pub(super) target: Tensor,
    pub(super) critic_params: Tensor,
}

impl Workspace {
    /// Buffers for an actor with layers `actor` and widths `actor_dims`,
    /// critics of widths `critic_dims`, and the Polyak update of `target`
    /// toward `critic_params`.
    pub(super) fn new(
        actor: &[Linear],
        actor_dims: &[usize],
        critic_dims: &[usize],
        batch: usize,
        target: &Tensor,
        critic_params: &Tensor,
    ) -> Self {
        let device = target.device();
        let b = batch as i64;
        let empty =
            |rows: i64, cols: usize| Tensor::empty([rows, cols as i64], (Kind::Float, device));
        let actor_input = empty(2 * b, actor_dims[0]);
        let critic_input = empty(2 * b, critic_dims[0]);
        let target_input = empty(b, critic_dims[0]);
        let actor_acts = Activations::new(&actor_input, actor_dims);
        let actor_halves = [0, b].map(|start| actor_acts.rows(start, b));
        let d_action = empty(b, *actor_dims.last().expect("actor output") / 2);
        let second = SecondSide {
            actor: actor.iter().map(Linear::shallow_clone).collect(),
            actor_inputs: actor_halves[0]
                .inputs
                .iter()
                .map(Tensor::shallow_clone)
                .collect(),
            actor_backward: networks::backward_buffers(actor_dims, b, device),
            d_action: d_action.shallow_clone(),
            target: target.shallow_clone(),
            critic_params: critic_params.shallow_clone(),
        };
        Self {
            actor: actor_acts,
            actor_halves,
            critics: [0, 1].map(|_| Activations::new(&critic_input, critic_dims)),
            targets: [0, 1].map(|_| Activations::new(&target_input, critic_dims)),
            critic_backward: [0, 1].map(|_| networks::backward_buffers(critic_dims, 2 * b, device)),
            d_action,
            second,
        }
    }
}
