//! Exact 2-D primitives of the fast checker: a branch-free `sin_cos`,
//! point/segment/rectangle distances. All in `f64`; "touching" is decided with
//! `<=` so that it counts as a collision.

use std::f64::consts::FRAC_2_PI;

use wide::{f64x4, i64x4, CmpEq, CmpGe, CmpGt, CmpLe, CmpLt};

// The constants are fdlibm's, digit for digit.
#[allow(clippy::excessive_precision)]
mod kernel {
    pub const PIO2_1: f64 = 1.570_796_326_734_125_614_17e+00;
    pub const PIO2_1T: f64 = 6.077_100_506_506_192_249_32e-11;
    pub const ROUND: f64 = 6_755_399_441_055_744.0; // 1.5 * 2^52
    pub const S: [f64; 6] = [
        -1.666_666_666_666_663_243_48e-01,
        8.333_333_333_322_489_461_24e-03,
        -1.984_126_982_985_794_931_34e-04,
        2.755_731_370_707_006_767_89e-06,
        -2.505_076_025_340_686_341_95e-08,
        1.589_690_995_211_550_102_21e-10,
    ];
    pub const C: [f64; 6] = [
        4.166_666_666_666_660_190_37e-02,
        -1.388_888_888_887_410_957_49e-03,
        2.480_158_728_947_672_941_78e-05,
        -2.755_731_435_139_066_330_35e-07,
        2.087_572_321_298_174_827_90e-09,
        -1.135_964_755_778_819_482_65e-11,
    ];
}

/// `(sin x, cos x)` within about one ulp for `|x| < 2^20`, branch-free
/// (Cody–Waite reduction by π/2, fdlibm's minimax kernels on [-π/4, π/4]):
/// one lane of [`sin_cos_x4`], so bit for bit what the vectorized check
/// computes. Several times faster than two libm calls.
///
/// ```
/// let (s, c) = waymaker_robot::geometry::sin_cos(2.5);
/// assert!((s - 2.5f64.sin()).abs() < 1e-15 && (c - 2.5f64.cos()).abs() < 1e-15);
/// ```
#[inline(always)]
pub fn sin_cos(x: f64) -> (f64, f64) {
    let (s, c) = sin_cos_x4(f64x4::splat(x));
    (s.as_array_ref()[0], c.as_array_ref()[0])
}

