//! `type = "sac"` in TOML, defaults, and validation errors that name the field.

use waymaker::{AgentConfig, AgentContext, Error};
use waymaker_sac::{DeviceChoice, SacConfig};

/// An agent for 3-dimensional observations and 2-dimensional actions.
fn context(seed: u64) -> AgentContext {
    AgentContext {
        observation_dim: 3,
        action_dim: 2,
        gamma: 0.99,
        seed,
    }
}

#[test]
fn defaults_are_the_papers() {
    let c = SacConfig::default();
    assert_eq!(c.actor_hidden, vec![256, 256]);
    assert_eq!(c.critic_hidden, vec![256, 256]);
    assert_eq!((c.actor_lr, c.critic_lr, c.alpha_lr), (3e-4, 3e-4, 3e-4));
    assert_eq!(
        (c.batch_size, c.buffer_size, c.learning_starts),
        (256, 1_000_000, 10_000)
    );
    assert_eq!((c.discount(), c.tau, c.initial_alpha), (0.99, 0.005, 1.0));
    assert_eq!(c.target_entropy_for(4), -4.0);
    assert_eq!((c.log_std_min, c.log_std_max), (-10.0, 2.0));
    assert_eq!(c.device, DeviceChoice::Cpu);
}

#[test]
fn toml_selects_sac_and_builds_an_agent() {
    let cfg: Box<dyn AgentConfig> = toml::from_str(
        "type = \"sac\"\nactor_hidden = [32]\ncritic_hidden = [32]\nbuffer_size = 100\nnum_threads = 1",
    )
    .unwrap();
    let mut agent = cfg.build(&context(0)).unwrap();
    assert_eq!(agent.name(), "sac");
    assert_eq!(agent.act(&[0.0, 0.1, 0.2], true).unwrap().len(), 2);
    let parsed: SacConfig = toml::from_str("device = \"auto\"").unwrap();
    assert_eq!(parsed.device, DeviceChoice::Auto);
}

#[test]
fn unknown_fields_and_bad_values_are_errors() {
    let err = toml::from_str::<SacConfig>("batchsize = 3")
        .unwrap_err()
        .to_string();
    assert!(err.contains("batchsize"), "{err}");
    let err = toml::from_str::<SacConfig>("device = \"tpu\"")
        .unwrap_err()
        .to_string();
    assert!(err.contains("tpu"), "{err}");
    for (cfg, field) in [
        (
            SacConfig {
                gamma: Some(1.5),
                ..SacConfig::default()
            },
            "agent.gamma",
        ),
        (
            SacConfig {
                batch_size: 0,
                ..SacConfig::default()
            },
            "agent.batch_size",
        ),
        (
            SacConfig {
                critic_hidden: vec![],
                ..SacConfig::default()
            },
            "agent.critic_hidden",
        ),
        (
            SacConfig {
                log_std_min: 3.0,
                ..SacConfig::default()
            },
            "agent.log_std_min",
        ),
        (
            SacConfig {
                tau: 0.0,
                ..SacConfig::default()
            },
            "agent.tau",
        ),
    ] {
        match cfg.validate() {
            Err(Error::Config { field: f, .. }) => assert_eq!(f, field),
            other => panic!("expected a config error for {field}, got {other:?}"),
        }
        assert!(cfg.build(&context(0)).is_err());
    }
}

#[test]
fn same_seed_same_result() {
    let run = || {
        let cfg = SacConfig {
            actor_hidden: vec![16],
            critic_hidden: vec![16],
            batch_size: 16,
            buffer_size: 200,
            learning_starts: 20,
            num_threads: Some(1),
            ..SacConfig::default()
        };
        let mut agent = cfg.build(&context(42)).unwrap();
        let mut obs = vec![0.0, 0.0, 0.0];
        let mut log = Vec::new();
        for k in 0..60 {
            let a = agent.act(&obs, true).unwrap();
            let next = vec![obs[0] + 0.1 * a[0], obs[1] + 0.1 * a[1], k as f64 * 0.01];
            agent
                .observe(waymaker::Transition {
                    observation: obs.clone(),
                    action: a.clone(),
                    reward: -next[0].abs(),
                    next_observation: next.clone(),
                    terminated: false,
                    truncated: false,
                    duration: 1 + k % 3,
                })
                .unwrap();
            if let Some(m) = agent.update().unwrap() {
                log.push(m["critic_loss"]);
            }
            log.extend(a);
            obs = next;
        }
        log
    };
    assert_eq!(run(), run());
}

#[test]
fn observations_and_transitions_the_agent_cannot_use_are_errors() {
    let cfg = SacConfig {
        actor_hidden: vec![8],
        critic_hidden: vec![8],
        buffer_size: 10,
        num_threads: Some(1),
        ..SacConfig::default()
    };
    let mut agent = cfg.build(&context(0)).unwrap();
    let err = agent.act(&[0.0, 0.1], false).unwrap_err();
    assert!(
        matches!(
            err,
            Error::Dimension {
                expected: 3,
                got: 2,
                ..
            }
        ),
        "{err}"
    );
    let good = waymaker::Transition {
        observation: vec![0.0; 3],
        action: vec![0.0; 2],
        reward: 1.0,
        next_observation: vec![0.0; 3],
        terminated: false,
        truncated: false,
        duration: 1,
    };
    agent.observe(good.clone()).unwrap();
    for bad in [
        waymaker::Transition {
            action: vec![0.0; 3],
            ..good.clone()
        },
        waymaker::Transition {
            reward: f64::NAN,
            ..good.clone()
        },
        waymaker::Transition {
            duration: 0,
            ..good.clone()
        },
    ] {
        assert!(agent.observe(bad.clone()).is_err(), "{bad:?}");
    }
}
