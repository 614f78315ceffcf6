//! 3-D convex hulls of sample clouds, robust to every legitimate input.
//!
//! [`Hull::of_points`] never fails on a non-empty finite point set:
//!
//! 1. the exact pre-filter (`prefilter.rs`) drops points strictly inside the hull of
//!    extreme points along fixed directions (those points cannot be hull vertices), in linear
//!    time;
//! 2. the affine dimension of the rest is read from the widths along the principal axes
//!    (relative tolerance [`FLAT_TOLERANCE`]);
//! 3. a full-dimensional cloud goes to parry3d's quickhull (`try_convex_hull`); a flat cloud
//!    (all samples on a plane, a line or one point, e.g. when a coordinate collapses) becomes an
//!    exact prism over its 2-D hull, of thickness equal to the measured residual width (zero for
//!    an exactly flat cloud), and a cloud parry rejects becomes the same prism over the principal
//!    frame, flagged [`Hull::approximate`] (a superset of the hull, so still sound);
//! 4. the largest distance of any input point outside the computed hull (rounding only) is
//!    measured and kept as [`Hull::slack`]; callers pad by `ε + slack` so nothing is lost.
//!
//! A hull is stored as faces (outward unit normal `n`, offset `b`: the face lies on
//! `n·x = b` and the hull in `n·x ≤ b`) and the triangles that tile each face. Distances to the
//! hull are exact: a point violating no face is inside; otherwise the nearest point lies on a
//! face the point violates (its normal cone is spanned by the normals of the faces meeting there,
//! at least one of which sees the point), so the distance is the minimum over the triangles of the
//! violated faces ([`Hull::distance`]).

use parry3d_f64::math::Vector3 as PVec;
use parry3d_f64::transformation::try_convex_hull;
use rayon::prelude::*;

use crate::geometry::relation::convex_hull;

use super::error::{check_finite, ReachError};
use super::prefilter::prefilter;
pub use super::steiner::Steiner;
use super::steiner::{cone_volume, exterior_angle, triangle_area, wedge_curvature, Edge};
use super::vec3::{add, cross, dist2_triangle, dot, norm, scale, sub, V3};

/// Widths below this fraction of the largest width count as zero when deciding whether a cloud
/// is flat (see the module docs).
pub const FLAT_TOLERANCE: f64 = 1e-9;

/// A planar face of a hull: `n·x ≤ b` on the hull, `n` a unit vector.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Face {
    /// Outward unit normal.
    pub normal: V3,
    /// Offset: the face lies on `normal · x = offset`.
    pub offset: f64,
    /// The face's triangles: `triangles[first..first + count]`.
    pub first: u32,
    /// Number of triangles of the face.
    pub count: u32,
}

/// How a hull was obtained.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum HullKind {
    /// Full-dimensional, from parry's quickhull.
    Solid,
    /// A prism over the 2-D hull of a (numerically) planar cloud.
    Flat,
    /// A box around a (numerically) collinear cloud or a single point.
    Linear,
    /// parry rejected a full-dimensional cloud; a prism in the principal frame replaces it.
    Fallback,
}

/// A hull with the input indices of its vertices and of its candidates
/// ([`Hull::of_points_tracked`]).
#[derive(Debug, Clone)]
pub struct TrackedHull {
    /// The hull (the one [`Hull::of_points`] gives).
    pub hull: Hull,
    /// For a [`HullKind::Solid`] hull, an index into the points of each vertex, in the order of
    /// [`Hull::vertices`] (empty for the other kinds).
    pub vertices: Vec<usize>,
    /// The indices (ascending) of the points that reached quickhull: a superset of the vertices
    /// (all points when the pre-filter dropped none).
    pub candidates: Vec<usize>,
}

/// A convex polytope in the (scaled) state space. See the module docs.
#[derive(Debug, Clone)]
pub struct Hull {
    vertices: Vec<V3>,
    faces: Vec<Face>,
    triangles: Vec<[V3; 3]>,
    edges: Vec<Edge>,
    kind: HullKind,
    approximate: bool,
    slack: f64,
    steiner: Steiner,
    lower: V3,
    upper: V3,
}

impl Hull {
    /// The convex hull of `points` (non-empty, finite). See the module docs for the method.
    pub fn of_points(points: &[V3]) -> Result<Self, ReachError> {
        Self::of_points_seeded(points, &[]).map(|(hull, _)| hull)
    }

    /// [`Hull::of_points`], with the pre-filter's first inner polytope spanned by the points
    /// `seed` (indices into `points`; out-of-range ones are ignored) instead of a scan for
    /// extreme points. Also returns, for a [`HullKind::Solid`] hull, an index into `points` of
    /// each vertex, in the order of [`Hull::vertices`] (empty for the other kinds).
    ///
    /// The hull is the same whatever the seed: any sample points span an inner polytope, so the
    /// pre-filter still keeps every vertex, and the hull is stored in a canonical order (below)
    /// that does not depend on which non-vertex points reached quickhull. In `segment` and
    /// `trajectory` modes the particles move a little per step, so the images of the previous
    /// step's vertices span a polytope close to the new hull and few points survive its test
    /// ([`Hull::of_points_tracked`] gives a better seed still).
    pub fn of_points_seeded(
        points: &[V3],
        seed: &[usize],
    ) -> Result<(Self, Vec<usize>), ReachError> {
        Self::of_points_tracked(points, seed).map(|t| (t.hull, t.vertices))
    }

