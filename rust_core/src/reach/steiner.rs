//! The Steiner decomposition of a padded convex polytope `K ⊕ B(r)`: the one place where the
//! pieces of the padded set and their volumes are defined. [`crate::reach::Hull`] sums them
//! into its [`Steiner`] terms (volume, area, curvature) and the exact sampler of
//! `crate::reach::sample` draws from them.
//!
//! Every point of `K ⊕ B(r)` outside `K` has one nearest point on `K`, and grouping the points by
//! the boundary face whose relative interior holds that nearest point splits the padding into
//! disjoint pieces (up to sets of zero volume):
//!
//! * a **facet prism** `T + [0, r]·n` over each boundary triangle `T` (outward normal `n`):
//!   volume `area(T)·r`;
//! * an **edge wedge** (a cylinder sector) along each edge shared by faces with normals `n₁, n₂`:
//!   the points `q + ρ·u`, `q` on the edge, `u` on the arc from `n₁` to `n₂` (the exterior
//!   dihedral angle `θ = ∠(n₁, n₂)`), `ρ ≤ r`: volume `½·θ·ℓ·r²`;
//! * a **vertex cap** `v + (N(v) ∩ B(r))` at each vertex, `N(v)` its normal cone. The normal
//!   cones of the vertices tile space, so the caps together are one ball `B(r)` cut into pieces
//!   and moved: `v + d` with `d ∈ B(r)` lies in the cap of the vertex maximising `d·v`. Volume
//!   `(4π/3)·r³` for all caps together.
//!
//! `K` itself is split into the cones (tetrahedra) from an inner point `c` over the boundary
//! triangles, volume `area(T)·(b − n·c)/3` for the face `n·x = b`. Summing the pieces gives
//! Steiner's formula `vol(K ⊕ B(r)) = V + A·r + C·r² + (4π/3)·r³` with `C = ½ Σ θ·ℓ`.
//!
//! For a flat `K` (a polygon, a segment, a point) the same pieces hold with zero-volume cones
//! and zero-area side faces: the two sides of the polygon are two facets of opposite normals,
//! and each polygon edge gets two quarter-turn wedges.

use super::vec3::{cross, dot, norm, sub, V3};

/// Area of the triangle `abc`.
#[inline]
pub fn triangle_area(a: V3, b: V3, c: V3) -> f64 {
    0.5 * norm(cross(sub(b, a), sub(c, a)))
}

/// Volume of the cone from `centre` over a boundary triangle of area `area` on the face
/// `normal · x = offset` (the hull on the side `≤ offset`, so the volume is `≥ 0` for an inner
/// centre).
#[inline]
pub fn cone_volume(area: f64, normal: V3, offset: f64, centre: V3) -> f64 {
    area * (offset - dot(normal, centre)) / 3.0
}

/// The exterior dihedral angle between faces of unit normals `n1` and `n2`: the angle of the
/// edge's wedge.
#[inline]
pub fn exterior_angle(n1: V3, n2: V3) -> f64 {
    dot(n1, n2).clamp(-1.0, 1.0).acos()
}

/// The edge's contribution `½·θ·ℓ` to the curvature term (its wedge has volume `½·θ·ℓ·r²`).
#[inline]
pub fn wedge_curvature(length: f64, angle: f64) -> f64 {
    0.5 * length * angle
}

/// Volume of all vertex caps together: the ball `B(r)`.
#[inline]
pub fn caps_volume(r: f64) -> f64 {
    4.0 / 3.0 * std::f64::consts::PI * r.powi(3)
}

/// An edge of a hull between two faces (indices into [`crate::reach::Hull::faces`]); only edges
/// between faces of different planes are listed (an edge inside a face has a zero-angle wedge).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Edge {
    /// The edge's end points.
    pub ends: [V3; 2],
    /// The two faces meeting there.
    pub faces: [u32; 2],
}

impl Edge {
    /// The edge's length.
    pub fn length(&self) -> f64 {
        norm(sub(self.ends[1], self.ends[0]))
    }
}

/// Intrinsic volumes of a convex body K, for Steiner's formula
/// `vol(K ⊕ B(ε)) = volume + area·ε + curvature·ε² + (4π/3)·ε³`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Steiner {
    /// Volume of K.
    pub volume: f64,
    /// Surface area of K (twice the area for a flat K).
    pub area: f64,
    /// `½ Σ_edges length · exterior dihedral angle` (= ∫ support function over the sphere).
    pub curvature: f64,
}

impl Steiner {
    /// `vol(K ⊕ B(ε))`.
    pub fn padded_volume(&self, eps: f64) -> f64 {
        self.volume + self.area * eps + self.curvature * eps * eps + caps_volume(eps)
    }
}
