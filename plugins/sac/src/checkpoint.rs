//! Checkpoints: the whole agent in one file, written atomically; and the
//! policy alone, for acting without the training state.
//!
//! `DIR/sac_checkpoint.bin` holds the magic line `WAYMAKER-SAC`, a
//! little-endian `u64` header length, a JSON header (format version,
//! configuration, dimensions, counters, Adam step, the generator state, the
//! observation statistics of an agent that normalizes observations, the
//! blob sizes) and then little-endian float32 blobs: parameters, Adam's
//! first and second moments, target critics, replay-buffer rows. It is
//! written to a temporary file in the same directory, synced and renamed
//! over the old one.
//!
//! `DIR/sac_policy.bin` has the same layout with the magic line
//! `WAYMAKER-SAC-POLICY` and one blob: the actor's parameters followed by
//! `log alpha` (a few hundred kilobytes, small enough to commit beside a
//! run's results); its header holds the same observation statistics. An
//! agent loaded from it acts as the trained one; its critics, optimizer
//! state and replay buffer are fresh.

use std::fs::File;
use std::io::{BufReader, BufWriter, Read, Write};
use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};
use tch::Tensor;

use waymaker::{Error, Result, SeededRng};

use crate::observation_normalizer::ObservationNormalizer;
use crate::sac::{host, SacCounters};
use crate::{Sac, SacConfig};

/// File name of the checkpoint inside the directory given to `save`/`load`.
pub const CHECKPOINT_FILE: &str = "sac_checkpoint.bin";
/// File name of the policy inside the directory given to `save_policy`/`load_policy`.
pub const POLICY_FILE: &str = "sac_policy.bin";
const MAGIC: &[u8] = b"WAYMAKER-SAC\n";
const POLICY_MAGIC: &[u8] = b"WAYMAKER-SAC-POLICY\n";
const FORMAT_VERSION: u32 = 1;
/// Config fields that may differ between the run that saved and the one that loads.
const FREE_FIELDS: [&str; 2] = ["device", "num_threads"];

/// The header of both files: what they record about the agent that wrote
/// them (the format, its configuration and dimensions, its counters and
/// its generator) and the layout `L` of what follows.
#[derive(Serialize, Deserialize)]
struct Header<L> {
    format_version: u32,
    config: SacConfig,
    observation_dim: usize,
    action_dim: usize,
    counters: SacCounters,
    rng: SeededRng,
    /// The running observation statistics (absent when the agent does not
    /// normalize observations, and in files written before it could).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    observation_normalizer: Option<ObservationNormalizer>,
    /// Written beside the fields above (so that the JSON stays flat).
    #[serde(flatten)]
    layout: L,
}

impl<L> Header<L> {
    fn new(sac: &Sac, layout: L) -> Self {
        Self {
            format_version: FORMAT_VERSION,
            config: sac.config.clone(),
            observation_dim: sac.obs_dim,
            action_dim: sac.action_dim,
            counters: sac.counters,
            rng: sac.rng.clone(),
            observation_normalizer: sac.normalizer.clone(),
            layout,
        }
    }
}

/// What a checkpoint file holds after its header.
#[derive(Serialize, Deserialize)]
struct CheckpointLayout {
    num_params: usize,
    num_critic_params: usize,
    buffer_len: usize,
    buffer_next: usize,
    buffer_width: usize,
    adam_step: u64,
}

/// What a policy file holds after its header.
#[derive(Serialize, Deserialize)]
struct PolicyLayout {
    num_actor_params: usize,
}

fn ckpt_err(path: &Path, message: impl Into<String>) -> Error {
    Error::Checkpoint {
        path: path.to_path_buf(),
        message: message.into(),
    }
}

