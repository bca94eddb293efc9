//! A straightforward autograd implementation of the same SAC update, written
//! the way Stable-Baselines3 or CleanRL would write it: one MLP call per
//! critic, autograd for every gradient, a per-tensor Adam loop. It is the
//! oracle the hand-written gradients are tested against and the in-process
//! baseline of `waymaker bench sac` (the `waymaker-bench` crate).

use tch::{Kind, Tensor};

use crate::replay_buffer::Columns;
use crate::sac::{host, Minibatch};
use crate::squashed_gaussian::{self, fill_noise};
use crate::Sac;

type Layer = (Tensor, Tensor);

/// The naive SAC learner: its own copies of the agent's parameters as
/// autograd leaves, one per weight and bias.
pub struct NaiveSac {
    critic: Vec<Layer>,
    actor: Vec<Layer>,
    log_alpha: Tensor,
    target: Vec<Layer>,
    m: Vec<Tensor>,
    v: Vec<Tensor>,
    step: i32,
    columns: Columns,
    rows: Tensor,
    obs_dim: i64,
    action_dim: i64,
    batch: i64,
    gamma_scale: (f64, f64),
    log_std: (f64, f64),
    lr: (f64, f64, f64),
    adam: (f64, f64, f64),
    tau: f64,
    target_entropy: f64,
    learn_alpha: bool,
    rng: waymaker::SeededRng,
    noise: Vec<f32>,
}

fn leaves(layers: &[crate::networks::Linear]) -> Vec<Layer> {
    layers
        .iter()
        .map(|l| {
            (
                l.w.detach().copy().set_requires_grad(true),
                l.b.detach().copy().set_requires_grad(true),
            )
        })
        .collect()
}

impl NaiveSac {
    /// A copy of `sac`'s parameters, target critics and replay buffer.
    pub fn from_agent(sac: &Sac) -> Self {
        let critic = leaves(&sac.critic);
        let actor = leaves(&sac.actor);
        let log_alpha = sac.log_alpha.detach().copy().set_requires_grad(true);
        let target = crate::networks::layer_views(
            &sac.target.copy(),
            0,
            &crate::networks::critic_dims(sac.obs_dim, sac.action_dim, &sac.config.critic_hidden),
            2,
        );
        let target = target.into_iter().map(|l| (l.w, l.b)).collect();
        let all: Vec<&Tensor> = critic
            .iter()
            .chain(&actor)
            .flat_map(|(w, b)| [w, b])
            .chain([&log_alpha])
            .collect();
        let m = all.iter().map(|t| t.zeros_like()).collect();
        let v = all.iter().map(|t| t.zeros_like()).collect();
        let c = &sac.config;
        let (rows_host, _) = sac.buffer.export();
        let columns = sac.buffer.columns();
        let rows = Tensor::from_slice(&rows_host)
            .view([sac.buffer.len() as i64, columns.width])
            .to_device(sac.device);
        Self {
            critic,
            actor,
            log_alpha,
            target,
            m,
            v,
            step: 0,
            columns,
            rows,
            obs_dim: sac.obs_dim as i64,
            action_dim: sac.action_dim as i64,
            batch: c.batch_size as i64,
            gamma_scale: (c.discount(), c.reward_scale),
            log_std: (c.log_std_min, c.log_std_max),
            lr: (c.critic_lr, c.actor_lr, c.alpha_lr),
            adam: (c.adam_beta1, c.adam_beta2, c.adam_eps),
            tau: c.tau,
            target_entropy: c.target_entropy_for(sac.action_dim),
            learn_alpha: c.learn_alpha,
            rng: sac.rng.clone(),
            noise: Vec::new(),
        }
    }

    fn critic_q(layers: &[Layer], c: i64, x: &Tensor) -> Tensor {
        let mut h = x.shallow_clone();
        for (k, (w, b)) in layers.iter().enumerate() {
            h = h.mm(&w.get(c)) + b.get(c);
            if k + 1 < layers.len() {
                h = h.relu();
            }
        }
        h
    }

    fn actor_out(&self, x: &Tensor) -> Tensor {
        let mut h = x.shallow_clone();
        for (k, (w, b)) in self.actor.iter().enumerate() {
            h = h.mm(w) + b;
            if k + 1 < self.actor.len() {
                h = h.relu();
            }
        }
        h
    }

