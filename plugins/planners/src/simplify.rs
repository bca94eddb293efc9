//! Path simplification after OMPL's `PathSimplifier::simplify`: random
//! vertex reduction, shortcuts between points anywhere on the path, and
//! B-spline-like corner cutting. Every change is accepted only when all the
//! new segments are valid at the resolution and the path gets shorter, so the
//! result is never longer and never invalid.

use rand::Rng;
use serde::{Deserialize, Serialize};
use waymaker::path::polyline_length;
use waymaker::space::{distance, interpolate_into};
use waymaker::{Error, JointPath, MotionValidator, PlanningBudget, Result, SeededRng};

use crate::budget::BudgetClock;
use crate::motion::{MotionChecking, SegmentChecker};

/// Parameters of [`PathSimplifier`] (OMPL's defaults where OMPL has one).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct SimplifierConfig {
    /// Wall-clock budget in seconds.
    pub time_limit_s: f64,
    /// Random pairs are drawn at most this fraction of the path apart
    /// (OMPL's `rangeRatio`, 0.33).
    pub range_ratio: f64,
    /// Shortcut ends closer than this fraction of the path length to a
    /// vertex snap to it (OMPL's `snapToVertex`, 0.005).
    pub snap_to_vertex: f64,
    /// Rounds of vertex reduction and of shortcutting while they still
    /// improve (OMPL runs up to 5).
    pub max_rounds: usize,
    /// Corner-cutting passes (OMPL's `smoothBSpline` with 3 steps; 0 turns
    /// it off).
    pub bspline_steps: usize,
    /// How segments are checked.
    pub motion_checking: MotionChecking,
    /// The whole sequence (vertex reduction, shortcuts, corner cutting) runs
    /// again while a pass shortens the path by more than
    /// [`Self::min_pass_gain`], at most this many passes (OMPL runs one; each
    /// later pass starts from a shorter path with new random pairs).
    pub max_passes: usize,
    /// Relative length reduction a pass must reach for another to follow.
    pub min_pass_gain: f64,
}

impl Default for SimplifierConfig {
    fn default() -> Self {
        Self {
            time_limit_s: 1.0,
            range_ratio: 0.33,
            snap_to_vertex: 0.005,
            max_rounds: 5,
            bspline_steps: 3,
            motion_checking: MotionChecking::Bisection,
            max_passes: 4,
            min_pass_gain: 0.005,
        }
    }
}

impl SimplifierConfig {
    /// Checks the ranges of the parameters.
    pub fn validate(&self) -> Result<()> {
        let bad = |field: &str, msg: String| Err(Error::config("<simplifier>", field, msg));
        if self.time_limit_s.is_nan() || self.time_limit_s < 0.0 {
            return bad(
                "time_limit_s",
                format!("must be >= 0, got {}", self.time_limit_s),
            );
        }
        if !(self.range_ratio > 0.0 && self.range_ratio <= 1.0) {
            return bad(
                "range_ratio",
                format!("must be in (0, 1], got {}", self.range_ratio),
            );
        }
        if self.max_passes == 0 {
            return bad("max_passes", "must be at least 1".into());
        }
        if !(self.min_pass_gain >= 0.0 && self.min_pass_gain < 1.0) {
            return bad(
                "min_pass_gain",
                format!("must be in [0, 1), got {}", self.min_pass_gain),
            );
        }
        if !(0.0..0.5).contains(&self.snap_to_vertex) {
            return bad(
                "snap_to_vertex",
                format!("must be in [0, 0.5), got {}", self.snap_to_vertex),
            );
        }
        Ok(())
    }
}

/// Shortens valid paths while keeping them valid.
#[derive(Clone, Debug)]
pub struct PathSimplifier {
    config: SimplifierConfig,
    segment: SegmentChecker,
    a: Vec<f64>,
    b: Vec<f64>,
    c: Vec<f64>,
}