/// [`sin_cos`] of four angles at once in one vector register (AVX where the
/// build targets it), branch-free. Quadrant `k mod 4` maps `(sin r, cos r)`
/// of the reduced angle to `(sin r, cos r)`, `(cos r, -sin r)`, `(-sin r,
/// -cos r)`, `(-cos r, sin r)`, read from the low bits of the rounding
/// step (`x · 2/π + 1.5·2^52`) and applied by blends.
///
/// ```
/// use waymaker_robot::geometry::{sin_cos, sin_cos_x4};
/// let x = [0.3, -2.0, 3.1, 7.5];
/// let (s, c) = sin_cos_x4(wide::f64x4::from(x));
/// for k in 0..4 {
///     assert_eq!((s.to_array()[k], c.to_array()[k]), sin_cos(x[k]));
/// }
/// ```
#[inline(always)]
pub fn sin_cos_x4(x: f64x4) -> (f64x4, f64x4) {
    use kernel::*;
    let splat = f64x4::splat;
    // `shifted` is 1.5·2^52 + k: its mantissa holds 2^51 + k, so its low
    // two bits are k mod 4 (for |k| < 2^51, here |x| < 2^20).
    let shifted = x * splat(FRAC_2_PI) + splat(ROUND);
    let k = shifted - splat(ROUND);
    let r = (x - k * splat(PIO2_1)) - k * splat(PIO2_1T);
    let z = r * r;
    let z2 = z * z;
    let z4 = z2 * z2;
    let poly = |c: &[f64; 6]| {
        (splat(c[0]) + z * splat(c[1]))
            + z2 * (splat(c[2]) + z * splat(c[3]))
            + z4 * (splat(c[4]) + z * splat(c[5]))
    };
    let sin_r = r + r * z * poly(&S);
    let cos_r = (splat(1.0) - splat(0.5) * z) + z2 * poly(&C);
    let quadrant = bytemuck::cast::<f64x4, i64x4>(shifted) & i64x4::splat(3);
    let is = |q: i64| bytemuck::cast::<i64x4, f64x4>(quadrant.cmp_eq(i64x4::splat(q)));
    let odd = is(1) | is(3);
    let negative_sin = is(2) | is(3);
    let negative_cos = is(1) | is(2);
    let s = odd.blend(cos_r, sin_r);
    let c = odd.blend(sin_r, cos_r);
    (negative_sin.blend(-s, s), negative_cos.blend(-c, c))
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

/// Whether the segments `a b` and `c d` come within `contact` of each other
/// (`contact2 = contact²`), i.e. whether capsules around them whose radii sum
/// to `contact` touch or overlap: the same question as
/// `segment_segment_dist2(a, b, c, d) <= contact2`, answered without a
/// division or a branch. One lane of [`capsules_touch_lanes`], the test the
/// checker runs.
///
/// ```
/// use waymaker_robot::geometry::capsules_touch;
/// // Crossing segments (radii 0), then segments 0.125 apart: capsules
/// // whose radii sum to 0.125 touch, thinner ones do not.
/// assert!(capsules_touch([0.0, 0.0], [1.0, 1.0], [0.0, 1.0], [1.0, 0.0], 0.0));
/// assert!(capsules_touch([0.0, 0.0], [1.0, 0.0], [0.5, 0.125], [0.5, 1.0], 0.125 * 0.125));
/// assert!(!capsules_touch([0.0, 0.0], [1.0, 0.0], [0.5, 0.125], [0.5, 1.0], 0.124 * 0.124));
/// ```
#[inline(always)]
pub fn capsules_touch(a: [f64; 2], b: [f64; 2], c: [f64; 2], d: [f64; 2], contact2: f64) -> bool {
    let lanes = capsules_touch_lanes(
        splat_point(a),
        splat_point(b),
        splat_point(c),
        splat_point(d),
        f64x4::splat(contact2),
    );
    lanes & 1 != 0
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
/// rectangle rounded by `r`: the same question as `segment_rect_dist2(a, b,
/// h) <= r * r`, answered without a branch. One lane of
/// [`capsule_touches_rect_lanes`], the test the checker runs.
///
/// ```
/// use waymaker_robot::geometry::capsule_touches_rect;
/// // A segment 0.05 beyond the right side of a unit square, then one that
/// // misses the rounded corner.
/// assert!(capsule_touches_rect([1.05, -2.0], [1.05, 2.0], [1.0, 1.0], 0.05));
/// assert!(!capsule_touches_rect([1.2, 1.2], [2.0, 1.2], [1.0, 1.0], 0.25));
/// ```
#[inline(always)]
pub fn capsule_touches_rect(a: [f64; 2], b: [f64; 2], h: [f64; 2], r: f64) -> bool {
    let (a, b, h) = (splat_point(a), splat_point(b), splat_point(h));
    capsule_touches_rect_lanes(a, b, h, f64x4::splat(r)) & 1 != 0
}

/// `p` in every lane, as `(x, y)` lanes.
#[inline(always)]
fn splat_point(p: [f64; 2]) -> (f64x4, f64x4) {
    (f64x4::splat(p[0]), f64x4::splat(p[1]))
}

/// Per lane, whether point `p` is within `sqrt(e2)` of the segment
/// `s0 -> s1` (within it of the nearer end, or projecting inside the
/// segment with `cross² <= e2 len²`), and the cross product `(p - s0) ×
/// (s1 - s0)`: the lane test of [`capsules_touch_lanes`].
#[inline(always)]
fn point_near_segment_x4(
    p: (f64x4, f64x4),
    s0: (f64x4, f64x4),
    s1: (f64x4, f64x4),
    e2: f64x4,
) -> (f64x4, f64x4) {
    let (ux, uy) = (s1.0 - s0.0, s1.1 - s0.1);
    let (wx, wy) = (p.0 - s0.0, p.1 - s0.1);
    let (vx, vy) = (p.0 - s1.0, p.1 - s1.1);
    let dot = wx * ux + wy * uy;
    let len2 = ux * ux + uy * uy;
    let cross = wx * uy - wy * ux;
    let near_start = (wx * wx + wy * wy).cmp_le(e2);
    let near_end = (vx * vx + vy * vy).cmp_le(e2);
    let near_inside = (cross * cross).cmp_le(e2 * len2);
    let before = dot.cmp_le(f64x4::ZERO);
    let after = dot.cmp_ge(len2);
    (
        before.blend(near_start, after.blend(near_end, near_inside)),
        cross,
    )
}

/// [`capsules_touch`] of four segment pairs at once, one per lane: bit `l`
/// of the result says whether segments `a_l b_l` and `c_l d_l` come within
/// `sqrt(contact2_l)` of each other. Each argument is a segment end point
/// as `(x, y)` lanes. The four end-point-to-segment tests (a point is
/// within the contact distance of a segment when it is within it of the
/// nearer end, or projects inside the segment with `cross² <= contact²
/// len²`) and their cross products, which are also the orientations of the
/// proper-crossing test.
#[inline(always)]
pub fn capsules_touch_lanes(
    a: (f64x4, f64x4),
    b: (f64x4, f64x4),
    c: (f64x4, f64x4),
    d: (f64x4, f64x4),
    contact2: f64x4,
) -> i32 {
    let test = |p, s0, s1| point_near_segment_x4(p, s0, s1, contact2);
    let (n0, o0) = test(a, c, d);
    let (n1, o1) = test(b, c, d);
    let (n2, o2) = test(c, a, b);
    let (n3, o3) = test(d, a, b);
    let zero = f64x4::ZERO;
    let opposite =
        |x: f64x4, y: f64x4| (x.cmp_gt(zero) & y.cmp_lt(zero)) | (x.cmp_lt(zero) & y.cmp_gt(zero));
    (n0 | n1 | n2 | n3 | (opposite(o0, o1) & opposite(o2, o3))).move_mask()
}

/// [`capsule_touches_rect`] of four segments against four rectangles, lane
/// by lane: lane `l` tests the segment `a_l b_l` (in rectangle `l`'s frame)
/// of radius `r_l` against `[-h_l, h_l]`. Bit `l` of the result is lane
/// `l`'s answer, branch-free and division-free: the segment meets the
/// rectangle rounded by `r` when it meets the rectangle grown by `r` along
/// x or the one grown along y (separating axes), or passes within `r` of a
/// corner.
#[inline(always)]
pub fn capsule_touches_rect_lanes(
    a: (f64x4, f64x4),
    b: (f64x4, f64x4),
    h: (f64x4, f64x4),
    r: f64x4,
) -> i32 {
    let (ax, ay, bx, by) = (a.0, a.1, b.0, b.1);
    let (hx, hy) = h;
    let (gx, gy) = (hx + r, hy + r);
    let (x0, x1) = (ax.fast_min(bx), ax.fast_max(bx));
    let (y0, y1) = (ay.fast_min(by), ay.fast_max(by));
    // The segment's normal and its offset, for the third separating axis.
    let (nx, ny) = (ay - by, bx - ax);
    let offset = (nx * ax + ny * ay).abs();
    let meets = |hx: f64x4, hy: f64x4| {
        x0.cmp_le(hx)
            & x1.cmp_ge(-hx)
            & y0.cmp_le(hy)
            & y1.cmp_ge(-hy)
            & offset.cmp_le(nx.abs() * hx + ny.abs() * hy)
    };
    let r2 = r * r;
    let corner = |cx: f64x4, cy: f64x4| point_near_segment_x4((cx, cy), a, b, r2).0;
    let touch = meets(gx, hy)
        | meets(hx, gy)
        | corner(hx, hy)
        | corner(-hx, hy)
        | corner(hx, -hy)
        | corner(-hx, -hy);
    touch.move_mask()
}

#[cfg(test)]
mod tests {
    use proptest::prelude::*;
    use wide::f64x4;

    use super::*;

    #[test]
    fn sin_cos_is_within_two_ulps_of_libm_and_lanes_match_bit_for_bit() {
        let ulp = |x: f64| f64::EPSILON * x.abs().max(f64::MIN_POSITIVE);
        for i in -200_000..=200_000 {
            let x = i as f64 * 1.37e-4;
            let (s, c) = sin_cos(x);
            assert!(
                (s - x.sin()).abs() <= 2.0 * ulp(x.sin()).max(1e-300),
                "sin {x}"
            );
            assert!(
                (c - x.cos()).abs() <= 2.0 * ulp(x.cos()).max(1e-300),
                "cos {x}"
            );
            let (sv, cv) = sin_cos_x4(f64x4::from([x, -x, x + 1.0, 0.5 * x]));
            for (k, y) in [x, -x, x + 1.0, 0.5 * x].into_iter().enumerate() {
                let (s1, c1) = sin_cos(y);
                assert_eq!(sv.to_array()[k].to_bits(), s1.to_bits(), "lane {k} sin {y}");
                assert_eq!(cv.to_array()[k].to_bits(), c1.to_bits(), "lane {k} cos {y}");
            }
        }
    }

    fn point() -> impl Strategy<Value = [f64; 2]> {
        prop::array::uniform2(-1.0f64..1.0)
    }

    proptest! {
        /// The branch-free capsule test answers what the distance says,
        /// except within rounding of the contact distance.
        #[test]
        fn capsules_touch_agrees_with_the_segment_distance(
            a in point(), b in point(), c in point(), d in point(), e in 0.0f64..0.5
        ) {
            let d2 = segment_segment_dist2(a, b, c, d);
            prop_assume!((d2.sqrt() - e).abs() > 1e-12);
            prop_assert_eq!(capsules_touch(a, b, c, d, e * e), d2 <= e * e);
        }

        /// The branch-free capsule–rectangle test answers what the distance
        /// says, except within rounding of the radius.
        #[test]
        fn capsule_touches_rect_agrees_with_the_segment_distance(
            a in point(), b in point(), h in prop::array::uniform2(0.0f64..0.5), r in 0.0f64..0.3
        ) {
            let d2 = segment_rect_dist2(a, b, h);
            prop_assume!((d2.sqrt() - r).abs() > 1e-12);
            prop_assert_eq!(capsule_touches_rect(a, b, h, r), d2 <= r * r);
        }

        /// Each lane of the four-wide tests answers its own question.
        #[test]
        fn lanes_are_independent(
            a in prop::array::uniform4(point()), b in prop::array::uniform4(point()),
            c in prop::array::uniform4(point()), d in prop::array::uniform4(point()),
            e in prop::array::uniform4(0.0f64..0.5)
        ) {
            let x = |p: &[[f64; 2]; 4]| (f64x4::from(p.map(|p| p[0])), f64x4::from(p.map(|p| p[1])));
            let pairs = capsules_touch_lanes(x(&a), x(&b), x(&c), x(&d), f64x4::from(e.map(|e| e * e)));
            let half = (f64x4::from(c.map(|c| c[0].abs())), f64x4::from(c.map(|c| c[1].abs())));
            let rects = capsule_touches_rect_lanes(x(&a), x(&b), half, f64x4::from(e));
            for l in 0..4 {
                prop_assert_eq!(pairs >> l & 1 != 0, capsules_touch(a[l], b[l], c[l], d[l], e[l] * e[l]));
                let h = [c[l][0].abs(), c[l][1].abs()];
                prop_assert_eq!(rects >> l & 1 != 0, capsule_touches_rect(a[l], b[l], h, e[l]));
            }
        }

        /// Touching segments (an end point on the other segment) touch at
        /// contact distance 0.
        #[test]
        fn an_end_point_on_the_other_segment_touches(
            a in point(), b in point(), c in point(), t in 0.0f64..=1.0
        ) {
            let p = [a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1])];
            // p lies on a b up to rounding; a segment from p away from a b
            // touches it at a contact of 1e-9.
            prop_assert!(capsules_touch(a, b, p, c, 1e-18));
        }
    }
}
