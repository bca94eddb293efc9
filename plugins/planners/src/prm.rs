//! PRM (Kavraki, Švestka, Latombe & Overmars, 1996) with a roadmap that
//! persists across queries on the same static scene, and its lazy variant
//! (Bohlin & Kavraki, 2000) whose edges are checked only when a candidate
//! path uses them.
//!
//! Learning phase: sample valid milestones and join each to its `k` nearest
//! neighbours by valid straight segments (lazy: unchecked). As in the 1996
//! paper, neighbours already in the new milestone's connected component are
//! skipped, except for `max_redundant_edges` of them, which close cycles so
//! that roadmap paths are not needlessly long. Neighbours come from a k-d
//! index ([`crate::nn::KdIndex`]).
//!
//! Query phase: attach start and goal to their nearest milestones in order
//! of distance (one edge per component; the goal stops at the first
//! component the start reaches), A* over the roadmap, and (lazy) check the
//! path's unknown edges, dropping blocked ones and searching again. When a
//! regular roadmap does not connect start and goal, they stay in the
//! roadmap as milestones (as in OMPL's PRM) and the roadmap is expanded
//! between their two components by RRT-Connect until they meet or the
//! budget runs out; the milestones on the bridge persist. The lazy variant
//! does the same when every candidate path was blocked. Otherwise
//! start and goal are detached afterwards, so the roadmap holds only its
//! own milestones.

use rand::Rng;
use serde::{Deserialize, Serialize};
use waymaker::{
    Error, JointPath, MotionValidator, Planner, PlannerConfig, PlannerOutcome, PlannerStats,
    PlannerStatus, PlanningBudget, PlanningProblem, Result, SeededRng,
};

use crate::budget::BudgetClock;
use crate::graph::{AStar, EdgeStatus, Graph, UnionFind};
use crate::motion::{MotionChecking, SegmentChecker};
use crate::nn::{FlatStates, KdIndex};

/// Parameters of [`Prm`] (`type = "prm"`).
///
/// ```
/// use waymaker::PlannerConfig;
/// use waymaker_planners::PrmConfig;
/// // In a config file: `type = "prm"` and these fields.
/// let cfg: PrmConfig = toml::from_str("k_neighbors = 8").unwrap();
/// assert_eq!(cfg.build().unwrap().name(), "prm");
/// ```
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct PrmConfig {
    /// Neighbours each milestone tries to connect to (OMPL's default 10).
    pub k_neighbors: usize,
    /// Neighbours in the same connected component that are still connected
    /// (cycles); 0 is the 1996 paper's forest.
    pub max_redundant_edges: usize,
    /// Milestones the roadmap is grown to before the first query is
    /// answered (the learning phase); 0 grows only on demand.
    pub roadmap_milestones: usize,
    /// Longest extension of the expansion that joins a query's start and
    /// goal components when the roadmap does not connect them. `None`:
    /// RRT-Connect's default, 0.2 × the joint limits' maximum extent.
    pub expansion_range: Option<f64>,
    /// Keep every milestone the expansion adds (`true`), or only those on
    /// the path that joined the components (`false`, the default: the
    /// roadmap keeps the bridge and stays small, so later queries search a
    /// smaller graph).
    pub keep_expansion_trees: bool,
    /// The expansion checks its edges at `expansion_coarse_factor` × the
    /// resolution while it grows (bisection order) and the edges of the
    /// path that joins the components at the full resolution before it is
    /// returned (a blocked one is dropped and the expansion goes on). 1 or
    /// less checks every expansion edge fully.
    pub expansion_coarse_factor: f64,
    /// How segments are checked.
    pub motion_checking: MotionChecking,
}

impl Default for PrmConfig {
    fn default() -> Self {
        Self {
            k_neighbors: 10,
            max_redundant_edges: 2,
            roadmap_milestones: 2000,
            expansion_range: None,
            keep_expansion_trees: false,
            expansion_coarse_factor: crate::rrt_connect::DEFAULT_COARSE_FACTOR,
            motion_checking: MotionChecking::Bisection,
        }
    }
}