impl PathSimplifier {
    /// A simplifier with the given parameters.
    pub fn new(config: SimplifierConfig) -> Result<Self> {
        config.validate()?;
        Ok(Self {
            segment: SegmentChecker::new(config.motion_checking),
            config,
            a: Vec::new(),
            b: Vec::new(),
            c: Vec::new(),
        })
    }

    /// The parameters.
    pub fn config(&self) -> &SimplifierConfig {
        &self.config
    }

    /// Simplifies a valid `path` (each segment valid under `validator`)
    /// within the configured time limit. Start and goal are kept exactly.
    ///
    /// ```
    /// use std::sync::Arc;
    /// use rand::SeedableRng;
    /// use waymaker::testing::BoxWorld;
    /// use waymaker::{DiscreteMotionValidator, JointPath};
    /// use waymaker_planners::simplify::{PathSimplifier, SimplifierConfig};
    /// let mv = DiscreteMotionValidator::new(Arc::new(BoxWorld::default()), 0.01);
    /// let zigzag = JointPath::new(vec![
    ///     vec![-0.8, 0.8], vec![-0.5, 0.6], vec![-0.3, 0.9], vec![0.0, 0.7], vec![0.8, 0.8],
    /// ]);
    /// let mut s = PathSimplifier::new(SimplifierConfig::default()).unwrap();
    /// let mut rng = waymaker::SeededRng::seed_from_u64(0);
    /// let short = s.simplify(&zigzag, &mv, &mut rng);
    /// assert!(short.length() < zigzag.length());
    /// assert_eq!(short.goal(), zigzag.goal());
    /// ```
    pub fn simplify(
        &mut self,
        path: &JointPath,
        validator: &dyn MotionValidator,
        rng: &mut SeededRng,
    ) -> JointPath {
        let budget = PlanningBudget {
            time_limit_s: Some(self.config.time_limit_s),
            max_iterations: None,
        };
        let clock = BudgetClock::start(&budget);
        let mut states = path.states.clone();
        if states.len() < 3 {
            return JointPath::new(states);
        }
        let mut length = polyline_length(&states);
        for _ in 0..self.config.max_passes {
            self.simplify_pass(&mut states, validator, rng, &clock);
            let shorter = polyline_length(&states);
            let gain = (length - shorter) / length.max(f64::MIN_POSITIVE);
            length = shorter;
            if gain <= self.config.min_pass_gain || clock.out_of_time() || states.len() < 3 {
                break;
            }
        }
        JointPath::new(states)
    }

    /// One pass of OMPL's sequence: vertex reduction, shortcuts, corner
    /// cutting and vertex reduction again, each while it improves.
    fn simplify_pass(
        &mut self,
        states: &mut Vec<Vec<f64>>,
        validator: &dyn MotionValidator,
        rng: &mut SeededRng,
        clock: &BudgetClock,
    ) {
        let mut rounds = 0;
        while rounds < self.config.max_rounds && !clock.out_of_time() {
            rounds += 1;
            if !self.reduce_vertices(states, validator, rng, clock) {
                break;
            }
        }
        rounds = 0;
        while rounds < self.config.max_rounds && !clock.out_of_time() {
            rounds += 1;
            if !self.shortcut(states, validator, rng, clock) {
                break;
            }
        }
        if self.config.bspline_steps > 0 && !clock.out_of_time() {
            let min_change = polyline_length(states) / 100.0;
            self.smooth_bspline(states, validator, min_change, clock);
            // Corner cutting multiplies the vertices; drop the redundant ones.
            self.remove_duplicates(states);
            rounds = 0;
            while rounds < self.config.max_rounds && !clock.out_of_time() {
                rounds += 1;
                if !self.reduce_vertices(states, validator, rng, clock) {
                    break;
                }
            }
        }
    }

