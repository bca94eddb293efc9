//! The roadmap graph: compact adjacency over edge ids, connected components,
//! and A* with reusable buffers.

use std::cmp::Ordering;
use std::collections::BinaryHeap;

use crate::nn::FlatStates;

/// What is known about an edge's segment.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum EdgeStatus {
    /// Not checked yet (lazy roadmaps).
    Unknown,
    /// Checked and valid.
    Valid,
    /// Checked and blocked; A* skips it.
    Invalid,
}

/// An undirected edge.
#[derive(Clone, Copy, Debug)]
pub struct Edge {
    /// One end.
    pub a: u32,
    /// The other end.
    pub b: u32,
    /// Validity knowledge.
    pub status: EdgeStatus,
}

impl Edge {
    /// The end that is not `u`.
    #[inline]
    pub fn other(&self, u: u32) -> u32 {
        if self.a == u {
            self.b
        } else {
            self.a
        }
    }
}

/// Disjoint sets with path halving and union by size.
#[derive(Clone, Debug, Default)]
pub struct UnionFind {
    parent: Vec<u32>,
    size: Vec<u32>,
}

impl UnionFind {
    /// Removes every element.
    pub fn clear(&mut self) {
        self.parent.clear();
        self.size.clear();
    }

    /// Adds a singleton; returns its id.
    pub fn push(&mut self) -> u32 {
        let i = self.parent.len() as u32;
        self.parent.push(i);
        self.size.push(1);
        i
    }

    /// Number of elements.
    pub fn len(&self) -> usize {
        self.parent.len()
    }

    /// Whether there is no element.
    pub fn is_empty(&self) -> bool {
        self.parent.is_empty()
    }

    /// Representative of `x`'s set.
    #[inline]
    pub fn find(&mut self, mut x: u32) -> u32 {
        while self.parent[x as usize] != x {
            let p = self.parent[x as usize];
            self.parent[x as usize] = self.parent[p as usize];
            x = self.parent[x as usize];
        }
        x
    }

    /// Merges the sets of `a` and `b`.
    pub fn union(&mut self, a: u32, b: u32) {
        let (ra, rb) = (self.find(a), self.find(b));
        if ra == rb {
            return;
        }
        let (big, small) = if self.size[ra as usize] >= self.size[rb as usize] {
            (ra, rb)
        } else {
            (rb, ra)
        };
        self.parent[small as usize] = big;
        self.size[big as usize] += self.size[small as usize];
    }
}

/// An undirected graph over states, with edge ids.
#[derive(Clone, Debug, Default)]
pub struct Graph {
    /// Edge ids incident to each vertex.
    pub adjacency: Vec<Vec<u32>>,
    /// Every edge.
    pub edges: Vec<Edge>,
}

impl Graph {
    /// Removes everything.
    pub fn clear(&mut self) {
        self.adjacency.clear();
        self.edges.clear();
    }

    /// Adds a vertex; returns its id.
    pub fn add_vertex(&mut self) -> u32 {
        self.adjacency.push(Vec::new());
        (self.adjacency.len() - 1) as u32
    }

    /// Adds an edge; returns its id.
    pub fn add_edge(&mut self, a: u32, b: u32, status: EdgeStatus) -> u32 {
        let id = self.edges.len() as u32;
        self.edges.push(Edge { a, b, status });
        self.adjacency[a as usize].push(id);
        self.adjacency[b as usize].push(id);
        id
    }

    /// Removes the vertices from `n_vertices` on and the edges from
    /// `n_edges` on; the removed edges must only touch removed vertices or
    /// be the last ones in their kept ends' lists.
    pub fn truncate(&mut self, n_vertices: usize, n_edges: usize) {
        for e in n_edges..self.edges.len() {
            let Edge { a, b, .. } = self.edges[e];
            for v in [a, b] {
                if (v as usize) < n_vertices {
                    self.adjacency[v as usize].retain(|&x| (x as usize) < n_edges);
                }
            }
        }
        self.edges.truncate(n_edges);
        self.adjacency.truncate(n_vertices);
    }
}

