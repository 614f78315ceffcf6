//! Named regions: an axis-aligned rectangle or a convex polygon, with an optional kind.

use serde::{Deserialize, Serialize};

use super::point::Point;
use super::polygon::ConvexPolygon;
use super::GeometryError;

/// What a region is for by default (colours and default avoid sets only: the task formula decides
/// what must be reached or avoided).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum RegionKind {
    /// A region of interest to reach.
    Target,
    /// An obstacle, avoided by default.
    Obstacle,
}

impl RegionKind {
    /// The lower-case name used in scenario files and in Python (`"target"`, `"obstacle"`).
    pub fn as_str(self) -> &'static str {
        match self {
            Self::Target => "target",
            Self::Obstacle => "obstacle",
        }
    }
}

/// The shape as written in a scenario: kept so the scenario serialises back as written.
#[derive(Debug, Clone, PartialEq)]
pub enum Shape {
    /// `[xmin, xmax, ymin, ymax]`.
    Rect([f64; 4]),
    /// Vertices in either orientation, as given.
    Polygon(Vec<Point>),
}

/// A named, validated region.
#[derive(Debug, Clone, PartialEq)]
pub struct Region {
    name: String,
    kind: Option<RegionKind>,
    shape: Shape,
    polygon: ConvexPolygon,
}

impl Region {
    /// Validates the shape (non-empty box, or a simple convex polygon).
    pub fn new(
        name: impl Into<String>,
        kind: Option<RegionKind>,
        shape: Shape,
    ) -> Result<Self, GeometryError> {
        let polygon = match &shape {
            Shape::Rect([x0, x1, y0, y1]) => ConvexPolygon::from_box(*x0, *x1, *y0, *y1)?,
            Shape::Polygon(points) => ConvexPolygon::new(points)?,
        };
        Ok(Self {
            name: name.into(),
            kind,
            shape,
            polygon,
        })
    }

    /// The region's name (its atomic proposition).
    pub fn name(&self) -> &str {
        &self.name
    }

    /// Its kind, if any.
    pub fn kind(&self) -> Option<RegionKind> {
        self.kind
    }

    /// The shape as given.
    pub fn shape(&self) -> &Shape {
        &self.shape
    }

    /// The region as a counter-clockwise convex polygon.
    pub fn polygon(&self) -> &ConvexPolygon {
        &self.polygon
    }

    /// Signed distance to the boundary (negative inside).
    #[inline]
    pub fn signed_distance(&self, p: Point) -> f64 {
        self.polygon.signed_distance(p)
    }

    /// Whether `p` is in the region offset by `margin` (negative shrinks, positive inflates).
    #[inline]
    pub fn contains(&self, p: Point, margin: f64) -> bool {
        self.polygon.contains(p, margin)
    }

    /// The area centroid (exactly the midpoint for a rectangle).
    pub fn centroid(&self) -> Point {
        match self.shape {
            Shape::Rect([x0, x1, y0, y1]) => [0.5 * (x0 + x1), 0.5 * (y0 + y1)],
            Shape::Polygon(_) => self.polygon.centroid(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rect_and_equal_polygon_agree() {
        let r = Region::new("a", None, Shape::Rect([1.0, 2.0, 0.0, 1.0])).unwrap();
        let pts = vec![[1.0, 1.0], [2.0, 1.0], [2.0, 0.0], [1.0, 0.0]];
        let q = Region::new("b", Some(RegionKind::Target), Shape::Polygon(pts)).unwrap();
        for i in 0..30 {
            for j in 0..20 {
                let p = [0.5 + 0.06 * i as f64, -0.5 + 0.1 * j as f64];
                assert_eq!(r.signed_distance(p), q.signed_distance(p));
            }
        }
        assert_eq!(r.centroid(), [1.5, 0.5]);
        assert_eq!(q.kind().map(RegionKind::as_str), Some("target"));
    }
}