    /// OMPL's `reduceVertices`: joins random vertex pairs by a straight
    /// segment when it is valid. Returns whether any vertex was removed.
    pub fn reduce_vertices(
        &mut self,
        states: &mut Vec<Vec<f64>>,
        validator: &dyn MotionValidator,
        rng: &mut SeededRng,
        clock: &BudgetClock,
    ) -> bool {
        let max_steps = states.len();
        let mut no_change = 0;
        let mut changed = false;
        let mut step = 0;
        while step < max_steps && no_change < max_steps && states.len() >= 3 {
            step += 1;
            if clock.out_of_time() {
                break;
            }
            let max_n = states.len() - 1;
            let range = ((states.len() as f64 * self.config.range_ratio).round() as usize).max(1);
            let p1 = rng.random_range(0..=max_n);
            let p2 = rng.random_range(p1.saturating_sub(range)..=(p1 + range).min(max_n));
            let (p1, p2) = (p1.min(p2), p1.max(p2));
            if p2 - p1 < 2 {
                no_change += 1;
                continue;
            }
            if self
                .segment
                .motion_between_valid(validator, &states[p1], &states[p2])
            {
                states.drain(p1 + 1..p2);
                no_change = 0;
                changed = true;
            } else {
                no_change += 1;
            }
        }
        changed
    }

    /// OMPL's `shortcutPath`: joins two random points anywhere on the path
    /// (snapped to a vertex when close) when the straight segment between
    /// them is valid and shorter. The pieces from the neighbouring vertices
    /// to the new points are checked too, so the path stays valid at the
    /// resolution. Returns whether the path got shorter.
    pub fn shortcut(
        &mut self,
        states: &mut Vec<Vec<f64>>,
        validator: &dyn MotionValidator,
        rng: &mut SeededRng,
        clock: &BudgetClock,
    ) -> bool {
        if states.len() < 3 {
            return false;
        }
        let max_steps = states.len();
        let mut cumulative = Vec::with_capacity(states.len());
        let mut changed = false;
        let mut no_change = 0;
        let mut step = 0;
        while step < max_steps && no_change < max_steps && states.len() >= 3 {
            step += 1;
            if clock.out_of_time() {
                break;
            }
            cumulative.clear();
            cumulative.push(0.0);
            for w in states.windows(2) {
                let last = *cumulative.last().unwrap_or(&0.0);
                cumulative.push(last + distance(&w[0], &w[1]));
            }
            let length = *cumulative.last().unwrap_or(&0.0);
            if length <= 0.0 {
                break;
            }
            let snap = self.config.snap_to_vertex * length;
            let reach = self.config.range_ratio * length;
            let t0: f64 = rng.random::<f64>() * length;
            let lo = (t0 - reach).max(0.0);
            let hi = (t0 + reach).min(length);
            let t1 = lo + rng.random::<f64>() * (hi - lo);
            let (t0, t1) = (t0.min(t1), t0.max(t1));
            if t1 - t0 < snap {
                no_change += 1;
                continue;
            }
            let p0 = locate(&cumulative, t0, snap);
            let p1 = locate(&cumulative, t1, snap);
            // p = (segment index, fraction) or a vertex (fraction 0).
            let (i0, f0) = p0;
            let (i1, f1) = p1;
            // The first kept vertex after the new segment; at least one
            // vertex must be cut out for the path to get shorter.
            let after = if f1 > 0.0 { i1 + 1 } else { i1 };
            if after < i0 + 2 {
                no_change += 1;
                continue;
            }
            self.a.clear();
            self.a.extend_from_slice(&states[i0]);
            if f0 > 0.0 {
                self.a.resize(states[i0].len(), 0.0);
                interpolate_into(&states[i0], &states[i0 + 1], f0, &mut self.a);
            }
            self.b.clear();
            self.b.extend_from_slice(&states[i1]);
            if f1 > 0.0 {
                interpolate_into(&states[i1], &states[i1 + 1], f1, &mut self.b);
            }
            // Length of the part replaced, vertex to vertex.
            let old = cumulative[after] - cumulative[i0];
            let new = distance(&states[i0], &self.a)
                + distance(&self.a, &self.b)
                + distance(&self.b, &states[after]);
            if new >= old - 1e-12 * old.max(1.0) {
                no_change += 1;
                continue;
            }
            let seg = &mut self.segment;
            let ok = (f0 == 0.0 || seg.state(validator, &self.a))
                && (f1 == 0.0 || seg.state(validator, &self.b))
                && seg.motion_between_valid(validator, &self.a, &self.b)
                && (f0 == 0.0 || seg.motion_between_valid(validator, &states[i0], &self.a))
                && (f1 == 0.0 || seg.motion_between_valid(validator, &self.b, &states[after]));
            if !ok {
                no_change += 1;
                continue;
            }
            let mut insert = Vec::with_capacity(2);
            if f0 > 0.0 {
                insert.push(self.a.clone());
            }
            if f1 > 0.0 {
                insert.push(self.b.clone());
            }
            states.splice(i0 + 1..after, insert);
            changed = true;
            no_change = 0;
        }
        changed
    }

