//! Exact 2-D primitives of the fast checker: a branch-free `sin_cos`,
//! point/segment/rectangle distances. All in `f64`; "touching" is decided with
//! `<=` so that it counts as a collision.

use std::f64::consts::FRAC_2_PI;

/// `(sin x, cos x)` within about one ulp for `|x| < 2^20`, branch-free
/// (Cody–Waite reduction by π/2, fdlibm's minimax kernels on [-π/4, π/4]).
/// Several times faster than two libm calls, which is what matters in the
/// forward kinematics of a collision check.
///
/// ```
/// let (s, c) = waymaker_robot::geometry::sin_cos(2.5);
/// assert!((s - 2.5f64.sin()).abs() < 1e-15 && (c - 2.5f64.cos()).abs() < 1e-15);
/// ```
// The constants are fdlibm's, digit for digit.
#[allow(clippy::excessive_precision)]
#[inline(always)]
pub fn sin_cos(x: f64) -> (f64, f64) {
    const PIO2_1: f64 = 1.570_796_326_734_125_614_17e+00;
    const PIO2_1T: f64 = 6.077_100_506_506_192_249_32e-11;
    const ROUND: f64 = 6_755_399_441_055_744.0; // 1.5 * 2^52
    const S1: f64 = -1.666_666_666_666_663_243_48e-01;
    const S2: f64 = 8.333_333_333_322_489_461_24e-03;
    const S3: f64 = -1.984_126_982_985_794_931_34e-04;
    const S4: f64 = 2.755_731_370_707_006_767_89e-06;
    const S5: f64 = -2.505_076_025_340_686_341_95e-08;
    const S6: f64 = 1.589_690_995_211_550_102_21e-10;
    const C1: f64 = 4.166_666_666_666_660_190_37e-02;
    const C2: f64 = -1.388_888_888_887_410_957_49e-03;
    const C3: f64 = 2.480_158_728_947_672_941_78e-05;
    const C4: f64 = -2.755_731_435_139_066_330_35e-07;
    const C5: f64 = 2.087_572_321_298_174_827_90e-09;
    const C6: f64 = -1.135_964_755_778_819_482_65e-11;
    let kf = (x * FRAC_2_PI + ROUND) - ROUND;
    let k = kf as i64;
    let r = (x - kf * PIO2_1) - kf * PIO2_1T;
    let z = r * r;
    let sin_r = r + r * z * (S1 + z * (S2 + z * (S3 + z * (S4 + z * (S5 + z * S6)))));
    let cos_r = 1.0 - 0.5 * z + z * z * (C1 + z * (C2 + z * (C3 + z * (C4 + z * (C5 + z * C6)))));
    // Quadrant k mod 4 maps (sin r, cos r) to (s, c) = (sin r, cos r),
    // (cos r, -sin r), (-sin r, -cos r), (-cos r, sin r); done without
    // branches (random angles would mispredict them).
    let odd = (k & 1) as f64;
    let s = sin_r * (1.0 - odd) + cos_r * odd;
    let c = cos_r * (1.0 - odd) + sin_r * odd;
    let s = f64::from_bits(s.to_bits() ^ (((k as u64) & 2) << 62));
    let c = f64::from_bits(c.to_bits() ^ ((((k + 1) as u64) & 2) << 62));
    (s, c)
}

/// Squared distance from point `p` to segment `a b`.
#[inline(always)]
pub fn point_segment_dist2(p: [f64; 2], a: [f64; 2], b: [f64; 2]) -> f64 {
    let (abx, aby) = (b[0] - a[0], b[1] - a[1]);
    let (apx, apy) = (p[0] - a[0], p[1] - a[1]);
    let len2 = abx * abx + aby * aby;
    let t = if len2 > 0.0 {
        ((apx * abx + apy * aby) / len2).clamp(0.0, 1.0)
    } else {
        0.0
    };
    let (dx, dy) = (apx - t * abx, apy - t * aby);
    dx * dx + dy * dy
}

#[inline(always)]
fn orient(a: [f64; 2], b: [f64; 2], c: [f64; 2]) -> f64 {
    (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0])
}

