//! `normalize_observations`: the networks see observations normalized by the
//! running statistics of the stored ones, when acting and in every update,
//! and checkpoints and policies carry the statistics.

mod common;

use common::{random_transition, tiny_config};
use rand::SeedableRng;
use waymaker::{Agent, SeededRng, Transition};
use waymaker_sac::checkpoint::{CHECKPOINT_FILE, POLICY_FILE};
use waymaker_sac::{ObservationNormalizer, Sac, SacConfig};

const OBS: usize = 5;
const ACT: usize = 3;

fn normalizing() -> SacConfig {
    SacConfig {
        normalize_observations: true,
        ..tiny_config()
    }
}

/// Random transitions whose observations are far from zero mean and unit
/// variance (component `d` centred on `d` with spread `0.05 (d + 1)`), as a
/// task's positions are.
fn offset_transitions(n: usize, seed: u64) -> Vec<Transition> {
    let mut rng = SeededRng::seed_from_u64(seed);
    let skew = |x: &mut Vec<f64>| {
        for (d, v) in x.iter_mut().enumerate() {
            *v = d as f64 + 0.05 * (d + 1) as f64 * *v;
        }
    };
    (0..n)
        .map(|k| {
            let mut t = random_transition(&mut rng, OBS, ACT, k);
            skew(&mut t.observation);
            skew(&mut t.next_observation);
            t
        })
        .collect()
}

fn normalized(norm: &ObservationNormalizer, x: &[f64]) -> Vec<f64> {
    norm.normalize(x).into_iter().map(f64::from).collect()
}

#[test]
fn the_statistics_are_those_of_the_stored_observations() {
    let transitions = offset_transitions(200, 3);
    let mut sac = Sac::new(normalizing(), OBS, ACT, 1).unwrap();
    for t in &transitions {
        sac.observe(t.clone()).unwrap();
    }
    let norm = sac.observation_normalizer().unwrap();
    assert_eq!(norm.count(), 200);
    for d in 0..OBS {
        let mean = transitions.iter().map(|t| t.observation[d]).sum::<f64>() / 200.0;
        assert!((norm.mean()[d] - mean).abs() < 1e-12, "dimension {d}");
    }
    let plain = Sac::new(tiny_config(), OBS, ACT, 1).unwrap();
    assert!(plain.observation_normalizer().is_none());
}

/// The normalizing agent acts and updates as a plain agent with the same
/// initial parameters does on observations normalized beforehand with the
/// same statistics: the same minibatches, noise and Adam steps.
#[test]
fn acting_and_updating_see_the_normalized_observations() {
    let transitions = offset_transitions(300, 7);
    let mut with = Sac::new(normalizing(), OBS, ACT, 11).unwrap();
    for t in &transitions {
        with.observe(t.clone()).unwrap();
    }
    let norm = with.observation_normalizer().unwrap().clone();
    let mut plain = Sac::new(tiny_config(), OBS, ACT, 11).unwrap();
    assert_eq!(with.parameters(), plain.parameters());
    for t in &transitions {
        plain
            .observe(Transition {
                observation: normalized(&norm, &t.observation),
                next_observation: normalized(&norm, &t.next_observation),
                ..t.clone()
            })
            .unwrap();
    }
    let x = transitions[17].next_observation.clone();
    assert_eq!(
        with.act(&x, false).unwrap(),
        plain.act(&normalized(&norm, &x), false).unwrap()
    );
    let mut raw = Sac::new(tiny_config(), OBS, ACT, 11).unwrap();
    assert_ne!(
        with.act(&x, false).unwrap(),
        raw.act(&x, false).unwrap(),
        "the raw observation gives another action"
    );

    with.train_steps(5).unwrap();
    plain.train_steps(5).unwrap();
    // The normalizing agent normalizes in float32 on the device, the
    // reference in float64 before storing: equal up to rounding.
    let gap = with
        .parameters()
        .iter()
        .zip(plain.parameters())
        .map(|(a, b)| (a - b).abs())
        .fold(0.0f32, f32::max);
    assert!(gap < 1e-4, "parameters differ by {gap} after 5 updates");
    let moved = with
        .parameters()
        .iter()
        .zip(raw.parameters())
        .map(|(a, b)| (a - b).abs())
        .fold(0.0f32, f32::max);
    assert!(moved > 1e-3, "the updates moved the parameters ({moved})");
}

