//! Jerk-limited motion of our own (the job ruckig does):
//!
//! - [`JerkProfile`]: the time-optimal rest-to-rest 7-phase profile (jerk
//!   `+J, 0, −J, 0, −J, 0, +J`) of a scalar move under velocity, acceleration
//!   and jerk limits;
//! - [`PointToPointMove`]: a multi-joint straight-line move that drives one
//!   normalised profile for all joints, so they start and stop together and
//!   the motion never leaves the segment (phase synchronisation); the
//!   slowest joint's limits decide, which makes it the time-optimal
//!   straight-line move;
//! - [`SmoothedTrajectory`]: any timed trajectory, averaged over a moving
//!   window of width `T_f` (a box FIR filter). Averaging keeps `|q̇| ≤ v` and
//!   `|q̈| ≤ a`, makes the jerk `(q̈(t) − q̈(t − T_f)) / T_f`, so `|jerk| ≤ 2a/T_f`,
//!   and moves the point by at most `‖q̈‖ T_f² / 24` from the trajectory's
//!   own state at the window's centre: a stated bound on the deviation from
//!   the planned path, at the price of `T_f` more seconds.

use waymaker::error::require_positive_input;
use waymaker::{Error, MotionLimits, Result};

use crate::timed::ContinuousTrajectory;

/// A scalar rest-to-rest move from 0 to `distance` with the 7-phase
/// jerk-limited time-optimal profile.
///
/// ```
/// use waymaker_timing::jerk::JerkProfile;
/// // Long move: all limits reached; duration = d/v + v/a + a/j.
/// let p = JerkProfile::new(10.0, 1.0, 2.0, 10.0).unwrap();
/// assert!((p.duration() - (10.0 + 0.5 + 0.2)).abs() < 1e-12);
/// ```
#[derive(Clone, Debug, PartialEq)]
pub struct JerkProfile {
    jerk: f64,
    /// Phase start times, 8 entries (the last is the duration).
    t: [f64; 8],
    /// State `(p, v, a)` at each phase start.
    start: [[f64; 3]; 8],
}

impl JerkProfile {
    /// The time-optimal profile for `distance > 0` under `v_max`, `a_max`,
    /// `j_max > 0`.
    pub fn new(distance: f64, v_max: f64, a_max: f64, j_max: f64) -> Result<Self> {
        for (name, x) in [
            ("distance", distance),
            ("velocity limit", v_max),
            ("acceleration limit", a_max),
            ("jerk limit", j_max),
        ] {
            require_positive_input(&format!("jerk-limited move: {name}"), x)?;
        }
        // Time to accelerate from rest to `v` (jerk, constant, jerk phases).
        let ramp = |v: f64| -> (f64, f64) {
            if v * j_max >= a_max * a_max {
                (a_max / j_max, v / a_max - a_max / j_max)
            } else {
                ((v / j_max).sqrt(), 0.0)
            }
        };
        let (mut tj, mut ta) = ramp(v_max);
        let d_acc = v_max * (2.0 * tj + ta) / 2.0;
        let tv;
        if 2.0 * d_acc <= distance {
            tv = (distance - 2.0 * d_acc) / v_max;
        } else {
            // The velocity limit is not reached: find the peak velocity.
            let r = a_max / j_max;
            let vp = 0.5 * a_max * (-r + (r * r + 4.0 * distance / a_max).sqrt());
            let vp = if vp * j_max >= a_max * a_max {
                vp
            } else {
                (0.5 * distance * j_max.sqrt()).powf(2.0 / 3.0)
            };
            (tj, ta) = ramp(vp);
            tv = 0.0;
        }
        let phases = [tj, ta, tj, tv, tj, ta, tj];
        let jerks = [1.0, 0.0, -1.0, 0.0, -1.0, 0.0, 1.0];
        let mut t = [0.0; 8];
        let mut start = [[0.0; 3]; 8];
        for i in 0..7 {
            t[i + 1] = t[i] + phases[i];
            start[i + 1] = integrate(start[i], jerks[i] * j_max, phases[i]);
        }
        // Remove the rounding of the integration: end exactly at rest at `distance`.
        start[7] = [distance, 0.0, 0.0];
        Ok(Self {
            jerk: j_max,
            t,
            start,
        })
    }

