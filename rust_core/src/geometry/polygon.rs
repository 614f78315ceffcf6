//! Convex polygons: validation (vertex count, finiteness, repeated vertices, self-intersection,
//! convexity, collinear vertices), counter-clockwise normalisation, signed distance and
//! containment with a margin, area, centroid and bounding box.

use super::point::{cross, dist_to_segment, dot, segments_touch, sub, Point};
use super::GeometryError;

/// Largest polygon searched for a pair of crossing edges when it is not convex (the search is
/// quadratic; a larger invalid polygon is refused naming the vertex or its turning number).
pub const SEARCHED_VERTICES: usize = 512;

/// Largest number of vertices of one polygon (validation is linear; the region tests of the
/// reachability engine are linear in it per set).
pub const MAX_VERTICES: usize = 4096;

/// The first pair of non-adjacent edges that touch, as an error.
fn crossing_edges(points: &[Point]) -> Option<GeometryError> {
    let n = points.len();
    for i in 0..n {
        for j in (i + 2)..n {
            if i == 0 && j == n - 1 {
                continue;
            }
            let (a, b) = (points[i], points[(i + 1) % n]);
            let (c, d) = (points[j], points[(j + 1) % n]);
            if segments_touch(a, b, c, d) {
                return Some(GeometryError::SelfIntersecting {
                    edge_a: i,
                    edge_b: j,
                    a: [a, b],
                    b: [c, d],
                });
            }
        }
    }
    None
}

/// A strictly convex polygon with counter-clockwise vertices, its outward unit edge normals and
/// offsets precomputed (`n_i · p ≤ c_i` for every edge `i` ⇔ `p` inside).
#[derive(Debug, Clone, PartialEq)]
pub struct ConvexPolygon {
    vertices: Vec<Point>,
    normals: Vec<Point>,
    offsets: Vec<f64>,
}

impl ConvexPolygon {
    /// Validates `points` (in either orientation) and stores them counter-clockwise. Errors name
    /// the offending vertex or edges by their index in `points`.
    pub fn new(points: &[Point]) -> Result<Self, GeometryError> {
        let n = points.len();
        if n < 3 {
            return Err(GeometryError::TooFewVertices { count: n });
        }
        if n > MAX_VERTICES {
            return Err(GeometryError::TooManyVertices {
                count: n,
                limit: MAX_VERTICES,
            });
        }
        if let Some(index) = points
            .iter()
            .position(|p| !p[0].is_finite() || !p[1].is_finite())
        {
            return Err(GeometryError::NonFinite {
                index,
                value: points[index],
            });
        }
        for i in 0..n {
            let j = (i + 1) % n;
            if points[i] == points[j] {
                return Err(GeometryError::RepeatedVertex {
                    index: i,
                    next: j,
                    value: points[i],
                });
            }
        }
        // O(n): every vertex turns the same way, no vertex is collinear with its neighbours
        // (relative to the edge lengths, with an allowance for rounding at large coordinates),
        // and the edges turn once around (a consistently turning polygon that winds k > 1 times,
        // a pentagram, is not simple). Only a polygon that fails is searched for a crossing pair
        // of edges (O(n^2), up to SEARCHED_VERTICES), to name it.
        let twice_area: f64 = (0..n).map(|i| cross(points[i], points[(i + 1) % n])).sum();
        let sign = twice_area.signum();
        let scale = points
            .iter()
            .flat_map(|p| [p[0].abs(), p[1].abs()])
            .fold(1.0, f64::max);
        let mut turning = 0.0;
        let mut failure = None;
        for i in 0..n {
            let prev = points[(i + n - 1) % n];
            let next = points[(i + 1) % n];
            let (e1, e2) = (sub(points[i], prev), sub(next, points[i]));
            let (l1, l2) = (e1[0].hypot(e1[1]), e2[0].hypot(e2[1]));
            let o = cross(e1, e2);
            let tol = 1e-12 * l1 * l2 + 4.0 * f64::EPSILON * scale * (l1 + l2);
            if o.abs() <= tol {
                failure.get_or_insert(GeometryError::Collinear {
                    index: i,
                    value: points[i],
                });
            } else if o.signum() != sign {
                failure.get_or_insert(GeometryError::NonConvex {
                    index: i,
                    value: points[i],
                });
            }
            turning += o.atan2(dot(e1, e2));
        }
        let turns = (turning.abs() / std::f64::consts::TAU).round() as usize;
        if failure.is_none() && turns != 1 {
            failure = Some(GeometryError::Winds { turns });
        }
        if let Some(f) = failure {
            if n <= SEARCHED_VERTICES {
                if let Some(e) = crossing_edges(points) {
                    return Err(e);
                }
            }
            return Err(f);
        }
        let mut vertices = points.to_vec();
        if sign < 0.0 {
            vertices.reverse();
        }
        let mut normals = Vec::with_capacity(n);
        let mut offsets = Vec::with_capacity(n);
        for i in 0..n {
            let e = sub(vertices[(i + 1) % n], vertices[i]);
            let len = e[0].hypot(e[1]);
            let nrm = [e[1] / len, -e[0] / len];
            normals.push(nrm);
            offsets.push(dot(nrm, vertices[i]));
        }
        Ok(Self {
            vertices,
            normals,
            offsets,
        })
    }

