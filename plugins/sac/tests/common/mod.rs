//! Shared helpers of the integration tests.
#![allow(dead_code)]

use rand::{Rng, SeedableRng};
use waymaker::{Agent, SeededRng, Transition};
use waymaker_sac::{Sac, SacConfig};

/// A small agent on the CPU with `n` random transitions stored.
pub fn small_agent(config: SacConfig, obs: usize, act: usize, n: usize, seed: u64) -> Sac {
    let mut sac = Sac::new(config, obs, act, seed).unwrap();
    let mut rng = SeededRng::seed_from_u64(seed + 100);
    for k in 0..n {
        sac.observe(random_transition(&mut rng, obs, act, k))
            .unwrap();
    }
    sac
}

/// A random transition; every 7th is terminal, durations cycle 1..=4.
pub fn random_transition(rng: &mut SeededRng, obs: usize, act: usize, k: usize) -> Transition {
    let mut v = |n: usize| -> Vec<f64> { (0..n).map(|_| rng.random_range(-1.0..1.0)).collect() };
    Transition {
        observation: v(obs),
        action: v(act),
        reward: v(1)[0],
        next_observation: v(obs),
        terminated: k % 7 == 3,
        truncated: k % 11 == 5,
        duration: 1 + k % 4,
    }
}

/// A config with tiny networks.
pub fn tiny_config() -> SacConfig {
    SacConfig {
        actor_hidden: vec![16, 8],
        critic_hidden: vec![12, 10],
        batch_size: 32,
        buffer_size: 1000,
        learning_starts: 0,
        num_threads: Some(1),
        ..SacConfig::default()
    }
}