/// Parameters of the lazy variant (`type = "lazy_prm"`).
///
/// ```
/// use waymaker::PlannerConfig;
/// use waymaker_planners::LazyPrmConfig;
/// // In a config file: `type = "lazy_prm"` and these fields.
/// let cfg: LazyPrmConfig = toml::from_str("roadmap_milestones = 500").unwrap();
/// assert_eq!(cfg.build().unwrap().name(), "lazy_prm");
/// ```
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct LazyPrmConfig {
    /// Neighbours each milestone is joined to, unchecked.
    pub k_neighbors: usize,
    /// Milestones the roadmap is grown to before the first query.
    pub roadmap_milestones: usize,
    /// Edges are pre-filtered when added by a check at `coarse_factor` ×
    /// the resolution (bisection order, so a blocked edge usually fails in a
    /// few checks); the full-resolution check still happens only along
    /// candidate paths. 0 or 1 adds every edge unchecked (Bohlin & Kavraki's
    /// pure lazy PRM).
    pub coarse_factor: f64,
    /// How segments are checked.
    pub motion_checking: MotionChecking,
}

impl Default for LazyPrmConfig {
    fn default() -> Self {
        Self {
            k_neighbors: 10,
            roadmap_milestones: 4000,
            coarse_factor: 8.0,
            motion_checking: MotionChecking::Bisection,
        }
    }
}

#[typetag::serde(name = "prm")]
impl PlannerConfig for PrmConfig {
    fn build(&self) -> Result<Box<dyn Planner>> {
        Ok(Box::new(Prm::new(self.clone())?))
    }
}

#[typetag::serde(name = "lazy_prm")]
impl PlannerConfig for LazyPrmConfig {
    fn build(&self) -> Result<Box<dyn Planner>> {
        Ok(Box::new(Prm::lazy(self.clone())?))
    }
}

/// How the roadmap was grown.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct GrowthReport {
    /// Milestones in the roadmap afterwards.
    pub milestones: usize,
    /// Edges in the roadmap afterwards.
    pub edges: usize,
    /// Samples drawn (valid or not).
    pub samples: usize,
    /// Seconds spent.
    pub time_s: f64,
}

/// Identity of the static scene a roadmap was built on: the state checker's
/// address, the resolution and the dimension.
type SceneKey = (usize, u64, usize);

fn scene_key(validator: &dyn MotionValidator) -> SceneKey {
    let checker = validator.state_checker();
    (
        checker as *const dyn waymaker::StateValidityChecker as *const () as usize,
        validator.resolution().to_bits(),
        checker.dof(),
    )
}

/// PRM with a persistent roadmap (regular or lazy).
///
/// The roadmap belongs to the scene of the validator it was built with (the
/// state checker object, the resolution): a query on another checker clears
/// it first. Call [`Planner::clear`] when the static scene behind the same
/// checker changes.
#[derive(Clone, Debug)]
pub struct Prm {
    name: &'static str,
    lazy: bool,
    k_neighbors: usize,
    max_redundant_edges: usize,
    roadmap_milestones: usize,
    coarse_factor: f64,
    expansion_range: Option<f64>,
    keep_expansion_trees: bool,
    expansion_coarse_factor: f64,
    scene: Option<SceneKey>,
    states: FlatStates,
    index: KdIndex,
    graph: Graph,
    components: UnionFind,
    segment: SegmentChecker,
    astar: AStar,
    neighbors: Vec<(f64, u32)>,
    sample: Vec<f64>,
    path_vertices: Vec<u32>,
    path_edges: Vec<u32>,
    attached_components: Vec<u32>,
    side: Vec<u8>,
    side_members: [Vec<u32>; 2],
    new_state: Vec<f64>,
}

/// Expansion side of the start's component.
const SIDE_START: u8 = 1;
/// Expansion side of the goal's component.
const SIDE_GOAL: u8 = 2;
/// Halvings of an expansion step whose end state is invalid.
const EXPANSION_BACKOFF: usize = 2;

/// What a query found on the roadmap.
enum Answer {
    /// A path (states from start to goal).
    Path(Vec<Vec<f64>>),
    /// Start and goal (now milestones `s`, `g`) reach no common component.
    Disconnected(u32, u32),
    /// No path (lazy: every candidate was blocked).
    NoPath,
}

