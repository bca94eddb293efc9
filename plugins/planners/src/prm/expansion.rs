//! The expansion between a query's start and goal components when the
//! roadmap does not connect them: RRT-Connect whose two trees are the
//! components (labelled as sides), and the pruning of its dead branches
//! afterwards.

use rand::Rng;
use waymaker::{MotionValidator, SeededRng};

use super::Prm;
use crate::budget::BudgetClock;
use crate::extend::{steer, Grow, Steer};
use crate::graph::EdgeStatus;

/// Expansion side of the start's component.
const SIDE_START: u8 = 1;
/// Expansion side of the goal's component.
const SIDE_GOAL: u8 = 2;
/// Halvings of an expansion step whose end state is invalid.
const EXPANSION_BACKOFF: usize = 2;

impl Prm {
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
        let segment = &self.segment;
        let steered = steer(
            self.states.get(near),
            target,
            d2,
            range,
            backoff,
            &mut self.new_state,
            // A reached target vertex is a known valid milestone.
            |q, reach| (reach && target_vertex.is_some()) || segment.state(validator, q),
        );
        let reach = match steered {
            Steer::AtNearest => return Grow::Reached(near),
            Steer::Blocked => return Grow::Trapped,
            Steer::Valid { reached } => reached,
        };
        let new_state = std::mem::take(&mut self.new_state);
        let q = self.states.get(near);
        let (from, to) = if side == SIDE_START {
            (q, &new_state[..])
        } else {
            (&new_state[..], q)
        };
        let valid = if self.expansion_coarse_factor > 1.0 {
            let resolution = self.expansion_coarse_factor * validator.resolution();
            self.segment.interior_at(validator, from, to, resolution)
        } else {
            self.segment.motion_between_valid(validator, from, to)
        };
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
            Grow::at(v, reach)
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
    pub(super) fn expand_between(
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
    pub(super) fn prune_expansion(
        &mut self,
        first_new: usize,
        first_new_edge: usize,
        on_path: bool,
    ) {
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
}
