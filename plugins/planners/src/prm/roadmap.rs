//! The roadmap's learning phase: uniform milestones joined to their `k`
//! nearest neighbours (checked, or pre-filtered for the lazy variant), the
//! growth entry points and their [`GrowthReport`], and the connected
//! components.

use rand::Rng;
use serde::{Deserialize, Serialize};
use waymaker::{MotionValidator, PlanningBudget, SeededRng};

use super::Prm;
use crate::budget::BudgetClock;
use crate::graph::EdgeStatus;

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

impl Prm {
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
    pub(super) fn lazy_edge_plausible(
        &mut self,
        validator: &dyn MotionValidator,
        v: u32,
        u: u32,
    ) -> bool {
        self.coarse_factor <= 1.0
            || self.segment.interior_at(
                validator,
                self.states.get(v),
                self.states.get(u),
                self.coarse_factor * validator.resolution(),
            )
    }

    /// Draws one uniform sample and adds it as a milestone when valid.
    pub(super) fn try_add_milestone(
        &mut self,
        validator: &dyn MotionValidator,
        rng: &mut SeededRng,
    ) -> bool {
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

    /// Recomputes the connected components over the edges not known to be
    /// blocked.
    pub(super) fn rebuild_components(&mut self) {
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
}
