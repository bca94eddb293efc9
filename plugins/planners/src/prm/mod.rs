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
//!
//! The parts: `config` holds the two configurations, `roadmap` the
//! learning phase (milestones, edges, components), `query` the query phase
//! (attach, search, lazy validation, detach) and `expansion` the
//! RRT-Connect expansion between a query's start and goal components.

mod config;
mod expansion;
mod query;
mod roadmap;

pub use config::{LazyPrmConfig, PrmConfig};
pub use roadmap::GrowthReport;

use waymaker::error::{require_non_negative, require_positive};
use waymaker::{
    Error, JointPath, MotionValidator, Planner, PlannerOutcome, PlannerStats, PlannerStatus,
    PlanningBudget, PlanningProblem, Result, SeededRng,
};

use crate::budget::BudgetClock;
use crate::graph::{AStar, Graph, UnionFind};
use crate::motion::{MotionChecking, SegmentChecker};
use crate::nn::{FlatStates, KdIndex};

use query::Answer;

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

impl Prm {
    /// A regular PRM (every roadmap edge checked when added).
    pub fn new(config: PrmConfig) -> Result<Self> {
        Self::check_positive("<prm>", "k_neighbors", config.k_neighbors)?;
        require_non_negative(
            "<prm>",
            "expansion_coarse_factor",
            config.expansion_coarse_factor,
        )?;
        if let Some(r) = config.expansion_range {
            require_positive("<prm>", "expansion_range", r)?;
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
        require_non_negative("<lazy_prm>", "coarse_factor", config.coarse_factor)?;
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
