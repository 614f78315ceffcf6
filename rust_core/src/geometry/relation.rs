//! Three-valued tests of an ε-padded convex set against a convex region offset by a margin:
//! the primitive of the reach-avoid checks (`hull(points) ⊕ B_ε` versus region `⊕ margin`).
//! For ε-RandUP the padded hull lives in `(x1, x2, θ)`; its projection onto the plane is
//! `conv(projected points) ⊕ B²_ε`, so passing the sampled positions and ε here is exact. Use
//! margin `−r` for regions to reach, `+r` for regions to avoid, and the workspace polygon with
//! margin `−r` for "inside the workspace".
//!
//! For a convex region `C` with signed distance `sd` (a convex function), and `K = conv(points)`:
//!
//! - `K ⊕ B_ε ⊆ {sd ≤ m}` ⇔ `K ⊆ {sd ≤ m − ε}` ⇔ every vertex of `K` has `sd ≤ m − ε` (a convex
//!   function attains its maximum over a polytope at a vertex);
//! - `K ⊕ B_ε` meets `D = {sd ≤ m}` ⇔ `dist(K, D) ≤ ε`. For `m ≥ 0`, `D = C ⊕ B_m` and
//!   `dist(K, D) = max(dist(K, C) − m, 0)`, so the test is `dist(K, C) ≤ m + ε`. For `m < 0`, `D`
//!   is `C` eroded by `|m|`, exactly the intersection of the edge half-planes moved inwards
//!   ([`erode`]), and the test is `dist(K, D) ≤ ε` ([`convex_distance`]: 0 when they overlap,
//!   else the least vertex-to-edge distance). (Eroding by `|m| − ε` instead would be wrong near
//!   corners: erosion followed by dilation rounds them.)

use super::point::{cross, dist_to_segment, dot, orient, segments_touch, sub, Point};
use super::polygon::ConvexPolygon;

/// How a (padded) set relates to a region.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum SetRelation {
    /// Entirely inside the region.
    Inside,
    /// Disjoint from the region.
    Outside,
    /// Partly inside, partly outside.
    Partial,
}

/// The convex hull of `points` (Andrew's monotone chain), counter-clockwise, without collinear
/// points; fewer than 3 points (or all collinear) give the extreme points only.
pub fn convex_hull(points: &[Point]) -> Vec<Point> {
    let mut pts: Vec<Point> = points.to_vec();
    pts.sort_by(|a, b| a[0].total_cmp(&b[0]).then(a[1].total_cmp(&b[1])));
    pts.dedup();
    if pts.len() < 3 {
        return pts;
    }
    let mut hull: Vec<Point> = Vec::with_capacity(2 * pts.len());
    for pass in 0..2 {
        let start = hull.len();
        let iter: Box<dyn Iterator<Item = &Point>> = if pass == 0 {
            Box::new(pts.iter())
        } else {
            Box::new(pts.iter().rev())
        };
        for &p in iter {
            while hull.len() >= start + 2
                && orient(hull[hull.len() - 2], hull[hull.len() - 1], p) <= 0.0
            {
                hull.pop();
            }
            hull.push(p);
        }
        hull.pop();
    }
    hull
}

/// The closed half-planes `n·x ≤ c` (outward unit normals) of a counter-clockwise polygon, each
/// moved inwards by `shrink`.
fn halfplanes(poly: &[Point], shrink: f64) -> Vec<(Point, f64)> {
    let m = poly.len();
    (0..m)
        .map(|i| {
            let (a, b) = (poly[i], poly[(i + 1) % m]);
            let e = sub(b, a);
            let len = e[0].hypot(e[1]);
            let nrm = [e[1] / len, -e[0] / len];
            (nrm, dot(nrm, a) - shrink)
        })
        .collect()
}

/// Sutherland–Hodgman clipping of a convex point list (a polygon, a segment or a point) against
/// closed half-planes; empty when nothing is left.
fn clip(points: &[Point], planes: &[(Point, f64)]) -> Vec<Point> {
    let mut cur: Vec<Point> = points.to_vec();
    for &(nrm, c) in planes {
        let f = |p: Point| dot(nrm, p) - c;
        let k = cur.len();
        let mut next = Vec::with_capacity(k + 1);
        for j in 0..k {
            let (p, q) = (cur[j], cur[(j + 1) % k]);
            let (fp, fq) = (f(p), f(q));
            if fp <= 0.0 {
                next.push(p);
            }
            if (fp < 0.0 && fq > 0.0) || (fp > 0.0 && fq < 0.0) {
                let t = fp / (fp - fq);
                next.push([p[0] + t * (q[0] - p[0]), p[1] + t * (q[1] - p[1])]);
            }
        }
        if next.is_empty() {
            return next;
        }
        cur = next;
    }
    cur
}