#[test]
fn checkpoints_and_policies_carry_the_statistics() {
    let dir = tempfile::tempdir().unwrap();
    let mut a = Sac::new(normalizing(), OBS, ACT, 2).unwrap();
    for t in offset_transitions(150, 9) {
        a.observe(t).unwrap();
    }
    a.train_steps(3).unwrap();
    a.save(dir.path()).unwrap();
    a.save_policy(dir.path()).unwrap();
    let x = [0.1, 1.2, 1.9, 3.1, 4.0];

    let mut b = Sac::new(normalizing(), OBS, ACT, 99).unwrap();
    b.load(dir.path()).unwrap();
    assert_eq!(b.observation_normalizer(), a.observation_normalizer());
    assert_eq!(b.act(&x, false).unwrap(), a.act(&x, false).unwrap());

    let mut c = Sac::new(normalizing(), OBS, ACT, 99).unwrap();
    c.load_policy(dir.path()).unwrap();
    assert_eq!(c.observation_normalizer(), a.observation_normalizer());
    assert_eq!(c.act(&x, false).unwrap(), a.act(&x, false).unwrap());

    // An agent that does not normalize cannot take them, nor the reverse.
    let mut plain = Sac::new(tiny_config(), OBS, ACT, 2).unwrap();
    let err = plain.load(dir.path()).unwrap_err().to_string();
    assert!(err.contains("normalize_observations"), "{err}");
    let other = tempfile::tempdir().unwrap();
    plain.save(other.path()).unwrap();
    let err = b.load(other.path()).unwrap_err().to_string();
    assert!(err.contains("normalize_observations"), "{err}");
    assert_eq!(b.observation_normalizer(), a.observation_normalizer());
}

/// Rewrites the JSON header of `file` through `edit`.
fn edit_header(file: &std::path::Path, magic_len: usize, edit: impl Fn(&mut serde_json::Value)) {
    let bytes = std::fs::read(file).unwrap();
    let len = u64::from_le_bytes(bytes[magic_len..magic_len + 8].try_into().unwrap()) as usize;
    let start = magic_len + 8;
    let mut header: serde_json::Value = serde_json::from_slice(&bytes[start..start + len]).unwrap();
    edit(&mut header);
    let header = serde_json::to_vec(&header).unwrap();
    let mut out = bytes[..magic_len].to_vec();
    out.extend_from_slice(&(header.len() as u64).to_le_bytes());
    out.extend_from_slice(&header);
    out.extend_from_slice(&bytes[start + len..]);
    std::fs::write(file, out).unwrap();
}

/// An agent with `n` transitions stored, saved (checkpoint and policy) in a
/// fresh directory.
fn saved_agent(config: SacConfig, n: usize) -> (tempfile::TempDir, Sac) {
    let dir = tempfile::tempdir().unwrap();
    let mut a = Sac::new(config, OBS, ACT, 4).unwrap();
    for t in offset_transitions(n, 1) {
        a.observe(t).unwrap();
    }
    a.save(dir.path()).unwrap();
    a.save_policy(dir.path()).unwrap();
    (dir, a)
}

#[test]
fn files_written_before_the_option_existed_still_load() {
    let (dir, a) = saved_agent(tiny_config(), 50);
    let drop_field = |h: &mut serde_json::Value| {
        let removed = h["config"]
            .as_object_mut()
            .unwrap()
            .remove("normalize_observations");
        assert!(removed.is_some());
    };
    edit_header(
        &dir.path().join(CHECKPOINT_FILE),
        b"WAYMAKER-SAC\n".len(),
        drop_field,
    );
    edit_header(
        &dir.path().join(POLICY_FILE),
        b"WAYMAKER-SAC-POLICY\n".len(),
        drop_field,
    );
    let mut b = Sac::new(tiny_config(), OBS, ACT, 8).unwrap();
    b.load(dir.path()).unwrap();
    assert_eq!(b.parameters(), a.parameters());
    b.load_policy(dir.path()).unwrap();
    let mut normalizing_agent = Sac::new(normalizing(), OBS, ACT, 8).unwrap();
    let err = normalizing_agent.load(dir.path()).unwrap_err().to_string();
    assert!(err.contains("normalize_observations"), "{err}");
}

#[test]
fn statistics_that_do_not_fit_the_agent_are_a_checkpoint_error() {
    let (dir, _) = saved_agent(normalizing(), 20);
    let file = dir.path().join(CHECKPOINT_FILE);
    let magic = b"WAYMAKER-SAC\n".len();
    let pristine = std::fs::read(&file).unwrap();
    edit_header(&file, magic, |h| {
        h["observation_normalizer"]["mean"]
            .as_array_mut()
            .unwrap()
            .pop();
    });
    let mut b = Sac::new(normalizing(), OBS, ACT, 8).unwrap();
    let err = b.load(dir.path()).unwrap_err().to_string();
    assert!(err.contains("observation statistics"), "{err}");
    std::fs::write(&file, &pristine).unwrap();
    edit_header(&file, magic, |h| {
        h.as_object_mut().unwrap().remove("observation_normalizer");
    });
    let err = b.load(dir.path()).unwrap_err().to_string();
    assert!(err.contains("no observation statistics"), "{err}");
    assert_eq!(
        b.observation_normalizer().unwrap().count(),
        0,
        "left unchanged"
    );
}
