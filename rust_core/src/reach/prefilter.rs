//! The exact pre-filter of [`super::hull::Hull::of_points`]: drops the sample points that lie
//! strictly inside the hull of a few extreme samples. Such a point is not a vertex of the hull of
//! all samples, so the hull of the kept points is the hull of all of them.
//!
//! * **Inner polytope** (Akl–Toussaint): the samples extreme along fixed directions span a
//!   polytope `P ⊆ conv(samples)` (parry's hull of those few points). Rounds of growing direction
//!   sets: 13 antipodal pairs over all points, then more pairs over the survivors only.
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
//! full-dimensional `P`) is returned unchanged.

use rayon::prelude::*;

use super::hull::{solid, Hull};
use super::vec3::{dot, norm, scale, sub, V3};

/// Clouds smaller than this are returned unchanged.
pub(crate) const PREFILTER_MIN: usize = 2048;

/// Columns per side of each axis grid.
const GRID: usize = 32;

/// Rounds of the filter: `(stride, extra direction pairs)`. Round `k` takes the extremes along
/// the 13 pairs of [`directions`] and `extra` more pairs among every `stride`-th survivor of the
/// previous round (any sample points span an inner polytope; the first round looks at a
/// subsample to save time, the later ones at all survivors, so the last polytope is spanned by
/// exact extremes).
const ROUNDS: [(usize, usize); 3] = [(8, 48), (1, 160), (1, 320)];