    /// [`Hull::of_points_seeded`], also returning the candidates: the indices (ascending) of the
    /// points that passed the pre-filter and reached quickhull, i.e. the vertices and the points
    /// near the boundary. In `segment` and `trajectory` modes they are the better seed for the
    /// next step: the new hull's vertices are images of points near the old boundary (the noise
    /// and the closed loop move the extremes among them), and many of those images span a
    /// polytope closer to the new hull than the images of the old vertices alone (a seed of more
    /// than 8192 indices is thinned to at most that many). The hull is the same whatever the
    /// seed.
    pub fn of_points_tracked(points: &[V3], seed: &[usize]) -> Result<TrackedHull, ReachError> {
        if points.is_empty() {
            return Err(ReachError::Empty { what: "points" });
        }
        // Every non-finite point survives the pre-filter (see `prefilter.rs`), so checking the
        // kept points (ascending) finds the first bad row without a pass over all of them.
        let kept = prefilter(points, seed);
        let candidates: Vec<V3> = kept.iter().map(|&i| points[i]).collect();
        if let Err(ReachError::NonFinite { what, row, value }) = check_finite("points", &candidates)
        {
            return Err(ReachError::NonFinite {
                what,
                row: kept[row],
                value,
            });
        }
        let frame = Frame::of(&candidates);
        let wmax = frame.width[0].max(frame.width[1]).max(frame.width[2]);
        let dims = frame
            .width
            .iter()
            .filter(|w| **w > FLAT_TOLERANCE * wmax)
            .count();
        let (mut hull, vertex_of) = match dims {
            3 => match solid_indexed(&candidates) {
                Some((hull, at)) => (hull, at.into_iter().map(|c| kept[c]).collect()),
                None => (prism(&frame, &candidates, HullKind::Fallback), Vec::new()),
            },
            2 => (prism(&frame, &candidates, HullKind::Flat), Vec::new()),
            _ => (prism(&frame, &candidates, HullKind::Linear), Vec::new()),
        };
        hull.slack = measured_slack(&hull, &candidates);
        Ok(TrackedHull {
            hull,
            vertices: vertex_of,
            candidates: kept,
        })
    }

    /// The hull's vertices (deduplicated; for a prism, both layers).
    pub fn vertices(&self) -> &[V3] {
        &self.vertices
    }

    /// The faces (outward normals and offsets).
    pub fn faces(&self) -> &[Face] {
        &self.faces
    }

    /// The triangles tiling the boundary, grouped by face.
    pub fn triangles(&self) -> &[[V3; 3]] {
        &self.triangles
    }

    /// The edges between faces of different planes, with the faces meeting there (the wedges
    /// of the Steiner decomposition, `steiner.rs`).
    pub fn edges(&self) -> &[Edge] {
        &self.edges
    }

    /// How the hull was obtained.
    pub fn kind(&self) -> HullKind {
        self.kind
    }

    /// Whether the hull is a (sound) superset of the exact hull: a thin cloud replaced by a prism
    /// of its residual thickness, or the fallback after parry rejected the cloud.
    pub fn approximate(&self) -> bool {
        self.approximate
    }

    /// The largest distance of an input point outside the hull (rounding; usually 0 or ~1e-16).
    pub fn slack(&self) -> f64 {
        self.slack
    }

    /// Volume, surface area and edge-curvature term (Steiner's formula).
    pub fn steiner(&self) -> Steiner {
        self.steiner
    }

    /// Axis-aligned bounding box `(lower, upper)` of the vertices.
    pub fn bounds(&self) -> (V3, V3) {
        (self.lower, self.upper)
    }

    /// The largest violation `max_f (n_f·p − b_f)`: `≤ 0` inside, and a lower bound of the
    /// distance outside.
    #[inline]
    pub fn max_violation(&self, p: V3) -> f64 {
        self.faces
            .iter()
            .map(|f| dot(f.normal, p) - f.offset)
            .fold(f64::NEG_INFINITY, f64::max)
    }

    /// Exact Euclidean distance from `p` to the hull (0 inside).
    pub fn distance(&self, p: V3) -> f64 {
        self.distance_among(p, 0..self.faces.len() as u32)
    }

    /// [`Hull::distance`] when only the faces in `faces` can be violated at `p` (every other
    /// face is known to hold there); exact under that promise.
    pub fn distance_among(&self, p: V3, faces: impl IntoIterator<Item = u32>) -> f64 {
        let mut best = f64::INFINITY;
        let mut outside = false;
        for fi in faces {
            let f = &self.faces[fi as usize];
            if dot(f.normal, p) - f.offset > 0.0 {
                outside = true;
                let tris = &self.triangles[f.first as usize..(f.first + f.count) as usize];
                for t in tris {
                    best = best.min(dist2_triangle(p, t[0], t[1], t[2]));
                }
            }
        }
        if outside {
            best.sqrt()
        } else {
            0.0
        }
    }

    /// Whether `dist(p, hull) ≤ r`, exact, when only the faces in `faces` may be violated at `p`.
    /// Cheap decisions first: a face violated by more than `r` proves the distance exceeds `r`;
    /// no violated face means inside; the most violated face's triangles usually hold the nearest
    /// point, so they are tried before the others.
    #[inline]
    pub fn within_among(&self, p: V3, r: f64, faces: &[u32]) -> bool {
        let mut vmax = 0.0;
        let mut best = u32::MAX;
        for &fi in faces {
            let f = &self.faces[fi as usize];
            let v = dot(f.normal, p) - f.offset;
            if v > vmax {
                if v > r {
                    return false;
                }
                vmax = v;
                best = fi;
            }
        }
        if best == u32::MAX {
            return true;
        }
        let r2 = r * r;
        if self.face_dist2(p, best) <= r2 {
            return true;
        }
        faces.iter().any(|&fi| {
            let f = &self.faces[fi as usize];
            fi != best && dot(f.normal, p) - f.offset > 0.0 && self.face_dist2(p, fi) <= r2
        })
    }

