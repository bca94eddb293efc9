//! Continuous-time trajectories and their sampling at the control period.

use waymaker::error::require_positive_input;
use waymaker::{Error, MotionLimits, Result, Trajectory};

use crate::curve::PathCurve;

/// A motion `q(t)` on `[0, duration]` that can be evaluated at any instant.
pub trait ContinuousTrajectory {
    /// Number of joints.
    fn dof(&self) -> usize;
    /// Total duration (s).
    fn duration(&self) -> f64;
    /// Position, velocity and acceleration at time `t` (clamped to
    /// `[0, duration]`), written into the slices.
    fn state_at(&self, t: f64, q: &mut [f64], qd: &mut [f64], qdd: &mut [f64]);
    /// The exact final position.
    fn end_position(&self) -> Vec<f64>;
}

/// Samples at `dt` of a motion lasting `duration` seconds: one per started
/// control period (at least one), the last at the end of the motion.
pub fn sample_count(duration: f64, dt: f64) -> usize {
    ((duration / dt) - 1e-9).ceil().max(1.0) as usize
}

/// Samples `traj` every `dt` seconds as a [`Trajectory`]: sample `k` is the
/// state at `(k + 1) dt` (the start, `t = 0`, is not included); the last
/// sample is the exact end position at rest, at `ceil(duration / dt) dt`.
pub fn sample(traj: &dyn ContinuousTrajectory, dt: f64) -> Result<Trajectory> {
    require_positive_input("control period dt", dt)?;
    let duration = traj.duration();
    if !duration.is_finite() || duration < 0.0 {
        return Err(Error::Solver(format!(
            "trajectory duration is {duration}; expected a finite value"
        )));
    }
    let n = sample_count(duration, dt);
    let dof = traj.dof();
    let mut out = Trajectory {
        dt,
        duration,
        positions: Vec::with_capacity(n),
        velocities: Vec::with_capacity(n),
        accelerations: Vec::with_capacity(n),
    };
    for k in 0..n - 1 {
        let (mut q, mut qd, mut qdd) = (vec![0.0; dof], vec![0.0; dof], vec![0.0; dof]);
        traj.state_at(
            ((k + 1) as f64 * dt).min(duration),
            &mut q,
            &mut qd,
            &mut qdd,
        );
        out.positions.push(q);
        out.velocities.push(qd);
        out.accelerations.push(qdd);
    }
    out.positions.push(traj.end_position());
    out.velocities.push(vec![0.0; dof]);
    out.accelerations.push(vec![0.0; dof]);
    if out.positions.iter().flatten().any(|x| !x.is_finite())
        || out.velocities.iter().flatten().any(|x| !x.is_finite())
        || out.accelerations.iter().flatten().any(|x| !x.is_finite())
    {
        return Err(Error::Solver(
            "time parameterization produced a non-finite sample".into(),
        ));
    }
    Ok(out)
}

/// Largest `|qdot_i| / v_i` and `|qddot_i| / a_i` over `samples` uniformly
/// spaced instants in `[0, duration]` (both ends included).
pub fn max_limit_ratios(
    traj: &dyn ContinuousTrajectory,
    limits: &MotionLimits,
    samples: usize,
) -> (f64, f64) {
    let dof = traj.dof();
    let (mut q, mut qd, mut qdd) = (vec![0.0; dof], vec![0.0; dof], vec![0.0; dof]);
    let (mut rv, mut ra) = (0.0_f64, 0.0_f64);
    let n = samples.max(2);
    for k in 0..n {
        let t = traj.duration() * k as f64 / (n - 1) as f64;
        traj.state_at(t, &mut q, &mut qd, &mut qdd);
        for j in 0..dof {
            rv = rv.max(qd[j].abs() / limits.velocity[j]);
            ra = ra.max(qdd[j].abs() / limits.acceleration[j]);
        }
    }
    (rv, ra)
}

/// A motion along a [`PathCurve`] whose path acceleration `s̈` is constant
/// between consecutive grid points, so that `b = ṡ²` is linear in `s` there:
/// the form of a discretized time-optimal solution (and of a trapezoidal
/// profile). `b` at the first and last grid point is 0 (rest).
#[derive(Clone, Debug)]
pub struct TimedPath {
    curve: PathCurve,
    grid: Vec<f64>,
    b: Vec<f64>,
    times: Vec<f64>,
    pieces: Vec<usize>,
}

