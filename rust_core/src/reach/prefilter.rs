//! The exact pre-filter of [`super::hull::Hull::of_points`]: drops the sample points that lie
//! strictly inside the hull of a few extreme samples. Such a point is not a vertex of the hull of
//! all samples, so the hull of the kept points is the hull of all of them.
//!
//! * **Inner polytope** (Akl–Toussaint): the samples extreme along fixed directions span a
//!   polytope `P ⊆ conv(samples)` (parry's hull of those few points). Rounds of growing direction
//!   sets: 13 antipodal pairs over all points, then more pairs over the survivors only; each
//!   later round's polytope is spanned by the previous one's vertices and the new extremes, so
//!   the polytopes only grow.
//! * **Exact O(1) test** of `p ∈ int P`, with a margin `m` that absorbs every rounding of the
//!   planes and of the test (`m = 10⁻⁹·(diameter + largest |coordinate|)`). For each axis `a`, a
//!   grid of `G × G` columns over `P`'s extent in the other two coordinates:
//!   - a column is *interior* when the lines along `a` through its four corners cross `P` over a
//!     length `> 2m`; the projection of `P` is convex, so the whole column projects inside it;
//!   - the column lists the faces whose projected triangles come within `m` of it. The line along
//!     `a` through any point `p` of an interior column leaves `P` through a face whose triangle
//!     contains the exit point, so both exit faces are listed; if `p` is below both by `m`
//!     (`n·p < b − m`, and `|n_a| ≤ 1`), `p` lies inside that chord of `P` at distance `≥ m`
//!     from its ends, over the interior of the projection: `p ∈ int P`. The converse holds
//!     trivially (every listed face is a face of `P`), so the test is exact up to the margin;
//!   - `p` is tested in the first axis whose column holding it is interior; with none it is kept.
//!
//! Kept points are therefore a superset of the hull's vertices; a flat or tiny cloud (no
//! full-dimensional `P`) is returned unchanged. A point with a non-finite coordinate is never
//! used to span `P` and always kept (its grid coordinates are not finite), so the caller checks
//! finiteness on the kept points only.

use rayon::prelude::*;

use super::hull::{solid, Frame, Hull};
use super::vec3::{dot, norm, scale, sub, V3};

/// Clouds smaller than this are returned unchanged.
pub(crate) const PREFILTER_MIN: usize = 2048;

/// Columns per side of each axis grid.
const GRID: usize = 32;

/// Rounds of the filter: `(stride, extra direction pairs)`. Round `k` takes the extremes along
/// the 13 pairs of [`directions`] and `extra` more pairs among every `stride`-th survivor of the
/// previous round (any sample points span an inner polytope; the first round looks at a
/// subsample to save time, the later ones at all survivors, so the last polytope is spanned by
/// exact extremes, unless a survivor set is too large: a later round looks at every
/// `max(stride, ⌈survivors / EXTREMES_MAX⌉)`-th survivor).
const ROUNDS: [(usize, usize); 3] = [(8, 48), (1, 160), (1, 320)];

/// The most survivors a round after the first scans for extremes (a larger survivor set is
/// strided): after a seed that fits the new cloud poorly (a cloud changing shape between steps)
/// a thick shell survives, and its extremes along hundreds of directions would cost more than the
/// rest of the filter; a strided shell spans nearly the same polytope, and the next round scans
/// the few points left in full.
const EXTREMES_MAX: usize = 8192;

/// A seed larger than this is thinned to every `⌈len / SEED_MAX⌉`-th index (any sample points
/// span an inner polytope; the thinning bounds the cost of its hull).
const SEED_MAX: usize = 8192;