/// Result of one expansion step.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Grow {
    /// The segment was blocked.
    Trapped,
    /// A new milestone one range away (index).
    Advanced(u32),
    /// The target is reached (its index).
    Reached(u32),
}

impl Prm {
    /// A regular PRM (every roadmap edge checked when added).
    pub fn new(config: PrmConfig) -> Result<Self> {
        Self::check_positive("<prm>", "k_neighbors", config.k_neighbors)?;
        let cf = config.expansion_coarse_factor;
        if !(cf.is_finite() && cf >= 0.0) {
            return Err(Error::config(
                "<prm>",
                "expansion_coarse_factor",
                format!("must be a finite factor >= 0, got {cf}"),
            ));
        }
        if let Some(r) = config.expansion_range {
            if !(r.is_finite() && r > 0.0) {
                return Err(Error::config(
                    "<prm>",
                    "expansion_range",
                    format!("must be a positive finite distance, got {r}"),
                ));
            }
        }
        let mut prm = Self::with(
            "prm",
            false,
            config.k_neighbors,
            config.max_redundant_edges,
            config.roadmap_milestones,
            0.0,
            config.motion_checking,
        );
        prm.expansion_range = config.expansion_range;
        prm.keep_expansion_trees = config.keep_expansion_trees;
        prm.expansion_coarse_factor = config.expansion_coarse_factor;
        Ok(prm)
    }

    /// A lazy PRM (edges checked only along candidate paths; results kept).
    pub fn lazy(config: LazyPrmConfig) -> Result<Self> {
        Self::check_positive("<lazy_prm>", "k_neighbors", config.k_neighbors)?;
        let cf = config.coarse_factor;
        if !(cf.is_finite() && cf >= 0.0) {
            return Err(Error::config(
                "<lazy_prm>",
                "coarse_factor",
                format!("must be a finite factor >= 0, got {cf}"),
            ));
        }
        let mut prm = Self::with(
            "lazy_prm",
            true,
            config.k_neighbors,
            usize::MAX,
            config.roadmap_milestones,
            config.coarse_factor,
            config.motion_checking,
        );
        // The expansion checks its edges at the same coarse factor.
        prm.expansion_coarse_factor = config.coarse_factor;
        Ok(prm)
    }

    fn check_positive(file: &str, field: &str, v: usize) -> Result<()> {
        if v == 0 {
            Err(Error::config(file, field, "must be at least 1, got 0"))
        } else {
            Ok(())
        }
    }

    fn with(
        name: &'static str,
        lazy: bool,
        k_neighbors: usize,
        max_redundant_edges: usize,
        roadmap_milestones: usize,
        coarse_factor: f64,
        motion_checking: MotionChecking,
    ) -> Self {
        Self {
            name,
            lazy,
            k_neighbors,
            max_redundant_edges,
            roadmap_milestones,
            coarse_factor,
            expansion_range: None,
            keep_expansion_trees: false,
            expansion_coarse_factor: 1.0,
            scene: None,
            states: FlatStates::default(),
            index: KdIndex::default(),
            graph: Graph::default(),
            components: UnionFind::default(),
            segment: SegmentChecker::new(motion_checking),
            astar: AStar::default(),
            neighbors: Vec::new(),
            sample: Vec::new(),
            path_vertices: Vec::new(),
            path_edges: Vec::new(),
            attached_components: Vec::new(),
            side: Vec::new(),
            side_members: [Vec::new(), Vec::new()],
            new_state: Vec::new(),
        }
    }

    /// Whether edges are checked lazily.
    pub fn is_lazy(&self) -> bool {
        self.lazy
    }

    /// Milestones in the roadmap.
    pub fn milestones(&self) -> usize {
        self.states.len()
    }

    /// Edges in the roadmap (lazy: including unchecked and blocked ones).
    pub fn edges(&self) -> usize {
        self.graph.edges.len()
    }

    /// Number of connected components (lazy: optimistic, over unchecked
    /// edges too).
    pub fn components(&mut self) -> usize {
        (0..self.states.len() as u32)
            .filter(|&i| self.components.find(i) == i)
            .count()
    }

