//! Exact uniform sampling of a padded hull `H ⊕ B(r)` (scaled coordinates) through its Steiner
//! decomposition (`steiner.rs`), without rejection from a bounding box.
//!
//! A draw picks one piece with probability proportional to its exact volume (a guide table over
//! the cumulative volumes) and a uniform point in it:
//!
//! * a cone (tetrahedron from the vertices' mean over a boundary triangle): the cube folded
//!   into the tetrahedron (Rocchini & Cignoni, 2000), exact;
//! * a facet prism `T + [0, r]·n`: a uniform point of `T` (the unit square folded onto the
//!   triangle) plus `t·n`, `t ~ U[0, r]`;
//! * an edge wedge: a uniform point of the edge plus `ρ·u`, `u` at an angle `φ ~ U[0, θ]` from the
//!   first face's normal towards the second's, `ρ = r·√U` (the area element of a disc sector is
//!   `ρ dρ dφ`);
//! * the vertex caps: `d` uniform in `B(r)` (rejection from its cube, exact) and the point
//!   `v + d` for the vertex `v` maximising `d·v` (whose normal cone holds `d`), found by a walk
//!   on the vertex graph.
//!
//! The pieces are disjoint and their union is the padded set, so the points are uniform on it.
//! A padding point drawn within `r − tol` of its piece's triangle, edge or vertex (each on `H`)
//! is in the set whatever the rounding (`tol` is a thousand times it); one drawn closer to the
//! rim is certified by its piece's exact distance test (to the triangle, the edge, the vertex:
//! `dist(p, H)` is at most that distance) and redrawn, with a fresh piece, when rounding put it
//! a hair outside; a cone's point lies in `H` up to rounding far below any radius. Chunks and
//! streams are those of the grid sampler (the shared loop
//! [`super::sample::sample_until_accepted`], one ChaCha8 stream per chunk of
//! [`super::sample::CHUNK`]), so the output depends on the seed only.

use rand::RngExt;
use rand_chacha::ChaCha8Rng;

use super::hull::Hull;
use super::sample::sample_until_accepted;
use super::steiner::{caps_volume, cone_volume, exterior_angle, triangle_area, wedge_curvature};
use super::vec3::{add, cross, dist2_segment, dist2_triangle, dot, norm, scale, sub, V3};

/// One piece of the decomposition (see the module docs).
#[derive(Debug, Clone, Copy)]
enum Piece {
    /// The tetrahedron `apex, tri`.
    Cone { apex: V3, tri: [V3; 3] },
    /// The prism `tri + [0, r]·normal`.
    Prism { tri: [V3; 3], normal: V3 },
    /// The wedge along `a b`: directions `cos φ·n1 + sin φ·w`, `φ ∈ [0, angle]`.
    Wedge {
        a: V3,
        b: V3,
        n1: V3,
        w: V3,
        angle: f64,
    },
    /// All vertex caps (one ball of radius `r`, cut by the vertices' normal cones).
    Caps,
}

/// The exact sampler of `H ⊕ B(r)` by its Steiner pieces (see the module docs).
#[derive(Debug)]
pub struct SteinerSampler<'a> {
    hull: &'a Hull,
    r: f64,
    pieces: Vec<Piece>,
    /// Cumulative piece volumes (`cdf[k]` = volume of pieces `0..=k`).
    cdf: Vec<f64>,
    /// Guide table: `guide[j]` is the first piece whose cumulative volume exceeds
    /// `j·volume/guide.len()`, where the search for a draw in that slot starts (the same piece
    /// as a binary search over `cdf`, in about one step).
    guide: Vec<u32>,
    /// Points whose offset from their piece's triangle, edge or vertex is at most `r − tol` are
    /// in the set without a check (`tol` is a thousand times the rounding of a point and of
    /// the engine's distance test at the hull's coordinates).
    tol: f64,
    /// The vertex graph (edges between faces of different planes): `neighbours[first[i]..
    /// first[i + 1]]` are the neighbours of vertex `i`.
    first: Vec<u32>,
    neighbours: Vec<u32>,
    /// Start vertices of the walk to the support vertex: the extreme vertex along each of the
    /// 26 directions of `crate::reach::prefilter`.
    starts: Vec<(V3, u32)>,
    /// Exponent `a` of the wedge radius `ρ = r·Uᵃ` (`½`, exact; tests bias it).
    wedge_power: f64,
}