/// Indices (ascending) of the points of `points` that are not strictly inside an inner polytope
/// (see the module docs). With a `seed` (indices into `points`; out-of-range ones are ignored)
/// spanning a full-dimensional polytope, that polytope replaces the first round's: in `segment`
/// and `trajectory` modes the images of the previous step's candidates (its hull's vertices and
/// the points near them) span a polytope close to the new hull at no scan cost. Any set of
/// sample points spans an inner polytope, so the result is exact whatever the seed.
pub(crate) fn prefilter(points: &[V3], seed: &[usize]) -> Vec<usize> {
    let n = points.len();
    if n < PREFILTER_MIN {
        return (0..n).collect();
    }
    let mut kept: Option<Vec<usize>> = None;
    // The vertices of the last inner polytope: every later one is spanned by them and its own
    // extremes, so it contains the last one.
    let mut inner: Vec<V3> = Vec::new();
    let mut rounds = &ROUNDS[..];
    let seed_points: Vec<V3> = seed
        .iter()
        .step_by(seed.len().div_ceil(SEED_MAX).max(1))
        .filter(|&&i| i < n && finite(points[i]))
        .map(|&i| points[i])
        .collect();
    if let Some((k, v)) = filter_round(points, None, &seed_points) {
        kept = Some(k);
        inner = v;
        rounds = &ROUNDS[1..];
    }
    for &(stride, extra) in rounds {
        let len = kept.as_ref().map_or(n, Vec::len);
        if len < PREFILTER_MIN {
            break;
        }
        let stride = if kept.is_some() {
            stride.max(len.div_ceil(EXTREMES_MAX))
        } else {
            stride
        };
        let mut dirs = half_directions();
        dirs.extend(
            fibonacci_directions(2 * extra)
                .into_iter()
                .filter(|d| d[2] > 0.0),
        );
        let mut spanning = extremes(points, kept.as_deref(), stride, &dirs);
        spanning.extend_from_slice(&inner);
        if let Some((k, v)) = filter_round(points, kept.as_deref(), &spanning) {
            kept = Some(k);
            inner = v;
        }
    }
    kept.unwrap_or_else(|| (0..n).collect())
}

/// Whether every coordinate is finite.
#[inline]
fn finite(p: V3) -> bool {
    p[0].is_finite() && p[1].is_finite() && p[2].is_finite()
}

/// The 26 directions of `{−1, 0, 1}³ \ {0}`, normalised.
pub(crate) fn directions() -> Vec<V3> {
    let mut d = Vec::with_capacity(26);
    for i in -1i32..=1 {
        for j in -1i32..=1 {
            for k in -1i32..=1 {
                if (i, j, k) != (0, 0, 0) {
                    let v = [i as f64, j as f64, k as f64];
                    d.push(scale(v, 1.0 / norm(v)));
                }
            }
        }
    }
    d
}

/// One direction of each of the 13 antipodal pairs of [`directions`].
fn half_directions() -> Vec<V3> {
    directions()
        .into_iter()
        .filter(|d| (d[2], d[1], d[0]) > (0.0, 0.0, 0.0))
        .collect()
}

/// `n` unit directions spread over the sphere (a Fibonacci lattice).
fn fibonacci_directions(n: usize) -> Vec<V3> {
    let golden = std::f64::consts::PI * (3.0 - 5f64.sqrt());
    (0..n)
        .map(|i| {
            let z = 1.0 - (2.0 * i as f64 + 1.0) / n as f64;
            let r = (1.0 - z * z).max(0.0).sqrt();
            let a = golden * i as f64;
            [r * a.cos(), r * a.sin(), z]
        })
        .collect()
}

/// The extreme points along `±dirs` of every `stride`-th point of `subset` (indices into
/// `points`; all points when `None`); one dot product per pair gives both.
fn extremes(points: &[V3], subset: Option<&[usize]>, stride: usize, dirs: &[V3]) -> Vec<V3> {
    let len = subset.map_or(points.len(), <[usize]>::len);
    let at = |i: usize| subset.map_or(i, |s| s[i]);
    let nd = dirs.len();
    let init = || vec![(f64::NEG_INFINITY, 0usize, f64::INFINITY, 0usize); nd];
    let block = 4096 * stride;
    let best = (0..len.div_ceil(block))
        .into_par_iter()
        .fold(init, |mut acc, c| {
            for i in (c * block..len.min((c + 1) * block)).step_by(stride) {
                let j = at(i);
                let p = points[j];
                if !finite(p) {
                    continue;
                }
                for (k, d) in dirs.iter().enumerate() {
                    let v = dot(*d, p);
                    let a = &mut acc[k];
                    if v > a.0 {
                        *a = (v, j, a.2, a.3);
                    }
                    if v < a.2 {
                        a.2 = v;
                        a.3 = j;
                    }
                }
            }
            acc
        })
        .reduce(init, |mut a, b| {
            for k in 0..nd {
                if b[k].0 > a[k].0 {
                    a[k].0 = b[k].0;
                    a[k].1 = b[k].1;
                }
                if b[k].2 < a[k].2 {
                    a[k].2 = b[k].2;
                    a[k].3 = b[k].3;
                }
            }
            a
        });
    // A direction with no finite point among those looked at has no extreme.
    best.iter()
        .flat_map(|b| {
            [
                (b.0 > f64::NEG_INFINITY).then(|| points[b.1]),
                (b.2 < f64::INFINITY).then(|| points[b.3]),
            ]
        })
        .flatten()
        .collect()
}