impl TimedPath {
    /// A timing of `curve` with `ṡ² = b[k]` at `s = grid[k]`. Every grid
    /// interval must lie in one piece of the curve, `b` must be finite and
    /// `>= 0`, and no interval may have `b = 0` at both ends.
    pub fn new(curve: PathCurve, grid: Vec<f64>, b: Vec<f64>) -> Result<Self> {
        Error::check_dim("timed path (b per grid point)", grid.len(), b.len())?;
        if grid.len() < 2 {
            return Err(Error::InvalidInput(
                "a timed path needs at least 2 grid points".into(),
            ));
        }
        let mut times = Vec::with_capacity(grid.len());
        times.push(0.0);
        let mut pieces = Vec::with_capacity(grid.len() - 1);
        for k in 0..grid.len() - 1 {
            let h = grid[k + 1] - grid[k];
            let root = b[k].max(0.0).sqrt() + b[k + 1].max(0.0).sqrt();
            let dt = 2.0 * h / root;
            if !(h > 0.0 && dt.is_finite() && b[k].is_finite() && b[k + 1].is_finite()) {
                return Err(Error::Solver(format!(
                    "grid interval {k} (s in [{}, {}]) cannot be traversed: path speed squared {} and {}",
                    grid[k],
                    grid[k + 1],
                    b[k],
                    b[k + 1]
                )));
            }
            times.push(times[k] + dt);
            pieces.push(curve.piece_at(0.5 * (grid[k] + grid[k + 1])));
        }
        Ok(Self {
            curve,
            grid,
            b,
            times,
            pieces,
        })
    }

    /// The geometric path.
    pub fn curve(&self) -> &PathCurve {
        &self.curve
    }

    /// Grid points in `s`.
    pub fn grid(&self) -> &[f64] {
        &self.grid
    }

    /// `ṡ²` at the grid points.
    pub fn path_speed_squared(&self) -> &[f64] {
        &self.b
    }

    /// Time at which each grid point is reached.
    pub fn grid_times(&self) -> &[f64] {
        &self.times
    }

    /// State on grid interval `k` at `tau` seconds after entering it.
    pub fn state_in_interval(
        &self,
        k: usize,
        tau: f64,
        q: &mut [f64],
        qd: &mut [f64],
        qdd: &mut [f64],
    ) {
        let h = self.grid[k + 1] - self.grid[k];
        let (b0, b1) = (self.b[k].max(0.0), self.b[k + 1].max(0.0));
        let a = (b1 - b0) / (2.0 * h);
        let c0 = b0.sqrt();
        let tau = tau.clamp(0.0, self.times[k + 1] - self.times[k]);
        let s =
            (self.grid[k] + c0 * tau + 0.5 * a * tau * tau).clamp(self.grid[k], self.grid[k + 1]);
        // ṡ from the (exact) linear b(s), robust where the time form rounds.
        let sd = (b0 + 2.0 * a * (s - self.grid[k])).max(0.0).sqrt();
        self.curve.eval_on(self.pieces[k], s, q, qd, qdd);
        for j in 0..q.len() {
            let d1 = qd[j];
            qd[j] = d1 * sd;
            qdd[j] = d1 * a + qdd[j] * sd * sd;
        }
    }

    /// Largest velocity and acceleration ratios to `limits` over
    /// `per_interval` uniformly spaced instants in each grid interval (both
    /// ends, with the interval's own acceleration): a sampling
    /// `per_interval` times denser than the grid.
    pub fn max_limit_ratios_dense(&self, limits: &MotionLimits, per_interval: usize) -> (f64, f64) {
        let dof = self.curve.dof();
        let (mut q, mut qd, mut qdd) = (vec![0.0; dof], vec![0.0; dof], vec![0.0; dof]);
        let (mut rv, mut ra) = (0.0_f64, 0.0_f64);
        let m = per_interval.max(1);
        for k in 0..self.grid.len() - 1 {
            let span = self.times[k + 1] - self.times[k];
            for i in 0..=m {
                self.state_in_interval(k, span * i as f64 / m as f64, &mut q, &mut qd, &mut qdd);
                for j in 0..dof {
                    rv = rv.max(qd[j].abs() / limits.velocity[j]);
                    ra = ra.max(qdd[j].abs() / limits.acceleration[j]);
                }
            }
        }
        (rv, ra)
    }
}

impl ContinuousTrajectory for TimedPath {
    fn dof(&self) -> usize {
        self.curve.dof()
    }

    fn duration(&self) -> f64 {
        self.times[self.times.len() - 1]
    }

    fn state_at(&self, t: f64, q: &mut [f64], qd: &mut [f64], qdd: &mut [f64]) {
        let last = self.grid.len() - 2;
        let k = match self.times[1..].binary_search_by(|x| x.total_cmp(&t)) {
            Ok(i) => i.min(last),
            Err(i) => i.min(last),
        };
        self.state_in_interval(k, t - self.times[k], q, qd, qdd);
    }

    fn end_position(&self) -> Vec<f64> {
        self.curve.end_point()
    }
}