    /// Binds the roadmap to `validator`'s scene, clearing it if it was
    /// built on another one.
    fn bind(&mut self, validator: &dyn MotionValidator) {
        let key = scene_key(validator);
        if self.scene != Some(key) {
            self.clear();
            self.scene = Some(key);
            self.states.reset(key.2);
            self.index.invalidate();
        }
    }

    /// Grows the roadmap (learning phase) until `budget` runs out; its
    /// `max_iterations` counts samples drawn.
    pub fn grow(
        &mut self,
        validator: &dyn MotionValidator,
        budget: &PlanningBudget,
        rng: &mut SeededRng,
    ) -> GrowthReport {
        self.grow_to(validator, usize::MAX, budget, rng)
    }

    /// Grows the roadmap until it has `milestones` milestones or `budget`
    /// runs out.
    pub fn grow_to(
        &mut self,
        validator: &dyn MotionValidator,
        milestones: usize,
        budget: &PlanningBudget,
        rng: &mut SeededRng,
    ) -> GrowthReport {
        self.bind(validator);
        let clock = BudgetClock::start(budget);
        let mut samples = 0;
        while self.states.len() < milestones && !clock.exhausted(samples) {
            samples += 1;
            self.try_add_milestone(validator, rng);
        }
        GrowthReport {
            milestones: self.states.len(),
            edges: self.graph.edges.len(),
            samples,
            time_s: clock.elapsed_s(),
        }
    }

    /// Lazy PRM's pre-filter of a new edge `v -> u`: passes when the edge
    /// is valid at `coarse_factor` times the resolution (always when the
    /// factor is at most 1); the full check waits for a candidate path.
    fn lazy_edge_plausible(&mut self, validator: &dyn MotionValidator, v: u32, u: u32) -> bool {
        self.coarse_factor <= 1.0
            || self.segment.interior_at(
                validator,
                self.states.get(v),
                self.states.get(u),
                self.coarse_factor * validator.resolution(),
            )
    }

    /// Draws one uniform sample and adds it as a milestone when valid.
    fn try_add_milestone(&mut self, validator: &dyn MotionValidator, rng: &mut SeededRng) -> bool {
        let checker = validator.state_checker();
        let bounds = checker.joint_limits().bounds();
        self.sample.resize(bounds.len(), 0.0);
        for (x, &(lo, hi)) in self.sample.iter_mut().zip(bounds) {
            *x = lo + (hi - lo) * rng.random::<f64>();
        }
        if !checker.is_valid(&self.sample) {
            return false;
        }
        let n = self.states.len();
        self.index.sync(&self.states);
        self.index.k_nearest(
            &self.states,
            &self.sample,
            self.k_neighbors,
            n,
            |_| true,
            &mut self.neighbors,
        );
        let v = self.states.push(&self.sample);
        self.graph.add_vertex();
        self.components.push();
        let mut redundant = 0;
        for i in 0..self.neighbors.len() {
            let u = self.neighbors[i].1;
            if self.lazy {
                if self.lazy_edge_plausible(validator, v, u) {
                    self.graph.add_edge(v, u, EdgeStatus::Unknown);
                    self.components.union(v, u);
                }
                continue;
            }
            if self.components.find(u) == self.components.find(v) {
                if redundant >= self.max_redundant_edges {
                    continue;
                }
                redundant += 1;
            }
            if self
                .segment
                .motion_between_valid(validator, self.states.get(v), self.states.get(u))
            {
                self.graph.add_edge(v, u, EdgeStatus::Valid);
                self.components.union(v, u);
            }
        }
        true
    }

