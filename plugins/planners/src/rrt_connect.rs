//! RRT-Connect (Kuffner & LaValle, 2000): two trees, one rooted at the start
//! and one at the goal, that take turns to *extend* toward a random sample
//! and to *connect* (extend repeatedly) toward the other tree's new state.

use rand::Rng;
use serde::{Deserialize, Serialize};
use waymaker::error::{require_non_negative, require_positive};
use waymaker::{
    JointPath, MotionValidator, Planner, PlannerConfig, PlannerOutcome, PlannerStats,
    PlannerStatus, PlanningBudget, PlanningProblem, Result, SeededRng,
};

use crate::budget::BudgetClock;
use crate::extend::{steer, Grow, Steer};
use crate::motion::{MotionChecking, SegmentChecker, StridePass};
use crate::nn::{FlatStates, KdIndex};

/// OMPL's default range: this fraction of the space's maximum extent.
pub const DEFAULT_RANGE_FRACTION: f64 = 0.2;

/// Parameters of [`RrtConnect`] (`type = "rrt_connect"`).
///
/// ```
/// use waymaker::PlannerConfig;
/// use waymaker_planners::RrtConnectConfig;
/// // In a config file: `type = "rrt_connect"` and these fields.
/// let cfg: RrtConnectConfig = toml::from_str("range = 1.5").unwrap();
/// assert_eq!(cfg.range, Some(1.5));
/// assert_eq!(cfg.build().unwrap().name(), "rrt_connect");
/// ```
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct RrtConnectConfig {
    /// Longest extension (joint-space distance). `None`: OMPL's default,
    /// 0.2 × the joint limits' maximum extent.
    pub range: Option<f64>,
    /// Tree edges are checked at `coarse_factor` × the validator's
    /// resolution while the trees grow (every `coarse_factor`-th sample of
    /// the full-resolution check, the factor rounded down to a whole
    /// number); the edges of a candidate solution are then checked at the
    /// full resolution, skipping the samples already checked, and a blocked
    /// edge's subtree is dropped (lazy collision checking). 1 checks every
    /// edge fully as it is added (OMPL's behaviour). Ignored with
    /// `motion_checking = "validator"`.
    pub coarse_factor: f64,
    /// When an extension's end state is invalid, retry at half the step
    /// this many times before the extension is trapped (0: OMPL's
    /// behaviour). Connect steps never back off.
    pub backoff: usize,
    /// How segments are checked.
    pub motion_checking: MotionChecking,
}

/// Default of [`RrtConnectConfig::coarse_factor`].
pub const DEFAULT_COARSE_FACTOR: f64 = 8.0;

impl Default for RrtConnectConfig {
    fn default() -> Self {
        Self {
            range: None,
            coarse_factor: DEFAULT_COARSE_FACTOR,
            backoff: 2,
            motion_checking: MotionChecking::Bisection,
        }
    }
}

#[typetag::serde(name = "rrt_connect")]
impl PlannerConfig for RrtConnectConfig {
    fn build(&self) -> Result<Box<dyn Planner>> {
        Ok(Box::new(RrtConnect::new(self.clone())?))
    }
}

/// One search tree: states stored flat, parent indices (`u32::MAX` at the
/// root).
#[derive(Clone, Debug, Default)]
struct Tree {
    states: FlatStates,
    parents: Vec<u32>,
    /// Whether the edge to the parent was checked at the full resolution
    /// (otherwise only its coarse samples were).
    verified: Vec<bool>,
    remap: Vec<u32>,
    /// Nearest-neighbour index over `states` (a linear scan while small).
    index: KdIndex,
    nearest_buf: Vec<(f64, u32)>,
}

impl Tree {
    fn reset(&mut self, root: &[f64]) {
        self.states.reset(root.len());
        self.parents.clear();
        self.verified.clear();
        self.index.invalidate();
        self.states.push(root);
        self.parents.push(u32::MAX);
        self.verified.push(true);
    }

    fn add(&mut self, q: &[f64], parent: u32, verified: bool) -> u32 {
        self.parents.push(parent);
        self.verified.push(verified);
        self.states.push(q)
    }

    /// Drops node `i` and all its descendants. Parents always precede
    /// their children, so one pass in index order finds and compacts them.
    fn remove_subtree(&mut self, i: u32) {
        let n = self.parents.len();
        let dof = self.states.dof();
        self.index.invalidate();
        self.remap.clear();
        self.remap.resize(n, u32::MAX);
        let mut kept = 0u32;
        let mut buf = vec![0.0; dof];
        for k in 0..n {
            let p = self.parents[k];
            let dead = k as u32 == i || (p != u32::MAX && self.remap[p as usize] == u32::MAX);
            if dead {
                continue;
            }
            self.remap[k] = kept;
            let kk = kept as usize;
            self.parents[kk] = if p == u32::MAX {
                p
            } else {
                self.remap[p as usize]
            };
            self.verified[kk] = self.verified[k];
            if kk != k {
                buf.copy_from_slice(self.states.get(k as u32));
                self.states.set(kept, &buf);
            }
            kept += 1;
        }
        self.parents.truncate(kept as usize);
        self.verified.truncate(kept as usize);
        self.states.truncate(kept as usize);
    }