#[derive(Clone, Copy, Debug)]
struct Open {
    f: f64,
    node: u32,
}

impl PartialEq for Open {
    fn eq(&self, other: &Self) -> bool {
        self.cmp(other) == Ordering::Equal
    }
}
impl Eq for Open {}
impl PartialOrd for Open {
    fn partial_cmp(&self, other: &Self) -> Option<Ordering> {
        Some(self.cmp(other))
    }
}
impl Ord for Open {
    fn cmp(&self, other: &Self) -> Ordering {
        // Min-heap on f, ties broken by node id for determinism.
        other
            .f
            .total_cmp(&self.f)
            .then_with(|| other.node.cmp(&self.node))
    }
}

/// A* over a [`Graph`] with Euclidean edge costs and heuristic; the buffers
/// are kept between searches (a generation stamp avoids clearing them).
#[derive(Clone, Debug, Default)]
pub struct AStar {
    g: Vec<f64>,
    parent: Vec<u32>,
    stamp: Vec<u32>,
    closed: Vec<u32>,
    generation: u32,
    heap: BinaryHeap<Open>,
}

impl AStar {
    /// Shortest path `from -> to` over edges that are not
    /// [`EdgeStatus::Invalid`], as vertex ids, or `None`. Also writes the
    /// edge ids along it into `edges_out`.
    pub fn search(
        &mut self,
        graph: &Graph,
        states: &FlatStates,
        from: u32,
        to: u32,
        path_out: &mut Vec<u32>,
        edges_out: &mut Vec<u32>,
    ) -> bool {
        let n = graph.adjacency.len();
        if self.g.len() < n {
            self.g.resize(n, f64::INFINITY);
            self.parent.resize(n, u32::MAX);
            self.stamp.resize(n, 0);
            self.closed.resize(n, 0);
        }
        self.generation = self.generation.wrapping_add(1);
        if self.generation == 0 {
            self.stamp.iter_mut().for_each(|s| *s = 0);
            self.closed.iter_mut().for_each(|s| *s = 0);
            self.generation = 1;
        }
        let gen = self.generation;
        self.heap.clear();
        let goal = states.get(to);
        let h = |v: u32| crate::nn::squared_distance(states.get(v), goal).sqrt();
        self.g[from as usize] = 0.0;
        self.parent[from as usize] = u32::MAX;
        self.stamp[from as usize] = gen;
        self.heap.push(Open {
            f: h(from),
            node: from,
        });
        let mut parent_edge_found = false;
        while let Some(Open { node: u, .. }) = self.heap.pop() {
            if self.closed[u as usize] == gen {
                continue;
            }
            self.closed[u as usize] = gen;
            if u == to {
                parent_edge_found = true;
                break;
            }
            let gu = self.g[u as usize];
            let su = states.get(u);
            for &e in &graph.adjacency[u as usize] {
                let edge = graph.edges[e as usize];
                if edge.status == EdgeStatus::Invalid {
                    continue;
                }
                let v = edge.other(u);
                if self.closed[v as usize] == gen {
                    continue;
                }
                let gv = gu + crate::nn::squared_distance(su, states.get(v)).sqrt();
                if self.stamp[v as usize] != gen || gv < self.g[v as usize] {
                    self.stamp[v as usize] = gen;
                    self.g[v as usize] = gv;
                    self.parent[v as usize] = e;
                    self.heap.push(Open {
                        f: gv + h(v),
                        node: v,
                    });
                }
            }
        }
        path_out.clear();
        edges_out.clear();
        if !parent_edge_found {
            return false;
        }
        let mut v = to;
        path_out.push(v);
        while v != from {
            let e = self.parent[v as usize];
            edges_out.push(e);
            v = graph.edges[e as usize].other(v);
            path_out.push(v);
        }
        path_out.reverse();
        edges_out.reverse();
        true
    }
}