    /// Adds `q` as a temporary vertex joined to its nearest milestones, in
    /// order of distance; segments run from `q` into the roadmap for the
    /// start (`outward`) and from the roadmap to `q` for the goal. Returns
    /// the vertex and, for a regular roadmap, records the components it
    /// reaches in `attached_components`: one edge per component (a second
    /// edge into a component it already reaches would not change the
    /// answer), and the attachment stops at the first component that is in
    /// `stop_at` (the start's components, when attaching the goal).
    fn attach(
        &mut self,
        validator: &dyn MotionValidator,
        q: &[f64],
        outward: bool,
        n_permanent: usize,
        stop_at: &[u32],
    ) -> u32 {
        self.index.k_nearest(
            &self.states,
            q,
            self.k_neighbors,
            n_permanent,
            |_| true,
            &mut self.neighbors,
        );
        let v = self.states.push(q);
        self.graph.add_vertex();
        self.attached_components.clear();
        for i in 0..self.neighbors.len() {
            let u = self.neighbors[i].1;
            if self.lazy {
                if self.lazy_edge_plausible(validator, v, u) {
                    self.graph.add_edge(v, u, EdgeStatus::Unknown);
                }
                continue;
            }
            let component = self.components.find(u);
            if self.attached_components.contains(&component) {
                continue;
            }
            let (from, to) = if outward {
                (self.states.get(v), self.states.get(u))
            } else {
                (self.states.get(u), self.states.get(v))
            };
            if self.segment.motion_between_valid(validator, from, to) {
                self.graph.add_edge(v, u, EdgeStatus::Valid);
                self.attached_components.push(component);
                if stop_at.contains(&component) {
                    break;
                }
            }
        }
        v
    }

    /// Removes the temporary vertices and edges of a query.
    fn detach(&mut self, n_permanent: usize, n_permanent_edges: usize) {
        self.graph.truncate(n_permanent, n_permanent_edges);
        self.states.truncate(n_permanent);
        if self.index.built() > n_permanent {
            self.index.invalidate();
        }
    }

    /// One query on the current roadmap: attach, search, (lazy) validate.
    /// A regular roadmap whose start and goal reach no common component
    /// keeps them as milestones (as OMPL's PRM does) and answers
    /// [`Answer::Disconnected`] so that the roadmap can be expanded between
    /// them; otherwise the temporary vertices are removed again.
    fn query(
        &mut self,
        validator: &dyn MotionValidator,
        start: &[f64],
        goal: &[f64],
        clock: &BudgetClock,
    ) -> Answer {
        let n = self.states.len();
        let n_edges = self.graph.edges.len();
        let s = self.attach(validator, start, true, n, &[]);
        let start_components = std::mem::take(&mut self.attached_components);
        let g = self.attach(validator, goal, false, n, &start_components);
        let connected = self.lazy
            || self
                .attached_components
                .iter()
                .any(|c| start_components.contains(c));
        if !connected {
            // Keep start and goal: union-find entries s = n, g = n + 1.
            self.components.push();
            self.components.push();
            for &c in &start_components {
                self.components.union(s, c);
            }
            for i in 0..self.attached_components.len() {
                let c = self.attached_components[i];
                self.components.union(g, c);
            }
            self.attached_components = start_components;
            return Answer::Disconnected(s, g);
        }
        self.attached_components = start_components;
        let found = self.search(validator, s, g, clock);
        if found.is_none() && self.lazy && !clock.out_of_time() {
            // Every candidate was blocked: keep start and goal for the
            // expansion, joined to what their unblocked edges reach.
            self.components.push();
            self.components.push();
            for v in [s, g] {
                for k in 0..self.graph.adjacency[v as usize].len() {
                    let edge = self.graph.edges[self.graph.adjacency[v as usize][k] as usize];
                    if edge.status != EdgeStatus::Invalid {
                        self.components.union(v, edge.other(v));
                    }
                }
            }
            return Answer::Disconnected(s, g);
        }
        self.detach(n, n_edges);
        match found {
            Some(path) => Answer::Path(path),
            None => Answer::NoPath,
        }
    }

    /// A* from `s` to `g` (lazy: checking the path's unknown edges and
    /// searching again when one is blocked) and the states along it.
    fn search(
        &mut self,
        validator: &dyn MotionValidator,
        s: u32,
        g: u32,
        clock: &BudgetClock,
    ) -> Option<Vec<Vec<f64>>> {
        while !clock.out_of_time() {
            if !self.astar.search(
                &self.graph,
                &self.states,
                s,
                g,
                &mut self.path_vertices,
                &mut self.path_edges,
            ) {
                return None;
            }
            // Regular roadmaps have unknown edges only from an expansion.
            if self.validate_path(validator) {
                return Some(
                    self.path_vertices
                        .iter()
                        .map(|&v| self.states.get(v).to_vec())
                        .collect(),
                );
            }
        }
        None
    }