    /// Squared distance from `p` to the triangles of face `fi`.
    #[inline]
    fn face_dist2(&self, p: V3, fi: u32) -> f64 {
        let f = &self.faces[fi as usize];
        self.triangles[f.first as usize..(f.first + f.count) as usize]
            .iter()
            .map(|t| dist2_triangle(p, t[0], t[1], t[2]))
            .fold(f64::INFINITY, f64::min)
    }

    /// The exact distance from `p` when it is at most `cap`; otherwise some value `> cap` (a
    /// lower bound of the distance). Cheaper than [`Hull::distance`] far from the hull.
    pub fn distance_capped(&self, p: V3, cap: f64) -> f64 {
        let vmax = self.max_violation(p);
        if vmax > cap {
            return vmax;
        }
        if vmax <= 0.0 {
            return 0.0;
        }
        self.distance(p)
    }

    /// Whether `dist(p, hull) ≤ r` (exact).
    pub fn within(&self, p: V3, r: f64) -> bool {
        self.distance(p) <= r
    }

    /// The support function `h(d) = max_v d·v` over the vertices.
    pub fn support(&self, d: V3) -> f64 {
        self.vertices
            .iter()
            .map(|v| dot(*v, d))
            .fold(f64::NEG_INFINITY, f64::max)
    }

    /// The hull of `H ⊕ [−half, half]` (a box with the given half-widths, all `≥ 0`): the hull of
    /// every vertex plus every box corner.
    pub fn minkowski_box(&self, half: V3) -> Result<Self, ReachError> {
        if half == [0.0; 3] {
            return Ok(self.clone());
        }
        let mut pts = Vec::with_capacity(self.vertices.len() * 8);
        for v in &self.vertices {
            for k in 0..8 {
                let s = |bit: usize, i: usize| if k >> bit & 1 == 1 { half[i] } else { -half[i] };
                pts.push([v[0] + s(0, 0), v[1] + s(1, 1), v[2] + s(2, 2)]);
            }
        }
        Self::of_points(&pts)
    }
}

/// Candidates checked exactly for the slack (all of them when there are fewer).
const SLACK_CHECKS: usize = 20_000;

/// The slack of a hull over the points it was built from (see the module docs): the exact
/// largest distance of a checked point outside, over every candidate when there are at most
/// [`SLACK_CHECKS`] of them or the hull has few faces, else over an evenly strided subset; for
/// parry's hulls at least `1e-12 × diagonal`, which bounds quickhull's visibility tolerance
/// (`100 · f64::EPSILON` in coordinates normalised by the bounding-box diagonal) with room for
/// rounding in the face planes.
fn measured_slack(hull: &Hull, candidates: &[V3]) -> f64 {
    let stride = if candidates.len() <= SLACK_CHECKS || hull.faces.len() <= 64 {
        1
    } else {
        candidates.len().div_ceil(SLACK_CHECKS)
    };
    let measured = candidates
        .par_iter()
        .step_by(stride)
        .map(|p| hull.distance(*p))
        .reduce(|| 0.0, f64::max);
    let floor = if hull.kind == HullKind::Solid {
        1e-12 * norm(sub(hull.upper, hull.lower))
    } else {
        0.0
    };
    measured.max(floor)
}

/// The lexicographic order of points (the hull's canonical vertex order; every point reaching it
/// is finite).
fn lex(a: &V3, b: &V3) -> std::cmp::Ordering {
    a.partial_cmp(b).unwrap_or(std::cmp::Ordering::Equal)
}

fn dedup(points: &mut Vec<V3>) {
    points.sort_by(lex);
    points.dedup();
}

/// parry's quickhull on a full-dimensional cloud; `None` when parry rejects it or returns a
/// degenerate mesh.
pub(super) fn solid(points: &[V3]) -> Option<Hull> {
    solid_indexed(points).map(|(hull, _)| hull)
}