/// One round: the indices among `subset` (all points when `None`) of the points not strictly
/// inside the hull of `spanning` (sample points), and that hull's vertices; `None` when that
/// hull is not full-dimensional (nothing can be dropped).
fn filter_round(
    points: &[V3],
    subset: Option<&[usize]>,
    spanning: &[V3],
) -> Option<(Vec<usize>, Vec<V3>)> {
    if spanning.len() < 4 {
        return None;
    }
    let inner = solid(spanning)?;
    let test = InnerTest::new(&inner)?;
    let keep = |&i: &usize| !test.strictly_inside(points[i]);
    let kept = match subset {
        None => (0..points.len()).into_par_iter().filter(keep).collect(),
        Some(s) => s.par_iter().copied().filter(keep).collect(),
    };
    Some((kept, inner.vertices().to_vec()))
}

/// The exact interior test of the module docs, in `P`'s principal frame (the grids map sample
/// points to it on the fly; the face tests need no rotation).
struct InnerTest {
    /// `(n, b − m)` of every face, in the sample frame.
    planes: Vec<[f64; 4]>,
    grids: Vec<ColumnGrid>,
}

/// One column: its face list and an interval `(lo, hi)` of the axis coordinate such that the
/// whole prism `column × (lo, hi)` lies in `P` shrunk by `m`: the prism is the hull of the four
/// corner chords cut to their common range, each inside the shrunk polytope. A point strictly
/// in it needs no face test.
///
/// The face list holds the listed faces with `n_a < 0` (`faces[first..mid]`, the *lower* faces)
/// then those with `n_a > 0` (`faces[mid..end]`, the *upper* ones); faces parallel to the axis
/// are not needed (see [`InnerTest::strictly_inside`]).
#[derive(Clone, Copy)]
struct Column {
    first: u32,
    mid: u32,
    end: u32,
    lo: f64,
    hi: f64,
}

/// The columns along one axis of the principal frame.
struct ColumnGrid {
    /// Rows mapping a sample point `p` to its grid coordinates, `row·p − offset` for the two
    /// spanning coordinates (in columns) and `row·p` for the column axis.
    rows: [V3; 3],
    offsets: [f64; 2],
    /// Per column: its lower and upper face lists in `faces` (`end == u32::MAX` for a column
    /// that is not interior) and the fast interval (see [`ColumnGrid::cell`]).
    cells: Vec<Column>,
    /// `(lo, hi)` of every column's fast prism, apart for a compact lookup (empty when none).
    fast: Vec<[f64; 2]>,
    faces: Vec<u32>,
    /// The volume of the union of the fast prisms.
    fast_volume: f64,
}

impl InnerTest {
    fn new(p: &Hull) -> Option<Self> {
        // Work in P's principal frame: a thin, tilted cloud is a thin slab there, whose columns
        // along the thin axis are nearly all fast prism (in the sample frame few would be).
        let axes = Frame::of(p.vertices()).axes;
        let rotate = |x: V3| [dot(axes[0], x), dot(axes[1], x), dot(axes[2], x)];
        let (lo0, hi0) = p.bounds();
        let mut lo = [f64::INFINITY; 3];
        let mut hi = [f64::NEG_INFINITY; 3];
        for v in p.vertices() {
            let r = rotate(*v);
            for k in 0..3 {
                lo[k] = lo[k].min(r[k]);
                hi[k] = hi[k].max(r[k]);
            }
        }
        let extent = norm(sub(hi, lo)).max(norm(sub(hi0, lo0)));
        let reach = (0..3).fold(0.0f64, |a, i| {
            a.max(lo[i].abs())
                .max(hi[i].abs())
                .max(lo0[i].abs())
                .max(hi0[i].abs())
        });
        if !(extent > 0.0 && extent.is_finite()) {
            return None;
        }
        let m = 1e-9 * (extent + reach);
        let planes: Vec<[f64; 4]> = p
            .faces()
            .iter()
            .map(|f| [f.normal[0], f.normal[1], f.normal[2], f.offset - m])
            .collect();
        let rotated: Vec<[f64; 4]> = planes
            .iter()
            .map(|q| {
                let n = rotate([q[0], q[1], q[2]]);
                [n[0], n[1], n[2], q[3]]
            })
            .collect();
        if rotated.iter().flatten().any(|v| !v.is_finite()) {
            return None;
        }
        // Each face's bounding box in the frame.
        let boxes: Vec<(V3, V3)> = p
            .faces()
            .iter()
            .map(|f| {
                let tris = &p.triangles()[f.first as usize..(f.first + f.count) as usize];
                let mut bmin = [f64::INFINITY; 3];
                let mut bmax = [f64::NEG_INFINITY; 3];
                for v in tris.iter().flatten() {
                    let r = rotate(*v);
                    for k in 0..3 {
                        bmin[k] = bmin[k].min(r[k]);
                        bmax[k] = bmax[k].max(r[k]);
                    }
                }
                (bmin, bmax)
            })
            .collect();
        let mut grids: Vec<ColumnGrid> = (0..3)
            .into_par_iter()
            .filter_map(|axis| ColumnGrid::new(&boxes, &rotated, &axes, axis, m, lo, hi, reach))
            .collect();
        // The grid whose fast prisms fill most of P first (most points then need one lookup).
        grids.sort_by(|a, b| b.fast_volume.total_cmp(&a.fast_volume));
        Some(Self { planes, grids })
    }

