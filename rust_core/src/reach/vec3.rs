//! Small 3-vector helpers on `[f64; 3]` and the exact closest-point query of a point to a
//! (possibly degenerate) triangle, the primitive behind every distance-to-hull computation.

/// A point or vector in the (scaled) state space.
pub type V3 = [f64; 3];

/// `a − b`.
#[inline]
pub fn sub(a: V3, b: V3) -> V3 {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

/// `a + b`.
#[inline]
pub fn add(a: V3, b: V3) -> V3 {
    [a[0] + b[0], a[1] + b[1], a[2] + b[2]]
}

/// `k · a`.
#[inline]
pub fn scale(a: V3, k: f64) -> V3 {
    [a[0] * k, a[1] * k, a[2] * k]
}

/// Dot product.
#[inline]
pub fn dot(a: V3, b: V3) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

/// Cross product.
#[inline]
pub fn cross(a: V3, b: V3) -> V3 {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

/// Euclidean norm.
#[inline]
pub fn norm(a: V3) -> f64 {
    dot(a, a).sqrt()
}

/// Squared distance from `p` to the segment `[a, b]` (a point when `a = b`).
#[inline]
pub fn dist2_segment(p: V3, a: V3, b: V3) -> f64 {
    let ab = sub(b, a);
    let len2 = dot(ab, ab);
    let t = if len2 > 0.0 {
        (dot(sub(p, a), ab) / len2).clamp(0.0, 1.0)
    } else {
        0.0
    };
    let d = sub(p, add(a, scale(ab, t)));
    dot(d, d)
}

/// Squared Euclidean distance from `p` to the closed triangle `abc`.
///
/// Exact up to rounding for every triangle, degenerate ones (collinear or coincident vertices)
/// included: when the triangle has (relatively) no area the answer is the distance to its three
/// edges; otherwise the point is projected on the plane and, when the projection falls outside
/// the triangle, the nearest edge gives the answer (the closest point of a convex set to an
/// outside point lies on its boundary).
pub fn dist2_triangle(p: V3, a: V3, b: V3, c: V3) -> f64 {
    let ab = sub(b, a);
    let ac = sub(c, a);
    let n = cross(ab, ac);
    let n2 = dot(n, n);
    let scale2 = dot(ab, ab).max(dot(ac, ac)).max(dot(sub(c, b), sub(c, b)));
    let edges = || {
        dist2_segment(p, a, b)
            .min(dist2_segment(p, b, c))
            .min(dist2_segment(p, c, a))
    };
    if n2 <= 1e-24 * scale2 * scale2 {
        return edges();
    }
    // Barycentric test of the projection: signs of the sub-triangle normals along n.
    let ap = sub(p, a);
    let bp = sub(p, b);
    let cp = sub(p, c);
    let s_ab = dot(cross(ab, ap), n);
    let s_bc = dot(cross(sub(c, b), bp), n);
    let s_ca = dot(cross(sub(a, c), cp), n);
    if s_ab >= 0.0 && s_bc >= 0.0 && s_ca >= 0.0 {
        let h = dot(ap, n);
        h * h / n2
    } else {
        edges()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn triangle_distance_closed_forms() {
        let (a, b, c) = ([0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]);
        // Above the interior.
        assert!((dist2_triangle([0.2, 0.2, 3.0], a, b, c) - 9.0).abs() < 1e-15);
        // Beside an edge, in the plane.
        assert!((dist2_triangle([0.5, -2.0, 0.0], a, b, c) - 4.0).abs() < 1e-15);
        // Off a vertex.
        assert!((dist2_triangle([2.0, 0.0, 1.0], a, b, c) - 2.0).abs() < 1e-15);
        // Beyond the hypotenuse.
        let d = dist2_triangle([1.0, 1.0, 0.0], a, b, c);
        assert!((d - 0.5).abs() < 1e-15);
    }

    #[test]
    fn degenerate_triangles_are_segments_or_points() {
        let (a, b) = ([0.0, 0.0, 0.0], [2.0, 0.0, 0.0]);
        assert!((dist2_triangle([1.0, 3.0, 4.0], a, b, b) - 25.0).abs() < 1e-12);
        assert!((dist2_triangle([1.0, 3.0, 4.0], a, [1.0, 0.0, 0.0], b) - 25.0).abs() < 1e-12);
        assert!((dist2_triangle([3.0, 0.0, 0.0], a, a, a) - 9.0).abs() < 1e-15);
    }

    #[test]
    fn triangle_distance_matches_brute_force() {
        let (a, b, c) = ([0.1, -0.3, 0.2], [1.2, 0.4, -0.5], [-0.4, 0.9, 0.7]);
        let mut seed = 12345u64;
        let mut rnd = || {
            seed = seed
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (seed >> 11) as f64 / (1u64 << 53) as f64
        };
        for _ in 0..200 {
            let p = [3.0 * rnd() - 1.5, 3.0 * rnd() - 1.5, 3.0 * rnd() - 1.5];
            let mut best = f64::INFINITY;
            let n = 300;
            for i in 0..=n {
                for j in 0..=(n - i) {
                    let (u, v) = (i as f64 / n as f64, j as f64 / n as f64);
                    let q = add(a, add(scale(sub(b, a), u), scale(sub(c, a), v)));
                    best = best.min(dot(sub(p, q), sub(p, q)));
                }
            }
            let exact = dist2_triangle(p, a, b, c);
            assert!(
                exact <= best + 1e-12,
                "exact {exact} above brute force {best}"
            );
            assert!(
                best.sqrt() - exact.sqrt() < 6e-3,
                "exact {exact} vs grid {best}"
            );
        }
    }
}
