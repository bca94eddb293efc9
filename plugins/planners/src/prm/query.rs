//! The query phase: attach start and goal to the roadmap, A* over it,
//! (lazy) validate the candidate path's unknown edges, and detach the
//! temporary vertices again.

use waymaker::MotionValidator;

use super::Prm;
use crate::budget::BudgetClock;
use crate::graph::EdgeStatus;

/// What a query found on the roadmap.
pub(super) enum Answer {
    /// A path (states from start to goal).
    Path(Vec<Vec<f64>>),
    /// Start and goal (now milestones `s`, `g`) reach no common component.
    Disconnected(u32, u32),
    /// No path (lazy: every candidate was blocked).
    NoPath,
}

impl Prm {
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
    pub(super) fn query(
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
    pub(super) fn search(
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