impl<'a> SteinerSampler<'a> {
    /// The pieces of `hull ⊕ B(r)` (`r > 0`) and their volumes.
    pub fn new(hull: &'a Hull, r: f64) -> Self {
        let verts = hull.vertices();
        let centre = scale(
            verts.iter().fold([0.0; 3], |a, v| add(a, *v)),
            1.0 / verts.len().max(1) as f64,
        );
        let tris = hull.triangles();
        let faces = hull.faces();
        let mut pieces = Vec::with_capacity(3 * tris.len() + hull.edges().len() + 1);
        let mut volumes = Vec::with_capacity(pieces.capacity());
        for f in faces {
            for tri in &tris[f.first as usize..(f.first + f.count) as usize] {
                let area = triangle_area(tri[0], tri[1], tri[2]);
                pieces.push(Piece::Cone {
                    apex: centre,
                    tri: *tri,
                });
                volumes.push(cone_volume(area, f.normal, f.offset, centre).max(0.0));
                pieces.push(Piece::Prism {
                    tri: *tri,
                    normal: f.normal,
                });
                volumes.push(area * r);
            }
        }
        for e in hull.edges() {
            let (n1, n2) = (
                faces[e.faces[0] as usize].normal,
                faces[e.faces[1] as usize].normal,
            );
            let angle = exterior_angle(n1, n2);
            // The unit vector across the wedge from `n1` towards `n2`: normal to the edge and to
            // `n1` (well conditioned even when the two faces are nearly coplanar).
            let mut w = cross(n1, sub(e.ends[1], e.ends[0]));
            let wl = norm(w);
            if !(angle > 0.0 && wl > 0.0) {
                continue;
            }
            if dot(w, n2) < 0.0 {
                w = scale(w, -1.0);
            }
            pieces.push(Piece::Wedge {
                a: e.ends[0],
                b: e.ends[1],
                n1,
                w: scale(w, 1.0 / wl),
                angle,
            });
            volumes.push(wedge_curvature(e.length(), angle) * r * r);
        }
        pieces.push(Piece::Caps);
        volumes.push(caps_volume(r));
        let mut total = 0.0;
        let cdf = volumes
            .iter()
            .map(|v| {
                total += v;
                total
            })
            .collect();
        let (lo, hi) = hull.bounds();
        let size = (0..3).fold(r, |m, i| m.max(lo[i].abs()).max(hi[i].abs()));
        let (first, neighbours) = vertex_graph(hull);
        let starts = crate::reach::prefilter::directions()
            .into_iter()
            .filter_map(|dir| {
                let mut best = (f64::NEG_INFINITY, None);
                for (i, v) in verts.iter().enumerate() {
                    let s = dot(dir, *v);
                    if s > best.0 && first[i + 1] > first[i] {
                        best = (s, Some(i as u32));
                    }
                }
                best.1.map(|i| (dir, i))
            })
            .collect();
        let mut sampler = Self {
            first,
            neighbours,
            starts,
            hull,
            r,
            tol: 1e-12 * (1.0 + size),
            pieces,
            cdf,
            guide: Vec::new(),
            wedge_power: 0.5,
        };
        sampler.build_guide();
        sampler
    }

    /// Fills [`SteinerSampler::guide`] from the cumulative volumes.
    fn build_guide(&mut self) {
        let (g, total) = (self.cdf.len(), self.volume());
        self.guide = (0..g)
            .map(|j| {
                self.cdf
                    .partition_point(|&c| c <= j as f64 / g as f64 * total) as u32
            })
            .collect();
    }