    /// The axis-aligned rectangle `[xmin, xmax] × [ymin, ymax]` (validated: non-empty, finite).
    pub fn from_box(xmin: f64, xmax: f64, ymin: f64, ymax: f64) -> Result<Self, GeometryError> {
        let finite = [xmin, xmax, ymin, ymax].iter().all(|v| v.is_finite());
        if !finite || xmin >= xmax || ymin >= ymax {
            return Err(GeometryError::InvalidBox {
                value: [xmin, xmax, ymin, ymax],
            });
        }
        Self::new(&[[xmin, ymin], [xmax, ymin], [xmax, ymax], [xmin, ymax]])
    }

    /// Counter-clockwise vertices.
    pub fn vertices(&self) -> &[Point] {
        &self.vertices
    }

    /// The edges as `(start, end)` pairs, counter-clockwise.
    pub fn edges(&self) -> impl Iterator<Item = (Point, Point)> + '_ {
        let n = self.vertices.len();
        (0..n).map(move |i| (self.vertices[i], self.vertices[(i + 1) % n]))
    }

    /// Signed Euclidean distance to the boundary: negative inside, positive outside, 0 on it.
    pub fn signed_distance(&self, p: Point) -> f64 {
        let mut worst = f64::NEG_INFINITY;
        for (nrm, c) in self.normals.iter().zip(&self.offsets) {
            worst = worst.max(dot(*nrm, p) - c);
        }
        if worst <= 0.0 {
            // Inside a convex polygon the nearest boundary point lies on the nearest edge line.
            worst
        } else {
            self.edges()
                .map(|(a, b)| dist_to_segment(p, a, b))
                .fold(f64::INFINITY, f64::min)
        }
    }

    /// Whether `p` lies in the polygon offset by `margin`: `sd(p) ≤ margin` (a negative margin
    /// shrinks, a positive one inflates by the disc of that radius).
    #[inline]
    pub fn contains(&self, p: Point, margin: f64) -> bool {
        // Fast rejection through the half-planes: sd ≥ max_i (n_i·p − c_i).
        let mut worst = f64::NEG_INFINITY;
        for (nrm, c) in self.normals.iter().zip(&self.offsets) {
            worst = worst.max(dot(*nrm, p) - c);
            if worst > margin {
                return false;
            }
        }
        worst <= 0.0 || margin <= 0.0 || self.signed_distance(p) <= margin
    }

    /// Area (positive).
    pub fn area(&self) -> f64 {
        let n = self.vertices.len();
        0.5 * (0..n)
            .map(|i| cross(self.vertices[i], self.vertices[(i + 1) % n]))
            .sum::<f64>()
    }

    /// Area centroid (computed relative to the first vertex to limit cancellation).
    pub fn centroid(&self) -> Point {
        let n = self.vertices.len();
        let o = self.vertices[0];
        let (mut cx, mut cy, mut a2) = (0.0, 0.0, 0.0);
        for i in 0..n {
            let (p, q) = (sub(self.vertices[i], o), sub(self.vertices[(i + 1) % n], o));
            let w = cross(p, q);
            cx += (p[0] + q[0]) * w;
            cy += (p[1] + q[1]) * w;
            a2 += w;
        }
        [o[0] + cx / (3.0 * a2), o[1] + cy / (3.0 * a2)]
    }

    /// Bounding box `[xmin, xmax, ymin, ymax]`.
    pub fn bounding_box(&self) -> [f64; 4] {
        let mut b = [
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::INFINITY,
            f64::NEG_INFINITY,
        ];
        for p in &self.vertices {
            b[0] = b[0].min(p[0]);
            b[1] = b[1].max(p[0]);
            b[2] = b[2].min(p[1]);
            b[3] = b[3].max(p[1]);
        }
        b
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn square() -> ConvexPolygon {
        ConvexPolygon::from_box(0.0, 2.0, 0.0, 1.0).unwrap()
    }

    #[test]
    fn signed_distance_closed_forms() {
        let s = square();
        assert_eq!(s.signed_distance([1.0, 0.5]), -0.5);
        assert_eq!(s.signed_distance([0.25, 0.5]), -0.25);
        assert_eq!(s.signed_distance([3.0, 0.5]), 1.0);
        assert!((s.signed_distance([5.0, 5.0]) - 5.0).abs() < 1e-15); // corner (2,1): (3,4)
        assert_eq!(s.signed_distance([2.0, 0.3]), 0.0);
    }

    #[test]
    fn margins_shrink_and_inflate_like_minkowski_with_a_disc() {
        let s = square();
        // Inflated by 0.5: the corner is rounded, so (2.4, 1.4) (distance 0.566) is out.
        assert!(s.contains([2.3, 1.3], 0.5));
        assert!(!s.contains([2.4, 1.4], 0.5));
        assert!(s.contains([2.5, 0.5], 0.5));
        assert!(!s.contains([2.51, 0.5], 0.5));
        // Shrunk by 0.25: a box [0.25, 1.75] x [0.25, 0.75].
        assert!(s.contains([0.25, 0.25], -0.25));
        assert!(!s.contains([0.2, 0.5], -0.25));
        assert!(!s.contains([1.0, 0.8], -0.25));
        // Brute force against the definition on a grid.
        for i in 0..60 {
            for j in 0..40 {
                let p = [-1.0 + i as f64 * 0.07, -1.0 + j as f64 * 0.075];
                let sd = s.signed_distance(p);
                for m in [-0.3, 0.0, 0.2, 0.6] {
                    assert_eq!(s.contains(p, m), sd <= m, "{p:?} margin {m}");
                }
            }
        }
    }

    #[test]
    fn orientation_is_normalised_and_centroid_area_are_exact() {
        let cw = ConvexPolygon::new(&[[0.0, 0.0], [0.0, 3.0], [3.0, 0.0]]).unwrap();
        assert_eq!(cw.vertices()[0], [3.0, 0.0]);
        assert!((cw.area() - 4.5).abs() < 1e-15);
        let c = cw.centroid();
        assert!((c[0] - 1.0).abs() < 1e-15 && (c[1] - 1.0).abs() < 1e-15);
        assert_eq!(square().bounding_box(), [0.0, 2.0, 0.0, 1.0]);
    }

    #[test]
    fn rejects_invalid_polygons_with_the_offending_index() {
        use GeometryError as E;
        let bad = |pts: &[Point]| ConvexPolygon::new(pts).unwrap_err();
        assert_eq!(
            bad(&[[0.0, 0.0], [1.0, 0.0]]),
            E::TooFewVertices { count: 2 }
        );
        assert!(matches!(
            bad(&[[0.0, 0.0], [1.0, f64::NAN], [0.0, 1.0]]),
            E::NonFinite { index: 1, .. }
        ));
        assert!(matches!(
            bad(&[[0.0, 0.0], [1.0, 0.0], [1.0, 0.0], [0.0, 1.0]]),
            E::RepeatedVertex { index: 1, .. }
        ));
        // Bow tie.
        assert!(matches!(
            bad(&[[0.0, 0.0], [1.0, 1.0], [1.0, 0.0], [0.0, 1.0]]),
            E::SelfIntersecting { .. }
        ));
        // Pentagram: consistent turning but not simple.
        let star: Vec<Point> = (0..5)
            .map(|k| {
                let a = std::f64::consts::FRAC_PI_2 + k as f64 * 4.0 * std::f64::consts::PI / 5.0;
                [a.cos(), a.sin()]
            })
            .collect();
        assert!(matches!(bad(&star), E::SelfIntersecting { .. }));
        // Arrow head (reflex vertex 2).
        assert!(matches!(
            bad(&[[0.0, 0.0], [2.0, 0.0], [1.0, 0.5], [2.0, 2.0], [0.0, 2.0]]),
            E::NonConvex { index: 2, .. }
        ));
        assert!(matches!(
            bad(&[[0.0, 0.0], [1.0, 0.0], [2.0, 0.0], [1.0, 1.0]]),
            E::Collinear { index: 1, .. }
        ));
        // A valid rectangle far from the origin is not "collinear" (relative tolerance).
        assert!(ConvexPolygon::new(&[
            [5e11, 0.0],
            [5e11 + 1.0, 0.0],
            [5e11 + 1.0, 1.0],
            [5e11, 1.0]
        ])
        .is_ok());
        // A large star (winds twice) is refused in linear time, naming its turning number.
        let big_star: Vec<Point> = (0..2001)
            .map(|k| {
                let a = k as f64 * 2.0 * std::f64::consts::TAU / 2001.0;
                [a.cos(), a.sin()]
            })
            .collect();
        assert_eq!(bad(&big_star), E::Winds { turns: 2 });
        let many: Vec<Point> = (0..MAX_VERTICES + 1)
            .map(|k| {
                let a = k as f64 * std::f64::consts::TAU / (MAX_VERTICES + 1) as f64;
                [a.cos(), a.sin()]
            })
            .collect();
        assert!(matches!(bad(&many), E::TooManyVertices { .. }));
        assert!(matches!(
            ConvexPolygon::from_box(1.0, 0.0, 0.0, 1.0).unwrap_err(),
            E::InvalidBox { .. }
        ));
    }
}