/// Writes the agent atomically to `dir/sac_checkpoint.bin`.
pub(crate) fn save(sac: &Sac, dir: &Path) -> Result<()> {
    let (rows, next) = sac.buffer.export();
    let header = Header::new(
        sac,
        CheckpointLayout {
            num_params: sac.critic_numel + sac.actor_numel + 1,
            num_critic_params: sac.critic_numel,
            buffer_len: sac.buffer.len(),
            buffer_next: next,
            buffer_width: sac.buffer.columns().width as usize,
            adam_step: sac.adam.step,
        },
    );
    let blobs = [
        host(&sac.params),
        host(&sac.adam.m),
        host(&sac.adam.v),
        host(&sac.target),
        rows,
    ];
    write_file(dir, CHECKPOINT_FILE, MAGIC, &header, &blobs)
}

/// Writes the policy (actor and temperature) atomically to
/// `dir/sac_policy.bin`.
pub(crate) fn save_policy(sac: &Sac, dir: &Path) -> Result<()> {
    let header = Header::new(
        sac,
        PolicyLayout {
            num_actor_params: sac.actor_numel,
        },
    );
    let policy = sac
        .params
        .narrow(0, sac.critic_numel as i64, sac.actor_numel as i64 + 1);
    write_file(dir, POLICY_FILE, POLICY_MAGIC, &header, &[host(&policy)])
}

/// Writes `magic`, the JSON header and the float blobs to `dir/name`
/// through a synced temporary file renamed over the old one.
fn write_file(
    dir: &Path,
    name: &str,
    magic: &[u8],
    header: &impl Serialize,
    blobs: &[Vec<f32>],
) -> Result<()> {
    std::fs::create_dir_all(dir).map_err(|e| Error::io(dir, e))?;
    let path = dir.join(name);
    let tmp: PathBuf = dir.join(format!(".{name}.tmp-{}", std::process::id()));
    let header = serde_json::to_vec(header).map_err(|e| ckpt_err(&path, format!("header: {e}")))?;
    let write = || -> std::io::Result<()> {
        let file = File::create(&tmp)?;
        let mut w = BufWriter::with_capacity(1 << 20, file);
        w.write_all(magic)?;
        w.write_all(&(header.len() as u64).to_le_bytes())?;
        w.write_all(&header)?;
        for blob in blobs {
            for x in blob {
                w.write_all(&x.to_le_bytes())?;
            }
        }
        let file = w.into_inner().map_err(|e| e.into_error())?;
        file.sync_all()?;
        Ok(())
    };
    if let Err(e) = write() {
        let _ = std::fs::remove_file(&tmp);
        return Err(Error::io(&tmp, e));
    }
    std::fs::rename(&tmp, &path).map_err(|e| Error::io(&path, e))?;
    if let Ok(d) = File::open(dir) {
        let _ = d.sync_all();
    }
    Ok(())
}

fn read_blob(r: &mut impl Read, n: usize, path: &Path, what: &str) -> Result<Vec<f32>> {
    let mut bytes = vec![0u8; n * 4];
    r.read_exact(&mut bytes).map_err(|_| {
        ckpt_err(
            path,
            format!("file is truncated inside the {what} ({n} floats expected)"),
        )
    })?;
    Ok(bytes
        .chunks_exact(4)
        .map(|c| f32::from_le_bytes([c[0], c[1], c[2], c[3]]))
        .collect())
}