/// Whether closed segments `a b` and `c d` share a point (proper crossing,
/// touching and collinear overlap included).
#[inline]
pub fn segments_intersect(a: [f64; 2], b: [f64; 2], c: [f64; 2], d: [f64; 2]) -> bool {
    let d1 = orient(c, d, a);
    let d2 = orient(c, d, b);
    let d3 = orient(a, b, c);
    let d4 = orient(a, b, d);
    if ((d1 > 0.0 && d2 < 0.0) || (d1 < 0.0 && d2 > 0.0))
        && ((d3 > 0.0 && d4 < 0.0) || (d3 < 0.0 && d4 > 0.0))
    {
        return true;
    }
    let on = |p: [f64; 2], q: [f64; 2], r: [f64; 2], o: f64| {
        o == 0.0
            && r[0] >= p[0].min(q[0])
            && r[0] <= p[0].max(q[0])
            && r[1] >= p[1].min(q[1])
            && r[1] <= p[1].max(q[1])
    };
    on(c, d, a, d1) || on(c, d, b, d2) || on(a, b, c, d3) || on(a, b, d, d4)
}

/// Squared distance between segments `a b` and `c d` (0 when they meet).
/// In the plane the closest points of two disjoint segments include an
/// endpoint of one of them, so four point–segment distances are exact.
#[inline]
pub fn segment_segment_dist2(a: [f64; 2], b: [f64; 2], c: [f64; 2], d: [f64; 2]) -> f64 {
    if segments_intersect(a, b, c, d) {
        return 0.0;
    }
    point_segment_dist2(a, c, d)
        .min(point_segment_dist2(b, c, d))
        .min(point_segment_dist2(c, a, b))
        .min(point_segment_dist2(d, a, b))
}

/// Squared distance from point `p` to the axis-aligned rectangle
/// `[-h, h]` centred at the origin (0 inside).
#[inline(always)]
pub fn point_rect_dist2(p: [f64; 2], h: [f64; 2]) -> f64 {
    let dx = (p[0].abs() - h[0]).max(0.0);
    let dy = (p[1].abs() - h[1]).max(0.0);
    dx * dx + dy * dy
}

/// Whether segment `a b` meets the closed rectangle `[-h, h]` centred at the
/// origin (separating-axis test on x, y and the segment's normal).
#[inline(always)]
pub fn segment_meets_rect(a: [f64; 2], b: [f64; 2], h: [f64; 2]) -> bool {
    if a[0].min(b[0]) > h[0] || a[0].max(b[0]) < -h[0] {
        return false;
    }
    if a[1].min(b[1]) > h[1] || a[1].max(b[1]) < -h[1] {
        return false;
    }
    let (nx, ny) = (a[1] - b[1], b[0] - a[0]);
    (nx * a[0] + ny * a[1]).abs() <= nx.abs() * h[0] + ny.abs() * h[1]
}

/// Squared distance from segment `a b` to the rectangle `[-h, h]` centred at
/// the origin (0 when they meet). Exact: for disjoint convex polygons in the
/// plane the closest pair involves a vertex of one of them.
#[inline]
pub fn segment_rect_dist2(a: [f64; 2], b: [f64; 2], h: [f64; 2]) -> f64 {
    if segment_meets_rect(a, b, h) {
        return 0.0;
    }
    let mut d = point_rect_dist2(a, h).min(point_rect_dist2(b, h));
    for corner in [[h[0], h[1]], [-h[0], h[1]], [h[0], -h[1]], [-h[0], -h[1]]] {
        d = d.min(point_segment_dist2(corner, a, b));
    }
    d
}

/// Whether the capsule of segment `a b` and radius `r` touches or overlaps
/// the rectangle `[-h, h]` at the origin, i.e. whether the segment meets the
/// rectangle rounded by `r`: the union of the rectangle grown by `r` along x,
/// the one grown along y, and the four corner discs. Rejects on the
/// rectangle grown by `r` first; only the corner regions need a distance.
#[inline(always)]
pub fn capsule_touches_rect(a: [f64; 2], b: [f64; 2], h: [f64; 2], r: f64) -> bool {
    let (gx, gy) = (h[0] + r, h[1] + r);
    if a[0].min(b[0]) > gx || a[0].max(b[0]) < -gx || a[1].min(b[1]) > gy || a[1].max(b[1]) < -gy {
        return false;
    }
    if segment_meets_rect(a, b, [gx, h[1]]) || segment_meets_rect(a, b, [h[0], gy]) {
        return true;
    }
    let r2 = r * r;
    point_segment_dist2([h[0], h[1]], a, b) <= r2
        || point_segment_dist2([-h[0], h[1]], a, b) <= r2
        || point_segment_dist2([h[0], -h[1]], a, b) <= r2
        || point_segment_dist2([-h[0], -h[1]], a, b) <= r2
}