    /// The three SAC losses at the current parameters: critic, actor, alpha.
    fn losses(&self, rows: &Tensor, noise: &Tensor) -> (Tensor, Tensor, Tensor) {
        let (b, ds, da) = (self.batch, self.obs_dim, self.action_dim);
        let cols = self.columns;
        let obs = rows.narrow(1, cols.observation, ds);
        let obs_action = rows.narrow(1, cols.observation, ds + da);
        let reward = rows.narrow(1, cols.reward, 1);
        let discount = rows.narrow(1, cols.discount, 1);
        let next_obs = rows.narrow(1, cols.next_observation, ds);
        let (lo, hi) = self.log_std;
        let y = tch::no_grad(|| {
            let next = squashed_gaussian::sample(
                &self.actor_out(&next_obs),
                &noise.narrow(0, b, b),
                da,
                lo,
                hi,
            );
            let x = Tensor::cat(&[&next_obs, &next.action], 1);
            let q =
                Self::critic_q(&self.target, 0, &x).minimum(&Self::critic_q(&self.target, 1, &x));
            let alpha = self.log_alpha.exp();
            &reward * self.gamma_scale.1 + &discount * (q - alpha * &next.log_prob)
        });
        let q1 = Self::critic_q(&self.critic, 0, &obs_action);
        let q2 = Self::critic_q(&self.critic, 1, &obs_action);
        let critic_loss =
            0.5 * ((&q1 - &y).square().mean(Kind::Float) + (&q2 - &y).square().mean(Kind::Float));
        let pi =
            squashed_gaussian::sample(&self.actor_out(&obs), &noise.narrow(0, 0, b), da, lo, hi);
        let x_pi = Tensor::cat(&[&obs, &pi.action], 1);
        let q_pi =
            Self::critic_q(&self.critic, 0, &x_pi).minimum(&Self::critic_q(&self.critic, 1, &x_pi));
        let alpha = self.log_alpha.exp().detach();
        let actor_loss = (alpha * &pi.log_prob - q_pi).mean(Kind::Float);
        let alpha_loss =
            -(&self.log_alpha * (pi.log_prob.detach() + self.target_entropy)).mean(Kind::Float);
        (critic_loss, actor_loss, alpha_loss)
    }

    /// Autograd gradients of the critic loss (critic parameters), the actor
    /// loss (actor parameters) and the alpha loss (`log alpha`), flattened in
    /// the agent's parameter layout.
    fn gradients(&self, rows: &Tensor, noise: &Tensor) -> Vec<Tensor> {
        let (critic_loss, actor_loss, alpha_loss) = self.losses(rows, noise);
        let flat = |l: &[Layer]| -> Vec<Tensor> {
            l.iter()
                .flat_map(|(w, b)| [w.shallow_clone(), b.shallow_clone()])
                .collect()
        };
        let mut grads = Tensor::run_backward(&[critic_loss], &flat(&self.critic), true, false);
        grads.extend(Tensor::run_backward(
            &[actor_loss],
            &flat(&self.actor),
            true,
            false,
        ));
        if self.learn_alpha {
            grads.extend(Tensor::run_backward(
                &[alpha_loss],
                &[&self.log_alpha],
                false,
                false,
            ));
        } else {
            grads.push(self.log_alpha.zeros_like());
        }
        grads
    }

    /// One full naive update: sample, losses, autograd, per-tensor Adam, Polyak.
    pub fn update(&mut self) {
        let b = self.batch as usize;
        let len = self.rows.size()[0];
        let idx = Tensor::randint(len, [self.batch], (Kind::Int64, self.rows.device()));
        fill_noise(
            &mut self.rng,
            2 * b,
            self.action_dim as usize,
            &mut self.noise,
        );
        let noise = Tensor::from_slice(&self.noise)
            .view([2 * self.batch, self.action_dim + 1])
            .to_device(self.rows.device());
        let rows = self.rows.index_select(0, &idx);
        let grads = self.gradients(&rows, &noise);
        self.step += 1;
        let (b1, b2, eps) = self.adam;
        let (bias1, bias2) = (1.0 - b1.powi(self.step), 1.0 - b2.powi(self.step));
        let n_critic = 2 * self.critic.len();
        let n_actor = 2 * self.actor.len();
        let mut params: Vec<Tensor> = self
            .critic
            .iter()
            .chain(&self.actor)
            .flat_map(|(w, b)| [w.shallow_clone(), b.shallow_clone()])
            .collect();
        params.push(self.log_alpha.shallow_clone());
        tch::no_grad(|| {
            for (k, (p, g)) in params.iter_mut().zip(&grads).enumerate() {
                let lr = if k < n_critic {
                    self.lr.0
                } else if k < n_critic + n_actor {
                    self.lr.1
                } else {
                    self.lr.2
                };
                let _ = self.m[k].lerp_(g, 1.0 - b1);
                let _ = self.v[k].lerp_(&g.square(), 1.0 - b2);
                let denom = self.v[k].sqrt() / bias2.sqrt() + eps;
                let _ = p.g_sub_(&(&self.m[k] / denom * (lr / bias1)));
            }
            for ((tw, tb), (w, b)) in self.target.iter_mut().zip(&self.critic) {
                let _ = tw.lerp_(w, self.tau);
                let _ = tb.lerp_(b, self.tau);
            }
        });
    }
}

/// Autograd gradients for the agent's current parameters and `batch`, in
/// the layout of [`Sac::parameters`].
pub(crate) fn autograd_gradients(sac: &Sac, batch: &Minibatch) -> Vec<f32> {
    let naive = NaiveSac::from_agent(sac);
    let grads = naive.gradients(&batch.rows, &batch.noise);
    let flat = Tensor::cat(
        &grads.iter().map(|g| g.reshape([-1])).collect::<Vec<_>>(),
        0,
    );
    host(&flat)
}

impl Sac {
    /// Checks the hand-written gradients against libtorch autograd on one
    /// minibatch drawn from the replay buffer: returns `(manual, autograd)`
    /// flat gradients in the layout of [`Sac::parameters`]. Parameters are
    /// not changed (the generator advances).
    pub fn gradient_check(&mut self) -> (Vec<f32>, Vec<f32>) {
        let batch = self.sample_minibatch();
        let _ = self.compute_gradients(&batch, false);
        (self.gradients(), autograd_gradients(self, &batch))
    }
}