    /// The piece holding the cumulative volume `x ∈ [0, volume)`: the first `k` with
    /// `cdf[k] > x` (the last piece when rounding puts `x` past the end).
    #[inline]
    fn piece_at(&self, x: f64) -> usize {
        let g = self.guide.len();
        let slot = ((x / self.volume() * g as f64) as usize).min(g - 1);
        // The guide's slot bound is computed as in `build_guide`, so start there or before.
        let mut k = (self.guide[slot] as usize).min(self.pieces.len() - 1);
        while k > 0 && self.cdf[k - 1] > x {
            k -= 1;
        }
        while k + 1 < self.pieces.len() && self.cdf[k] <= x {
            k += 1;
        }
        k
    }

    /// The sum of the pieces' volumes (`vol(H ⊕ B(r))`, Steiner's formula up to rounding).
    pub fn volume(&self) -> f64 {
        self.cdf.last().copied().unwrap_or(0.0)
    }

    /// Number of pieces with their own volume (cones, prisms, wedges, and the caps as one).
    pub fn pieces(&self) -> usize {
        self.pieces.len()
    }

    /// `n` points uniform in `H ⊕ B(r)` and the number of draws (`n` plus the rare points
    /// redrawn after the rounding check).
    pub fn sample(&self, n: usize, seed: u64, stream_base: u64) -> (Vec<V3>, usize) {
        sample_until_accepted(n, seed, stream_base, |rng| {
            let k = self.draw_piece(rng);
            self.point_in(k, rng)
        })
    }

    /// A piece, with probability proportional to its volume.
    #[inline]
    fn draw_piece(&self, rng: &mut ChaCha8Rng) -> usize {
        self.piece_at(rng.random::<f64>() * self.volume())
    }

    /// A uniform point of piece `k`, `None` when the point failed its piece's distance check
    /// (rounding).
    #[inline]
    fn point_in(&self, k: usize, rng: &mut ChaCha8Rng) -> Option<V3> {
        let r2 = self.r * self.r;
        match self.pieces[k] {
            Piece::Cone { apex, tri } => Some(in_tetrahedron(apex, tri, rng)),
            Piece::Prism { tri, normal } => {
                let t = self.r * rng.random::<f64>();
                let p = add(in_triangle(tri, rng), scale(normal, t));
                (t <= self.r - self.tol || dist2_triangle(p, tri[0], tri[1], tri[2]) <= r2)
                    .then_some(p)
            }
            Piece::Wedge { a, b, n1, w, angle } => {
                let s: f64 = rng.random();
                let phi = angle * rng.random::<f64>();
                let rho = self.r * rng.random::<f64>().powf(self.wedge_power);
                let (sin, cos) = phi.sin_cos();
                let q = add(a, scale(sub(b, a), s));
                let p = add(q, scale(add(scale(n1, cos), scale(w, sin)), rho));
                (rho <= self.r - self.tol || dist2_segment(p, a, b) <= r2).then_some(p)
            }
            Piece::Caps => {
                let d = in_ball(self.r, rng);
                let v = self.support_vertex(d)?;
                let p = add(v, d);
                let e = sub(p, v);
                (norm(d) <= self.r - self.tol || dot(e, e) <= r2).then_some(p)
            }
        }
    }
}

/// The vertex graph of `hull` in compressed rows (see [`SteinerSampler::first`]).
fn vertex_graph(hull: &Hull) -> (Vec<u32>, Vec<u32>) {
    let verts = hull.vertices();
    let index: std::collections::HashMap<[u64; 3], u32> = verts
        .iter()
        .enumerate()
        .map(|(i, v)| (v.map(f64::to_bits), i as u32))
        .collect();
    let mut pairs: Vec<(u32, u32)> = Vec::with_capacity(2 * hull.edges().len());
    for e in hull.edges() {
        let at = |p: V3| index.get(&p.map(f64::to_bits)).copied();
        if let (Some(a), Some(b)) = (at(e.ends[0]), at(e.ends[1])) {
            if a != b {
                pairs.push((a, b));
                pairs.push((b, a));
            }
        }
    }
    pairs.sort_unstable();
    pairs.dedup();
    let mut first = vec![0u32; verts.len() + 1];
    for &(a, _) in &pairs {
        first[a as usize + 1] += 1;
    }
    for i in 0..verts.len() {
        first[i + 1] += first[i];
    }
    (first, pairs.into_iter().map(|(_, b)| b).collect())
}

