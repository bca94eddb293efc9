//! Save -> load restores the whole agent; mismatching or corrupt checkpoints
//! are clear errors.

mod common;

use common::{random_transition, small_agent, tiny_config};
use rand::SeedableRng;
use waymaker::{Agent, Error, SeededRng};
use waymaker_sac::checkpoint::{CHECKPOINT_FILE, POLICY_FILE};
use waymaker_sac::{Sac, SacConfig};

#[test]
fn save_load_gives_identical_actions_and_identical_next_update() {
    let dir = tempfile::tempdir().unwrap();
    let mut a = small_agent(tiny_config(), 5, 3, 300, 9);
    a.train_steps(25).unwrap();
    Agent::save(&a, dir.path()).unwrap();
    assert!(dir.path().join(CHECKPOINT_FILE).exists());

    let mut b = Sac::new(tiny_config(), 5, 3, 12345).unwrap();
    assert_ne!(a.parameters(), b.parameters());
    Agent::load(&mut b, dir.path()).unwrap();
    assert_eq!(a.parameters(), b.parameters());
    assert_eq!(a.target_parameters(), b.target_parameters());
    assert_eq!(a.counters(), b.counters());
    assert_eq!(a.replay_buffer().len(), b.replay_buffer().len());

    let obs = [0.1, -0.2, 0.3, 0.0, 0.5];
    assert_eq!(a.act(&obs, false).unwrap(), b.act(&obs, false).unwrap());
    assert_eq!(
        a.act(&obs, true).unwrap(),
        b.act(&obs, true).unwrap(),
        "the generator state is restored"
    );

    // The next update (same minibatch, same noise, same Adam state) is identical.
    let ma = a.train_steps(1).unwrap().unwrap();
    let mb = b.train_steps(1).unwrap().unwrap();
    assert_eq!(ma, mb);
    assert_eq!(a.parameters(), b.parameters());

    // and so is what follows a new transition through the Agent interface
    let mut rng = SeededRng::seed_from_u64(5);
    let t = random_transition(&mut rng, 5, 3, 1);
    a.observe(t.clone()).unwrap();
    b.observe(t).unwrap();
    a.train_steps(3).unwrap();
    b.train_steps(3).unwrap();
    assert_eq!(a.parameters(), b.parameters());
}

#[test]
fn from_checkpoint_rebuilds_the_saved_agent_without_its_config() {
    let dir = tempfile::tempdir().unwrap();
    let mut a = small_agent(tiny_config(), 5, 3, 200, 4);
    a.train_steps(10).unwrap();
    a.save(dir.path()).unwrap();
    let mut b = Sac::from_checkpoint(dir.path(), None, Some(2)).unwrap();
    assert_eq!(
        b.config().threads(),
        2,
        "the thread count given replaces the saved one"
    );
    assert_eq!(a.parameters(), b.parameters());
    assert_eq!(a.counters(), b.counters());
    assert_eq!(a.replay_buffer().len(), b.replay_buffer().len());
    assert_eq!(a.train_steps(2).unwrap(), b.train_steps(2).unwrap());
    assert_eq!(a.parameters(), b.parameters());
    // a directory without a checkpoint names the file it looked for
    let empty = tempfile::tempdir().unwrap();
    match Sac::from_checkpoint(empty.path(), None, None) {
        Err(e) => assert!(e.to_string().contains(CHECKPOINT_FILE), "{e}"),
        Ok(_) => panic!("an empty directory is not a checkpoint"),
    }
}

#[test]
fn saving_twice_replaces_atomically_and_leaves_no_temporary_file() {
    let dir = tempfile::tempdir().unwrap();
    let mut a = small_agent(tiny_config(), 4, 2, 50, 1);
    a.save(dir.path()).unwrap();
    a.train_steps(2).unwrap();
    a.save(dir.path()).unwrap();
    let names: Vec<String> = std::fs::read_dir(dir.path())
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    assert_eq!(names, vec![CHECKPOINT_FILE.to_string()]);
    let mut b = Sac::new(tiny_config(), 4, 2, 3).unwrap();
    b.load(dir.path()).unwrap();
    assert_eq!(a.parameters(), b.parameters());
}