    /// Adds a milestone found by the expansion, on `side`.
    fn add_expansion_milestone(&mut self, q: &[f64], side: u8) -> u32 {
        let v = self.states.push(q);
        self.graph.add_vertex();
        self.components.push();
        self.side.push(side);
        self.side_members[(side - 1) as usize].push(v);
        v
    }

    /// Index and squared distance of the milestone on `side` nearest to `q`.
    /// A side much smaller than the roadmap is scanned through its member
    /// list; a large one through the k-d index, filtered.
    fn nearest_on_side(&mut self, q: &[f64], side: u8) -> Option<(u32, f64)> {
        let members = &self.side_members[(side - 1) as usize];
        if members.len() * 4 < self.states.len() {
            let mut best = (u32::MAX, f64::INFINITY);
            for &i in members {
                let d = crate::nn::squared_distance(self.states.get(i), q);
                if d < best.1 || (d == best.1 && i < best.0) {
                    best = (i, d);
                }
            }
            return (best.0 != u32::MAX).then_some(best);
        }
        self.index.sync(&self.states);
        let labels = &self.side;
        self.index.k_nearest(
            &self.states,
            q,
            1,
            usize::MAX,
            |i| labels[i as usize] == side,
            &mut self.neighbors,
        );
        self.neighbors.first().map(|&(d, i)| (i, d))
    }

    /// One RRT extension of `side` toward `target` (at most `range`; an
    /// invalid end state is retried at half the step `backoff` times). When
    /// `target_vertex` is given and reached, the edge goes to that vertex
    /// and no new milestone is made. Segments run from the start's side
    /// outward and into the goal's side.
    fn extend(
        &mut self,
        validator: &dyn MotionValidator,
        side: u8,
        target: &[f64],
        target_vertex: Option<u32>,
        range: f64,
        backoff: usize,
    ) -> Grow {
        let Some((near, d2)) = self.nearest_on_side(target, side) else {
            return Grow::Trapped;
        };
        if d2 == 0.0 {
            return Grow::Reached(near);
        }
        let d = d2.sqrt();
        let mut step = range;
        let mut reach = d <= step;
        let mut new_state = std::mem::take(&mut self.new_state);
        let mut valid = false;
        for attempt in 0..=backoff {
            if attempt > 0 {
                step = 0.5 * step.min(d);
                reach = false;
            }
            new_state.clear();
            if reach {
                new_state.extend_from_slice(target);
            } else {
                let t = step / d;
                let q = self.states.get(near);
                new_state.extend(q.iter().zip(target).map(|(a, b)| a + t * (b - a)));
            }
            // A reached target vertex is a known valid milestone.
            if (reach && target_vertex.is_some()) || self.segment.state(validator, &new_state) {
                valid = true;
                break;
            }
        }
        if valid {
            let q = self.states.get(near);
            let (from, to) = if side == SIDE_START {
                (q, &new_state[..])
            } else {
                (&new_state[..], q)
            };
            valid = if self.expansion_coarse_factor > 1.0 {
                let resolution = self.expansion_coarse_factor * validator.resolution();
                self.segment.interior_at(validator, from, to, resolution)
            } else {
                self.segment.motion_between_valid(validator, from, to)
            };
        }
        let grown = if !valid {
            Grow::Trapped
        } else {
            let v = match (reach, target_vertex) {
                (true, Some(t)) => t,
                _ => self.add_expansion_milestone(&new_state, side),
            };
            let status = if self.expansion_coarse_factor > 1.0 {
                EdgeStatus::Unknown
            } else {
                EdgeStatus::Valid
            };
            self.graph.add_edge(near, v, status);
            self.components.union(near, v);
            if reach {
                Grow::Reached(v)
            } else {
                Grow::Advanced(v)
            }
        };
        self.new_state = new_state;
        grown
    }