    /// Total duration (s).
    pub fn duration(&self) -> f64 {
        self.t[7]
    }

    /// `(position, velocity, acceleration, jerk)` at time `t` (clamped).
    pub fn state(&self, t: f64) -> [f64; 4] {
        if t >= self.t[7] {
            return [self.start[7][0], 0.0, 0.0, 0.0];
        }
        let t = t.max(0.0);
        let i = (0..7).rev().find(|&i| t >= self.t[i]).unwrap_or(0);
        let jerk = self.jerk * [1.0, 0.0, -1.0, 0.0, -1.0, 0.0, 1.0][i];
        let [p, v, a] = integrate(self.start[i], jerk, t - self.t[i]);
        [p, v, a, jerk]
    }
}

fn integrate([p, v, a]: [f64; 3], j: f64, dt: f64) -> [f64; 3] {
    [
        p + v * dt + a * dt * dt / 2.0 + j * dt * dt * dt / 6.0,
        v + a * dt + j * dt * dt / 2.0,
        a + j * dt,
    ]
}

/// A jerk-limited straight-line move between two joint states.
#[derive(Clone, Debug, PartialEq)]
pub struct PointToPointMove {
    start: Vec<f64>,
    delta: Vec<f64>,
    goal: Vec<f64>,
    profile: JerkProfile,
}

impl PointToPointMove {
    /// The time-optimal straight-line move from `start` to `goal` under
    /// `limits` and per-joint `jerk` limits.
    pub fn new(start: &[f64], goal: &[f64], limits: &MotionLimits, jerk: &[f64]) -> Result<Self> {
        let dof = start.len();
        Error::check_dim("point-to-point move (goal)", dof, goal.len())?;
        Error::check_dim("point-to-point move (jerk limits)", dof, jerk.len())?;
        limits.validate(dof)?;
        check_jerk_limits(jerk)?;
        if start.iter().chain(goal).any(|x| !x.is_finite()) {
            return Err(Error::InvalidInput(
                "point-to-point move: start or goal is not finite".into(),
            ));
        }
        let delta: Vec<f64> = goal.iter().zip(start).map(|(g, s)| g - s).collect();
        let (mut v, mut a, mut j) = (f64::INFINITY, f64::INFINITY, f64::INFINITY);
        for i in 0..dof {
            let d = delta[i].abs();
            if d > 0.0 {
                v = v.min(limits.velocity[i] / d);
                a = a.min(limits.acceleration[i] / d);
                j = j.min(jerk[i] / d);
            }
        }
        if !v.is_finite() {
            return Err(Error::InvalidInput(
                "point-to-point move: start equals goal (zero-length path)".into(),
            ));
        }
        Ok(Self {
            start: start.to_vec(),
            delta,
            goal: goal.to_vec(),
            profile: JerkProfile::new(1.0, v, a, j)?,
        })
    }

    /// Jerk of every joint at time `t`.
    pub fn jerk_at(&self, t: f64) -> Vec<f64> {
        let s = self.profile.state(t);
        self.delta.iter().map(|d| d * s[3]).collect()
    }
}

impl ContinuousTrajectory for PointToPointMove {
    fn dof(&self) -> usize {
        self.start.len()
    }

    fn duration(&self) -> f64 {
        self.profile.duration()
    }

    fn state_at(&self, t: f64, q: &mut [f64], qd: &mut [f64], qdd: &mut [f64]) {
        let [p, v, a, _] = self.profile.state(t);
        for i in 0..self.start.len() {
            q[i] = self.start[i] + self.delta[i] * p;
            qd[i] = self.delta[i] * v;
            qdd[i] = self.delta[i] * a;
        }
    }

    fn end_position(&self) -> Vec<f64> {
        self.goal.clone()
    }
}