/// The convex polygon `poly` eroded by `d ≥ 0` (exact for convex polygons: the intersection of
/// the edge half-planes moved inwards); possibly degenerate (a segment or a point) or empty.
pub fn erode(poly: &ConvexPolygon, d: f64) -> Vec<Point> {
    clip(poly.vertices(), &halfplanes(poly.vertices(), d))
}

fn edges_of(p: &[Point]) -> impl Iterator<Item = (Point, Point)> + '_ {
    let n = p.len();
    (0..n).map(move |i| (p[i], p[(i + 1) % n]))
}

/// Euclidean distance between the convex hulls of two counter-clockwise convex point lists
/// (polygons, segments or points); 0 when they meet.
pub fn convex_distance(a: &[Point], b: &[Point]) -> f64 {
    if a.is_empty() || b.is_empty() {
        return f64::INFINITY;
    }
    if a.len() >= 3 && !clip(b, &halfplanes(a, 0.0)).is_empty() {
        return 0.0;
    }
    if b.len() >= 3 && !clip(a, &halfplanes(b, 0.0)).is_empty() {
        return 0.0;
    }
    let mut best = f64::INFINITY;
    for (p, q) in edges_of(a) {
        for (r, s) in edges_of(b) {
            if segments_touch(p, q, r, s) {
                return 0.0;
            }
            best = best
                .min(dist_to_segment(p, r, s))
                .min(dist_to_segment(r, p, q));
        }
    }
    best
}

/// Clearance of `conv(points) ⊕ B_epsilon` from `poly` inflated by `margin ≥ 0`:
/// `d(conv(points), poly) − epsilon − margin`. Positive: the padded set misses the inflated
/// polygon by that distance; `≤ 0`: they meet (then the value is not a penetration depth). It is
/// positive when [`relation`] answers [`SetRelation::Outside`] for the same `margin` (the same
/// distance decides both, up to the rounding of one subtraction at the boundary).
///
/// ```
/// use skillweave_core::geometry::{relation::clearance, ConvexPolygon};
/// let unit = ConvexPolygon::new(&[[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]]).unwrap();
/// // A point 2 m right of the square, padded by 0.25, square inflated by 0.5: 1.25 m apart.
/// assert!((clearance(&[[3.0, 0.5]], 0.25, &unit, 0.5) - 1.25).abs() < 1e-12);
/// ```
pub fn clearance(points: &[Point], epsilon: f64, poly: &ConvexPolygon, margin: f64) -> f64 {
    convex_distance(&convex_hull(points), poly.vertices()) - epsilon - margin
}

/// Relation of `conv(points) ⊕ B_epsilon` to `poly` offset by `margin` (see the module docs).
/// An empty point set is `Outside`.
pub fn relation(points: &[Point], epsilon: f64, poly: &ConvexPolygon, margin: f64) -> SetRelation {
    let hull = convex_hull(points);
    if hull.is_empty() {
        return SetRelation::Outside;
    }
    if hull
        .iter()
        .all(|v| poly.signed_distance(*v) <= margin - epsilon)
    {
        return SetRelation::Inside;
    }
    let meets = if margin >= 0.0 {
        convex_distance(&hull, poly.vertices()) <= margin + epsilon
    } else {
        let core = erode(poly, -margin);
        !core.is_empty() && convex_distance(&hull, &core) <= epsilon
    };
    if meets {
        SetRelation::Partial
    } else {
        SetRelation::Outside
    }
}