    /// Whether `p` is (provably) in the interior of the polytope.
    ///
    /// In an interior column, a point above the fast prism (`z ≥ hi`) needs only the column's
    /// upper faces: below it at the same `(u, v)` lies a point `q` of the prism, inside `P`
    /// shrunk by `m`, so every face with `n_a ≤ 0` has `n·p ≤ n·q ≤ b − m` at `p`; and the exit
    /// face of the line through `p` is an upper face (a line leaving through a face parallel to
    /// it would lie in that face, on the boundary of `P`'s projection, which the column does not
    /// touch). Symmetrically below the prism with the lower faces. A column whose corner chords
    /// have no common range keeps its whole list (as the lower one, with `lo = hi = ∞`).
    ///
    /// Every grid's fast prism is tried before the face test, which runs in the first grid whose
    /// column holding `p` is interior. The face planes are tested in the sample frame: they and
    /// the rotated ones differ by rounding only, far below the margin.
    #[inline]
    fn strictly_inside(&self, p: V3) -> bool {
        let mut first: Option<(&ColumnGrid, usize, f64)> = None;
        for g in &self.grids {
            if let Some(k) = g.cell(p) {
                let [lo, hi] = g.fast[k];
                let z = dot(g.rows[2], p);
                if z > lo && z < hi {
                    return true;
                }
                if first.is_none() && g.cells[k].end != u32::MAX {
                    first = Some((g, k, z));
                }
            }
        }
        let Some((g, k, z)) = first else {
            return false;
        };
        let c = &g.cells[k];
        let range = if z >= c.hi {
            c.mid as usize..c.end as usize
        } else {
            c.first as usize..c.mid as usize
        };
        g.faces[range].iter().all(|&f| {
            let q = &self.planes[f as usize];
            q[0] * p[0] + q[1] * p[1] + q[2] * p[2] - q[3] < 0.0
        })
    }
}

