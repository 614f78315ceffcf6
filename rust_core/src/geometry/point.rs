//! 2-D primitives: points as `[f64; 2]`, cross and dot products, point-to-segment distance and
//! segment intersection.

/// A point (or vector) in the plane.
pub type Point = [f64; 2];

/// `a − b`.
#[inline]
pub fn sub(a: Point, b: Point) -> Point {
    [a[0] - b[0], a[1] - b[1]]
}

/// Dot product.
#[inline]
pub fn dot(a: Point, b: Point) -> f64 {
    a[0] * b[0] + a[1] * b[1]
}

/// The z-component of the cross product `a × b` (twice the signed area of the triangle 0, a, b).
#[inline]
pub fn cross(a: Point, b: Point) -> f64 {
    a[0] * b[1] - a[1] * b[0]
}

/// `cross(b − a, c − a)`: positive when `a, b, c` turn left (counter-clockwise).
#[inline]
pub fn orient(a: Point, b: Point, c: Point) -> f64 {
    cross(sub(b, a), sub(c, a))
}

/// Euclidean norm (plain `sqrt(x² + y²)`: coordinates are metres, far from overflow, and this is
/// several times faster than `hypot` in the hot loops).
#[inline]
pub fn norm(a: Point) -> f64 {
    (a[0] * a[0] + a[1] * a[1]).sqrt()
}

/// Euclidean distance.
#[inline]
pub fn dist(a: Point, b: Point) -> f64 {
    norm(sub(a, b))
}

/// Distance from `p` to the segment `[a, b]`.
#[inline]
pub fn dist_to_segment(p: Point, a: Point, b: Point) -> f64 {
    let ab = sub(b, a);
    let len2 = dot(ab, ab);
    let t = if len2 > 0.0 {
        (dot(sub(p, a), ab) / len2).clamp(0.0, 1.0)
    } else {
        0.0
    };
    dist(p, [a[0] + t * ab[0], a[1] + t * ab[1]])
}

/// The intersection point of the segments `[a, b]` and `[c, d]` when they cross or touch at a
/// single point; `None` when they are disjoint or parallel (collinear overlaps are `None`: their
/// extreme points are endpoints of the segments).
pub fn segment_intersection(a: Point, b: Point, c: Point, d: Point) -> Option<Point> {
    let r = sub(b, a);
    let s = sub(d, c);
    let denom = cross(r, s);
    let scale = norm(r) * norm(s);
    if denom.abs() <= 1e-14 * scale {
        return None;
    }
    let ac = sub(c, a);
    let t = cross(ac, s) / denom;
    let u = cross(ac, r) / denom;
    let tol = 1e-12;
    if (-tol..=1.0 + tol).contains(&t) && (-tol..=1.0 + tol).contains(&u) {
        let t = t.clamp(0.0, 1.0);
        Some([a[0] + t * r[0], a[1] + t * r[1]])
    } else {
        None
    }
}

/// Whether the closed segments `[a, b]` and `[c, d]` share a point (collinear overlaps included).
pub fn segments_touch(a: Point, b: Point, c: Point, d: Point) -> bool {
    let (o1, o2, o3, o4) = (
        orient(a, b, c),
        orient(a, b, d),
        orient(c, d, a),
        orient(c, d, b),
    );
    if o1 * o2 < 0.0 && o3 * o4 < 0.0 {
        return true;
    }
    let on = |p: Point, q: Point, x: Point, o: f64| {
        o == 0.0
            && x[0] >= p[0].min(q[0])
            && x[0] <= p[0].max(q[0])
            && x[1] >= p[1].min(q[1])
            && x[1] <= p[1].max(q[1])
    };
    on(a, b, c, o1) || on(a, b, d, o2) || on(c, d, a, o3) || on(c, d, b, o4)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn segment_distance_closed_forms() {
        assert_eq!(dist_to_segment([0.5, 2.0], [0.0, 0.0], [1.0, 0.0]), 2.0);
        assert_eq!(dist_to_segment([4.0, 4.0], [0.0, 0.0], [1.0, 0.0]), 5.0);
        assert_eq!(dist_to_segment([-3.0, 0.0], [0.0, 0.0], [0.0, 0.0]), 3.0);
    }

    #[test]
    fn intersections() {
        let p = segment_intersection([0.0, 0.0], [2.0, 2.0], [0.0, 2.0], [2.0, 0.0]).unwrap();
        assert!((p[0] - 1.0).abs() < 1e-15 && (p[1] - 1.0).abs() < 1e-15);
        assert!(segment_intersection([0.0, 0.0], [1.0, 0.0], [0.0, 1.0], [1.0, 1.0]).is_none());
        assert!(segment_intersection([0.0, 0.0], [1.0, 0.0], [2.0, -1.0], [2.0, 1.0]).is_none());
        assert!(segments_touch(
            [0.0, 0.0],
            [2.0, 0.0],
            [1.0, 0.0],
            [3.0, 0.0]
        ));
        assert!(segments_touch(
            [0.0, 0.0],
            [2.0, 0.0],
            [2.0, 0.0],
            [2.0, 5.0]
        ));
        assert!(!segments_touch(
            [0.0, 0.0],
            [1.0, 0.0],
            [1.5, 0.0],
            [3.0, 0.0]
        ));
    }
}