    /// Index and squared distance of the state nearest to `q`.
    fn nearest(&mut self, q: &[f64]) -> Option<(u32, f64)> {
        if self.states.len() < crate::nn::KD_MIN_STATES {
            return self.states.nearest(q);
        }
        self.index.sync(&self.states);
        self.index.k_nearest(
            &self.states,
            q,
            1,
            usize::MAX,
            |_| true,
            &mut self.nearest_buf,
        );
        self.nearest_buf.first().map(|&(d, i)| (i, d))
    }

    /// Pushes the states from `i` up to the root onto `out`.
    fn chain_to_root(&self, mut i: u32, out: &mut Vec<Vec<f64>>) {
        while i != u32::MAX {
            out.push(self.states.get(i).to_vec());
            i = self.parents[i as usize];
        }
    }
}

/// The RRT-Connect planner. It keeps its trees' memory between queries (no
/// allocation in the inner loop once warm) but no knowledge of the scene.
#[derive(Clone, Debug)]
pub struct RrtConnect {
    config: RrtConnectConfig,
    start_tree: Tree,
    goal_tree: Tree,
    segment: SegmentChecker,
    sample: Vec<f64>,
    new_state: Vec<f64>,
    target: Vec<f64>,
}

impl RrtConnect {
    /// A planner with the given parameters.
    pub fn new(config: RrtConnectConfig) -> Result<Self> {
        if let Some(r) = config.range {
            require_positive("<rrt_connect>", "range", r)?;
        }
        // 1 or less: every edge is checked at the full resolution at once.
        require_non_negative("<rrt_connect>", "coarse_factor", config.coarse_factor)?;
        Ok(Self {
            segment: SegmentChecker::new(config.motion_checking),
            config,
            start_tree: Tree::default(),
            goal_tree: Tree::default(),
            sample: Vec::new(),
            new_state: Vec::new(),
            target: Vec::new(),
        })
    }

    /// The parameters.
    pub fn config(&self) -> &RrtConnectConfig {
        &self.config
    }

    /// The range used on `validator`'s space.
    pub fn range_for(&self, validator: &dyn MotionValidator) -> f64 {
        self.config.range.unwrap_or_else(|| {
            DEFAULT_RANGE_FRACTION * validator.state_checker().joint_limits().maximum_extent()
        })
    }

    /// Number of states in the two trees after the last query.
    pub fn tree_sizes(&self) -> (usize, usize) {
        (self.start_tree.states.len(), self.goal_tree.states.len())
    }

    /// Extends `tree` one step (at most `range`) toward `target`. Segments
    /// are checked in the direction of the final path: from the tree for the
    /// start tree, toward the tree for the goal tree.
    #[allow(clippy::too_many_arguments)]
    fn grow(
        tree: &mut Tree,
        is_start_tree: bool,
        target: &[f64],
        range: f64,
        coarse: Option<usize>,
        backoff: usize,
        validator: &dyn MotionValidator,
        segment: &mut SegmentChecker,
        new_state: &mut Vec<f64>,
    ) -> Grow {
        let Some((near_index, d2)) = tree.nearest(target) else {
            return Grow::Trapped;
        };
        let near = tree.states.get(near_index);
        let steered = steer(near, target, d2, range, backoff, new_state, |q, _| {
            segment.state(validator, q)
        });
        let reach = match steered {
            Steer::AtNearest => return Grow::Reached(near_index),
            Steer::Blocked => return Grow::Trapped,
            Steer::Valid { reached } => reached,
        };
        let (from, to) = if is_start_tree {
            (near, &new_state[..])
        } else {
            (&new_state[..], near)
        };
        let valid = match coarse {
            Some(stride) => {
                segment.interior_strided(validator, from, to, stride, StridePass::Multiples)
            }
            None => segment.motion_between_valid(validator, from, to),
        };
        if !valid {
            return Grow::Trapped;
        }
        let i = tree.add(new_state, near_index, coarse.is_none());
        Grow::at(i, reach)
    }
}

