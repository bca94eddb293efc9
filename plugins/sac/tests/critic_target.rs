//! The semi-MDP critic target, recomputed by hand from the parameters.

mod common;

use common::{small_agent, tiny_config};
use waymaker::Transition;
use waymaker_sac::{Sac, SacConfig};

/// Evaluates an MLP stored in the agent's flat layout (`copies` = 2 for the
/// stacked critics, returning critic `which`).
fn mlp(
    params: &[f32],
    offset: &mut usize,
    dims: &[usize],
    copies: usize,
    which: usize,
    x: &[f64],
) -> Vec<f64> {
    let mut h = x.to_vec();
    for (k, w) in dims.windows(2).enumerate() {
        let (i, o) = (w[0], w[1]);
        let wbase = *offset + which * i * o;
        let bbase = *offset + copies * i * o + which * o;
        let mut z: Vec<f64> = (0..o).map(|c| f64::from(params[bbase + c])).collect();
        for (r, hr) in h.iter().enumerate() {
            for (c, zc) in z.iter_mut().enumerate() {
                *zc += hr * f64::from(params[wbase + r * o + c]);
            }
        }
        if k + 2 < dims.len() {
            z.iter_mut().for_each(|v| *v = v.max(0.0));
        }
        h = z;
        *offset += copies * (i * o + o);
    }
    h
}

fn by_hand(sac: &Sac, t: &Transition, eps: &[f64], cfg: &SacConfig) -> f64 {
    let (obs, act) = (3, 2);
    let p = sac.parameters();
    let target = sac.target_parameters();
    let cdims = [obs + act, cfg.critic_hidden[0], 1];
    let adims = [obs, cfg.actor_hidden[0], 2 * act];
    let critic_len = 2 * ((obs + act) * cdims[1] + cdims[1] + cdims[1] + 1);
    let mut off = critic_len;
    let out = mlp(&p, &mut off, &adims, 1, 0, &t.next_observation);
    let alpha = f64::from(p[p.len() - 1]).exp();
    let mut a = vec![0.0; act];
    let mut log_prob = 0.0;
    for j in 0..act {
        let ls = out[act + j].clamp(cfg.log_std_min, cfg.log_std_max);
        let u = out[j] + ls.exp() * eps[j];
        a[j] = u.tanh();
        // the textbook density: Gaussian minus log(1 - tanh^2)
        log_prob += -0.5 * eps[j] * eps[j]
            - ls
            - 0.5 * (2.0 * std::f64::consts::PI).ln()
            - (1.0 - a[j] * a[j]).ln();
    }
    let x: Vec<f64> = t.next_observation.iter().chain(&a).cloned().collect();
    let q = |which| {
        let mut off = 0;
        mlp(&target, &mut off, &cdims, 2, which, &x)[0]
    };
    let min_q = q(0).min(q(1));
    let bootstrap = if t.terminated {
        0.0
    } else {
        cfg.discount().powi(t.duration as i32)
    };
    cfg.reward_scale * t.reward + bootstrap * (min_q - alpha * log_prob)
}

#[test]
fn semi_mdp_target_matches_hand_computation() {
    let cfg = SacConfig {
        actor_hidden: vec![7],
        critic_hidden: vec![6],
        gamma: Some(0.9),
        reward_scale: 2.0,
        initial_alpha: 0.5,
        batch_size: 16,
        ..tiny_config()
    };
    let mut sac = small_agent(cfg.clone(), 3, 2, 100, 4);
    // Train a little so that target critics, critics and alpha all differ.
    sac.train_steps(30).unwrap();
    assert_ne!(
        sac.target_parameters(),
        sac.parameters()[..sac.target_parameters().len()].to_vec()
    );
    let mk = |reward: f64, terminated: bool, truncated: bool, duration: usize, s: f64| Transition {
        observation: vec![0.0; 3],
        action: vec![0.0; 2],
        reward,
        next_observation: vec![s, -0.5 * s, 0.25],
        terminated,
        truncated,
        duration,
    };
    let batch = vec![
        mk(0.3, false, false, 1, 0.2),
        mk(-1.2, false, true, 3, -0.7), // truncated: still bootstraps, with gamma^3
        mk(0.8, true, false, 5, 0.9),   // terminal: no bootstrap
        mk(-0.1, false, false, 7, 0.4),
    ];
    let noise = [0.3, -1.1, 0.0, 0.7, -2.0, 1.5, 0.9, 0.1];
    let y = sac.critic_targets(&batch, &noise).unwrap();
    for (k, t) in batch.iter().enumerate() {
        let expected = by_hand(&sac, t, &noise[2 * k..2 * k + 2], &cfg);
        assert!(
            (y[k] - expected).abs() < 1e-4 * (1.0 + expected.abs()),
            "transition {k}: target {} vs by hand {expected}",
            y[k]
        );
    }
    // H matters: the same transition with H = 1 gives a different target.
    let mut short = batch[1].clone();
    short.duration = 1;
    let y_short = sac.critic_targets(&[short], &noise[2..4]).unwrap();
    assert!((y_short[0] - y[1]).abs() > 1e-3);
    // terminal: exactly the scaled reward
    assert!((y[2] - 2.0 * 0.8).abs() < 1e-6);
}