impl SteinerSampler<'_> {
    /// The vertex maximising `d·v`: a walk on the vertex graph from the start vertex of the
    /// nearest of the 26 directions, moving to a better neighbour while there is one (on a
    /// convex polytope a vertex no neighbour improves on is the maximum); a scan of every
    /// vertex when the hull has no graph.
    #[inline]
    fn support_vertex(&self, d: V3) -> Option<V3> {
        let verts = self.hull.vertices();
        let Some(&(_, start)) = self
            .starts
            .iter()
            .max_by(|a, b| dot(d, a.0).total_cmp(&dot(d, b.0)))
        else {
            let mut best = (f64::NEG_INFINITY, None);
            for v in verts {
                let s = dot(d, *v);
                if s > best.0 {
                    best = (s, Some(*v));
                }
            }
            return best.1;
        };
        let mut at = start as usize;
        let mut best = dot(d, verts[at]);
        loop {
            let mut next = at;
            for &nb in &self.neighbours[self.first[at] as usize..self.first[at + 1] as usize] {
                let s = dot(d, verts[nb as usize]);
                if s > best {
                    best = s;
                    next = nb as usize;
                }
            }
            if next == at {
                return Some(verts[at]);
            }
            at = next;
        }
    }
}

/// A uniform point of the tetrahedron `apex, tri` (the unit cube folded onto it).
#[inline]
fn in_tetrahedron(apex: V3, tri: [V3; 3], rng: &mut ChaCha8Rng) -> V3 {
    let (mut s, mut t, mut u): (f64, f64, f64) = (rng.random(), rng.random(), rng.random());
    if s + t > 1.0 {
        s = 1.0 - s;
        t = 1.0 - t;
    }
    if t + u > 1.0 {
        let tmp = u;
        u = 1.0 - s - t;
        t = 1.0 - tmp;
    } else if s + t + u > 1.0 {
        let tmp = u;
        u = s + t + u - 1.0;
        s = 1.0 - t - tmp;
    }
    add(
        apex,
        add(
            scale(sub(tri[0], apex), s),
            add(scale(sub(tri[1], apex), t), scale(sub(tri[2], apex), u)),
        ),
    )
}

/// A uniform point of the triangle `tri` (the unit square folded onto it).
#[inline]
fn in_triangle(tri: [V3; 3], rng: &mut ChaCha8Rng) -> V3 {
    let (mut u, mut v): (f64, f64) = (rng.random(), rng.random());
    if u + v > 1.0 {
        u = 1.0 - u;
        v = 1.0 - v;
    }
    add(
        tri[0],
        add(scale(sub(tri[1], tri[0]), u), scale(sub(tri[2], tri[0]), v)),
    )
}