/// A trajectory slowed down uniformly by `factor ≥ 1` (time `t` of the
/// result is time `t / factor` of the original): velocities scale by
/// `1/factor`, accelerations by `1/factor²`.
pub struct TimeScaled {
    inner: Box<dyn ContinuousTrajectory + Send>,
    factor: f64,
}

impl TimeScaled {
    /// Slows `inner` down by `factor`.
    pub fn new(inner: Box<dyn ContinuousTrajectory + Send>, factor: f64) -> Self {
        Self { inner, factor }
    }
}

impl ContinuousTrajectory for TimeScaled {
    fn dof(&self) -> usize {
        self.inner.dof()
    }
    fn duration(&self) -> f64 {
        self.inner.duration() * self.factor
    }
    fn state_at(&self, t: f64, q: &mut [f64], qd: &mut [f64], qdd: &mut [f64]) {
        self.inner.state_at(t / self.factor, q, qd, qdd);
        for i in 0..q.len() {
            qd[i] /= self.factor;
            qdd[i] /= self.factor * self.factor;
        }
    }
    fn end_position(&self) -> Vec<f64> {
        self.inner.end_position()
    }
}

/// A trajectory averaged over a moving window (box FIR filter); see the
/// module docs for the limits it keeps and the deviation it may cause.
pub struct SmoothedTrajectory {
    inner: Box<dyn ContinuousTrajectory + Send>,
    window: f64,
    deviation_bound: f64,
}

/// Simpson sub-intervals per window for the position average.
const SIMPSON_STEPS: usize = 64;

impl SmoothedTrajectory {
    /// Averages `inner` over windows of `window` seconds (> 0).
    pub fn new(
        inner: Box<dyn ContinuousTrajectory + Send>,
        window: f64,
        acceleration: &[f64],
    ) -> Self {
        let norm = acceleration.iter().map(|a| a * a).sum::<f64>().sqrt();
        Self {
            inner,
            window,
            deviation_bound: norm * window * window / 24.0,
        }
    }

    /// Width of the averaging window (s).
    pub fn window(&self) -> f64 {
        self.window
    }

    /// Bound on the Euclidean distance between the smoothed state at `t`
    /// and the original trajectory's state at `t − window/2`.
    pub fn deviation_bound(&self) -> f64 {
        self.deviation_bound
    }

    /// The original trajectory's position at its own time `t` (for checks).
    pub fn original_position(&self, t: f64) -> Vec<f64> {
        let n = self.inner.dof();
        let (mut q, mut qd, mut qdd) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
        self.inner_state(t, &mut q, &mut qd, &mut qdd);
        q
    }

    fn inner_state(&self, t: f64, q: &mut [f64], qd: &mut [f64], qdd: &mut [f64]) {
        if t <= 0.0 {
            self.inner.state_at(0.0, q, qd, qdd);
            qd.fill(0.0);
            qdd.fill(0.0);
        } else if t >= self.inner.duration() {
            q.copy_from_slice(&self.inner.end_position());
            qd.fill(0.0);
            qdd.fill(0.0);
        } else {
            self.inner.state_at(t, q, qd, qdd);
        }
    }

    /// Jerk of every joint at time `t` (the left limit where the
    /// acceleration of the original jumps).
    pub fn jerk_at(&self, t: f64) -> Vec<f64> {
        let n = self.inner.dof();
        let (mut q, mut qd, mut a1) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
        let mut a0 = vec![0.0; n];
        self.inner_state(t, &mut q, &mut qd, &mut a1);
        self.inner_state(t - self.window, &mut q, &mut qd, &mut a0);
        a1.iter()
            .zip(&a0)
            .map(|(x, y)| (x - y) / self.window)
            .collect()
    }
}

impl ContinuousTrajectory for SmoothedTrajectory {
    fn dof(&self) -> usize {
        self.inner.dof()
    }

    fn duration(&self) -> f64 {
        self.inner.duration() + self.window
    }