/// The points of `points` that are not strictly inside an inner polytope (see the module docs).
pub(crate) fn prefilter(points: &[V3]) -> Vec<V3> {
    if points.len() < PREFILTER_MIN {
        return points.to_vec();
    }
    let mut kept: Option<Vec<V3>> = None;
    for (stride, extra) in ROUNDS {
        let current = kept.as_deref().unwrap_or(points);
        if current.len() < PREFILTER_MIN {
            break;
        }
        let mut dirs = half_directions();
        dirs.extend(
            fibonacci_directions(2 * extra)
                .into_iter()
                .filter(|d| d[2] > 0.0),
        );
        kept = Some(filter_round(current, stride, &dirs));
    }
    kept.unwrap_or_else(|| points.to_vec())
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

/// The extreme points along `±dirs` of every `stride`-th point (one dot product per pair gives
/// both).
fn extremes(points: &[V3], stride: usize, dirs: &[V3]) -> Vec<V3> {
    let nd = dirs.len();
    let init = || vec![(f64::NEG_INFINITY, 0usize, f64::INFINITY, 0usize); nd];
    let block = 4096 * stride;
    let best = points
        .par_chunks(block)
        .enumerate()
        .fold(init, |mut acc, (c, chunk)| {
            for (i, p) in chunk.iter().enumerate().step_by(stride) {
                for (k, d) in dirs.iter().enumerate() {
                    let v = dot(*d, *p);
                    let a = &mut acc[k];
                    if v > a.0 {
                        *a = (v, c * block + i, a.2, a.3);
                    }
                    if v < a.2 {
                        a.2 = v;
                        a.3 = c * block + i;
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
    best.iter()
        .flat_map(|b| [points[b.1], points[b.3]])
        .collect()
}

/// One round: the inner polytope of the extremes along `±dirs` of every `stride`-th point, and
/// the points not strictly inside it.
fn filter_round(points: &[V3], stride: usize, dirs: &[V3]) -> Vec<V3> {
    let Some(inner) = solid(&extremes(points, stride, dirs)) else {
        return points.to_vec();
    };
    let Some(test) = InnerTest::new(&inner) else {
        return points.to_vec();
    };
    points
        .par_iter()
        .filter(|p| !test.strictly_inside(**p))
        .copied()
        .collect()
}

/// The exact interior test of the module docs.
struct InnerTest {
    /// `(n, b − m)` of every face.
    planes: Vec<[f64; 4]>,
    grids: Vec<ColumnGrid>,
}

/// One column: its face list and an interval `(lo, hi)` of the axis coordinate such that the
/// whole prism `column × (lo, hi)` lies in `P` shrunk by `m`: the prism is the hull of the four
/// corner chords cut to their common range, each inside the shrunk polytope. A point strictly
/// in it needs no face test.
#[derive(Clone, Copy)]
struct Column {
    first: u32,
    count: u32,
    lo: f64,
    hi: f64,
}

/// The columns along one axis.
struct ColumnGrid {
    /// The column axis.
    axis: usize,
    /// The two coordinates spanning the grid.
    uv: [usize; 2],
    origin: [f64; 2],
    inv_step: [f64; 2],
    /// Per column: `(first, count)` into `faces` (`count == u32::MAX` for a column that is not
    /// interior) and the fast interval (see [`ColumnGrid::column`]).
    cells: Vec<Column>,
    faces: Vec<u32>,
}

impl InnerTest {
    fn new(p: &Hull) -> Option<Self> {
        let (lo, hi) = p.bounds();
        let extent = norm(sub(hi, lo));
        let reach = (0..3).fold(0.0f64, |a, i| a.max(lo[i].abs()).max(hi[i].abs()));
        if !(extent > 0.0 && extent.is_finite()) {
            return None;
        }
        let m = 1e-9 * (extent + reach);
        let planes: Vec<[f64; 4]> = p
            .faces()
            .iter()
            .map(|f| [f.normal[0], f.normal[1], f.normal[2], f.offset - m])
            .collect();
        if planes.iter().flatten().any(|v| !v.is_finite()) {
            return None;
        }
        let grids = (0..3)
            .filter_map(|axis| ColumnGrid::new(p, &planes, axis, m, lo, hi, reach))
            .collect();
        Some(Self { planes, grids })
    }

    /// Whether `p` is (provably) in the interior of the polytope.
    #[inline]
    fn strictly_inside(&self, p: V3) -> bool {
        for g in &self.grids {
            if let Some(c) = g.column(p) {
                let z = p[g.axis];
                if z > c.lo && z < c.hi {
                    return true;
                }
                let list = &g.faces[c.first as usize..(c.first + c.count) as usize];
                return list
                    .iter()
                    .map(|&f| {
                        let q = &self.planes[f as usize];
                        q[0] * p[0] + q[1] * p[1] + q[2] * p[2] - q[3]
                    })
                    .fold(f64::NEG_INFINITY, f64::max)
                    < 0.0;
            }
        }
        false
    }
}

impl ColumnGrid {
    #[allow(clippy::too_many_arguments)]
    fn new(
        p: &Hull,
        planes: &[[f64; 4]],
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
        let n1 = GRID + 1;
        let chords: Vec<Option<(f64, f64)>> = (0..n1 * n1)
            .map(|id| {
                let (i, j) = (id % n1, id / n1);
                let (u, v) = (
                    origin[0] + i as f64 * step[0],
                    origin[1] + j as f64 * step[1],
                );
                let (mut zlo, mut zhi) = (f64::NEG_INFINITY, f64::INFINITY);
                for q in planes {
                    let c = q[3] - q[uv[0]] * u - q[uv[1]] * v;
                    let na = q[axis];
                    if na.abs() < 1e-12 {
                        // (Nearly) parallel to the line: must hold over the whole range of z.
                        if c <= na.abs() * (reach + 1.0) + m {
                            return None;
                        }
                    } else if na > 0.0 {
                        zhi = zhi.min(c / na);
                    } else {
                        zlo = zlo.max(c / na);
                    }
                }
                (zhi - zlo > 2.0 * m).then_some((zlo, zhi))
            })
            .collect();
        // Faces listed in every column their projected triangle comes within m of.
        let mut lists: Vec<Vec<u32>> = vec![Vec::new(); GRID * GRID];
        let cell_of = |x: f64, k: usize| {
            (((x - origin[k]) * inv_step[k]).floor().max(0.0) as usize).min(GRID - 1)
        };
        for (fi, f) in p.faces().iter().enumerate() {
            let tris = &p.triangles()[f.first as usize..(f.first + f.count) as usize];
            let mut bmin = [f64::INFINITY; 2];
            let mut bmax = [f64::NEG_INFINITY; 2];
            for t in tris {
                for v in t {
                    for k in 0..2 {
                        bmin[k] = bmin[k].min(v[uv[k]]);
                        bmax[k] = bmax[k].max(v[uv[k]]);
                    }
                }
            }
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
                    let c = Column {
                        first: faces.len() as u32,
                        count: list.len() as u32,
                        lo: lo + m,
                        hi: hi - m,
                    };
                    faces.extend_from_slice(list);
                    c
                } else {
                    Column {
                        first: 0,
                        count: u32::MAX,
                        lo: f64::INFINITY,
                        hi: f64::NEG_INFINITY,
                    }
                };
                cells.push(column);
            }
        }
        Some(Self {
            axis,
            uv,
            origin,
            inv_step,
            cells,
            faces,
        })
    }

    /// The interior column holding `p`, if it is one.
    #[inline]
    fn column(&self, p: V3) -> Option<&Column> {
        let a = (p[self.uv[0]] - self.origin[0]) * self.inv_step[0];
        let b = (p[self.uv[1]] - self.origin[1]) * self.inv_step[1];
        if !(a >= 0.0 && b >= 0.0 && a < GRID as f64 && b < GRID as f64) {
            return None;
        }
        let c = &self.cells[a as usize + GRID * b as usize];
        (c.count != u32::MAX).then_some(c)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::reach::hull::tests::cloud;

    /// The interior test against the brute-force test over every face, on points inside,
    /// outside, on the faces and near the vertices of an inner polytope.
    #[test]
    fn interior_test_agrees_with_every_face_up_to_the_margin() {
        let pts = cloud(60_000, 11, |p| {
            [p[0], 0.6 * p[1] + 0.2 * p[0], 0.5 * p[2] + 3.0]
        });
        let inner = solid(&extremes(&pts, 1, &half_directions())).unwrap();
        let test = InnerTest::new(&inner).unwrap();
        let (lo, hi) = inner.bounds();
        let m = 1e-9 * (norm(sub(hi, lo)) + 3.5);
        let mut probes = cloud(60_000, 12, |p| {
            [1.2 * p[0], 0.8 * p[1] + 0.2 * p[0], 0.6 * p[2] + 3.0]
        });
        // Points on the faces (triangle barycentres) and the vertices themselves.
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
        let mut dropped = 0;
        for p in &probes {
            let worst = inner
                .faces()
                .iter()
                .map(|f| dot(f.normal, *p) - f.offset)
                .fold(f64::NEG_INFINITY, f64::max);
            if test.strictly_inside(*p) {
                dropped += 1;
                assert!(worst < -m * 0.5, "{p:?} dropped at violation {worst}");
            } else {
                // Kept: outside, near the boundary, or in columns that are not interior (which
                // only happens within a column width of the boundary).
                assert!(worst > -0.2, "{p:?} kept deep inside ({worst})");
            }
        }
        assert!(dropped > probes.len() / 4, "{dropped} of {}", probes.len());
    }

    /// Brute force: every dropped point is strictly inside the hull of the kept ones (so the hull
    /// is unchanged), and the hull of the kept points has the support function of the hull of
    /// all points in every direction.
    fn assert_exact(points: &[V3]) -> usize {
        let kept = prefilter(points);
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

    #[test]
    fn flat_and_small_clouds_are_unchanged() {
        let flat = cloud(10_000, 13, |p| [p[0], p[1], 0.5]);
        assert_eq!(prefilter(&flat).len(), flat.len());
        let small = cloud(100, 14, |p| p);
        assert_eq!(prefilter(&small), small);
    }
}