impl ColumnGrid {
    #[allow(clippy::too_many_arguments)]
    fn new(
        boxes: &[(V3, V3)],
        planes: &[[f64; 4]],
        axes: &[V3; 3],
        axis: usize,
        m: f64,
        lo: V3,
        hi: V3,
        reach: f64,
    ) -> Option<Self> {
        let uv = [(axis + 1) % 3, (axis + 2) % 3];
        let origin = [lo[uv[0]], lo[uv[1]]];
        let side = [hi[uv[0]] - lo[uv[0]], hi[uv[1]] - lo[uv[1]]];
        if !(side[0] > 0.0 && side[1] > 0.0) {
            return None;
        }
        let step = [side[0] / GRID as f64, side[1] / GRID as f64];
        let inv_step = [1.0 / step[0], 1.0 / step[1]];
        // Corner lines: the chord of P shrunk by m along each (empty: `None`), kept when longer
        // than 2m.
        // The planes as `(n_u, n_v, b − m, ·)` by the sign of `n_a`: the upper and lower ones
        // with `1/n_a` (the bound `c · (1/n_a)` differs from `c / n_a` by an ulp of itself, far
        // below the margin), the (nearly) parallel ones with `|n_a|`.
        let (mut upper, mut lower, mut parallel) = (Vec::new(), Vec::new(), Vec::new());
        for q in planes {
            let na = q[axis];
            let row = |last: f64| [q[uv[0]], q[uv[1]], q[3], last];
            if na.abs() < 1e-12 {
                parallel.push(row(na.abs()));
            } else if na > 0.0 {
                upper.push(row(1.0 / na));
            } else {
                lower.push(row(1.0 / na));
            }
        }
        let n1 = GRID + 1;
        let chords: Vec<Option<(f64, f64)>> = (0..n1 * n1)
            .into_par_iter()
            .map(|id| {
                let (i, j) = (id % n1, id / n1);
                let (u, v) = (
                    origin[0] + i as f64 * step[0],
                    origin[1] + j as f64 * step[1],
                );
                let c = |q: &[f64; 4]| q[2] - q[0] * u - q[1] * v;
                // (Nearly) parallel to the line: must hold over the whole range of z.
                if parallel.iter().any(|q| c(q) <= q[3] * (reach + 1.0) + m) {
                    return None;
                }
                let zhi = upper.iter().fold(f64::INFINITY, |z, q| z.min(c(q) * q[3]));
                let zlo = lower
                    .iter()
                    .fold(f64::NEG_INFINITY, |z, q| z.max(c(q) * q[3]));
                (zhi - zlo > 2.0 * m).then_some((zlo, zhi))
            })
            .collect();
        // Faces listed in every column their projected triangle comes within m of.
        let mut lists: Vec<Vec<u32>> = vec![Vec::new(); GRID * GRID];
        let cell_of = |x: f64, k: usize| {
            (((x - origin[k]) * inv_step[k]).floor().max(0.0) as usize).min(GRID - 1)
        };
        for (fi, (bmin, bmax)) in boxes.iter().enumerate() {
            let bmin = [bmin[uv[0]], bmin[uv[1]]];
            let bmax = [bmax[uv[0]], bmax[uv[1]]];
            let (i0, i1) = (cell_of(bmin[0] - m, 0), cell_of(bmax[0] + m, 0));
            let (j0, j1) = (cell_of(bmin[1] - m, 1), cell_of(bmax[1] + m, 1));
            for j in j0..=j1 {
                for i in i0..=i1 {
                    lists[i + GRID * j].push(fi as u32);
                }
            }
        }
        let mut cells = Vec::with_capacity(GRID * GRID);
        let mut faces = Vec::new();
        for j in 0..GRID {
            for i in 0..GRID {
                let corners = [(0, 0), (1, 0), (0, 1), (1, 1)]
                    .map(|(di, dj)| chords[(i + di) + n1 * (j + dj)]);
                let list = &lists[i + GRID * j];
                let column = if corners.iter().all(Option::is_some) && !list.is_empty() {
                    // Common range of the corner chords, less m for the rounding of the test.
                    let lo = corners
                        .iter()
                        .flatten()
                        .fold(f64::NEG_INFINITY, |a, c| a.max(c.0));
                    let hi = corners
                        .iter()
                        .flatten()
                        .fold(f64::INFINITY, |a, c| a.min(c.1));
                    let (lo, hi) = (lo + m, hi - m);
                    let first = faces.len() as u32;
                    if lo < hi {
                        faces.extend(list.iter().filter(|&&f| planes[f as usize][axis] < 0.0));
                        let mid = faces.len() as u32;
                        faces.extend(list.iter().filter(|&&f| planes[f as usize][axis] > 0.0));
                        Column {
                            first,
                            mid,
                            end: faces.len() as u32,
                            lo,
                            hi,
                        }
                    } else {
                        // No prism: every listed face, tested as the "lower" list (z < lo).
                        faces.extend_from_slice(list);
                        let end = faces.len() as u32;
                        Column {
                            first,
                            mid: end,
                            end,
                            lo: f64::INFINITY,
                            hi: f64::INFINITY,
                        }
                    }
                } else {
                    Column {
                        first: 0,
                        mid: 0,
                        end: u32::MAX,
                        lo: f64::INFINITY,
                        hi: f64::NEG_INFINITY,
                    }
                };
                cells.push(column);
            }
        }
        let fast_volume = cells
            .iter()
            .filter(|c| c.lo < c.hi)
            .map(|c| c.hi - c.lo)
            .sum::<f64>()
            * step[0]
            * step[1];
        let fast = cells.iter().map(|c| [c.lo, c.hi]).collect();
        Some(Self {
            rows: [
                scale(axes[uv[0]], inv_step[0]),
                scale(axes[uv[1]], inv_step[1]),
                axes[axis],
            ],
            offsets: [origin[0] * inv_step[0], origin[1] * inv_step[1]],
            cells,
            fast,
            faces,
            fast_volume,
        })
    }

