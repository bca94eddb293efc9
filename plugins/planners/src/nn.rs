//! Nearest-neighbour search over states stored contiguously.

/// States of one dimension stored in one flat `Vec<f64>` (state `i` is
/// `data[i * dof..(i + 1) * dof]`), with exact nearest and k-nearest queries
/// by a linear scan (Euclidean distance).
///
/// A scan over contiguous `f64` needs no pointer chasing and no allocation;
/// it is as fast as a tree up to about [`KD_MIN_STATES`] states in 4–7
/// dimensions. [`KdIndex`] indexes larger sets.
///
/// ```
/// use waymaker_planners::nn::FlatStates;
/// let mut s = FlatStates::new(2);
/// s.push(&[0.0, 0.0]);
/// s.push(&[1.0, 1.0]);
/// assert_eq!(s.nearest(&[0.9, 0.8]).map(|(i, _)| i), Some(1));
/// ```
#[derive(Clone, Debug, Default)]
pub struct FlatStates {
    dof: usize,
    data: Vec<f64>,
}

impl FlatStates {
    /// An empty set of `dof`-dimensional states.
    pub fn new(dof: usize) -> Self {
        Self {
            dof,
            data: Vec::new(),
        }
    }

    /// Dimension of the states.
    pub fn dof(&self) -> usize {
        self.dof
    }

    /// Removes every state (keeps the memory) and sets the dimension.
    pub fn reset(&mut self, dof: usize) {
        self.dof = dof;
        self.data.clear();
    }

    /// Number of states.
    #[inline]
    pub fn len(&self) -> usize {
        self.data.len().checked_div(self.dof).unwrap_or(0)
    }

    /// Whether there is no state.
    pub fn is_empty(&self) -> bool {
        self.data.is_empty()
    }

    /// Appends a state and returns its index.
    #[inline]
    pub fn push(&mut self, q: &[f64]) -> u32 {
        debug_assert_eq!(q.len(), self.dof);
        let i = self.len() as u32;
        self.data.extend_from_slice(q);
        i
    }

    /// Drops the states from index `len` on.
    pub fn truncate(&mut self, len: usize) {
        self.data.truncate(len * self.dof);
    }

    /// State `i`.
    #[inline]
    pub fn get(&self, i: u32) -> &[f64] {
        let s = i as usize * self.dof;
        &self.data[s..s + self.dof]
    }

    /// Overwrites state `i`.
    #[inline]
    pub fn set(&mut self, i: u32, q: &[f64]) {
        let s = i as usize * self.dof;
        self.data[s..s + self.dof].copy_from_slice(q);
    }

    /// The flat storage.
    pub fn as_flat(&self) -> &[f64] {
        &self.data
    }

    /// Index and squared distance of the state nearest to `q`.
    #[inline]
    pub fn nearest(&self, q: &[f64]) -> Option<(u32, f64)> {
        let mut best = (u32::MAX, f64::INFINITY);
        for (i, s) in self.data.chunks_exact(self.dof).enumerate() {
            let d = squared_distance(s, q);
            if d < best.1 {
                best = (i as u32, d);
            }
        }
        (best.0 != u32::MAX).then_some(best)
    }

    /// The `k` states nearest to `q` as `(squared distance, index)`, nearest
    /// first, written into `out` (cleared first). States whose index is at or
    /// above `limit` are skipped.
    pub fn k_nearest(&self, q: &[f64], k: usize, limit: usize, out: &mut Vec<(f64, u32)>) {
        out.clear();
        if k == 0 {
            return;
        }
        let n = self.len().min(limit);
        for (i, s) in self.data[..n * self.dof].chunks_exact(self.dof).enumerate() {
            let d = squared_distance(s, q);
            if out.len() == k {
                if d >= out[k - 1].0 {
                    continue;
                }
                out.pop();
            }
            let pos = out.partition_point(|&(e, _)| e <= d);
            out.insert(pos, (d, i as u32));
        }
    }
}

/// Squared Euclidean distance.
#[inline]
pub fn squared_distance(a: &[f64], b: &[f64]) -> f64 {
    let mut acc = 0.0;
    for (x, y) in a.iter().zip(b) {
        let d = x - y;
        acc += d * d;
    }
    acc
}

/// Below this many states [`KdIndex`] scans them all: in 4–7 dimensions a
/// contiguous scan is as fast as the tree up to about this size
/// (`examples/nn_bench.rs`).
pub const KD_MIN_STATES: usize = 1500;

/// Points per k-d tree leaf.
const LEAF_SIZE: usize = 12;

#[derive(Clone, Copy, Debug)]
struct KdNode {
    /// Range of `order` covered by the node.
    start: u32,
    end: u32,
    /// Split dimension (`u32::MAX` at a leaf) and value.
    dim: u32,
    split: f64,
    /// Child nodes (left: coordinate <= split).
    left: u32,
    right: u32,
}