    /// Labels the milestones reachable from `s` over edges not known to be
    /// blocked [`SIDE_START`], those reachable from `g` [`SIDE_GOAL`], the
    /// rest 0. Returns whether `g` is reachable from `s`.
    fn label_sides(&mut self, s: u32, g: u32) -> bool {
        self.side.clear();
        self.side.resize(self.states.len(), 0);
        self.side_members.iter_mut().for_each(Vec::clear);
        let mut stack = Vec::new();
        for (root, label) in [(s, SIDE_START), (g, SIDE_GOAL)] {
            if self.side[root as usize] != 0 {
                return true;
            }
            self.side[root as usize] = label;
            stack.push(root);
            while let Some(u) = stack.pop() {
                self.side_members[(label - 1) as usize].push(u);
                for &e in &self.graph.adjacency[u as usize] {
                    let edge = self.graph.edges[e as usize];
                    if edge.status == EdgeStatus::Invalid {
                        continue;
                    }
                    let v = edge.other(u);
                    if self.side[v as usize] == 0 {
                        self.side[v as usize] = label;
                        stack.push(v);
                    }
                }
            }
        }
        false
    }

    /// Expands the roadmap between the start `s` and the goal `g` until
    /// their components meet or the budget runs out: RRT-Connect (Kuffner &
    /// LaValle 2000) whose two trees are the start's and the goal's
    /// connected components, so the roadmap's coverage is used and every
    /// state it adds stays in the roadmap as a milestone joined by a checked
    /// edge. Counts its iterations into `iterations`.
    fn expand_between(
        &mut self,
        validator: &dyn MotionValidator,
        s: u32,
        g: u32,
        clock: &BudgetClock,
        rng: &mut SeededRng,
        iterations: &mut usize,
    ) -> bool {
        let checker = validator.state_checker();
        let range = self.expansion_range.unwrap_or_else(|| {
            crate::rrt_connect::DEFAULT_RANGE_FRACTION * checker.joint_limits().maximum_extent()
        });
        if self.label_sides(s, g) {
            return true;
        }
        let bounds = checker.joint_limits().bounds();
        let mut sample = std::mem::take(&mut self.sample);
        let mut target = Vec::with_capacity(bounds.len());
        let mut side = SIDE_START;
        let mut connected = false;
        while !connected && !clock.exhausted(*iterations) {
            *iterations += 1;
            sample.clear();
            sample.extend(
                bounds
                    .iter()
                    .map(|&(lo, hi)| lo + (hi - lo) * rng.random::<f64>()),
            );
            let added = match self.extend(validator, side, &sample, None, range, EXPANSION_BACKOFF)
            {
                Grow::Trapped => None,
                Grow::Advanced(v) | Grow::Reached(v) => Some(v),
            };
            if let Some(x) = added {
                target.clear();
                target.extend_from_slice(self.states.get(x));
                let other = SIDE_START + SIDE_GOAL - side;
                loop {
                    match self.extend(validator, other, &target, Some(x), range, 0) {
                        Grow::Advanced(_) => continue,
                        Grow::Reached(_) => {
                            connected = true;
                            break;
                        }
                        Grow::Trapped => break,
                    }
                }
            }
            side = SIDE_START + SIDE_GOAL - side;
        }
        self.sample = sample;
        connected
    }

    /// Drops the expansion's milestones (from `first_new` on) and edges
    /// (from `first_new_edge` on) except those on the path just found
    /// (`on_path`), so the roadmap keeps the bridge between the two
    /// components without the trees' dead branches; the components are
    /// recomputed.
    fn prune_expansion(&mut self, first_new: usize, first_new_edge: usize, on_path: bool) {
        let mut kept_states = Vec::new();
        let mut kept_edges = Vec::new();
        let remap = |v: u32, kept: &mut Vec<u32>| -> u32 {
            if (v as usize) < first_new {
                return v;
            }
            match kept.iter().position(|&k| k == v) {
                Some(p) => (first_new + p) as u32,
                None => {
                    kept.push(v);
                    (first_new + kept.len() - 1) as u32
                }
            }
        };
        let mut kept_ids = Vec::new();
        if on_path {
            for (&e, w) in self.path_edges.iter().zip(self.path_vertices.windows(2)) {
                if (e as usize) < first_new_edge {
                    continue;
                }
                let a = remap(w[0], &mut kept_ids);
                let b = remap(w[1], &mut kept_ids);
                kept_edges.push((a, b));
            }
            for &v in &kept_ids {
                kept_states.extend_from_slice(self.states.get(v));
            }
        }
        self.graph.truncate(first_new, first_new_edge);
        self.states.truncate(first_new);
        if self.index.built() > first_new {
            self.index.invalidate();
        }
        for q in kept_states.chunks_exact(self.states.dof()) {
            self.states.push(q);
            self.graph.add_vertex();
        }
        for (a, b) in kept_edges {
            self.graph.add_edge(a, b, EdgeStatus::Valid);
        }
        self.rebuild_components();
    }

