//! The grid of the time-optimal program along the path: points in proportion
//! to each piece's joint-space length, graded geometrically next to every
//! rest point (the ends and the corners), where the path speed rises from 0.

use waymaker::MotionLimits;

use crate::curve::PathCurve;

/// Grid of `grid_points` points that contains every knot. Each piece gets
/// intervals in proportion to its joint-space length (at least two), and
/// next to every rest point (the ends and the corners) the first interval is
/// split geometrically down to the length of the acceleration phase from
/// rest (see [`rest_scale`]): there the optimal `b` rises from 0 to the
/// velocity limit within a short distance, which one long interval with
/// linear `b` (constant `s̈`) can follow only poorly — an `O(Δs)` loss per
/// rest point instead of the `O(Δs²)` elsewhere.
pub(super) fn build_grid(
    curve: &PathCurve,
    limits: &MotionLimits,
    grid_points: usize,
) -> (Vec<f64>, Vec<usize>) {
    let pieces = curve.pieces();
    let knots = curve.knots();
    let lengths = piece_lengths(curve);
    let intervals = (grid_points - 1).max(2 * pieces);
    let rest_knot = |k: usize| k == 0 || k == pieces || curve.corners().contains(&k);
    // Acceleration-phase length at the start and end of each piece (0 where
    // the piece does not touch a rest point).
    let mut scale = vec![[0.0_f64; 2]; pieces];
    for (p, sc) in scale.iter_mut().enumerate() {
        if rest_knot(p) {
            sc[0] = rest_scale(curve, limits, p, knots[p]);
        }
        if rest_knot(p + 1) {
            sc[1] = rest_scale(curve, limits, p, knots[p + 1]);
        }
    }
    // Graded points next to a rest point whose first interval is `h` long:
    // one at the end of the acceleration phase, `ell`, then a geometric
    // progression (ratio ≤ 2) up to `h`; where `ell` falls beyond the first
    // interval, one point at `ell` unless a uniform point is already close.
    let graded = |ell: f64, h: f64| -> usize {
        if ell <= 0.0 {
            0
        } else if h > 1.05 * ell {
            ((h / ell).log2().ceil() as usize).clamp(1, MAX_GRADED_POINTS)
        } else {
            let frac = ell / h - (ell / h).floor();
            usize::from(frac > 0.25 && frac < 0.75)
        }
    };
    // First pass: how many graded points each end gets.
    let count = allocate(&lengths, intervals);
    let mut extra = vec![[0usize; 2]; pieces];
    let mut total_extra = 0;
    for p in 0..pieces {
        let h = (knots[p + 1] - knots[p]) / count[p] as f64;
        for side in 0..2 {
            extra[p][side] = graded(scale[p][side], h);
            total_extra += extra[p][side];
        }
    }
    while total_extra > 0 && intervals < 2 * pieces + total_extra {
        // Too few points to grade every end: drop graded points, largest first.
        let (p, side) = (0..pieces)
            .flat_map(|p| [(p, 0), (p, 1)])
            .max_by_key(|&(p, side)| extra[p][side])
            .expect("at least one piece");
        extra[p][side] -= 1;
        total_extra -= 1;
    }
    let count = allocate(&lengths, intervals - total_extra);
    let mut grid = Vec::with_capacity(intervals + 1);
    let mut piece_of = Vec::with_capacity(intervals);
    let mut inner = Vec::new();
    grid.push(knots[0]);
    for p in 0..pieces {
        let (s0, s1) = (knots[p], knots[p + 1]);
        let c = count[p];
        let h = (s1 - s0) / c as f64;
        inner.clear();
        inner.extend((1..c).map(|i| s0 + (s1 - s0) * i as f64 / c as f64));
        for side in 0..2 {
            let e = extra[p][side];
            if e == 0 {
                continue;
            }
            let ell = scale[p][side];
            if ell < h {
                let ratio = (h / ell).powf(1.0 / e as f64);
                for i in 0..e {
                    let d = ell * ratio.powi(i as i32);
                    inner.push(if side == 0 { s0 + d } else { s1 - d });
                }
            } else if ell < 0.5 * (s1 - s0) {
                inner.push(if side == 0 { s0 + ell } else { s1 - ell });
            } else {
                // No room: a uniform-looking point keeps the count.
                inner.push(if side == 0 {
                    s0 + 0.5 * h
                } else {
                    s1 - 0.5 * h
                });
            }
        }
        inner.sort_by(f64::total_cmp);
        for &x in &inner {
            grid.push(x);
            piece_of.push(p);
        }
        grid.push(s1);
        piece_of.push(p);
    }
    (grid, piece_of)
}