    /// The index of the column holding the sample point `p`, if `p` is over the grid. (Rounding
    /// may put a point within ~10⁻¹⁶ of a column's side in its neighbour, which is harmless:
    /// prisms are inside `P` by `m`, and face lists take faces within `m` of the column.)
    #[inline]
    fn cell(&self, p: V3) -> Option<usize> {
        let a = dot(self.rows[0], p) - self.offsets[0];
        let b = dot(self.rows[1], p) - self.offsets[1];
        if !(a >= 0.0 && b >= 0.0 && a < GRID as f64 && b < GRID as f64) {
            return None;
        }
        Some(a as usize + GRID * b as usize)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::reach::hull::tests::cloud;

    /// The interior test of the inner polytope of `pts` against the brute-force test over every
    /// face, on `probes` and on points on the faces (triangle barycentres) and at the vertices:
    /// every dropped point is inside by the margin; returns the inner polytope, the test, the
    /// number of dropped probes and of probes inside by more than `deep`.
    fn check_interior_test(
        pts: &[V3],
        mut probes: Vec<V3>,
        deep: f64,
    ) -> (Hull, InnerTest, usize, usize) {
        let inner = solid(&extremes(pts, None, 1, &half_directions())).unwrap();
        let test = InnerTest::new(&inner).unwrap();
        let (lo, hi) = inner.bounds();
        let reach = (0..3).fold(0.0f64, |a, i| a.max(lo[i].abs()).max(hi[i].abs()));
        let m = 1e-9 * (norm(sub(hi, lo)) + reach);
        probes.extend(inner.triangles().iter().map(|t| {
            scale(
                [
                    t[0][0] + t[1][0] + t[2][0],
                    t[0][1] + t[1][1] + t[2][1],
                    t[0][2] + t[1][2] + t[2][2],
                ],
                1.0 / 3.0,
            )
        }));
        probes.extend_from_slice(inner.vertices());
        let (mut dropped, mut deep_inside) = (0, 0);
        for p in &probes {
            let worst = inner
                .faces()
                .iter()
                .map(|f| dot(f.normal, *p) - f.offset)
                .fold(f64::NEG_INFINITY, f64::max);
            deep_inside += usize::from(worst < -deep);
            if test.strictly_inside(*p) {
                dropped += 1;
                assert!(worst < -m * 0.5, "{p:?} dropped at violation {worst}");
            }
        }
        (inner, test, dropped, deep_inside)
    }

    /// The interior test against the brute-force test over every face, on points inside,
    /// outside, on the faces and near the vertices of an inner polytope.
    #[test]
    fn interior_test_agrees_with_every_face_up_to_the_margin() {
        let pts = cloud(60_000, 11, |p| {
            [p[0], 0.6 * p[1] + 0.2 * p[0], 0.5 * p[2] + 3.0]
        });
        let probes = cloud(60_000, 12, |p| {
            [1.2 * p[0], 0.8 * p[1] + 0.2 * p[0], 0.6 * p[2] + 3.0]
        });
        let n = probes.len();
        let (_, _, dropped, deep) = check_interior_test(&pts, probes, 0.2);
        // Kept: outside, near the boundary, or in columns that are not interior (which only
        // happens within a column width of the boundary).
        assert!(dropped >= deep, "{dropped} dropped, {deep} deep inside");
        assert!(dropped > n / 4, "{dropped} of {n}");
    }

    /// A thin slab tilted against every coordinate axis (the shape of some Section V clouds),
    /// probed inside, beside it, far above and below it and on its faces. In the slab's
    /// principal frame the fast prisms fill most of it (in the sample frame they would not).
    #[test]
    fn interior_test_on_a_tilted_slab() {
        let (e1, e2) = (
            scale([1.0, 1.0, 1.0], 1.0 / 3f64.sqrt()),
            scale([1.0, -1.0, 0.0], 1.0 / 2f64.sqrt()),
        );
        let e3 = crate::reach::vec3::cross(e1, e2);
        let slab = |p: V3, t: f64| {
            let q = [p[0], 0.7 * p[1], t * p[2]];
            [
                5.0 + q[0] * e1[0] + q[1] * e2[0] + q[2] * e3[0],
                -2.0 + q[0] * e1[1] + q[1] * e2[1] + q[2] * e3[1],
                1.0 + q[0] * e1[2] + q[1] * e2[2] + q[2] * e3[2],
            ]
        };
        let pts = cloud(80_000, 31, |p| slab(p, 0.03));
        // Inside, just outside the faces, and far off along the thin axis.
        let mut probes = cloud(40_000, 32, |p| slab(p, 0.033));
        probes.extend(cloud(5_000, 33, |p| slab(p, 40.0)));
        let (inner, test, dropped, deep) = check_interior_test(&pts, probes, 0.005);
        assert!(
            dropped * 10 >= deep * 9,
            "{dropped} dropped, {deep} deep inside"
        );
        let best = test.grids[0].fast_volume / inner.steiner().volume;
        assert!(best > 0.7, "fast prisms fill {best} of the slab");
    }

    /// Brute force: every dropped point is strictly inside the hull of the kept ones (so the hull
    /// is unchanged), and the hull of the kept points has the support function of the hull of
    /// all points in every direction.
    fn assert_exact(points: &[V3]) -> usize {
        assert_exact_seeded(points, &[])
    }

    /// [`assert_exact`] with a seed.
    fn assert_exact_seeded(points: &[V3], seed: &[usize]) -> usize {
        let kept: Vec<V3> = prefilter(points, seed).iter().map(|&i| points[i]).collect();
        assert!(kept.len() <= points.len());
        let full = solid(points).expect("full-dimensional");
        let part = solid(&kept).expect("full-dimensional");
        let mut sorted = kept.clone();
        sorted.sort_by(|a, b| a.partial_cmp(b).unwrap());
        for p in points {
            if sorted
                .binary_search_by(|q| q.partial_cmp(p).unwrap())
                .is_err()
            {
                assert!(part.max_violation(*p) < 0.0, "dropped {p:?} is not inside");
            }
        }
        for d in fibonacci_directions(500) {
            let (a, b) = (full.support(d), part.support(d));
            assert!(
                (a - b).abs() <= 1e-12 * (1.0 + a.abs()),
                "support {a} vs {b} along {d:?}"
            );
        }
        kept.len()
    }

    #[test]
    fn exact_on_adversarial_clouds() {
        // Every point on a sphere is a hull vertex: nothing may be dropped.
        let sphere: Vec<V3> = cloud(8000, 21, |p| p)
            .into_iter()
            .filter(|p| norm(*p) > 0.1)
            .map(|p| scale(p, 1.0 / norm(p)))
            .collect();
        assert_eq!(assert_exact(&sphere), sphere.len());
        // The sphere again with a dense interior (and every surface point duplicated).
        let mut shell = sphere.clone();
        shell.extend_from_slice(&sphere);
        shell.extend(cloud(40_000, 22, |p| scale(p, 0.5)));
        assert!(assert_exact(&shell) >= 2 * sphere.len());
        // A cube's surface: many coplanar boundary points (on the inner polytope's own planes),
        // plus the interior; and a tilted, elongated box, shifted far from the origin.
        let mut cube = cloud(30_000, 23, |p| p);
        cube.extend(cloud(12_000, 24, |p| {
            let k = ((p[0] + 1.0) * 3.0).floor() as usize % 6;
            let mut q = [p[1], p[2], if k.is_multiple_of(2) { 1.0 } else { -1.0 }];
            q.rotate_right(k / 2);
            q
        }));
        let kept = assert_exact(&cube);
        assert!(kept < cube.len() / 2, "{kept}");
        let far = cloud(50_000, 25, |p| {
            [1e3 + p[0], -2e3 + 0.01 * p[1] + 0.3 * p[0], 0.2 * p[2]]
        });
        assert_exact(&far);
        // Heavy duplicates of a few points.
        let few = cloud(40, 26, |p| p);
        let dup: Vec<V3> = (0..20_000).map(|i| few[i % few.len()]).collect();
        assert_exact(&dup);
    }

    /// Seeds of every kind keep the pre-filter exact: the vertices of the previous cloud of a
    /// moving particle set (the segment-mode seed, which also leaves fewer candidates than no
    /// seed), interior points only, a flat set, out-of-range and repeated indices.
    #[test]
    fn exact_with_any_seed() {
        let before = cloud(120_000, 41, |p| [p[0], 0.5 * p[1], 0.2 * p[2] + 0.1 * p[0]]);
        let (hull, vertices) = Hull::of_points_seeded(&before, &[]).unwrap();
        assert_eq!(vertices.len(), hull.vertices().len());
        let mut jitter = crate::dynamics::noise::seeded_rng(42, 0);
        let mut noise = || crate::dynamics::noise::uniform(&mut jitter, -0.01, 0.01);
        let after: Vec<V3> = before
            .iter()
            .map(|p| {
                let (s, c) = (0.1f64.sin(), 0.1f64.cos());
                [
                    c * p[0] - s * p[1] + 0.05 + noise(),
                    s * p[0] + c * p[1] + noise(),
                    1.02 * p[2] + noise(),
                ]
            })
            .collect();
        let unseeded = assert_exact_seeded(&after, &[]);
        let seeded = assert_exact_seeded(&after, &vertices);
        assert!(seeded < unseeded, "seeded {seeded}, unseeded {unseeded}");
        let interior: Vec<usize> = (0..after.len()).filter(|&i| norm(after[i]) < 0.1).collect();
        assert!(interior.len() > 10);
        assert_exact_seeded(&after, &interior);
        let flat: Vec<usize> = (0..after.len()).step_by(7).take(50).collect();
        let flat_cloud: Vec<V3> = after
            .iter()
            .enumerate()
            .map(|(i, p)| if i % 7 == 0 { [p[0], p[1], 0.0] } else { *p })
            .collect();
        assert_exact_seeded(&flat_cloud, &flat);
        let odd = [usize::MAX, after.len(), 3, 3, 3, 17, 17, 17, 17];
        assert_exact_seeded(&after, &odd);
        // More than SEED_MAX indices (thinned): every point, and every point reversed.
        let mut all: Vec<usize> = (0..after.len()).collect();
        assert!(all.len() > 4 * SEED_MAX);
        assert_exact_seeded(&after, &all);
        all.reverse();
        assert_exact_seeded(&after, &all);
    }

    /// A seed that fits the new cloud poorly leaves a thick shell (more than `EXTREMES_MAX`
    /// survivors, so the next round scans a strided shell); the later rounds, each spanned by
    /// the previous polytope's vertices and its extremes, still filter it down, exactly. The
    /// clouds: a sheet bent one way, seeded with the vertices of the sheet bent the other way.
    #[test]
    fn exact_after_a_seed_that_leaves_a_thick_shell() {
        let sheet = |bend: f64| {
            move |p: V3| {
                [
                    p[0],
                    0.8 * p[1] + 0.1 * p[0],
                    bend * p[0] * p[0] + 0.3 * p[1] * p[1] + 0.02 * p[2],
                ]
            }
        };
        let before = cloud(100_000, 61, sheet(-0.5));
        let after = cloud(100_000, 61, sheet(0.6));
        let (_, vertices) = Hull::of_points_seeded(&before, &[]).unwrap();
        let seed_points: Vec<V3> = vertices.iter().map(|&i| after[i]).collect();
        let (shell, inner) = filter_round(&after, None, &seed_points).unwrap();
        assert!(
            shell.len() > EXTREMES_MAX,
            "{} survive the seed",
            shell.len()
        );
        // The inner polytope's vertices are sample points (they span the next polytope).
        let mut sorted = after.clone();
        sorted.sort_by(|a, b| a.partial_cmp(b).unwrap());
        for v in &inner {
            assert!(sorted
                .binary_search_by(|q| q.partial_cmp(v).unwrap())
                .is_ok());
        }
        let kept = assert_exact_seeded(&after, &vertices);
        assert!(
            kept * 4 < shell.len(),
            "{kept} kept of a shell of {}",
            shell.len()
        );
    }

    #[test]
    fn flat_and_small_clouds_are_unchanged() {
        let flat = cloud(10_000, 13, |p| [p[0], p[1], 0.5]);
        assert_eq!(prefilter(&flat, &[]).len(), flat.len());
        let small = cloud(100, 14, |p| p);
        assert_eq!(
            prefilter(&small, &[0, 1, 2, 3]),
            (0..100).collect::<Vec<_>>()
        );
    }
}
