//! The workspace: a bounded axis-aligned rectangle.

use super::point::Point;
use super::polygon::ConvexPolygon;
use super::GeometryError;

/// The rectangle `[xmin, xmax] × [ymin, ymax]` the robot lives in.
#[derive(Debug, Clone, PartialEq)]
pub struct Workspace {
    bounds: [f64; 4],
    polygon: ConvexPolygon,
}

impl Workspace {
    /// Validates a non-empty, finite box.
    pub fn new(xmin: f64, xmax: f64, ymin: f64, ymax: f64) -> Result<Self, GeometryError> {
        Ok(Self {
            bounds: [xmin, xmax, ymin, ymax],
            polygon: ConvexPolygon::from_box(xmin, xmax, ymin, ymax)?,
        })
    }

    /// `[xmin, xmax, ymin, ymax]`.
    pub fn bounds(&self) -> [f64; 4] {
        self.bounds
    }

    /// The workspace as a polygon.
    pub fn polygon(&self) -> &ConvexPolygon {
        &self.polygon
    }

    /// Signed distance to the workspace boundary (negative inside).
    pub fn signed_distance(&self, p: Point) -> f64 {
        self.polygon.signed_distance(p)
    }

    /// Whether `p` lies in the workspace offset by `margin` (`−r`: a disc of radius r centred at
    /// `p` fits inside).
    #[inline]
    pub fn contains(&self, p: Point, margin: f64) -> bool {
        self.polygon.contains(p, margin)
    }

    /// Whether a closed polygon lies inside the workspace (all its vertices do).
    pub fn contains_polygon(&self, poly: &ConvexPolygon) -> bool {
        poly.vertices().iter().all(|v| self.contains(*v, 0.0))
    }

    /// Area.
    pub fn area(&self) -> f64 {
        (self.bounds[1] - self.bounds[0]) * (self.bounds[3] - self.bounds[2])
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shrunk_workspace_keeps_a_disc_inside() {
        let w = Workspace::new(0.0, 5.0, 0.0, 4.0).unwrap();
        assert!(w.contains([0.1, 2.0], -0.1));
        assert!(!w.contains([0.09, 2.0], -0.1));
        assert!(!w.contains([2.0, 3.95], -0.1));
        assert!(!w.contains([5.1, 2.0], 0.0));
        assert_eq!(w.area(), 20.0);
        assert!(Workspace::new(0.0, 0.0, 0.0, 1.0).is_err());
    }
}
