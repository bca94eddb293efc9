//! An update on two threads (its independent halves side by side) gives the
//! same parameters, bit for bit, as the same update on one thread.

mod common;

use common::{small_agent, tiny_config};
use waymaker_sac::SacConfig;

fn same_updates(config: SacConfig, obs: usize, act: usize, updates: usize) {
    let one = SacConfig {
        num_threads: Some(1),
        ..config.clone()
    };
    let two = SacConfig {
        num_threads: Some(2),
        ..config
    };
    let mut a = small_agent(one, obs, act, 600, 3);
    let mut b = small_agent(two, obs, act, 600, 3);
    for _ in 0..updates / 5 {
        let ma = a.train_steps(5).unwrap();
        let mb = b.train_steps(5).unwrap();
        assert_eq!(ma, mb, "update metrics");
    }
    assert_eq!(a.parameters(), b.parameters(), "parameters");
    assert_eq!(
        a.target_parameters(),
        b.target_parameters(),
        "target critics"
    );
    assert_eq!(a.counters(), b.counters());
}

#[test]
fn two_threads_match_one_on_tiny_networks() {
    same_updates(tiny_config(), 5, 3, 30);
}

#[test]
fn two_threads_match_one_with_one_hidden_layer_and_fixed_alpha() {
    let config = SacConfig {
        actor_hidden: vec![8],
        critic_hidden: vec![9],
        learn_alpha: false,
        ..tiny_config()
    };
    same_updates(config, 4, 2, 20);
}

#[test]
fn two_threads_match_one_at_the_presets_sizes() {
    // 256x256 networks, batch 256, the pusher's observation and action sizes.
    let config = SacConfig {
        learning_starts: 0,
        buffer_size: 1000,
        reward_scale: 10.0,
        ..SacConfig::default()
    };
    same_updates(config, 20, 4, 10);
}