/// Twice the signed area of a polygon (positive counter-clockwise).
pub fn twice_area(poly: &[Point]) -> f64 {
    let n = poly.len();
    (0..n).map(|i| cross(poly[i], poly[(i + 1) % n])).sum()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::dynamics::noise::{seeded_rng, uniform};

    #[test]
    fn hull_of_a_square_with_interior_points() {
        let pts = [
            [0.0, 0.0],
            [1.0, 0.0],
            [0.5, 0.5],
            [1.0, 1.0],
            [0.0, 1.0],
            [0.5, 0.0],
        ];
        let h = convex_hull(&pts);
        assert_eq!(h.len(), 4);
        assert!((twice_area(&h) - 2.0).abs() < 1e-15);
    }

    #[test]
    fn closed_form_relations() {
        let sq = ConvexPolygon::from_box(0.0, 2.0, 0.0, 2.0).unwrap();
        let small = [[0.5, 0.5], [1.5, 0.5], [1.0, 1.5]];
        assert_eq!(relation(&small, 0.1, &sq, 0.0), SetRelation::Inside);
        assert_eq!(relation(&small, 0.1, &sq, -0.4), SetRelation::Inside);
        assert_eq!(relation(&small, 0.1, &sq, -0.45), SetRelation::Partial);
        let far = [[3.0, 0.0], [3.5, 0.0], [3.0, 1.0]];
        assert_eq!(relation(&far, 0.4, &sq, 0.5), SetRelation::Outside);
        // Distance exactly 1 = margin + epsilon: touching counts.
        assert_eq!(relation(&far, 0.5, &sq, 0.5), SetRelation::Partial);
        // Shrunk by 0.9: the core [0.9, 1.1]^2, at distance 0.636 from the triangle.
        let side = [[0.1, 0.1], [0.8, 0.1], [0.1, 0.8]];
        assert_eq!(relation(&side, 0.0, &sq, -0.9), SetRelation::Outside);
        assert_eq!(relation(&side, 0.6, &sq, -0.9), SetRelation::Outside);
        assert_eq!(relation(&side, 0.7, &sq, -0.9), SetRelation::Partial);
        assert_eq!(relation(&[], 0.1, &sq, 0.0), SetRelation::Outside);
    }

    /// The quadrilateral the random tests classify sets against.
    fn test_region() -> ConvexPolygon {
        ConvexPolygon::new(&[[1.0, 1.0], [3.0, 1.2], [2.6, 2.8], [1.2, 2.5]]).unwrap()
    }

    /// `n` points within ±0.4 of a centre uniform in `[lo, hi]²`.
    fn random_cloud(rng: &mut rand_chacha::ChaCha8Rng, n: usize, lo: f64, hi: f64) -> Vec<Point> {
        let c = [uniform(rng, lo, hi), uniform(rng, lo, hi)];
        (0..n)
            .map(|_| {
                [
                    c[0] + uniform(rng, -0.4, 0.4),
                    c[1] + uniform(rng, -0.4, 0.4),
                ]
            })
            .collect()
    }

    /// Oracle: dense sampling of `conv(points) ⊕ B_ε` (points of the hull plus ε-disc offsets).
    #[test]
    fn random_relations_agree_with_sampling() {
        let mut rng = seeded_rng(3, 0);
        let region = test_region();
        for _ in 0..300 {
            let pts = random_cloud(&mut rng, 6, 0.0, 4.0);
            let eps = uniform(&mut rng, 0.0, 0.2);
            let margin = uniform(&mut rng, -0.3, 0.3);
            let rel = relation(&pts, eps, &region, margin);
            let hull = convex_hull(&pts);
            let (mut any_in, mut any_out) = (false, false);
            // Samples: convex combinations of hull vertices, offset by ε in 16 directions.
            for i in 0..hull.len() {
                for j in 0..hull.len() {
                    for t in 0..=8 {
                        let t = t as f64 / 8.0;
                        let p = [
                            hull[i][0] * (1.0 - t) + hull[j][0] * t,
                            hull[i][1] * (1.0 - t) + hull[j][1] * t,
                        ];
                        for k in 0..16 {
                            let a = k as f64 * std::f64::consts::TAU / 16.0;
                            let q = [p[0] + eps * a.cos(), p[1] + eps * a.sin()];
                            if region.contains(q, margin) {
                                any_in = true;
                            } else {
                                any_out = true;
                            }
                        }
                    }
                }
            }
            match rel {
                SetRelation::Inside => assert!(!any_out),
                SetRelation::Outside => assert!(!any_in),
                SetRelation::Partial => {}
            }
            if any_in && any_out {
                assert_eq!(rel, SetRelation::Partial);
            }
        }
    }

    /// Clearance against an oracle: the smallest sampled distance from the padded set to the
    /// polygon (dense points of the hull offset by ε, the region's signed distance) minus the
    /// margin; and its sign agrees with `relation`'s `Outside`.
    #[test]
    fn clearance_agrees_with_sampling_and_relation() {
        let mut rng = seeded_rng(4, 0);
        let region = test_region();
        for _ in 0..300 {
            let pts = random_cloud(&mut rng, 5, -1.0, 5.0);
            let eps = uniform(&mut rng, 0.0, 0.2);
            let margin = uniform(&mut rng, 0.0, 0.3);
            let got = clearance(&pts, eps, &region, margin);
            let outside = relation(&pts, eps, &region, margin) == SetRelation::Outside;
            assert_eq!(got > 0.0, outside, "clearance {got} vs relation");
            if got <= 0.0 {
                continue;
            }
            // The set misses the polygon: the sampled minimum over the padded set's boundary
            // approaches the exact clearance from above.
            let hull = convex_hull(&pts);
            let mut best = f64::INFINITY;
            for i in 0..hull.len() {
                let (a, b) = (hull[i], hull[(i + 1) % hull.len()]);
                for t in 0..=200 {
                    let t = t as f64 / 200.0;
                    let p = [a[0] * (1.0 - t) + b[0] * t, a[1] * (1.0 - t) + b[1] * t];
                    best = best.min(region.signed_distance(p) - eps - margin);
                }
            }
            assert!(got <= best + 1e-12, "{got} above the sampled {best}");
            assert!(best - got < 0.01, "{got} far below the sampled {best}");
        }
    }
}
