//! Per-interval pre-simplification: the feasible polygon of an interval's
//! constraints in the plane `(x_k, x_{k+1})`, and the few rows that describe
//! its upper boundary, which are all the cone program needs.

use waymaker::{Error, Result};

use super::half_planes::GridHalfPlanes;
use super::program::Row;

/// The rows the cone program needs, interval by interval: the constraints
/// that make an edge of the interval's feasible polygon (a chain of nearly
/// collinear edges as its chord), or, where one end is at rest (`fixed`),
/// the tightest bound on the other end alone.
pub(super) fn simplified_rows(planes: &GridHalfPlanes, fixed: &[bool]) -> Result<Vec<Row>> {
    let m = planes.intervals();
    let mut rows: Vec<Row> = Vec::with_capacity(4 * m);
    let mut polygon = Polygon::default();
    let mut merged: Vec<[f64; 2]> = Vec::with_capacity(8);
    for k in 0..m {
        let half_planes = planes.of_interval(k);
        let (f0, f1) = (fixed[k], fixed[k + 1]);
        match (f0, f1) {
            (true, true) => {
                return Err(Error::InvalidInput(format!(
                "grid interval {k} starts and ends at rest (corner or end); the grid is too coarse"
            )))
            }
            (true, false) | (false, true) => {
                // One free variable: the tightest upper bound is the only row.
                let idx = usize::from(f0);
                let best = half_planes.iter().map(|n| n[idx]).fold(0.0_f64, f64::max);
                if best > 0.0 {
                    let mut n = [0.0; 2];
                    n[idx] = best;
                    rows.push(Row { k, n });
                }
            }
            (false, false) => {
                polygon.reset(BOX);
                for (label, n) in half_planes.iter().enumerate() {
                    polygon.clip(*n, label as i32);
                }
                merged.clear();
                polygon.supporting_rows(half_planes, CHORD_TOLERANCE, &mut merged);
                rows.extend(merged.iter().map(|&n| Row { k, n }));
            }
        }
    }
    Ok(rows)
}

/// Relative slack up to which a chain of polygon edges is replaced by its
/// chord ([`Polygon::supporting_rows`]): at most 0.1 % of `b` at the cut-off
/// vertices, measured 0.007 % of the duration on the benchmark paths.
const CHORD_TOLERANCE: f64 = 1e-3;

const BOX: f64 = 1e6;
const BOX_UPPER_0: i32 = -1;
const BOX_UPPER_1: i32 = -2;
const BOX_LOWER: i32 = -3;

/// A convex polygon in the plane `(x_k, x_{k+1})`, edges labelled with the
/// constraint that made them.
#[derive(Default)]
struct Polygon {
    vertices: Vec<[f64; 2]>,
    /// `labels[i]` is the edge from `vertices[i]` to `vertices[i + 1]`.
    labels: Vec<i32>,
    scratch_v: Vec<[f64; 2]>,
    scratch_l: Vec<i32>,
}

impl Polygon {
    fn reset(&mut self, size: f64) {
        self.vertices.clear();
        self.labels.clear();
        self.vertices
            .extend_from_slice(&[[0.0, 0.0], [size, 0.0], [size, size], [0.0, size]]);
        self.labels
            .extend_from_slice(&[BOX_LOWER, BOX_UPPER_0, BOX_UPPER_1, BOX_LOWER]);
    }

    /// The rows that describe the polygon's upper boundary: each edge's own
    /// constraint, except that a chain of edges whose inner vertices stick
    /// out of the chord between its ends by at most `eps` (relative: `n ·
    /// v ≤ 1 + eps` for the chord `n · x ≤ 1`) is replaced by that chord. The
    /// chord cuts off only a sliver, so the result is a subset of the polygon.
    /// Edges on the axes (`x ≥ 0`) give no row (the cones imply them).
    fn supporting_rows(&self, planes: &[[f64; 2]], eps: f64, out: &mut Vec<[f64; 2]>) {
        let nv = self.vertices.len();
        let Some(start) = self.labels.iter().position(|&l| l == BOX_LOWER) else {
            return;
        };
        let plane = |label: i32| -> Option<[f64; 2]> {
            match label {
                BOX_UPPER_0 => Some([1.0 / BOX, 0.0]),
                BOX_UPPER_1 => Some([0.0, 1.0 / BOX]),
                l if l >= 0 => Some(planes[l as usize]),
                _ => None,
            }
        };
        // Edges in boundary order, starting after an axis edge.
        let edge = |i: usize| (start + 1 + i) % nv;
        let mut i = 0;
        while i < nv {
            let e = edge(i);
            let Some(n) = plane(self.labels[e]) else {
                i += 1;
                continue;
            };
            let a = self.vertices[e];
            // Extend the chord from vertex `a` over as many edges as allowed.
            let mut best = (i, n);
            let mut j = i + 1;
            while j < nv && plane(self.labels[edge(j)]).is_some() {
                let b = self.vertices[(edge(j) + 1) % nv];
                let det = a[0] * b[1] - a[1] * b[0];
                if det.abs() < 1e-12 * (a[0].abs() + a[1].abs()) * (b[0].abs() + b[1].abs()) {
                    break;
                }
                let c = [(b[1] - a[1]) / det, (a[0] - b[0]) / det];
                let ok = (i + 1..=j).all(|t| {
                    let v = self.vertices[edge(t)];
                    c[0] * v[0] + c[1] * v[1] <= 1.0 + eps
                });
                if !ok {
                    break;
                }
                best = (j, c);
                j += 1;
            }
            out.push(best.1);
            i = best.0 + 1;
        }
    }

    /// Intersects with `n · x ≤ 1` (Sutherland–Hodgman), labelling the new
    /// edge `label`.
    fn clip(&mut self, n: [f64; 2], label: i32) {
        let nv = self.vertices.len();
        if nv == 0 {
            return;
        }
        let f = |p: [f64; 2]| n[0] * p[0] + n[1] * p[1] - 1.0;
        if self.vertices.iter().all(|&p| f(p) <= 0.0) {
            return;
        }
        self.scratch_v.clear();
        self.scratch_l.clear();
        for i in 0..nv {
            let p = self.vertices[i];
            let qv = self.vertices[(i + 1) % nv];
            let lab = self.labels[i];
            let (fp, fq) = (f(p), f(qv));
            let cut = |t: f64| [p[0] + t * (qv[0] - p[0]), p[1] + t * (qv[1] - p[1])];
            if fp <= 0.0 {
                self.scratch_v.push(p);
                self.scratch_l.push(lab);
                if fq > 0.0 {
                    self.scratch_v.push(cut(fp / (fp - fq)));
                    self.scratch_l.push(label);
                }
            } else if fq <= 0.0 {
                self.scratch_v.push(cut(fp / (fp - fq)));
                self.scratch_l.push(lab);
            }
        }
        std::mem::swap(&mut self.vertices, &mut self.scratch_v);
        std::mem::swap(&mut self.labels, &mut self.scratch_l);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn polygon_keeps_only_supporting_constraints() {
        let mut p = Polygon::default();
        p.reset(10.0);
        p.clip([1.0, 0.0], 0); // x0 ≤ 1
        p.clip([0.5, 0.0], 1); // x0 ≤ 2: redundant
        p.clip([0.0, 1.0], 2); // x1 ≤ 1
        p.clip([0.6, 0.6], 3); // x0 + x1 ≤ 1.67: cuts the corner
        p.clip([0.1, 0.1], 4); // redundant
        let mut used = p.labels.clone();
        used.sort_unstable();
        used.dedup();
        assert_eq!(used, vec![BOX_LOWER, 0, 2, 3]);
    }
}
