//! A ring replay buffer in one preallocated `[capacity, width]` float32
//! tensor on the training device.
//!
//! Storing a transition allocates nothing: on the CPU the row is written in
//! place; on CUDA rows are staged in a preallocated host block and uploaded
//! in one copy before the next minibatch is drawn. A minibatch is one
//! `index_select` with indices drawn on the host by the agent's seeded
//! generator (one small upload per batch).

use tch::{Device, Kind, Tensor};

use waymaker::{Error, Result};

/// Column offsets of one stored transition.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Columns {
    /// `s`, `obs_dim` columns from 0; the action follows at once, so `[s, a]`
    /// is one slice (the critic input).
    pub observation: i64,
    /// `a`, `action_dim` columns.
    pub action: i64,
    /// `r` (unscaled).
    pub reward: i64,
    /// The bootstrap factor `(1 - terminated) gamma^H`.
    pub discount: i64,
    /// `s'`, `obs_dim` columns.
    pub next_observation: i64,
    /// 1 for a terminal transition.
    pub terminated: i64,
    /// `H`.
    pub duration: i64,
    /// Row width.
    pub width: i64,
}

impl Columns {
    fn new(obs_dim: usize, action_dim: usize) -> Self {
        let (ds, da) = (obs_dim as i64, action_dim as i64);
        Columns {
            observation: 0,
            action: ds,
            reward: ds + da,
            discount: ds + da + 1,
            next_observation: ds + da + 2,
            terminated: 2 * ds + da + 2,
            duration: 2 * ds + da + 3,
            width: 2 * ds + da + 4,
        }
    }
}

/// Rows staged on the host before one upload (CUDA only).
const STAGING_ROWS: usize = 1024;

/// The replay buffer.
pub struct ReplayBuffer {
    data: Tensor,
    columns: Columns,
    obs_dim: usize,
    action_dim: usize,
    capacity: usize,
    len: usize,
    next: usize,
    row: Vec<f32>,
    staging: Vec<f32>,
    staged_from: usize,
}

impl std::fmt::Debug for ReplayBuffer {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("ReplayBuffer")
            .field("capacity", &self.capacity)
            .field("len", &self.len)
            .field("device", &self.data.device())
            .finish()
    }
}

impl ReplayBuffer {
    /// An empty buffer of `capacity` transitions on `device`.
    pub fn new(capacity: usize, obs_dim: usize, action_dim: usize, device: Device) -> Self {
        let columns = Columns::new(obs_dim, action_dim);
        let width = columns.width as usize;
        let data = Tensor::empty([capacity as i64, columns.width], (Kind::Float, device));
        let staging = if device == Device::Cpu {
            Vec::new()
        } else {
            Vec::with_capacity(STAGING_ROWS * width)
        };
        Self {
            data,
            columns,
            obs_dim,
            action_dim,
            capacity,
            len: 0,
            next: 0,
            row: Vec::with_capacity(width),
            staging,
            staged_from: 0,
        }
    }

    /// Stored transitions.
    pub fn len(&self) -> usize {
        self.len
    }

    /// Whether nothing is stored.
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    /// Capacity in transitions.
    pub fn capacity(&self) -> usize {
        self.capacity
    }

    /// The column layout.
    pub fn columns(&self) -> Columns {
        self.columns
    }