impl RrtConnect {
    /// Checks the not yet verified edges of the candidate solution through
    /// `start_index` and `goal_index` at the full resolution (the samples
    /// the coarse pass skipped), in the path's
    /// direction. A blocked edge's subtree is dropped and `false` returned.
    fn verify(
        &mut self,
        validator: &dyn MotionValidator,
        stride: usize,
        start_index: u32,
        goal_index: u32,
    ) -> bool {
        for is_start in [true, false] {
            let (tree, mut i) = if is_start {
                (&mut self.start_tree, start_index)
            } else {
                (&mut self.goal_tree, goal_index)
            };
            while tree.parents[i as usize] != u32::MAX {
                let p = tree.parents[i as usize];
                if !tree.verified[i as usize] {
                    let (a, b) = (tree.states.get(p), tree.states.get(i));
                    let (from, to) = if is_start { (a, b) } else { (b, a) };
                    let rest = StridePass::Others;
                    if !self
                        .segment
                        .interior_strided(validator, from, to, stride, rest)
                    {
                        tree.remove_subtree(i);
                        return false;
                    }
                    tree.verified[i as usize] = true;
                }
                i = p;
            }
        }
        true
    }
}

impl Planner for RrtConnect {
    fn name(&self) -> &str {
        "rrt_connect"
    }

    fn plan(
        &mut self,
        problem: &PlanningProblem<'_>,
        budget: &PlanningBudget,
        rng: &mut SeededRng,
    ) -> PlannerOutcome {
        let clock = BudgetClock::start(budget);
        let validator = problem.validator;
        let checker = validator.state_checker();
        let dof = checker.dof();
        let done = |status, iterations| {
            PlannerOutcome::failure(
                status,
                PlannerStats {
                    iterations,
                    time_s: clock.elapsed_s(),
                    straight_line: false,
                },
            )
        };
        if problem.start.len() != dof || !checker.is_valid(problem.start) {
            return done(PlannerStatus::InvalidStart, 0);
        }
        if problem.goal.len() != dof || !checker.is_valid(problem.goal) {
            return done(PlannerStatus::InvalidGoal, 0);
        }
        let range = self.range_for(validator);
        let stride = self.config.coarse_factor.floor() as usize;
        let coarse = (self.config.motion_checking == MotionChecking::Bisection && stride > 1)
            .then_some(stride);
        let bounds = checker.joint_limits().bounds().to_vec();
        self.start_tree.reset(problem.start);
        self.goal_tree.reset(problem.goal);
        self.sample.resize(dof, 0.0);
        let mut extend_start = true;
        let mut iterations = 0;
        while !clock.exhausted(iterations) {
            iterations += 1;
            for (x, &(lo, hi)) in self.sample.iter_mut().zip(&bounds) {
                *x = lo + (hi - lo) * rng.random::<f64>();
            }
            let (tree, other) = if extend_start {
                (&mut self.start_tree, &mut self.goal_tree)
            } else {
                (&mut self.goal_tree, &mut self.start_tree)
            };
            let grown = Self::grow(
                tree,
                extend_start,
                &self.sample,
                range,
                coarse,
                self.config.backoff,
                validator,
                &mut self.segment,
                &mut self.new_state,
            );
            let added = match grown {
                Grow::Trapped => None,
                Grow::Advanced(i) | Grow::Reached(i) => Some(i),
            };
            if let Some(added) = added {
                // Connect: the other tree extends toward the new state until it
                // reaches it or gets trapped.
                self.target.clear();
                self.target.extend_from_slice(tree.states.get(added));
                let connected = loop {
                    match Self::grow(
                        other,
                        !extend_start,
                        &self.target,
                        range,
                        coarse,
                        0,
                        validator,
                        &mut self.segment,
                        &mut self.new_state,
                    ) {
                        Grow::Advanced(_) => continue,
                        Grow::Reached(j) => break Some(j),
                        Grow::Trapped => break None,
                    }
                };
                if let Some(other_index) = connected {
                    let (start_index, goal_index) = if extend_start {
                        (added, other_index)
                    } else {
                        (other_index, added)
                    };
                    if !self.verify(validator, stride, start_index, goal_index) {
                        extend_start = !extend_start;
                        continue;
                    }
                    let mut states = Vec::new();
                    self.start_tree.chain_to_root(start_index, &mut states);
                    states.reverse();
                    let goal_next = self.goal_tree.parents[goal_index as usize];
                    self.goal_tree.chain_to_root(goal_next, &mut states);
                    if goal_next == u32::MAX {
                        // The connection state is the goal root itself: make
                        // the last state the goal, bit for bit.
                        if let Some(last) = states.last_mut() {
                            last.copy_from_slice(problem.goal);
                        }
                    }
                    return PlannerOutcome::solved(
                        JointPath::new(states),
                        PlannerStats {
                            iterations,
                            time_s: clock.elapsed_s(),
                            straight_line: false,
                        },
                    );
                }
            }
            extend_start = !extend_start;
        }
        done(PlannerStatus::Timeout, iterations)
    }
}
