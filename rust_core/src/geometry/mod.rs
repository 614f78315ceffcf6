//! Everything geometric, written once: points and segments, convex polygons (signed distance,
//! containment with a margin, validity checks), the named regions of a scenario, the workspace
//! rectangle, labelling `L(x)` with the robot-radius rule, collision, uniform sampling of the free
//! workspace, the realisable labels of the region arrangement, and three-valued tests of a padded
//! convex set against a region.
//!
//! The robot radius `r` enters every predicate as a margin on the signed distance `sd` (negative
//! inside): a point is in a region *shrunk* by `r` (to reach) iff `sd ≤ −r`, and in a region
//! *inflated* by `r` (to avoid: the Minkowski sum with the disc of radius `r`) iff `sd ≤ r`.
//! Regions are closed sets.
//!
//! Files: [`point`] (2-D vector and segment primitives), [`polygon`] ([`ConvexPolygon`]),
//! [`region`] ([`Region`], [`Shape`], [`RegionKind`]), [`workspace`] ([`Workspace`]), [`label`]
//! ([`LabelRule`], [`Label`] bitmasks), [`layout`] ([`Layout`]: workspace + regions; labelling,
//! collision, sampling), [`realisable`] (realisable labels), [`relation`] (padded convex set versus
//! region).

pub mod label;
pub mod layout;
pub mod point;
pub mod polygon;
pub mod realisable;
pub mod region;
pub mod relation;
pub mod workspace;

pub use label::{Label, LabelRule, MAX_REGIONS};
pub use layout::Layout;
pub use point::Point;
pub use polygon::ConvexPolygon;
pub use realisable::realisable_labels;
pub use region::{Region, RegionKind, Shape};
pub use relation::SetRelation;
pub use workspace::Workspace;

/// Errors of the geometry module; every variant carries the offending value.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum GeometryError {
    /// A polygon needs at least three vertices.
    #[error("a polygon needs at least 3 vertices, got {count}")]
    TooFewVertices {
        /// Number of vertices given.
        count: usize,
    },
    /// More vertices than [`polygon::MAX_VERTICES`].
    #[error("a polygon may have at most {limit} vertices, got {count} (this limit is fixed: no workspace region needs more)")]
    TooManyVertices {
        /// Number of vertices given.
        count: usize,
        /// The limit.
        limit: usize,
    },
    /// The edges of a consistently turning polygon wind more than once around (a star).
    #[error("the polygon intersects itself: its edges turn {turns} times around (a convex polygon turns once)")]
    Winds {
        /// The turning number.
        turns: usize,
    },
    /// A coordinate is NaN or infinite.
    #[error("vertex {index} is not finite: {value:?}")]
    NonFinite {
        /// Index of the vertex.
        index: usize,
        /// The vertex.
        value: Point,
    },
    /// Two consecutive vertices coincide.
    #[error("vertices {index} and {next} coincide at {value:?}")]
    RepeatedVertex {
        /// Index of the first vertex.
        index: usize,
        /// Index of the next vertex.
        next: usize,
        /// The repeated point.
        value: Point,
    },
    /// Two non-adjacent edges of a polygon intersect.
    #[error("the polygon intersects itself: edge {edge_a} {a:?} crosses edge {edge_b} {b:?}")]
    SelfIntersecting {
        /// Index of the first edge (from vertex `edge_a` to the next).
        edge_a: usize,
        /// Index of the second edge.
        edge_b: usize,
        /// The first edge's endpoints.
        a: [Point; 2],
        /// The second edge's endpoints.
        b: [Point; 2],
    },
    /// The polygon turns the other way at a vertex (it is not convex).
    #[error("the polygon is not convex at vertex {index} {value:?}")]
    NonConvex {
        /// Index of the vertex.
        index: usize,
        /// The vertex.
        value: Point,
    },
    /// Three consecutive vertices are collinear (a degenerate vertex).
    #[error("vertex {index} {value:?} is collinear with its neighbours")]
    Collinear {
        /// Index of the vertex.
        index: usize,
        /// The vertex.
        value: Point,
    },
    /// A box is empty, inverted or not finite.
    #[error("box [xmin, xmax, ymin, ymax] = {value:?} is empty or inverted (need xmin < xmax, ymin < ymax, finite)")]
    InvalidBox {
        /// The box as `[xmin, xmax, ymin, ymax]`.
        value: [f64; 4],
    },
    /// More regions than a [`Label`] bitmask holds.
    #[error("at most {max} regions are supported, got {count}")]
    TooManyRegions {
        /// Number of regions given.
        count: usize,
        /// The limit ([`MAX_REGIONS`]).
        max: usize,
    },
    /// A region name is unknown.
    #[error("unknown region {name:?}; known: {known:?}")]
    UnknownRegion {
        /// The name asked for.
        name: String,
        /// The names known.
        known: Vec<String>,
    },
    /// Rejection sampling found too few free points.
    #[error("could not sample {wanted} free states: only {found} accepted in {tries} tries (is the free workspace empty?)")]
    NoFreeSpace {
        /// Samples asked for.
        wanted: usize,
        /// Samples accepted.
        found: usize,
        /// Candidates drawn.
        tries: usize,
    },
    /// A margin or radius is negative or not finite.
    #[error("`{what}` must be finite and >= 0, got {value}")]
    InvalidMargin {
        /// What the value is (`radius`, `epsilon`).
        what: &'static str,
        /// The value.
        value: f64,
    },
}