/// An exact nearest-neighbour index over a growing [`FlatStates`]: a k-d
/// tree (median splits on the widest dimension) over the states present at
/// the last rebuild, plus a linear scan over the states added since (all of
/// them below [`KD_MIN_STATES`]). The
/// tree is rebuilt when that tail grows past `128 + n / 32` states, so a
/// query scans a bounded tail and the rebuilds cost O(log n) amortized per
/// insertion. Results are identical to [`FlatStates::k_nearest`] (ties by
/// index).
///
/// ```
/// use waymaker_planners::nn::{FlatStates, KdIndex};
/// let mut s = FlatStates::new(2);
/// let mut index = KdIndex::default();
/// for i in 0..1000 {
///     s.push(&[(i % 37) as f64, (i / 37) as f64]);
/// }
/// index.sync(&s);
/// let mut out = Vec::new();
/// index.k_nearest(&s, &[3.2, 4.9], 1, usize::MAX, |_| true, &mut out);
/// assert_eq!(out[0].1, 5 * 37 + 3);
/// ```
#[derive(Clone, Debug, Default)]
pub struct KdIndex {
    nodes: Vec<KdNode>,
    /// Bounding box of each node's states: `dof` lows then `dof` highs.
    boxes: Vec<f64>,
    dof: usize,
    order: Vec<u32>,
    built: usize,
    stack: Vec<(u32, f64)>,
}

impl KdIndex {
    /// Forgets the tree (after states were moved or removed).
    pub fn invalidate(&mut self) {
        self.nodes.clear();
        self.boxes.clear();
        self.order.clear();
        self.built = 0;
    }

    /// States covered by the tree.
    pub fn built(&self) -> usize {
        self.built
    }

    /// Rebuilds the tree when `states` shrank below it or its tail of
    /// unindexed states is long. States below the built count must not
    /// have changed since the last rebuild.
    pub fn sync(&mut self, states: &FlatStates) {
        let n = states.len();
        if n < self.built {
            self.invalidate();
        }
        if n >= KD_MIN_STATES && n - self.built >= 128 + self.built / 32 {
            self.rebuild(states);
        }
    }

    fn rebuild(&mut self, states: &FlatStates) {
        let n = states.len();
        self.order.clear();
        self.order.extend(0..n as u32);
        self.nodes.clear();
        self.boxes.clear();
        self.dof = states.dof();
        self.built = n;
        if n > 0 {
            self.build_node(states, 0, n);
        }
    }

    fn build_node(&mut self, states: &FlatStates, start: usize, end: usize) -> u32 {
        let id = self.nodes.len() as u32;
        self.nodes.push(KdNode {
            start: start as u32,
            end: end as u32,
            dim: u32::MAX,
            split: 0.0,
            left: 0,
            right: 0,
        });
        let dof = states.dof();
        let b = self.boxes.len();
        self.boxes.resize(b + 2 * dof, 0.0);
        let (mut best_dim, mut best_spread) = (0, -1.0);
        for d in 0..dof {
            let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
            for &i in &self.order[start..end] {
                let x = states.get(i)[d];
                lo = lo.min(x);
                hi = hi.max(x);
            }
            self.boxes[b + d] = lo;
            self.boxes[b + dof + d] = hi;
            if hi - lo > best_spread {
                best_spread = hi - lo;
                best_dim = d;
            }
        }
        if end - start <= LEAF_SIZE {
            return id;
        }
        if best_spread <= 0.0 {
            return id;
        }
        let mid = (start + end) / 2;
        self.order[start..end].select_nth_unstable_by(mid - start, |&a, &b| {
            states.get(a)[best_dim].total_cmp(&states.get(b)[best_dim])
        });
        let split = states.get(self.order[mid])[best_dim];
        let left = self.build_node(states, start, mid);
        let right = self.build_node(states, mid, end);
        let node = &mut self.nodes[id as usize];
        node.dim = best_dim as u32;
        node.split = split;
        node.left = left;
        node.right = right;
        id
    }

    /// Squared distance from `q` to node `id`'s bounding box.
    #[inline]
    fn box_distance(&self, id: u32, q: &[f64]) -> f64 {
        let dof = self.dof;
        let b = id as usize * 2 * dof;
        let (lo, hi) = (&self.boxes[b..b + dof], &self.boxes[b + dof..b + 2 * dof]);
        let mut acc = 0.0;
        for d in 0..dof {
            let x = q[d];
            let e = if x < lo[d] {
                lo[d] - x
            } else if x > hi[d] {
                x - hi[d]
            } else {
                0.0
            };
            acc += e * e;
        }
        acc
    }

