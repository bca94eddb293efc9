//! The hand-written backward pass against libtorch autograd.

mod common;

use common::{small_agent, tiny_config};
use waymaker_sac::SacConfig;

fn assert_close(manual: &[f32], autograd: &[f32]) {
    assert_eq!(manual.len(), autograd.len());
    let scale = autograd.iter().fold(0f32, |m, g| m.max(g.abs()));
    assert!(scale > 0.0);
    for (k, (a, b)) in manual.iter().zip(autograd).enumerate() {
        assert!(
            (a - b).abs() <= 1e-4 * scale + 1e-5 * b.abs(),
            "gradient {k}: manual {a} vs autograd {b} (scale {scale})"
        );
    }
}

#[test]
fn gradients_match_autograd() {
    let mut sac = small_agent(tiny_config(), 5, 3, 200, 1);
    for _ in 0..3 {
        let (manual, autograd) = sac.gradient_check();
        assert_close(&manual, &autograd);
        sac.train_steps(5).unwrap();
    }
}

#[test]
fn gradients_match_autograd_with_clamped_log_std_and_fixed_alpha() {
    // A narrow clamp range makes many log-stds hit the clamp.
    let config = SacConfig {
        log_std_min: -0.05,
        log_std_max: 0.05,
        learn_alpha: false,
        initial_alpha: 0.3,
        reward_scale: 5.0,
        actor_hidden: vec![8],
        critic_hidden: vec![9],
        ..tiny_config()
    };
    let mut sac = small_agent(config, 4, 2, 100, 2);
    let (manual, autograd) = sac.gradient_check();
    assert_close(&manual, &autograd);
    assert_eq!(*manual.last().unwrap(), 0.0, "fixed alpha gets no gradient");
}