/// [`solid`], with an index into `points` of each vertex. The hull is canonical: vertices in
/// lexicographic order, each triangle rotated to start at its smallest vertex index (keeping its
/// orientation) and the triangles in lexicographic order, so it depends only on quickhull's
/// triangulation, not on the order in which quickhull met the points.
fn solid_indexed(points: &[V3]) -> Option<(Hull, Vec<usize>)> {
    let mut order: Vec<usize> = (0..points.len()).collect();
    order.sort_by(|&a, &b| lex(&points[a], &points[b]));
    order.dedup_by(|a, b| points[*a] == points[*b]);
    if order.len() < 4 {
        return None;
    }
    let input: Vec<PVec> = order
        .iter()
        .map(|&i| PVec::new(points[i][0], points[i][1], points[i][2]))
        .collect();
    let (verts, idx) = try_convex_hull(&input).ok()?;
    if idx.len() < 4 {
        return None;
    }
    // parry returns a subset of its input points (exact coordinates), in its own order.
    let mut rank: Vec<usize> = (0..verts.len()).collect();
    let key = |v: &PVec| [v.x, v.y, v.z];
    rank.sort_by(|&a, &b| lex(&key(&verts[a]), &key(&verts[b])));
    let vertices: Vec<V3> = rank.iter().map(|&r| key(&verts[r])).collect();
    let mut new_of = vec![0u32; verts.len()];
    for (k, &r) in rank.iter().enumerate() {
        new_of[r] = k as u32;
    }
    let mut idx: Vec<[u32; 3]> = idx
        .iter()
        .map(|t| {
            let t = t.map(|i| new_of[i as usize]);
            let first = (0..3).min_by_key(|&k| t[k]).unwrap_or(0);
            [t[first], t[(first + 1) % 3], t[(first + 2) % 3]]
        })
        .collect();
    idx.sort_unstable();
    let mut at = Vec::with_capacity(vertices.len());
    for v in &vertices {
        let k = order.binary_search_by(|&i| lex(&points[i], v)).ok()?;
        at.push(order[k]);
    }
    let centre = scale(
        vertices.iter().fold([0.0; 3], |a, v| add(a, *v)),
        1.0 / vertices.len() as f64,
    );
    let mut faces = Vec::with_capacity(idx.len());
    let mut triangles = Vec::with_capacity(idx.len());
    let mut area = 0.0;
    let mut volume = 0.0;
    for (t, tri) in idx.iter().enumerate() {
        let [a, b, c] = tri.map(|i| vertices[i as usize]);
        let n = cross(sub(b, a), sub(c, a));
        let len = norm(n);
        if len <= 0.0 || !len.is_finite() {
            return None;
        }
        let mut normal = scale(n, 1.0 / len);
        let mut offset = dot(normal, a);
        if dot(normal, centre) > offset {
            normal = scale(normal, -1.0);
            offset = -offset;
        }
        let tri_area = triangle_area(a, b, c);
        area += tri_area;
        volume += cone_volume(tri_area, normal, offset, centre);
        faces.push(Face {
            normal,
            offset,
            first: t as u32,
            count: 1,
        });
        triangles.push([a, b, c]);
    }
    // Edge term: every edge is shared by two triangles; exterior angle between their normals.
    let mut open: std::collections::HashMap<(u32, u32), usize> =
        std::collections::HashMap::with_capacity(idx.len() * 2);
    let mut curvature = 0.0;
    let mut edges = Vec::with_capacity(idx.len() * 3 / 2);
    for (t, tri) in idx.iter().enumerate() {
        for k in 0..3 {
            let (i, j) = (tri[k], tri[(k + 1) % 3]);
            let key = (i.min(j), i.max(j));
            if let Some(other) = open.remove(&key) {
                let edge = Edge {
                    ends: [vertices[j as usize], vertices[i as usize]],
                    faces: [other as u32, t as u32],
                };
                let angle = exterior_angle(faces[t].normal, faces[other].normal);
                curvature += wedge_curvature(edge.length(), angle);
                if angle > 0.0 {
                    edges.push(edge);
                }
            } else {
                open.insert(key, t);
            }
        }
    }
    if !open.is_empty() {
        return None; // not a closed two-manifold: let the caller fall back
    }
    let (lower, upper) = bounds_of(&vertices);
    let hull = Hull {
        vertices,
        faces,
        triangles,
        edges,
        kind: HullKind::Solid,
        approximate: false,
        slack: 0.0,
        steiner: Steiner {
            volume,
            area,
            curvature,
        },
        lower,
        upper,
    };
    Some((hull, at))
}

fn bounds_of(points: &[V3]) -> (V3, V3) {
    let mut lo = [f64::INFINITY; 3];
    let mut hi = [f64::NEG_INFINITY; 3];
    for p in points {
        for i in 0..3 {
            lo[i] = lo[i].min(p[i]);
            hi[i] = hi[i].max(p[i]);
        }
    }
    (lo, hi)
}

/// The principal frame of a cloud: centroid, orthonormal axes by decreasing variance, and the
/// cloud's extent `[min, max]` along each axis.
pub(super) struct Frame {
    centre: V3,
    /// Orthonormal, right-handed, by decreasing variance.
    pub(super) axes: [V3; 3],
    min: V3,
    max: V3,
    width: V3,
}

impl Frame {
    /// The frame of a non-empty cloud.
    pub(super) fn of(points: &[V3]) -> Self {
        let n = points.len() as f64;
        let centre = scale(points.iter().fold([0.0; 3], |a, p| add(a, *p)), 1.0 / n);
        let mut cov = nalgebra::Matrix3::<f64>::zeros();
        for p in points {
            let d = nalgebra::Vector3::from(sub(*p, centre));
            cov += d * d.transpose();
        }
        let eig = cov.symmetric_eigen();
        let mut order = [0usize, 1, 2];
        order.sort_by(|&a, &b| {
            eig.eigenvalues[b]
                .partial_cmp(&eig.eigenvalues[a])
                .unwrap_or(std::cmp::Ordering::Equal)
        });
        let col = |i: usize| {
            let c = eig.eigenvectors.column(order[i]);
            let v = [c[0], c[1], c[2]];
            let l = norm(v);
            if l > 0.0 && l.is_finite() {
                scale(v, 1.0 / l)
            } else {
                let mut e = [0.0; 3];
                e[i] = 1.0;
                e
            }
        };
        // Re-orthonormalise (Gram–Schmidt, third axis by cross product) for a right-handed frame.
        let e1 = col(0);
        let mut e2 = col(1);
        e2 = sub(e2, scale(e1, dot(e1, e2)));
        let l2 = norm(e2);
        e2 = if l2 > 1e-6 {
            scale(e2, 1.0 / l2)
        } else {
            let t = if e1[0].abs() < 0.9 {
                [1.0, 0.0, 0.0]
            } else {
                [0.0, 1.0, 0.0]
            };
            let v = sub(t, scale(e1, dot(e1, t)));
            scale(v, 1.0 / norm(v))
        };
        let e3 = cross(e1, e2);
        let axes = [e1, e2, e3];
        let mut min = [f64::INFINITY; 3];
        let mut max = [f64::NEG_INFINITY; 3];
        for p in points {
            let d = sub(*p, centre);
            for k in 0..3 {
                let c = dot(axes[k], d);
                min[k] = min[k].min(c);
                max[k] = max[k].max(c);
            }
        }
        let width = [max[0] - min[0], max[1] - min[1], max[2] - min[2]];
        Self {
            centre,
            axes,
            min,
            max,
            width,
        }
    }