/// A uniform point of the ball `B(r)` around the origin (rejection from its cube).
#[inline]
fn in_ball(r: f64, rng: &mut ChaCha8Rng) -> V3 {
    loop {
        let d: V3 = std::array::from_fn(|_| r * (2.0 * rng.random::<f64>() - 1.0));
        if dot(d, d) <= r * r {
            return d;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::dynamics::noise::seeded_rng;
    use crate::reach::hull::HullKind;
    use crate::reach::sample::sample_padded_naive;
    use crate::reach::sample::CHUNK;
    use crate::reach::scaling::Scaling;
    use crate::reach::set::PaddedHull;

    /// Samples per statistical check (small: the suite stays fast).
    const N: usize = 30_000;

    /// The corners of the box [0, 0.5] x [0, 0.3] x [0, 0.1] (its cones have unequal bases).
    fn box_corners() -> Vec<V3> {
        (0..8)
            .map(|k| {
                [
                    (k & 1) as f64 * 0.5,
                    (k >> 1 & 1) as f64 * 0.3,
                    (k >> 2 & 1) as f64 * 0.1,
                ]
            })
            .collect()
    }

    /// The test hulls: a random solid cloud, a thin bent sheet padded by a noise box (the shape of
    /// step mode's sets), a box, a flat hexagon, a segment and a point; with their radii.
    fn hulls() -> Vec<(&'static str, PaddedHull)> {
        let mut rng = seeded_rng(11, 0);
        let cloud: Vec<V3> = (0..40)
            .map(|_| std::array::from_fn(|_| 0.4 * rng.random::<f64>()))
            .collect();
        let sheet: Vec<V3> = (0..400)
            .map(|_| {
                let (x, y): (f64, f64) = (rng.random(), rng.random());
                [
                    x,
                    0.6 * y,
                    0.3 * x * x - 0.2 * y + 0.01 * rng.random::<f64>(),
                ]
            })
            .collect();
        let sheet = Hull::of_points(&sheet)
            .unwrap()
            .minkowski_box([0.02, 0.02, 0.01])
            .unwrap();
        let cube = box_corners();
        let hexagon: Vec<V3> = (0..6)
            .map(|k| {
                let a = k as f64 * std::f64::consts::PI / 3.0;
                [0.3 * a.cos(), 0.3 * a.sin(), 0.5]
            })
            .collect();
        let pad = |h: Hull, eps: f64| PaddedHull::new(h, eps, Scaling::default()).unwrap();
        vec![
            ("cloud", pad(Hull::of_points(&cloud).unwrap(), 0.15)),
            ("sheet", pad(sheet, 0.03)),
            ("cube", pad(Hull::of_points(&cube).unwrap(), 0.1)),
            ("hexagon", pad(Hull::of_points(&hexagon).unwrap(), 0.1)),
            (
                "segment",
                pad(Hull::of_points(&[[0.0; 3], [0.3, 0.1, -0.2]]).unwrap(), 0.1),
            ),
            (
                "point",
                pad(Hull::of_points(&[[0.2, 0.1, 0.0]]).unwrap(), 0.1),
            ),
        ]
    }

    /// The Steiner part holding `p` (0 the hull, 1 a facet prism, 2 an edge wedge, 3 a vertex
    /// cap), read from the exact distance alone: on a prism the distance equals the largest
    /// face violation, on a cap the distance to the nearest vertex.
    fn part(h: &Hull, p: V3, r: f64) -> usize {
        let d = h.distance(p);
        if d == 0.0 {
            return 0;
        }
        let tol = 1e-12 * r;
        if d - h.max_violation(p) <= tol {
            return 1;
        }
        let dv = h
            .vertices()
            .iter()
            .map(|v| norm(sub(p, *v)))
            .fold(f64::INFINITY, f64::min);
        if dv - d <= tol {
            3
        } else {
            2
        }
    }

    /// Chi-square of the part counts against the Steiner fractions; a part of zero volume must
    /// get no sample.
    fn parts_chi2(h: &Hull, r: f64, z: &[V3]) -> f64 {
        let s = h.steiner();
        let want = [s.volume, s.area * r, s.curvature * r * r, caps_volume(r)];
        let total: f64 = want.iter().sum();
        let mut counts = [0f64; 4];
        for p in z {
            counts[part(h, *p, r)] += 1.0;
        }
        let n = z.len() as f64;
        let mut chi2 = 0.0;
        for k in 0..4 {
            let e = n * want[k] / total;
            if e < 1e-9 {
                assert_eq!(counts[k], 0.0, "part {k} has no volume");
            } else {
                chi2 += (counts[k] - e).powi(2) / e;
            }
        }
        chi2
    }

    /// Kolmogorov–Smirnov distance of the padding points' distances to the hull from their exact
    /// law, read off Steiner's formula: `P(dist ≤ s | outside) = (A s + C s² + 4π/3 s³) / (same
    /// at r)`.
    fn distance_ks(h: &Hull, r: f64, z: &[V3]) -> (f64, usize) {
        let s = h.steiner();
        let f = |d: f64| s.area * d + s.curvature * d * d + caps_volume(d);
        let mut u: Vec<f64> = z
            .iter()
            .map(|p| h.distance(*p))
            .filter(|d| *d > 0.0)
            .map(|d| f(d) / f(r))
            .collect();
        u.sort_by(f64::total_cmp);
        let n = u.len() as f64;
        let ks = u
            .iter()
            .enumerate()
            .map(|(i, x)| ((i as f64 + 1.0) / n - x).max(x - i as f64 / n))
            .fold(0.0, f64::max);
        (ks, u.len())
    }

    /// Two-sample chi-square against the bounding-box rejection sampler on a 4×4×4 partition of
    /// the padded set's bounding box (equal sample sizes: Σ (a − b)² / (a + b)).
    fn boxes_chi2(p: &PaddedHull, z: &[V3], seed: u64) -> f64 {
        let reference = sample_padded_naive(p, z.len(), seed);
        let (lo, hi) = p.hull().bounds();
        let r = p.radius();
        let bin = |x: &V3| -> usize {
            (0..3).fold(0, |id, i| {
                let t = ((x[i] - lo[i] + r) / (hi[i] - lo[i] + 2.0 * r) * 4.0).floor();
                id * 4 + (t.max(0.0) as usize).min(3)
            })
        };
        let (mut a, mut b) = ([0f64; 64], [0f64; 64]);
        z.iter().for_each(|x| a[bin(x)] += 1.0);
        reference.iter().for_each(|x| b[bin(x)] += 1.0);
        (0..64)
            .filter(|&k| a[k] + b[k] > 0.0)
            .map(|k| (a[k] - b[k]).powi(2) / (a[k] + b[k]))
            .sum()
    }

    /// Critical values at α = 0.001: chi-square with ≤ 3 degrees of freedom, with ≤ 63, and the
    /// KS distance `1.95/√n`.
    const CHI2_3: f64 = 16.27;
    const CHI2_63: f64 = 103.4;
    fn ks_critical(n: usize) -> f64 {
        1.95 / (n as f64).sqrt()
    }

    #[test]
    fn pieces_sum_to_steiner_and_every_sample_is_in_the_padded_set() {
        for (name, p) in hulls() {
            let (h, r) = (p.hull(), p.radius());
            let s = SteinerSampler::new(h, r);
            let want = h.steiner().padded_volume(r);
            assert!(
                (s.volume() - want).abs() <= 1e-12 * want,
                "{name}: {} vs {want}",
                s.volume()
            );
            // The guide table finds the piece a binary search finds.
            let mut rng = seeded_rng(2, 0);
            for x in (0..2_000)
                .map(|_| rng.random::<f64>() * s.volume())
                .chain(s.cdf.iter().copied())
            {
                let want = s.cdf.partition_point(|&c| c <= x).min(s.pieces() - 1);
                assert_eq!(s.piece_at(x), want, "{name}: {x}");
            }
            // The walk on the vertex graph finds the support vertex a scan finds.
            for _ in 0..2_000 {
                let d = in_ball(1.0, &mut rng);
                let scan = h
                    .vertices()
                    .iter()
                    .map(|v| dot(d, *v))
                    .fold(f64::NEG_INFINITY, f64::max);
                let walk = s.support_vertex(d).unwrap();
                assert!(dot(d, walk) >= scan - 1e-12, "{name}: {d:?}");
            }
            let (z, tries) = s.sample(5_000, 1, 0);
            assert!(
                tries >= z.len() && tries < z.len() + 10,
                "{name}: {tries} draws"
            );
            for x in &z {
                assert!(h.within(*x, r), "{name}: {x:?} outside");
            }
        }
    }

    #[test]
    fn samples_are_uniform_on_the_padded_set() {
        let mut kinds = Vec::new();
        for (k, (name, p)) in hulls().into_iter().enumerate() {
            let (h, r) = (p.hull(), p.radius());
            kinds.push(h.kind());
            let (z, _) = SteinerSampler::new(h, r).sample(N, 20 + k as u64, 0);
            let chi2 = parts_chi2(h, r, &z);
            assert!(chi2 < CHI2_3, "{name}: parts chi2 {chi2}");
            let (ks, n) = distance_ks(h, r, &z);
            assert!(ks < ks_critical(n), "{name}: distance KS {ks} (n {n})");
            let chi2 = boxes_chi2(&p, &z, 40 + k as u64);
            assert!(chi2 < CHI2_63, "{name}: boxes chi2 {chi2}");
        }
        for kind in [HullKind::Solid, HullKind::Flat, HullKind::Linear] {
            assert!(kinds.contains(&kind), "{kind:?} not tested");
        }
    }

    impl SteinerSampler<'_> {
        /// Replaces each piece's volume `v` by `f(piece, v)` (biased variants for the tests).
        fn reweight(&mut self, f: impl Fn(&Piece, f64) -> f64) {
            let mut prev = 0.0;
            let mut total = 0.0;
            for (k, c) in self.cdf.iter_mut().enumerate() {
                let v = *c - prev;
                prev = *c;
                total += f(&self.pieces[k], v);
                *c = total;
            }
            self.build_guide();
        }
    }

    /// Each check above fails on a deliberately biased sampler: wedge radii uniform instead of
    /// `r·√U` (the distance law), the hull's cones picked by their triangle's area instead of
    /// their volume (the same mass inside, spread wrongly: the boxes), the caps left out (the
    /// parts).
    #[test]
    fn the_checks_reject_biased_samplers() {
        let all = hulls();
        let p = &all[0].1;
        let (h, r) = (p.hull(), p.radius());
        let mut radial = SteinerSampler::new(h, r);
        radial.wedge_power = 1.0;
        let (z, _) = radial.sample(N, 20, 0);
        let (ks, n) = distance_ks(h, r, &z);
        assert!(ks > 2.0 * ks_critical(n), "radial bias passed: KS {ks}");

        // A box whose cones have equal volumes but unequal bases, padded thinly (half the mass
        // inside).
        let cube = box_corners();
        let p =
            &PaddedHull::new(Hull::of_points(&cube).unwrap(), 0.03, Scaling::default()).unwrap();
        let (h, r) = (p.hull(), p.radius());
        let mut by_area = SteinerSampler::new(h, r);
        let cones: f64 = by_area
            .pieces
            .iter()
            .zip(std::iter::once(0.0).chain(by_area.cdf.iter().copied()))
            .zip(&by_area.cdf)
            .filter(|((pc, _), _)| matches!(pc, Piece::Cone { .. }))
            .map(|((_, a), b)| b - a)
            .sum();
        let area = h.steiner().area;
        by_area.reweight(|pc, v| match pc {
            Piece::Cone { tri, .. } => triangle_area(tri[0], tri[1], tri[2]) / area * cones,
            _ => v,
        });
        let (z, _) = by_area.sample(N, 20, 0);
        assert!(parts_chi2(h, r, &z) < CHI2_3, "the same mass inside");
        let chi2 = boxes_chi2(p, &z, 40);
        assert!(chi2 > 2.0 * CHI2_63, "cone bias passed: boxes chi2 {chi2}");

        let p = &all[0].1;
        let (h, r) = (p.hull(), p.radius());
        let mut no_caps = SteinerSampler::new(h, r);
        no_caps.reweight(|pc, v| if matches!(pc, Piece::Caps) { 0.0 } else { v });
        let (z, _) = no_caps.sample(N, 20, 0);
        let chi2 = parts_chi2(h, r, &z);
        assert!(
            chi2 > 2.0 * CHI2_3,
            "missing caps passed: parts chi2 {chi2}"
        );
    }

    #[test]
    fn results_do_not_depend_on_the_thread_count() {
        let all = hulls();
        let p = &all[1].1;
        let run = |threads: usize| {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .unwrap();
            pool.install(|| SteinerSampler::new(p.hull(), p.radius()).sample(3 * CHUNK + 17, 4, 9))
        };
        assert_eq!(run(1), run(3));
        let other = SteinerSampler::new(p.hull(), p.radius())
            .sample(100, 5, 9)
            .0;
        assert_ne!(other[..], run(1).0[..100]);
    }
}
