//! Property tests of the geometry against brute-force oracles: signed distance of random convex
//! polygons (hulls of random points) versus the distance to densely sampled boundary points and
//! an independent point-in-polygon test; margins versus the Minkowski definition; the padded-set
//! relation versus sampling.

use proptest::prelude::*;
use skillweave_core::geometry::relation::{convex_hull, relation};
use skillweave_core::geometry::{ConvexPolygon, Point, SetRelation};

/// Crossing-number point-in-polygon test, independent of the half-plane code under test.
fn inside_by_crossings(poly: &[Point], p: Point) -> bool {
    let n = poly.len();
    let mut inside = false;
    for i in 0..n {
        let (a, b) = (poly[i], poly[(i + 1) % n]);
        if (a[1] > p[1]) != (b[1] > p[1]) {
            let x = a[0] + (p[1] - a[1]) / (b[1] - a[1]) * (b[0] - a[0]);
            if p[0] < x {
                inside = !inside;
            }
        }
    }
    inside
}

/// Distance to the boundary by sampling 2000 points per edge (error at most edge/4000).
fn boundary_distance(poly: &[Point], p: Point) -> (f64, f64) {
    let n = poly.len();
    let mut best = f64::INFINITY;
    let mut max_step: f64 = 0.0;
    for i in 0..n {
        let (a, b) = (poly[i], poly[(i + 1) % n]);
        let len = ((b[0] - a[0]).powi(2) + (b[1] - a[1]).powi(2)).sqrt();
        max_step = max_step.max(len / 2000.0);
        for k in 0..=2000 {
            let t = k as f64 / 2000.0;
            let q = [a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1])];
            best = best.min(((p[0] - q[0]).powi(2) + (p[1] - q[1]).powi(2)).sqrt());
        }
    }
    (best, max_step)
}

fn polygon_strategy() -> impl Strategy<Value = Vec<Point>> {
    prop::collection::vec((0.0..4.0f64, 0.0..4.0f64), 3..12)
        .prop_map(|pts| convex_hull(&pts.into_iter().map(|(x, y)| [x, y]).collect::<Vec<_>>()))
        .prop_filter("needs a proper polygon", |h| {
            h.len() >= 3 && ConvexPolygon::new(h).is_ok_and(|p| p.area() > 0.05)
        })
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    #[test]
    fn signed_distance_matches_brute_force(hull in polygon_strategy(), px in -1.0..5.0f64, py in -1.0..5.0f64) {
        let poly = ConvexPolygon::new(&hull).unwrap();
        let p = [px, py];
        let sd = poly.signed_distance(p);
        let (d, step) = boundary_distance(poly.vertices(), p);
        prop_assert!((sd.abs() - d).abs() <= step + 1e-9, "sd {} vs sampled {}", sd, d);
        if d > 1e-9 {
            prop_assert_eq!(sd < 0.0, inside_by_crossings(poly.vertices(), p));
        }
        for m in [-0.3, -0.05, 0.0, 0.1, 0.4] {
            prop_assert_eq!(poly.contains(p, m), sd <= m);
        }
    }

    #[test]
    fn relation_agrees_with_sampled_padded_hull(
        hull in polygon_strategy(),
        pts in prop::collection::vec((0.0..4.0f64, 0.0..4.0f64), 1..6),
        eps in 0.0..0.3f64,
        margin in -0.4..0.4f64,
    ) {
        let region = ConvexPolygon::new(&hull).unwrap();
        let pts: Vec<Point> = pts.into_iter().map(|(x, y)| [x, y]).collect();
        let rel = relation(&pts, eps, &region, margin);
        let k = convex_hull(&pts);
        let (mut any_in, mut any_out) = (false, false);
        for i in 0..k.len() {
            for j in 0..k.len() {
                for t in 0..=6 {
                    let t = t as f64 / 6.0;
                    let c = [k[i][0] * (1.0 - t) + k[j][0] * t, k[i][1] * (1.0 - t) + k[j][1] * t];
                    for a in 0..24 {
                        for r in [0.0, 0.5, 1.0] {
                            let ang = a as f64 * std::f64::consts::TAU / 24.0;
                            let q = [c[0] + r * eps * ang.cos(), c[1] + r * eps * ang.sin()];
                            if region.contains(q, margin) { any_in = true } else { any_out = true }
                        }
                    }
                }
            }
        }
        match rel {
            SetRelation::Inside => prop_assert!(!any_out),
            SetRelation::Outside => prop_assert!(!any_in),
            SetRelation::Partial => {}
        }
        if any_in && any_out {
            prop_assert_eq!(rel, SetRelation::Partial);
        }
    }
}