    /// The `k` states nearest to `q` among those with index below `limit`
    /// for which `keep` holds, as `(squared distance, index)`, nearest first
    /// (ties: lower index first), written into `out` (cleared first).
    pub fn k_nearest(
        &mut self,
        states: &FlatStates,
        q: &[f64],
        k: usize,
        limit: usize,
        mut keep: impl FnMut(u32) -> bool,
        out: &mut Vec<(f64, u32)>,
    ) {
        out.clear();
        if k == 0 {
            return;
        }
        let limit = limit.min(states.len());
        let offer = |out: &mut Vec<(f64, u32)>, i: u32| {
            let d = squared_distance(states.get(i), q);
            if out.len() == k {
                let worst = out[k - 1];
                if d > worst.0 || (d == worst.0 && i > worst.1) {
                    return;
                }
                out.pop();
            }
            let pos = out.partition_point(|&(e, j)| e < d || (e == d && j < i));
            out.insert(pos, (d, i));
        };
        if !self.nodes.is_empty() {
            let mut stack = std::mem::take(&mut self.stack);
            stack.clear();
            stack.push((0, 0.0));
            while let Some((id, bound)) = stack.pop() {
                if out.len() == k && bound > out[k - 1].0 {
                    continue;
                }
                let node = self.nodes[id as usize];
                if node.dim == u32::MAX {
                    for &i in &self.order[node.start as usize..node.end as usize] {
                        if (i as usize) < limit && keep(i) {
                            offer(out, i);
                        }
                    }
                    continue;
                }
                let diff = q[node.dim as usize] - node.split;
                let (near, far) = if diff <= 0.0 {
                    (node.left, node.right)
                } else {
                    (node.right, node.left)
                };
                // Far side first on the stack, so the near side is visited
                // first; each bounded by the distance to its box.
                let far_bound = self.box_distance(far, q);
                if out.len() < k || far_bound <= out[k - 1].0 {
                    stack.push((far, far_bound));
                }
                stack.push((near, self.box_distance(near, q)));
            }
            self.stack = stack;
        }
        // The tail's indices are above every indexed one, so an equal
        // distance never displaces a result (ties: lower index first).
        let dof = states.dof();
        let first = self.built.min(limit);
        let tail = &states.as_flat()[first * dof..limit * dof];
        for (j, p) in tail.chunks_exact(dof).enumerate() {
            let d = squared_distance(p, q);
            if out.len() == k && d >= out[k - 1].0 {
                continue;
            }
            let i = (first + j) as u32;
            if !keep(i) {
                continue;
            }
            if out.len() == k {
                out.pop();
            }
            let pos = out.partition_point(|&(e, _)| e <= d);
            out.insert(pos, (d, i));
        }
    }
}

#[cfg(test)]
mod tests {
    use rand::{Rng, SeedableRng};
    use waymaker::SeededRng;

    use super::*;

    #[test]
    fn k_nearest_matches_a_sort() {
        let mut rng = SeededRng::seed_from_u64(1);
        let mut s = FlatStates::new(3);
        let pts: Vec<[f64; 3]> = (0..200).map(|_| rng.random()).collect();
        for p in &pts {
            s.push(p);
        }
        let q = [0.5, 0.5, 0.5];
        let mut out = Vec::new();
        s.k_nearest(&q, 7, usize::MAX, &mut out);
        let mut all: Vec<(f64, u32)> = pts
            .iter()
            .enumerate()
            .map(|(i, p)| (squared_distance(p, &q), i as u32))
            .collect();
        all.sort_by(|a, b| a.0.total_cmp(&b.0));
        assert_eq!(out, all[..7].to_vec());
        assert_eq!(s.nearest(&q).unwrap().0, all[0].1);
    }

    #[test]
    fn kd_index_matches_the_linear_scan() {
        let mut rng = SeededRng::seed_from_u64(2);
        for dof in [2usize, 4, 7] {
            let mut s = FlatStates::new(dof);
            let mut index = KdIndex::default();
            let (mut got, mut want) = (Vec::new(), Vec::new());
            for n in 0..3000usize {
                let p: Vec<f64> = (0..dof).map(|_| rng.random_range(-3.0..3.0)).collect();
                // Duplicates exercise the tie order.
                if n % 10 == 9 {
                    let dup = s.get(n as u32 / 2).to_vec();
                    s.push(&dup);
                } else {
                    s.push(&p);
                }
                index.sync(&s);
                if n % 7 != 0 {
                    continue;
                }
                let q: Vec<f64> = (0..dof).map(|_| rng.random_range(-3.0..3.0)).collect();
                let limit = n.saturating_sub(3);
                index.k_nearest(&s, &q, 10, limit, |i| i % 3 != 1, &mut got);
                want.clear();
                for i in 0..limit as u32 {
                    if i % 3 != 1 {
                        want.push((squared_distance(s.get(i), &q), i));
                    }
                }
                want.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
                want.truncate(10);
                assert_eq!(got, want, "dof {dof} n {n}");
            }
            assert!(index.built() > 2000);
        }
    }
}