fn expect_checkpoint_error(result: waymaker::Result<()>, needle: &str) {
    match result {
        Err(Error::Checkpoint { message, .. }) => {
            assert!(
                message.contains(needle),
                "message {message:?} lacks {needle:?}"
            )
        }
        other => panic!("expected a checkpoint error about {needle}, got {other:?}"),
    }
}

#[test]
fn mismatching_config_or_dimensions_are_checkpoint_errors() {
    let dir = tempfile::tempdir().unwrap();
    let a = small_agent(tiny_config(), 4, 2, 20, 1);
    a.save(dir.path()).unwrap();

    let other = SacConfig {
        critic_hidden: vec![32, 32],
        ..tiny_config()
    };
    let mut b = Sac::new(other, 4, 2, 1).unwrap();
    let before = b.parameters();
    expect_checkpoint_error(b.load(dir.path()), "critic_hidden");
    assert_eq!(b.parameters(), before, "a failed load changes nothing");

    let mut c = Sac::new(tiny_config(), 5, 2, 1).unwrap();
    expect_checkpoint_error(c.load(dir.path()), "observation_dim");

    let mut d = Sac::new(
        SacConfig {
            gamma: Some(0.95),
            ..tiny_config()
        },
        4,
        2,
        1,
    )
    .unwrap();
    expect_checkpoint_error(d.load(dir.path()), "gamma");

    // the device and thread count may differ
    let mut e = Sac::new(
        SacConfig {
            num_threads: Some(2),
            ..tiny_config()
        },
        4,
        2,
        1,
    )
    .unwrap();
    e.load(dir.path()).unwrap();
}

#[test]
fn corrupt_or_missing_checkpoints_are_errors() {
    let dir = tempfile::tempdir().unwrap();
    let mut b = Sac::new(tiny_config(), 4, 2, 1).unwrap();
    assert!(matches!(b.load(dir.path()), Err(Error::Io { .. })));

    let a = small_agent(tiny_config(), 4, 2, 20, 1);
    a.save(dir.path()).unwrap();
    let path = dir.path().join(CHECKPOINT_FILE);
    let bytes = std::fs::read(&path).unwrap();
    std::fs::write(&path, &bytes[..bytes.len() - 10]).unwrap();
    expect_checkpoint_error(b.load(dir.path()), "truncated");

    std::fs::write(&path, b"not a checkpoint at all").unwrap();
    expect_checkpoint_error(b.load(dir.path()), "magic");
}

#[test]
fn a_saved_policy_acts_as_the_trained_agent_and_is_a_fraction_of_the_checkpoint() {
    let dir = tempfile::tempdir().unwrap();
    let mut a = small_agent(tiny_config(), 5, 3, 300, 9);
    a.train_steps(25).unwrap();
    a.save(dir.path()).unwrap();
    a.save_policy(dir.path()).unwrap();
    let size = |f: &str| std::fs::metadata(dir.path().join(f)).unwrap().len();
    assert!(size(POLICY_FILE) * 4 < size(CHECKPOINT_FILE));

    let mut b = Sac::new(tiny_config(), 5, 3, 12345).unwrap();
    b.load_policy(dir.path()).unwrap();
    assert_eq!(a.counters(), b.counters());
    assert_eq!(b.replay_buffer().len(), 0, "no replay buffer in a policy");
    for obs in [[0.1, -0.2, 0.3, 0.0, 0.5], [1.0, 0.0, -1.0, 0.5, 0.2]] {
        assert_eq!(a.act(&obs, false).unwrap(), b.act(&obs, false).unwrap());
        assert_eq!(a.act(&obs, true).unwrap(), b.act(&obs, true).unwrap());
    }
    assert_eq!(a.alpha(), b.alpha());

    // A policy of another shape is refused, leaving the agent as it was.
    let mut c = Sac::new(tiny_config(), 4, 3, 1).unwrap();
    let before = c.parameters();
    let err = c.load_policy(dir.path()).unwrap_err();
    assert!(
        matches!(&err, Error::Checkpoint { message, .. } if message.contains("observation_dim")),
        "{err}"
    );
    assert_eq!(c.parameters(), before);
    // A checkpoint is not a policy file and the reverse.
    std::fs::rename(
        dir.path().join(CHECKPOINT_FILE),
        dir.path().join(POLICY_FILE),
    )
    .unwrap();
    let err = b.load_policy(dir.path()).unwrap_err().to_string();
    assert!(err.contains("magic"), "{err}");
}