    /// OMPL's `smoothBSpline`: subdivides the path and moves every other
    /// vertex to the midpoint of its neighbours' midpoints when both new
    /// segments are valid, up to `bspline_steps` passes.
    pub fn smooth_bspline(
        &mut self,
        states: &mut Vec<Vec<f64>>,
        validator: &dyn MotionValidator,
        min_change: f64,
        clock: &BudgetClock,
    ) {
        for _ in 0..self.config.bspline_steps {
            if clock.out_of_time() {
                return;
            }
            // Subdivide: insert the midpoint of every segment. A midpoint of
            // a valid segment is not one of its resolution samples, so the
            // halves are checked before the subdivision is kept.
            let mut sub = Vec::with_capacity(states.len() * 2);
            sub.push(states[0].clone());
            for w in states.windows(2) {
                let mid = waymaker::space::interpolate(&w[0], &w[1], 0.5);
                let ok = self.segment.state(validator, &mid)
                    && self.segment.motion_between_valid(validator, &w[0], &mid)
                    && self.segment.motion_between_valid(validator, &mid, &w[1]);
                if ok {
                    sub.push(mid);
                }
                sub.push(w[1].clone());
            }
            *states = sub;
            let mut moved = 0;
            let mut i = 1;
            while i + 1 < states.len() {
                if clock.out_of_time() {
                    return;
                }
                let dof = states[i].len();
                self.a.resize(dof, 0.0);
                self.b.resize(dof, 0.0);
                self.c.resize(dof, 0.0);
                interpolate_into(&states[i - 1], &states[i], 0.5, &mut self.a);
                interpolate_into(&states[i], &states[i + 1], 0.5, &mut self.b);
                interpolate_into(&self.a, &self.b, 0.5, &mut self.c);
                if distance(&states[i], &self.c) > min_change {
                    let seg = &mut self.segment;
                    let ok = seg.state(validator, &self.c)
                        && seg.motion_between_valid(validator, &states[i - 1], &self.c)
                        && seg.motion_between_valid(validator, &self.c, &states[i + 1]);
                    if ok {
                        states[i].copy_from_slice(&self.c);
                        moved += 1;
                    }
                }
                i += 2;
            }
            if moved == 0 {
                return;
            }
        }
    }

    /// Drops repeated consecutive states (zero-length segments); the other
    /// segments do not change.
    fn remove_duplicates(&self, states: &mut Vec<Vec<f64>>) {
        states.dedup_by(|b, a| a == b);
    }
}

/// Locates arc-length `t` on the path: `(segment index, fraction)`, with
/// fraction 0 meaning the vertex at that index (snapped within `snap`).
fn locate(cumulative: &[f64], t: f64, snap: f64) -> (usize, f64) {
    let n = cumulative.len();
    // First vertex whose arc length exceeds t.
    let j = cumulative.partition_point(|&c| c <= t).clamp(1, n - 1);
    let i = j - 1;
    let seg = cumulative[j] - cumulative[i];
    if t - cumulative[i] <= snap || seg <= 0.0 {
        return (i, 0.0);
    }
    if cumulative[j] - t <= snap {
        return (j, 0.0);
    }
    (i, (t - cumulative[i]) / seg)
}