/// Checks that the file was made with the same configuration (except the
/// fields that only choose where to run) and dimensions.
fn check_compatible<L>(sac: &Sac, header: &Header<L>, path: &Path) -> Result<()> {
    let format_version = header.format_version;
    if format_version != FORMAT_VERSION {
        return Err(ckpt_err(
            path,
            format!("format version {format_version} (this build reads {FORMAT_VERSION})"),
        ));
    }
    for (field, saved, now) in [
        ("observation_dim", header.observation_dim, sac.obs_dim),
        ("action_dim", header.action_dim, sac.action_dim),
    ] {
        if saved != now {
            return Err(ckpt_err(
                path,
                format!("{field} is {saved} in the checkpoint but {now} in this agent"),
            ));
        }
    }
    let as_map = |c: &SacConfig| match serde_json::to_value(c) {
        Ok(serde_json::Value::Object(m)) => m,
        _ => serde_json::Map::new(),
    };
    let (saved, now) = (as_map(&header.config), as_map(&sac.config));
    // A field the saving build did not have took its default there.
    let defaults = as_map(&SacConfig::default());
    for (key, value) in &now {
        if FREE_FIELDS.contains(&key.as_str()) {
            continue;
        }
        let old = saved
            .get(key)
            .or_else(|| defaults.get(key))
            .cloned()
            .unwrap_or(serde_json::Value::Null);
        if &old != value {
            return Err(ckpt_err(
                path,
                format!("config field `agent.{key}` is {old} in the checkpoint but {value} in the current config"),
            ));
        }
    }
    match (&sac.normalizer, &header.observation_normalizer) {
        (Some(_), Some(norm)) if !norm.fits(sac.obs_dim) => Err(ckpt_err(
            path,
            format!(
                "the observation statistics (saved for {} dimensions) do not fit this \
                 agent's {}-dimensional observations or hold a negative variance",
                norm.dim(),
                sac.obs_dim
            ),
        )),
        (Some(_), None) => Err(ckpt_err(
            path,
            "the agent normalizes observations but the file holds no observation statistics",
        )),
        _ => Ok(()),
    }
}

/// The observation statistics to restore: the file's when the agent
/// normalizes observations ([`check_compatible`] has checked them), none
/// otherwise.
fn restored_normalizer<L>(sac: &Sac, header: &Header<L>) -> Option<ObservationNormalizer> {
    sac.normalizer
        .as_ref()
        .and(header.observation_normalizer.clone())
}

/// Opens `dir/name`, checks its magic line and reads its JSON header;
/// returns the header and the reader positioned at the first blob.
fn read_header<H: serde::de::DeserializeOwned>(
    dir: &Path,
    name: &str,
    magic: &[u8],
) -> Result<(H, BufReader<File>, PathBuf)> {
    let path = dir.join(name);
    let file = File::open(&path).map_err(|e| Error::io(&path, e))?;
    let mut r = BufReader::with_capacity(1 << 20, file);
    let mut found = vec![0u8; magic.len()];
    if r.read_exact(&mut found).is_err() || found != magic {
        return Err(ckpt_err(&path, format!("not a {name} (bad magic line)")));
    }
    let mut len = [0u8; 8];
    r.read_exact(&mut len)
        .map_err(|_| ckpt_err(&path, "file is truncated in the header"))?;
    let len = u64::from_le_bytes(len) as usize;
    if len > 1 << 26 {
        return Err(ckpt_err(
            &path,
            format!("header length {len} is implausible"),
        ));
    }
    let mut header = vec![0u8; len];
    r.read_exact(&mut header)
        .map_err(|_| ckpt_err(&path, "file is truncated in the header"))?;
    let header = serde_json::from_slice(&header)
        .map_err(|e| ckpt_err(&path, format!("header is not valid: {e}")))?;
    Ok((header, r, path))
}

/// Fails unless `r` is at the end of the file.
fn expect_end(r: &mut impl Read, path: &Path, after: &str) -> Result<()> {
    let mut rest = [0u8; 1];
    if r.read(&mut rest).map_err(|e| Error::io(path, e))? != 0 {
        return Err(ckpt_err(
            path,
            format!("unexpected bytes after the {after}"),
        ));
    }
    Ok(())
}