    fn state_at(&self, t: f64, q: &mut [f64], qd: &mut [f64], qdd: &mut [f64]) {
        let n = q.len();
        let (mut p1, mut v1, mut a1) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
        let (mut p0, mut v0, mut a0) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
        let t = t.clamp(0.0, self.duration());
        let w = self.window;
        self.inner_state(t, &mut p1, &mut v1, &mut a1);
        self.inner_state(t - w, &mut p0, &mut v0, &mut a0);
        for i in 0..n {
            qd[i] = (p1[i] - p0[i]) / w;
            qdd[i] = (v1[i] - v0[i]) / w;
        }
        // Position: Simpson's rule for the window average.
        q.fill(0.0);
        let h = w / SIMPSON_STEPS as f64;
        for k in 0..=SIMPSON_STEPS {
            let weight = if k == 0 || k == SIMPSON_STEPS {
                1.0
            } else if k % 2 == 1 {
                4.0
            } else {
                2.0
            };
            self.inner_state(t - w + k as f64 * h, &mut p0, &mut v0, &mut a0);
            for i in 0..n {
                q[i] += weight * p0[i];
            }
        }
        for x in q.iter_mut() {
            *x *= h / 3.0 / w;
        }
    }

    fn end_position(&self) -> Vec<f64> {
        self.inner.end_position()
    }
}

/// Smooths a timed trajectory whose accelerations are within
/// `limits.acceleration` into one whose jerk is within `jerk`, velocities and
/// accelerations still within `limits`, and whose state stays within
/// `max_deviation` (Euclidean, joint space) of the original's. When the
/// deviation bound does not allow the window that the jerk limit needs, the
/// trajectory is first slowed down uniformly (accelerations shrink with the
/// square of the slow-down).
pub fn smooth(
    trajectory: Box<dyn ContinuousTrajectory + Send>,
    limits: &MotionLimits,
    jerk: &[f64],
    max_deviation: f64,
) -> Result<SmoothedTrajectory> {
    let dof = trajectory.dof();
    limits.validate(dof)?;
    Error::check_dim("jerk limits", dof, jerk.len())?;
    require_positive_input("max_deviation", max_deviation)?;
    let kappa = acceleration_scale(&limits.acceleration, jerk, max_deviation)?;
    let acc: Vec<f64> = limits.acceleration.iter().map(|a| a * kappa).collect();
    let window = filter_window(&acc, jerk);
    let inner: Box<dyn ContinuousTrajectory + Send> = if kappa < 1.0 {
        Box::new(TimeScaled::new(trajectory, 1.0 / kappa.sqrt()))
    } else {
        trajectory
    };
    Ok(SmoothedTrajectory::new(inner, window, &acc))
}

/// Checks that every joint's jerk limit is finite and > 0.
fn check_jerk_limits(jerk: &[f64]) -> Result<()> {
    for (i, &x) in jerk.iter().enumerate() {
        require_positive_input(&format!("jerk limit of joint {i}"), x)?;
    }
    Ok(())
}

/// The factor `κ ≤ 1` on the accelerations such that the box window that
/// the jerk limit needs, `T_f = max_i 2 κ a_i / j_i`, moves the motion by at
/// most `‖κ a‖ T_f² / 24 ≤ max_deviation`.
pub fn acceleration_scale(acceleration: &[f64], jerk: &[f64], max_deviation: f64) -> Result<f64> {
    check_jerk_limits(jerk)?;
    let t0 = filter_window(acceleration, jerk);
    let norm = acceleration.iter().map(|a| a * a).sum::<f64>().sqrt();
    Ok((24.0 * max_deviation / (norm * t0 * t0)).cbrt().min(1.0))
}

/// The narrowest box window that keeps `|jerk_i| ≤ 2 a_i / T_f ≤ j_i`.
pub fn filter_window(acceleration: &[f64], jerk: &[f64]) -> f64 {
    acceleration
        .iter()
        .zip(jerk)
        .map(|(a, j)| 2.0 * a / j)
        .fold(0.0, f64::max)
}