    fn point(&self, a: f64, b: f64, c: f64) -> V3 {
        add(
            self.centre,
            add(
                scale(self.axes[0], a),
                add(scale(self.axes[1], b), scale(self.axes[2], c)),
            ),
        )
    }
}

/// A prism in the principal frame: the 2-D hull of the cloud in `(e1, e2)` (or the bounding
/// rectangle when that hull is degenerate) times the cloud's extent along `e3`.
fn prism(frame: &Frame, points: &[V3], kind: HullKind) -> Hull {
    let use_polygon = kind != HullKind::Linear;
    let mut poly: Vec<[f64; 2]> = Vec::new();
    let mut normals2: Vec<[f64; 2]> = Vec::new();
    if use_polygon {
        let p2: Vec<[f64; 2]> = points
            .iter()
            .map(|p| {
                let d = sub(*p, frame.centre);
                [dot(frame.axes[0], d), dot(frame.axes[1], d)]
            })
            .collect();
        poly = convex_hull(&p2);
        if poly.len() >= 3 {
            for i in 0..poly.len() {
                let (a, b) = (poly[i], poly[(i + 1) % poly.len()]);
                let e = [b[0] - a[0], b[1] - a[1]];
                let l = e[0].hypot(e[1]);
                normals2.push([e[1] / l, -e[0] / l]);
            }
        }
    }
    if normals2.len() < 3 {
        let (x0, x1, y0, y1) = (frame.min[0], frame.max[0], frame.min[1], frame.max[1]);
        poly = vec![[x0, y0], [x1, y0], [x1, y1], [x0, y1]];
        normals2 = vec![[0.0, -1.0], [1.0, 0.0], [0.0, 1.0], [-1.0, 0.0]];
    }
    let (lo, hi) = (frame.min[2], frame.max[2]);
    let n = poly.len();
    let bottom: Vec<V3> = poly.iter().map(|q| frame.point(q[0], q[1], lo)).collect();
    let top: Vec<V3> = poly.iter().map(|q| frame.point(q[0], q[1], hi)).collect();
    let e3 = frame.axes[2];
    let c3 = dot(e3, frame.centre);
    let mut faces = Vec::with_capacity(n + 2);
    let mut triangles = Vec::with_capacity(4 * n);
    let mut push_face = |normal: V3, offset: f64, tris: Vec<[V3; 3]>, faces: &mut Vec<Face>| {
        faces.push(Face {
            normal,
            offset,
            first: triangles.len() as u32,
            count: tris.len() as u32,
        });
        triangles.extend(tris);
    };
    let fan = |layer: &[V3]| {
        (1..n - 1)
            .map(|i| [layer[0], layer[i], layer[i + 1]])
            .collect()
    };
    push_face(e3, c3 + hi, fan(&top), &mut faces);
    push_face(scale(e3, -1.0), -(c3 + lo), fan(&bottom), &mut faces);
    let mut perimeter = 0.0;
    // Faces: 0 top, 1 bottom, 2 + i the side over the polygon edge (i, i + 1).
    let mut edges = Vec::with_capacity(3 * n);
    for i in 0..n {
        let j = (i + 1) % n;
        let side = 2 + i as u32;
        edges.push(Edge {
            ends: [top[i], top[j]],
            faces: [0, side],
        });
        edges.push(Edge {
            ends: [bottom[i], bottom[j]],
            faces: [1, side],
        });
        edges.push(Edge {
            ends: [bottom[j], top[j]],
            faces: [side, 2 + j as u32],
        });
        let m = add(
            scale(frame.axes[0], normals2[i][0]),
            scale(frame.axes[1], normals2[i][1]),
        );
        let q = poly[i];
        let offset = dot(m, frame.centre) + normals2[i][0] * q[0] + normals2[i][1] * q[1];
        perimeter += (poly[j][0] - q[0]).hypot(poly[j][1] - q[1]);
        push_face(
            m,
            offset,
            vec![[bottom[i], bottom[j], top[j]], [bottom[i], top[j], top[i]]],
            &mut faces,
        );
    }
    let area2: f64 = (0..n)
        .map(|i| {
            let (a, b) = (poly[i], poly[(i + 1) % n]);
            0.5 * (a[0] * b[1] - a[1] * b[0])
        })
        .sum::<f64>()
        .abs();
    let h = hi - lo;
    let mut vertices = bottom;
    vertices.extend(top);
    dedup(&mut vertices);
    let (lower, upper) = bounds_of(&vertices);
    Hull {
        vertices,
        faces,
        triangles,
        edges,
        kind,
        approximate: h > 0.0 && kind != HullKind::Solid || kind == HullKind::Fallback,
        slack: 0.0,
        steiner: Steiner {
            volume: area2 * h,
            area: 2.0 * area2 + perimeter * h,
            curvature: 0.5 * std::f64::consts::PI * perimeter + std::f64::consts::PI * h,
        },
        lower,
        upper,
    }
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use crate::dynamics::noise::{seeded_rng, uniform};

    /// `n` points `f(u)`, `u` uniform in [−1, 1]³ (seeded): the reach tests' point clouds.
    pub(crate) fn cloud(n: usize, seed: u64, f: impl Fn([f64; 3]) -> V3) -> Vec<V3> {
        let mut rng = seeded_rng(seed, 0);
        (0..n)
            .map(|_| {
                f([
                    uniform(&mut rng, -1.0, 1.0),
                    uniform(&mut rng, -1.0, 1.0),
                    uniform(&mut rng, -1.0, 1.0),
                ])
            })
            .collect()
    }

    /// Every input point is inside (up to the slack) and every vertex is an input point.
    fn assert_hull_of(h: &Hull, pts: &[V3]) {
        for p in pts {
            assert!(h.distance(*p) <= h.slack() + 1e-12, "point {p:?} outside");
        }
        if !h.approximate() {
            for v in h.vertices() {
                assert!(
                    pts.iter().any(|p| norm(sub(*p, *v)) < 1e-9),
                    "vertex {v:?} not input"
                );
            }
        }
    }

    #[test]
    fn cube_corners_and_interior() {
        let mut pts = cloud(5000, 1, |p| scale(p, 0.9));
        for k in 0..8 {
            pts.push([
                if k & 1 == 1 { 1.0 } else { -1.0 },
                if k & 2 == 2 { 1.0 } else { -1.0 },
                if k & 4 == 4 { 1.0 } else { -1.0 },
            ]);
        }
        let h = Hull::of_points(&pts).unwrap();
        assert_eq!(h.kind(), HullKind::Solid);
        assert_eq!(h.vertices().len(), 8);
        let s = h.steiner();
        assert!((s.volume - 8.0).abs() < 1e-12);
        assert!((s.area - 24.0).abs() < 1e-12);
        // Box a×b×c: curvature term π(a + b + c).
        assert!((s.curvature - 6.0 * std::f64::consts::PI).abs() < 1e-12);
        assert!((h.distance([3.0, 0.0, 0.0]) - 2.0).abs() < 1e-12);
        assert!((h.distance([2.0, 2.0, 2.0]) - 3f64.sqrt()).abs() < 1e-12);
        assert_eq!(h.distance([0.3, -0.2, 0.9]), 0.0);
        assert_hull_of(&h, &pts);
    }

    #[test]
    fn ball_cloud_distance_matches_brute_force_over_vertices_and_triangles() {
        let pts = cloud(20_000, 2, |p| p)
            .into_iter()
            .filter(|p| norm(*p) <= 1.0)
            .collect::<Vec<_>>();
        let h = Hull::of_points(&pts).unwrap();
        assert_eq!(h.kind(), HullKind::Solid);
        assert_hull_of(&h, &pts);
        for q in cloud(300, 3, |p| scale(p, 1.6)) {
            let brute = if h.max_violation(q) <= 0.0 {
                0.0
            } else {
                h.triangles()
                    .iter()
                    .map(|t| dist2_triangle(q, t[0], t[1], t[2]))
                    .fold(f64::INFINITY, f64::min)
                    .sqrt()
            };
            assert!((h.distance(q) - brute).abs() < 1e-12);
        }
    }

    #[test]
    fn duplicates_are_fine() {
        let base = cloud(50, 4, |p| p);
        let mut pts = Vec::new();
        for _ in 0..100 {
            pts.extend_from_slice(&base);
        }
        let h = Hull::of_points(&pts).unwrap();
        assert_eq!(h.kind(), HullKind::Solid);
        assert_hull_of(&h, &pts);
        let single = Hull::of_points(&vec![[0.5, 0.25, -1.0]; 5000]).unwrap();
        assert_eq!(single.kind(), HullKind::Linear);
        assert!((single.distance([0.5, 0.25, 2.0]) - 3.0).abs() < 1e-12);
        assert!(single.steiner().volume.abs() < 1e-30);
    }

    #[test]
    fn coplanar_cloud_is_an_exact_flat_polygon() {
        // θ collapsed to a constant: every point on the plane z = 0.3.
        let pts = cloud(10_000, 5, |p| [p[0], 0.5 * p[1], 0.3]);
        let h = Hull::of_points(&pts).unwrap();
        assert_eq!(h.kind(), HullKind::Flat);
        assert_hull_of(&h, &pts);
        let (lo, hi) = h.bounds();
        assert!((lo[2] - 0.3).abs() < 1e-12 && (hi[2] - 0.3).abs() < 1e-12);
        assert!((h.distance([0.0, 0.0, 1.3]) - 1.0).abs() < 1e-12);
        // Beside the polygon, in its plane and off it.
        let d = h.distance([3.0, 0.0, 0.3]);
        assert!((2.0 - 1e-12..2.01).contains(&d), "{d}");
        let s = h.steiner();
        assert!(s.volume.abs() < 1e-9);
        // Area twice the polygon's (≈ 2 · 2 · 1), within sampling of the corners.
        assert!((s.area - 4.0).abs() < 0.05, "{}", s.area);
        // A tilted plane too.
        let tilted = cloud(3000, 6, |p| [p[0], p[1], 0.2 * p[0] - 0.7 * p[1]]);
        let ht = Hull::of_points(&tilted).unwrap();
        assert_eq!(ht.kind(), HullKind::Flat);
        assert_hull_of(&ht, &tilted);
    }

    #[test]
    fn collinear_cloud_is_a_segment() {
        let pts = cloud(4000, 7, |p| [p[0], 2.0 * p[0], -p[0]]);
        let h = Hull::of_points(&pts).unwrap();
        assert_eq!(h.kind(), HullKind::Linear);
        assert_hull_of(&h, &pts);
        // Perpendicular offset from the midpoint.
        let q = add([0.0; 3], scale([2.0, -1.0, 0.0], 1.0 / 5f64.sqrt()));
        assert!((h.distance(q) - 1.0).abs() < 1e-9);
        let s = h.steiner();
        let len = norm(sub(h.vertices()[0], h.vertices()[h.vertices().len() - 1]));
        // Padded segment: π ε² ℓ + 4/3 π ε³ → curvature term π ℓ.
        assert!((s.curvature - std::f64::consts::PI * len).abs() < 1e-6 * len);
    }

    #[test]
    fn tiny_inputs_and_errors() {
        assert!(matches!(
            Hull::of_points(&[]),
            Err(ReachError::Empty { .. })
        ));
        assert!(matches!(
            Hull::of_points(&[[0.0, f64::NAN, 0.0]]),
            Err(ReachError::NonFinite { row: 0, .. })
        ));
        // A large cloud of nothing but non-finite points, or with a few finite ones.
        let mut nan = vec![[f64::NAN; 3]; 5000];
        assert!(matches!(
            Hull::of_points_seeded(&nan, &[1, 2, 3, 4]),
            Err(ReachError::NonFinite { row: 0, .. })
        ));
        nan[0] = [0.0; 3];
        nan[4000] = [1.0, 0.0, 0.0];
        nan[4001] = [0.0, 1.0, 0.0];
        nan[4002] = [0.0, 0.0, 1.0];
        assert!(matches!(
            Hull::of_points(&nan),
            Err(ReachError::NonFinite { row: 1, .. })
        ));
        // In a large cloud (pre-filtered), seeded or not, the first bad row is reported.
        let mut big = cloud(50_000, 9, |p| p);
        big[31_234] = [0.1, 0.0, f64::INFINITY];
        big[40_000] = [f64::NAN, 0.0, 0.0];
        big[45_000] = [0.0, f64::NEG_INFINITY, 0.0];
        let seeds = [
            vec![],
            vec![40_000, 1, 2, 3, 4, 5],
            (0..50_000).step_by(97).collect(),
        ];
        for seed in &seeds {
            match Hull::of_points_seeded(&big, seed) {
                Err(ReachError::NonFinite { row, value, .. }) => {
                    assert_eq!(row, 31_234);
                    assert_eq!(value[2], f64::INFINITY);
                }
                other => panic!("{other:?}"),
            }
        }
        let two = Hull::of_points(&[[0.0; 3], [1.0, 0.0, 0.0]]).unwrap();
        assert!((two.distance([0.5, 1.0, 0.0]) - 1.0).abs() < 1e-12);
        let three = Hull::of_points(&[[0.0; 3], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]]).unwrap();
        assert_eq!(three.kind(), HullKind::Flat);
        assert!((three.distance([0.2, 0.2, -2.0]) - 2.0).abs() < 1e-12);
        let tet = Hull::of_points(&[[0.0; 3], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]])
            .unwrap();
        assert_eq!(tet.kind(), HullKind::Solid);
        assert!((tet.steiner().volume - 1.0 / 6.0).abs() < 1e-15);
    }

    #[test]
    fn prefilter_keeps_the_hull() {
        let pts = cloud(50_000, 8, |p| [p[0], 0.3 * p[1] + 0.1 * p[0], 0.05 * p[2]]);
        let kept = prefilter(&pts, &[]);
        assert!(kept.len() < pts.len() / 2, "{} kept", kept.len());
        let full = solid(&pts).unwrap();
        let filtered = Hull::of_points(&pts).unwrap();
        let mut a = full.vertices().to_vec();
        let mut b = filtered.vertices().to_vec();
        dedup(&mut a);
        dedup(&mut b);
        assert_eq!(a, b);
    }

    /// Two hulls are the same bit for bit.
    fn assert_same(a: &Hull, b: &Hull) {
        assert_eq!(a.kind(), b.kind());
        assert_eq!(a.vertices(), b.vertices());
        assert_eq!(a.faces(), b.faces());
        assert_eq!(a.triangles(), b.triangles());
        assert_eq!(a.slack(), b.slack());
        assert_eq!(a.steiner(), b.steiner());
        assert_eq!(a.bounds(), b.bounds());
    }

    /// The hull is canonical: the same, bit for bit, whatever the order of the input points,
    /// and the same from its own vertices (which is how certificates rebuild it).
    #[test]
    fn hull_is_canonical() {
        let pts = cloud(30_000, 51, |p| [p[0], 0.4 * p[1] + 0.3 * p[2], p[2] * p[2]]);
        let h = Hull::of_points(&pts).unwrap();
        let mut shuffled = pts.clone();
        let mut rng = seeded_rng(52, 0);
        for i in (1..shuffled.len()).rev() {
            let j = (uniform(&mut rng, 0.0, 1.0) * (i + 1) as f64) as usize;
            shuffled.swap(i, j.min(i));
        }
        assert_same(&h, &Hull::of_points(&shuffled).unwrap());
        let again = Hull::of_points(h.vertices()).unwrap();
        assert_eq!(again.vertices(), h.vertices());
        assert_eq!(again.triangles(), h.triangles());
        assert_eq!(again.faces(), h.faces());
    }

    /// `of_points_seeded` gives the hull of `of_points` whatever the seed, and an input index of
    /// every vertex; a sequence of moving clouds seeded step to step as in segment mode.
    #[test]
    fn seeded_hull_is_the_hull() {
        let mut pts = cloud(100_000, 53, |p| [p[0], 0.6 * p[1], 0.3 * p[2]]);
        let mut rng = seeded_rng(54, 0);
        let mut seed: Vec<usize> = Vec::new();
        for step in 0..6 {
            let plain = Hull::of_points(&pts).unwrap();
            let (h, at) = Hull::of_points_seeded(&pts, &seed).unwrap();
            assert_same(&plain, &h);
            assert_hull_of(&h, &pts);
            assert_eq!(at.len(), h.vertices().len());
            for (k, &i) in at.iter().enumerate() {
                assert_eq!(pts[i], h.vertices()[k], "step {step}");
            }
            for bad in [
                vec![usize::MAX, 0, 0],
                (0..pts.len()).step_by(1000).collect(),
            ] {
                assert_same(&plain, &Hull::of_points_seeded(&pts, &bad).unwrap().0);
            }
            seed = at;
            // A step of a turning, drifting, noisy particle set (indices kept).
            for p in pts.iter_mut() {
                let (s, c) = (0.2f64.sin(), 0.2f64.cos());
                let q = [c * p[0] - s * p[1], s * p[0] + c * p[1], p[2] + 0.05 * p[0]];
                *p = [
                    q[0] + 0.1 + uniform(&mut rng, -0.02, 0.02),
                    q[1] + uniform(&mut rng, -0.02, 0.02),
                    q[2] + uniform(&mut rng, -0.02, 0.02),
                ];
            }
        }
        // Kinds other than solid return no indices.
        let flat = cloud(5000, 55, |p| [p[0], p[1], 0.0]);
        let (h, at) = Hull::of_points_seeded(&flat, &[0, 1, 2, 3]).unwrap();
        assert_eq!(h.kind(), HullKind::Flat);
        assert!(at.is_empty());
    }

    /// `of_points_tracked` along a sequence of bending, turning, noisy sheets (the shape of the
    /// Section V clouds, whose old vertices' images leave a thick shell), seeded step to step
    /// with its candidates as `segment` mode does: the hull of `of_points` at every step, the
    /// candidates ascending and holding every vertex, every other point strictly inside; a seed
    /// larger than the thinning bound and a flat cloud (every point a candidate) too.
    #[test]
    fn tracked_hull_is_the_hull_seeded_with_its_candidates() {
        let base = cloud(120_000, 56, |p| p);
        let mut rng = seeded_rng(57, 0);
        let mut seed: Vec<usize> = Vec::new();
        for step in 0..6 {
            let (bend, turn) = (0.3 + 0.25 * step as f64, 0.15 * step as f64);
            let pts: Vec<V3> = base
                .iter()
                .map(|p| {
                    let (x, y) = (p[0], 0.7 * p[1]);
                    let z = bend * x * x - 0.4 * y * y + 0.02 * p[2];
                    let (s, c) = turn.sin_cos();
                    [
                        c * x - s * y + uniform(&mut rng, -0.01, 0.01),
                        s * x + c * y + uniform(&mut rng, -0.01, 0.01),
                        z + uniform(&mut rng, -0.01, 0.01),
                    ]
                })
                .collect();
            let plain = Hull::of_points(&pts).unwrap();
            let tracked = Hull::of_points_tracked(&pts, &seed).unwrap();
            assert_same(&plain, &tracked.hull);
            let (h, at, cand) = (&tracked.hull, &tracked.vertices, &tracked.candidates);
            assert_eq!(at.len(), h.vertices().len());
            assert!(cand.windows(2).all(|w| w[0] < w[1]), "step {step}");
            assert!(cand.len() < pts.len() / 4, "{} candidates", cand.len());
            for (k, &i) in at.iter().enumerate() {
                assert_eq!(pts[i], h.vertices()[k], "step {step}");
                assert!(cand.binary_search(&i).is_ok(), "vertex {i} not a candidate");
            }
            let mut is_candidate = vec![false; pts.len()];
            cand.iter().for_each(|&i| is_candidate[i] = true);
            for (i, p) in pts.iter().enumerate() {
                if !is_candidate[i] {
                    assert!(h.max_violation(*p) < 0.0, "dropped {i} not inside");
                }
            }
            let all: Vec<usize> = (0..pts.len()).collect();
            assert_same(&plain, &Hull::of_points_tracked(&pts, &all).unwrap().hull);
            seed = tracked.candidates;
        }
        let flat = cloud(5000, 58, |p| [p[0], p[1], 0.0]);
        let t = Hull::of_points_tracked(&flat, &[0, 1, 2, 3]).unwrap();
        assert_eq!(t.hull.kind(), HullKind::Flat);
        assert!(t.vertices.is_empty());
        assert_eq!(t.candidates, (0..flat.len()).collect::<Vec<_>>());
        let again = Hull::of_points_tracked(&flat, &t.candidates).unwrap();
        assert_same(&t.hull, &again.hull);
    }

    #[test]
    fn minkowski_box_adds_the_box() {
        let h = Hull::of_points(&[[0.0; 3], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]])
            .unwrap();
        let m = h.minkowski_box([0.1, 0.2, 0.3]).unwrap();
        for d in [
            [1.0, 0.0, 0.0],
            [0.0, -1.0, 0.0],
            [1.0, 1.0, 1.0],
            [-0.3, 0.5, -0.2],
        ] {
            let want = h.support(d) + 0.1 * d[0].abs() + 0.2 * d[1].abs() + 0.3 * d[2].abs();
            assert!((m.support(d) - want).abs() < 1e-12);
        }
        // From a flat hull the sum is full-dimensional.
        let flat = Hull::of_points(&[[0.0; 3], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]]).unwrap();
        assert_eq!(
            flat.minkowski_box([0.01; 3]).unwrap().kind(),
            HullKind::Solid
        );
    }
}