/// Restores the agent from `dir/sac_checkpoint.bin`; the agent is left
/// unchanged when the file is missing, corrupt or does not match.
pub(crate) fn load(sac: &mut Sac, dir: &Path) -> Result<()> {
    let (header, mut r, path) =
        read_header::<Header<CheckpointLayout>>(dir, CHECKPOINT_FILE, MAGIC)?;
    check_compatible(sac, &header, &path)?;
    let normalizer = restored_normalizer(sac, &header);
    let (counters, rng, header) = (header.counters, header.rng, header.layout);
    let expected_params = sac.critic_numel + sac.actor_numel + 1;
    if header.num_params != expected_params
        || header.num_critic_params != sac.critic_numel
        || header.buffer_width != sac.buffer.columns().width as usize
    {
        return Err(ckpt_err(
            &path,
            "parameter or replay-buffer layout differs from this agent's",
        ));
    }
    if header.buffer_len > sac.buffer.capacity() {
        return Err(ckpt_err(
            &path,
            "replay buffer holds more rows than the capacity",
        ));
    }
    let params = read_blob(&mut r, header.num_params, &path, "parameters")?;
    let m = read_blob(&mut r, header.num_params, &path, "Adam first moments")?;
    let v = read_blob(&mut r, header.num_params, &path, "Adam second moments")?;
    let target = read_blob(&mut r, header.num_critic_params, &path, "target critics")?;
    let rows = read_blob(
        &mut r,
        header.buffer_len * header.buffer_width,
        &path,
        "replay buffer",
    )?;
    expect_end(&mut r, &path, "replay buffer")?;
    sac.buffer
        .import(&rows, header.buffer_len, header.buffer_next)
        .map_err(|e| ckpt_err(&path, e.to_string()))?;
    let upload = |dst: &Tensor, src: &[f32]| {
        let mut dst = dst.shallow_clone();
        dst.copy_(&Tensor::from_slice(src));
    };
    upload(&sac.params, &params);
    upload(&sac.adam.m, &m);
    upload(&sac.adam.v, &v);
    upload(&sac.target, &target);
    sac.adam.step = header.adam_step;
    sac.counters = counters;
    sac.rng = rng;
    sac.normalizer = normalizer;
    Ok(())
}

impl Sac {
    /// The agent saved in `dir/sac_checkpoint.bin`, built from the
    /// configuration and dimensions its header records and restored with
    /// everything it holds (parameters, Adam's moments, target critics,
    /// replay buffer, counters, generator), to run on `device` with
    /// `num_threads` threads (`None`: the saved choice). For continuing
    /// or measuring a trained agent without its run's configuration file.
    ///
    /// ```no_run
    /// use std::path::Path;
    /// let mut sac = waymaker_sac::Sac::from_checkpoint(Path::new("runs/x/0/checkpoint/agent"), None, None)?;
    /// sac.train_steps(10)?;
    /// # Ok::<(), waymaker::Error>(())
    /// ```
    pub fn from_checkpoint(
        dir: &Path,
        device: Option<crate::DeviceChoice>,
        num_threads: Option<usize>,
    ) -> Result<Sac> {
        let (header, _, path) =
            read_header::<Header<CheckpointLayout>>(dir, CHECKPOINT_FILE, MAGIC)?;
        let mut config = header.config;
        if let Some(device) = device {
            config.device = device;
        }
        if num_threads.is_some() {
            config.num_threads = num_threads;
        }
        let mut sac = Sac::new(config, header.observation_dim, header.action_dim, 0)
            .map_err(|e| ckpt_err(&path, format!("the saved agent cannot be built: {e}")))?;
        load(&mut sac, dir)?;
        Ok(sac)
    }
}

/// Restores the policy (actor and temperature) from `dir/sac_policy.bin`,
/// with the generator state and counters it was saved with; the critics,
/// optimizer state and replay buffer are left as they are. The agent is
/// left unchanged when the file is missing, corrupt or does not match.
pub(crate) fn load_policy(sac: &mut Sac, dir: &Path) -> Result<()> {
    let (header, mut r, path) =
        read_header::<Header<PolicyLayout>>(dir, POLICY_FILE, POLICY_MAGIC)?;
    check_compatible(sac, &header, &path)?;
    let normalizer = restored_normalizer(sac, &header);
    let (counters, rng, header) = (header.counters, header.rng, header.layout);
    if header.num_actor_params != sac.actor_numel {
        return Err(ckpt_err(&path, "actor layout differs from this agent's"));
    }
    let policy = read_blob(&mut r, sac.actor_numel + 1, &path, "policy")?;
    expect_end(&mut r, &path, "policy")?;
    let mut dst = sac
        .params
        .narrow(0, sac.critic_numel as i64, sac.actor_numel as i64 + 1);
    dst.copy_(&Tensor::from_slice(&policy));
    sac.counters = counters;
    sac.rng = rng;
    sac.normalizer = normalizer;
    Ok(())
}