    /// Stores one transition, overwriting the oldest when full. `gamma` turns
    /// `(terminated, duration)` into the bootstrap factor.
    #[allow(clippy::too_many_arguments)]
    pub fn push(
        &mut self,
        observation: &[f64],
        action: &[f64],
        reward: f64,
        next_observation: &[f64],
        terminated: bool,
        duration: usize,
        gamma: f64,
    ) -> Result<()> {
        Error::check_dim(
            "SAC transition observation",
            self.obs_dim,
            observation.len(),
        )?;
        Error::check_dim("SAC transition action", self.action_dim, action.len())?;
        Error::check_dim(
            "SAC transition next_observation",
            self.obs_dim,
            next_observation.len(),
        )?;
        if duration == 0 {
            return Err(Error::InvalidInput(
                "SAC transition duration must be >= 1".into(),
            ));
        }
        let all_finite = observation
            .iter()
            .chain(action)
            .chain(next_observation)
            .all(|x| x.is_finite());
        if !all_finite || !reward.is_finite() {
            return Err(Error::InvalidInput(
                "SAC transition has a non-finite value".into(),
            ));
        }
        let discount = if terminated {
            0.0
        } else {
            gamma.powi(duration as i32)
        };
        self.row.clear();
        self.row.extend(observation.iter().map(|&x| x as f32));
        self.row.extend(action.iter().map(|&x| x as f32));
        self.row.push(reward as f32);
        self.row.push(discount as f32);
        self.row.extend(next_observation.iter().map(|&x| x as f32));
        self.row.push(if terminated { 1.0 } else { 0.0 });
        self.row.push(duration as f32);
        self.write_row();
        Ok(())
    }

    fn write_row(&mut self) {
        let width = self.columns.width as usize;
        if self.data.device() == Device::Cpu {
            // SAFETY: `data` is a contiguous float32 CPU tensor of
            // `capacity * width` elements that this struct owns and no other
            // tensor aliases mutably while we write; `next < capacity`.
            unsafe {
                let base = self.data.data_ptr() as *mut f32;
                std::ptr::copy_nonoverlapping(
                    self.row.as_ptr(),
                    base.add(self.next * width),
                    width,
                );
            }
        } else {
            if self.staging.is_empty() {
                self.staged_from = self.next;
            }
            self.staging.extend_from_slice(&self.row);
        }
        self.next = (self.next + 1) % self.capacity;
        self.len = (self.len + 1).min(self.capacity);
        let staged = self.staging.len() / width;
        if staged > 0 && (staged == STAGING_ROWS || self.next == 0) {
            self.flush();
        }
    }

    /// Uploads staged rows (a no-op on the CPU).
    pub fn flush(&mut self) {
        if self.staging.is_empty() {
            return;
        }
        let width = self.columns.width;
        let rows = self.staging.len() as i64 / width;
        let host = Tensor::from_slice(&self.staging).view([rows, width]);
        self.data
            .narrow(0, self.staged_from as i64, rows)
            .copy_(&host);
        self.staging.clear();
    }

    /// Gathers the rows at `indices` (on the buffer's device) into a
    /// `[n, width]` tensor.
    pub fn gather(&mut self, indices: &Tensor) -> Tensor {
        self.flush();
        self.data.index_select(0, indices)
    }

    /// Rows `[0, len)` as host floats, row-major, and the write position
    /// (for checkpoints). Staged rows not yet uploaded are taken from the
    /// host copy.
    pub(crate) fn export(&self) -> (Vec<f32>, usize) {
        let width = self.columns.width as usize;
        let mut data = if self.len == 0 {
            Vec::new()
        } else {
            let rows = self
                .data
                .narrow(0, 0, self.len as i64)
                .contiguous()
                .view([-1]);
            Vec::<f32>::try_from(rows.to_device(Device::Cpu)).expect("float buffer")
        };
        if !self.staging.is_empty() {
            let at = self.staged_from * width;
            data[at..at + self.staging.len()].copy_from_slice(&self.staging);
        }
        (data, self.next)
    }

    /// Replaces the contents with `len` rows (from [`ReplayBuffer::export`]).
    pub(crate) fn import(&mut self, rows: &[f32], len: usize, next: usize) -> Result<()> {
        let width = self.columns.width as usize;
        if len > self.capacity || next >= self.capacity.max(1) || rows.len() != len * width {
            return Err(Error::InvalidInput(format!(
                "replay buffer of {len} rows (next {next}) does not fit capacity {} x width {width}",
                self.capacity
            )));
        }
        self.staging.clear();
        if len > 0 {
            let host = Tensor::from_slice(rows).view([len as i64, width as i64]);
            self.data.narrow(0, 0, len as i64).copy_(&host);
        }
        self.len = len;
        self.next = next;
        Ok(())
    }
}
