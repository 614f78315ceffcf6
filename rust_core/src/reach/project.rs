//! Projection of a set to the position plane: the projection of `H ⊕ B(ε)` (scaled coordinates,
//! both position factors equal to `s`) is the convex polygon of the projected hull vertices
//! padded by a disc of radius `ε / s` (the projection of a Minkowski sum is the sum of the
//! projections, and a ball projects to a disc of the same radius).

use super::set::ReachSet;
use crate::geometry::relation::convex_hull;
use crate::geometry::Point;

/// The position-plane projection of a set: a convex polygon (counter-clockwise; fewer than 3
/// vertices when degenerate) and the radius of the disc it is padded by.
#[derive(Debug, Clone, PartialEq)]
pub struct Projection {
    /// Counter-clockwise vertices of the projected hull (physical coordinates).
    pub polygon: Vec<Point>,
    /// Radius of the disc the polygon is padded by (0 for a box).
    pub padding: f64,
}

/// Projects `set` to the position plane.
pub fn project(set: &ReachSet) -> Projection {
    let pts: Vec<Point> = set.outline_points().iter().map(|x| [x[0], x[1]]).collect();
    Projection {
        polygon: convex_hull(&pts),
        padding: set.position_padding(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::reach::{BoxSet, Hull, PaddedHull, Scaling};

    #[test]
    fn projections_of_a_box_and_of_a_scaled_padded_hull() {
        let b = ReachSet::Box(BoxSet::new([0.0, 1.0, 3.0], [2.0, 1.5, 3.1]).unwrap());
        let p = project(&b);
        assert_eq!(p.polygon.len(), 4);
        assert_eq!(p.padding, 0.0);
        let s = Scaling {
            position: 2.0,
            heading: 0.5,
        };
        let pts: Vec<[f64; 3]> = [
            [0.0, 0.0, 1.0],
            [1.0, 0.0, 2.0],
            [0.0, 1.0, 1.5],
            [0.3, 0.3, 0.0],
        ]
        .iter()
        .map(|x| s.to_scaled(*x))
        .collect();
        let h = PaddedHull::new(Hull::of_points(&pts).unwrap(), 0.1, s).unwrap();
        let p = project(&ReachSet::Padded(h));
        assert_eq!(p.polygon.len(), 3);
        assert!((p.padding - 0.05).abs() < 1e-15);
        for v in &p.polygon {
            assert!([[0.0, 0.0], [1.0, 0.0], [0.0, 1.0]]
                .iter()
                .any(|w| (v[0] - w[0]).abs() < 1e-12 && (v[1] - w[1]).abs() < 1e-12));
        }
    }
}