/// Most graded points next to one rest point.
const MAX_GRADED_POINTS: usize = 8;

/// Length in `s` of the acceleration phase from rest at `s` on `piece`: the
/// path speed squared that the limits allow there, `b_max`, over twice the
/// path acceleration from rest, `b_max / (2 s̈_max)` (0 where the tangent
/// vanishes).
fn rest_scale(curve: &PathCurve, limits: &MotionLimits, piece: usize, s: f64) -> f64 {
    let dof = curve.dof();
    let (mut q, mut d1, mut d2) = (vec![0.0; dof], vec![0.0; dof], vec![0.0; dof]);
    curve.eval_on(piece, s, &mut q, &mut d1, &mut d2);
    let mut b_max = f64::INFINITY;
    let mut sdd_max = f64::INFINITY;
    for j in 0..dof {
        let (v, a) = (limits.velocity[j], limits.acceleration[j]);
        if d1[j] != 0.0 {
            b_max = b_max.min(v * v / (d1[j] * d1[j]));
            sdd_max = sdd_max.min(a / d1[j].abs());
        }
        if d2[j] != 0.0 {
            b_max = b_max.min(a / d2[j].abs());
        }
    }
    let ell = b_max / (2.0 * sdd_max);
    if ell.is_finite() && ell > 0.0 {
        ell
    } else {
        0.0
    }
}

/// Joint-space length of each piece (3-point Gauss-Legendre on `|q'|`).
fn piece_lengths(curve: &PathCurve) -> Vec<f64> {
    let knots = curve.knots();
    let dof = curve.dof();
    let gl = [
        (0.5 - 0.5 * (0.6f64).sqrt(), 5.0 / 18.0),
        (0.5, 8.0 / 18.0),
        (0.5 + 0.5 * (0.6f64).sqrt(), 5.0 / 18.0),
    ];
    let (mut q, mut d1, mut d2) = (vec![0.0; dof], vec![0.0; dof], vec![0.0; dof]);
    (0..curve.pieces())
        .map(|p| {
            let h = knots[p + 1] - knots[p];
            gl.iter()
                .map(|&(x, w)| {
                    curve.eval_on(p, knots[p] + x * h, &mut q, &mut d1, &mut d2);
                    w * h * d1.iter().map(|v| v * v).sum::<f64>().sqrt()
                })
                .sum::<f64>()
                .max(1e-300)
        })
        .collect()
}

/// Splits `intervals` among pieces in proportion to `lengths`, at least two
/// each (largest-remainder rounding).
fn allocate(lengths: &[f64], intervals: usize) -> Vec<usize> {
    let pieces = lengths.len();
    let total: f64 = lengths.iter().sum();
    let spare = intervals - 2 * pieces;
    let ideal: Vec<f64> = lengths.iter().map(|l| l / total * spare as f64).collect();
    let mut count: Vec<usize> = ideal.iter().map(|x| 2 + x.floor() as usize).collect();
    let mut left = intervals - count.iter().sum::<usize>();
    let mut order: Vec<usize> = (0..pieces).collect();
    order.sort_by(|&a, &b| (ideal[b] - ideal[b].floor()).total_cmp(&(ideal[a] - ideal[a].floor())));
    for &p in order.iter().cycle() {
        if left == 0 {
            break;
        }
        count[p] += 1;
        left -= 1;
    }
    count
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn grid_contains_every_knot_and_two_intervals_per_piece() {
        let w: Vec<Vec<f64>> = (0..6).map(|i| vec![i as f64, (i * i) as f64]).collect();
        let c = PathCurve::not_a_knot(&w).unwrap();
        let (g, pieces) = build_grid(&c, &MotionLimits::uniform(2, 1.0, 2.0), 4);
        assert_eq!(g.len(), 11);
        for k in c.knots() {
            assert!(g.iter().any(|x| (x - k).abs() < 1e-15));
        }
        for (i, &p) in pieces.iter().enumerate() {
            assert!(g[i] >= c.knots()[p] - 1e-15 && g[i + 1] <= c.knots()[p + 1] + 1e-15);
        }
        let (g, _) = build_grid(&c, &MotionLimits::uniform(2, 1.0, 2.0), 101);
        assert_eq!(g.len(), 101);
    }
}