    /// Recomputes the connected components over the edges not known to be
    /// blocked.
    fn rebuild_components(&mut self) {
        self.components.clear();
        for _ in 0..self.states.len() {
            self.components.push();
        }
        for e in 0..self.graph.edges.len() {
            let edge = self.graph.edges[e];
            if edge.status != EdgeStatus::Invalid {
                self.components.union(edge.a, edge.b);
            }
        }
    }

    /// Checks the unknown edges of the current A* path, alternating from
    /// both ends, in the path's direction. Returns whether all are valid; a
    /// blocked edge is marked invalid.
    fn validate_path(&mut self, validator: &dyn MotionValidator) -> bool {
        let m = self.path_edges.len();
        let (mut lo, mut hi) = (0usize, m);
        let mut from_front = true;
        while lo < hi {
            let i = if from_front { lo } else { hi - 1 };
            if from_front {
                lo += 1;
            } else {
                hi -= 1;
            }
            from_front = !from_front;
            let e = self.path_edges[i] as usize;
            if self.graph.edges[e].status != EdgeStatus::Unknown {
                continue;
            }
            let (a, b) = (self.path_vertices[i], self.path_vertices[i + 1]);
            let valid = self.segment.motion_between_valid(
                validator,
                self.states.get(a),
                self.states.get(b),
            );
            self.graph.edges[e].status = if valid {
                EdgeStatus::Valid
            } else {
                EdgeStatus::Invalid
            };
            if !valid {
                return false;
            }
        }
        true
    }
}

impl Planner for Prm {
    fn name(&self) -> &str {
        self.name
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
        let mut samples = 0;
        let stats = |iterations: usize| PlannerStats {
            iterations,
            time_s: clock.elapsed_s(),
            straight_line: false,
        };
        if problem.start.len() != dof || !checker.is_valid(problem.start) {
            return PlannerOutcome::failure(PlannerStatus::InvalidStart, stats(0));
        }
        if problem.goal.len() != dof || !checker.is_valid(problem.goal) {
            return PlannerOutcome::failure(PlannerStatus::InvalidGoal, stats(0));
        }
        self.bind(validator);
        while self.states.len() < self.roadmap_milestones && !clock.exhausted(samples) {
            samples += 1;
            self.try_add_milestone(validator, rng);
        }
        let found = match self.query(validator, problem.start, problem.goal, &clock) {
            Answer::Path(states) => Some(states),
            Answer::Disconnected(s, g) => {
                let (first_new, first_new_edge) = (self.states.len(), self.graph.edges.len());
                let mut path = None;
                while self.expand_between(validator, s, g, &clock, rng, &mut samples) {
                    path = self.search(validator, s, g, &clock);
                    if path.is_some() || clock.out_of_time() {
                        break;
                    }
                    // An unknown edge of the bridge was blocked: the
                    // components were optimistic.
                    self.rebuild_components();
                }
                if !self.keep_expansion_trees {
                    self.prune_expansion(first_new, first_new_edge, path.is_some());
                }
                path
            }
            Answer::NoPath => None,
        };
        if let Some(mut states) = found {
            // Bit-exact ends.
            states[0].copy_from_slice(problem.start);
            if let Some(last) = states.last_mut() {
                last.copy_from_slice(problem.goal);
            }
            return PlannerOutcome::solved(JointPath::new(states), stats(samples));
        }
        PlannerOutcome::failure(PlannerStatus::Timeout, stats(samples))
    }

    fn clear(&mut self) {
        self.scene = None;
        self.states.reset(self.states.dof());
        self.index.invalidate();
        self.graph.clear();
        self.components.clear();
    }
}
