//! Exact uniform sampling from the engine's sets, parallel and reproducible.
//!
//! * A box: every coordinate independently uniform.
//! * A padded hull `H ⊕ B(r)` (scaled coordinates, `r = ε + slack`): [`sample_set`] draws from
//!   its Steiner pieces, each picked by its exact volume (`sample_steiner.rs`), with no
//!   rejection. [`PaddedSampler`], the former engine sampler kept as an independent reference
//!   (tests, benchmarks), samples the same set by rejection from a grid over its bounding box
//!   with an exact membership test. The grid only makes rejection cheaper; it never changes the
//!   distribution:
//!   - the distance to a convex set is convex, so a cell whose 8 corners are within `r` of `H`
//!     lies inside the padded set (*full*: samples there are accepted without a test);
//!   - the distance is 1-Lipschitz and every point of a cell is within half its diagonal of a
//!     corner, so a cell whose corners are all farther than `r + half-diagonal` misses the set
//!     (*empty*: never proposed); the largest face violation, a lower bound of the distance,
//!     is what is compared;
//!   - in the other (*boundary*) cells a candidate is accepted iff `dist(p, H) ≤ r`, computed
//!     exactly from the faces that can be violated somewhere in the cell (a face's largest value
//!     over a cell is at the corner picked by the signs of its normal).
//!
//!   A candidate is a uniform cell among the non-empty ones (all cells have equal volume) and a
//!   uniform point in it, so accepted points are uniform on the union of those cells restricted to
//!   the set, which is the set.
//!
//! Work is split into chunks of [`CHUNK`] samples; chunk `c` draws from its own ChaCha8 stream
//! `(seed, stream_base + c)` until it has its quota, so the output depends on the seed only,
//! never on the number of threads.

use rand::RngExt;
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;

use super::hull::Hull;
use super::sample_steiner::SteinerSampler;
use super::set::{BoxSet, PaddedHull, ReachSet};
use super::vec3::{dot, norm, V3};
use crate::dynamics::noise::seeded_rng;
use crate::dynamics::State;

/// Samples per reproducible chunk.
pub const CHUNK: usize = 8192;

/// Default number of grid cells of the grid sampler [`PaddedSampler`].
pub const GRID_CELLS: usize = 32_768;

/// The stream id of chunk `chunk` of purpose `purpose` (1: set sampling, 2: process noise) at
/// step `step`; distinct arguments give distinct ChaCha streams.
pub fn stream_id(purpose: u64, step: u64, chunk: u64) -> u64 {
    (purpose << 60) | ((step & 0x0fff_ffff) << 32) | (chunk & 0xffff_ffff)
}

/// `n` points from `draw`, each drawn again until `draw` accepts it (`Some`), in chunks of
/// [`CHUNK`] on the rayon pool, chunk `c` from its own stream `(seed, stream_base + c)` (so the
/// output depends on the seed only). Returns the points and the number of draws. Both samplers
/// of padded hulls run through it: the grid's rejection and the Steiner pieces' rounding redraws.
pub(crate) fn sample_until_accepted<F>(
    n: usize,
    seed: u64,
    stream_base: u64,
    draw: F,
) -> (Vec<V3>, usize)
where
    F: Fn(&mut ChaCha8Rng) -> Option<V3> + Sync,
{
    let mut out = vec![[0.0; 3]; n];
    let tries: usize = out
        .par_chunks_mut(CHUNK)
        .enumerate()
        .map(|(c, chunk)| {
            let mut rng = seeded_rng(seed, stream_base.wrapping_add(c as u64));
            let mut tries = 0usize;
            for x in chunk.iter_mut() {
                *x = loop {
                    tries += 1;
                    if let Some(p) = draw(&mut rng) {
                        break p;
                    }
                };
            }
            tries
        })
        .sum();
    (out, tries)
}

/// Draws `n` states uniformly from `set` (physical coordinates), reproducibly from `seed` and
/// the stream base (see [`stream_id`]). Returns the samples and the number of candidates drawn.
pub fn sample_set(set: &ReachSet, n: usize, seed: u64, stream_base: u64) -> (Vec<State>, usize) {
    match set {
        ReachSet::Box(b) => (sample_box(b, n, seed, stream_base), n),
        ReachSet::Padded(p) => {
            let sampler = SteinerSampler::new(p.hull(), p.radius());
            let (z, tries) = sampler.sample(n, seed, stream_base);
            let s = p.scaling();
            (z.into_iter().map(|z| s.to_physical(z)).collect(), tries)
        }
    }
}

/// `n` states uniform in the box.
pub fn sample_box(b: &BoxSet, n: usize, seed: u64, stream_base: u64) -> Vec<State> {
    let (lo, hi) = (b.lower(), b.upper());
    let mut out = vec![[0.0; 3]; n];
    out.par_chunks_mut(CHUNK)
        .enumerate()
        .for_each(|(c, chunk)| {
            let mut rng = seeded_rng(seed, stream_base.wrapping_add(c as u64));
            for x in chunk.iter_mut() {
                for i in 0..3 {
                    let u: f64 = rng.random();
                    x[i] = lo[i] + (hi[i] - lo[i]) * u;
                }
            }
        });
    out
}

/// Cheap sound shortcuts for `dist(p, H) ≤ r`: an inner polytope `I = conv(extreme vertices of
/// H in 26 directions) ⊆ H` (so `dist(p, I) ≤ r` implies the test) and the outer support bound
/// `max_k (d_k·p − h_H(d_k)) ≤ dist(p, H)` (each half-space contains H).
#[derive(Debug)]
struct Quick {
    inner: Option<(Hull, Vec<u32>)>,
    dirs: Vec<V3>,
    support: Vec<f64>,
    r_inner: f64,
    tol: f64,
}

impl Quick {
    fn new(hull: &Hull, r: f64) -> Self {
        let dirs = crate::reach::prefilter::directions();
        let verts = hull.vertices();
        let mut ext: Vec<V3> = dirs
            .iter()
            .map(|d| {
                *verts
                    .iter()
                    .max_by(|a, b| dot(*d, **a).total_cmp(&dot(*d, **b)))
                    .unwrap_or(&[0.0; 3])
            })
            .collect();
        ext.sort_by(|a, b| a.partial_cmp(b).unwrap_or(std::cmp::Ordering::Equal));
        ext.dedup();
        let support = dirs.iter().map(|d| hull.support(*d)).collect();
        let (lo, hi) = hull.bounds();
        let tol = 1e-12 * (1.0 + norm([hi[0] - lo[0], hi[1] - lo[1], hi[2] - lo[2]]));
        // Only a solid (exact) inner hull of real vertices is certainly inside H.
        let inner = Hull::of_points(&ext)
            .ok()
            .filter(|i| i.kind() == crate::reach::HullKind::Solid && hull.faces().len() > 64)
            .map(|i| {
                let all = (0..i.faces().len() as u32).collect();
                (i, all)
            });
        Self {
            inner,
            dirs,
            support,
            r_inner: r - tol,
            tol,
        }
    }

    /// A lower bound of `dist(p, H)`.
    #[inline]
    fn lower_bound(&self, p: V3) -> f64 {
        self.dirs
            .iter()
            .zip(&self.support)
            .map(|(d, h)| dot(*d, p) - h)
            .fold(f64::NEG_INFINITY, f64::max)
            - self.tol
    }

    /// `true` only if `dist(p, H) ≤ r` (a sufficient test).
    #[inline]
    fn accepts(&self, p: V3) -> bool {
        match &self.inner {
            Some((i, all)) => i.within_among(p, self.r_inner, all),
            None => false,
        }
    }
}

/// Cell classification of [`PaddedSampler`].
#[derive(Debug, Clone, Copy)]
enum Cell {
    /// Inside the padded set.
    Full,
    /// Test candidates against the faces `lists[first..first + count]`.
    Boundary { first: u32, count: u32 },
}

/// The grid-accelerated exact sampler of `H ⊕ B(r)` (see the module docs).
#[derive(Debug)]
pub struct PaddedSampler<'a> {
    quick: Quick,
    hull: &'a Hull,
    r: f64,
    lo: V3,
    h: V3,
    dims: [usize; 3],
    cells: Vec<(u32, Cell)>,
    lists: Vec<u32>,
    volume: f64,
}

impl<'a> PaddedSampler<'a> {
    /// Builds the grid (about `target_cells` cells) over the bounding box of `H ⊕ B(r)`.
    pub fn new(hull: &'a Hull, r: f64, target_cells: usize) -> Self {
        let (blo, bhi) = hull.bounds();
        let lo = [blo[0] - r, blo[1] - r, blo[2] - r];
        let ext = [bhi[0] + r - lo[0], bhi[1] + r - lo[1], bhi[2] + r - lo[2]];
        let vol = ext[0] * ext[1] * ext[2];
        let side = (vol / target_cells.max(1) as f64).cbrt();
        let dims: [usize; 3] =
            std::array::from_fn(|i| ((ext[i] / side).ceil() as usize).clamp(1, 512));
        let h: V3 = std::array::from_fn(|i| ext[i] / dims[i] as f64);
        let (nx, ny, nz) = (dims[0] + 1, dims[1] + 1, dims[2] + 1);
        let node = |i: usize, j: usize, k: usize| {
            [
                lo[0] + i as f64 * h[0],
                lo[1] + j as f64 * h[1],
                lo[2] + k as f64 * h[2],
            ]
        };
        let half_diag = 0.5 * norm(h);
        let all: Vec<u32> = (0..hull.faces().len() as u32).collect();
        let quick = Quick::new(hull, r);
        // Per node: whether it is in the padded set (exact), and a lower bound of its distance to
        // the hull.
        let nodes: Vec<(bool, f64)> = (0..nx * ny * nz)
            .into_par_iter()
            .map(|id| {
                let (i, j, k) = (id % nx, (id / nx) % ny, id / (nx * ny));
                let p = node(i, j, k);
                let lb = quick.lower_bound(p);
                if lb > r {
                    return (false, lb);
                }
                if quick.accepts(p) {
                    return (true, lb);
                }
                let lb = hull.max_violation(p);
                (lb <= r && hull.within_among(p, r, &all), lb)
            })
            .collect();
        let faces = hull.faces();
        let ncell = dims[0] * dims[1] * dims[2];
        let classified: Vec<(u32, Option<Vec<u32>>)> = (0..ncell)
            .into_par_iter()
            .filter_map(|id| {
                let (i, j, k) = (
                    id % dims[0],
                    (id / dims[0]) % dims[1],
                    id / (dims[0] * dims[1]),
                );
                let mut all_in = true;
                let mut lb_min = f64::INFINITY;
                for c in 0..8 {
                    let (a, b, e) = (i + (c & 1), j + (c >> 1 & 1), k + (c >> 2 & 1));
                    let (inside, lb) = nodes[a + nx * (b + ny * e)];
                    all_in &= inside;
                    lb_min = lb_min.min(lb);
                }
                if all_in {
                    return Some((id as u32, None));
                }
                if lb_min > r + half_diag {
                    return None;
                }
                let base = node(i, j, k);
                let list: Vec<u32> = faces
                    .iter()
                    .enumerate()
                    .filter(|(_, f)| {
                        let corner = [
                            base[0] + if f.normal[0] > 0.0 { h[0] } else { 0.0 },
                            base[1] + if f.normal[1] > 0.0 { h[1] } else { 0.0 },
                            base[2] + if f.normal[2] > 0.0 { h[2] } else { 0.0 },
                        ];
                        dot(f.normal, corner) - f.offset > 0.0
                    })
                    .map(|(fi, _)| fi as u32)
                    .collect();
                Some((id as u32, Some(list)))
            })
            .collect();
        let mut cells = Vec::with_capacity(classified.len());
        let mut lists = Vec::new();
        for (id, l) in classified {
            match l {
                None => cells.push((id, Cell::Full)),
                Some(l) => {
                    let first = lists.len() as u32;
                    lists.extend_from_slice(&l);
                    cells.push((
                        id,
                        Cell::Boundary {
                            first,
                            count: l.len() as u32,
                        },
                    ));
                }
            }
        }
        let volume = cells.len() as f64 * h[0] * h[1] * h[2];
        Self {
            quick,
            hull,
            r,
            lo,
            h,
            dims,
            cells,
            lists,
            volume,
        }
    }

    /// Total volume of the proposal cells (an upper bound of the set's volume).
    pub fn proposal_volume(&self) -> f64 {
        self.volume
    }

    /// Fraction of the proposal cells that are full (no membership test needed).
    pub fn full_fraction(&self) -> f64 {
        let full = self
            .cells
            .iter()
            .filter(|(_, c)| matches!(c, Cell::Full))
            .count();
        full as f64 / self.cells.len().max(1) as f64
    }

    /// `n` points uniform in `H ⊕ B(r)` (scaled coordinates) and the number of candidates drawn.
    pub fn sample(&self, n: usize, seed: u64, stream_base: u64) -> (Vec<V3>, usize) {
        if self.cells.is_empty() {
            return (vec![[0.0; 3]; n], 0);
        }
        sample_until_accepted(n, seed, stream_base, |rng| {
            let (id, cell) = self.cells[rng.random_range(0..self.cells.len())];
            let id = id as usize;
            let ijk = [
                id % self.dims[0],
                (id / self.dims[0]) % self.dims[1],
                id / (self.dims[0] * self.dims[1]),
            ];
            let p: V3 = std::array::from_fn(|a| {
                let u: f64 = rng.random();
                self.lo[a] + (ijk[a] as f64 + u) * self.h[a]
            });
            let ok = match cell {
                Cell::Full => true,
                Cell::Boundary { first, count } => {
                    self.quick.accepts(p)
                        || self.hull.within_among(
                            p,
                            self.r,
                            &self.lists[first as usize..(first + count) as usize],
                        )
                }
            };
            ok.then_some(p)
        })
    }
}

/// Uniform samples in a padded hull without the grid (reference implementation for tests and
/// the benchmark): rejection from the bounding box with the exact test.
pub fn sample_padded_naive(p: &PaddedHull, n: usize, seed: u64) -> Vec<V3> {
    let (blo, bhi) = p.hull().bounds();
    let r = p.radius();
    let mut rng = seeded_rng(seed, 0);
    let mut out = Vec::with_capacity(n);
    while out.len() < n {
        let z: V3 = std::array::from_fn(|i| {
            let u: f64 = rng.random();
            blo[i] - r + (bhi[i] - blo[i] + 2.0 * r) * u
        });
        if p.hull().within(z, r) {
            out.push(z);
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::reach::scaling::Scaling;
    use crate::reach::vec3::sub;

    fn ks_uniform(mut u: Vec<f64>) -> f64 {
        u.sort_by(|a, b| a.partial_cmp(b).unwrap());
        let n = u.len() as f64;
        u.iter()
            .enumerate()
            .map(|(i, x)| {
                ((i as f64 + 1.0) / n - x)
                    .abs()
                    .max((x - i as f64 / n).abs())
            })
            .fold(0.0, f64::max)
    }

    fn padded(points: &[V3], eps: f64) -> PaddedHull {
        PaddedHull::new(Hull::of_points(points).unwrap(), eps, Scaling::default()).unwrap()
    }

    #[test]
    fn padded_point_is_a_uniform_ball() {
        let c = [0.3, -0.2, 1.0];
        let p = padded(&[c], 0.05);
        let s = PaddedSampler::new(p.hull(), p.radius(), 4096);
        let n = 40_000;
        let (z, tries) = s.sample(n, 9, 0);
        assert!(tries >= n);
        let u: Vec<f64> = z
            .iter()
            .map(|x| {
                let d = norm(sub(*x, c)) / 0.05;
                assert!(d <= 1.0 + 1e-12);
                d.powi(3)
            })
            .collect();
        // KS critical value at α = 0.001: 1.95/√n.
        assert!(ks_uniform(u) < 1.95 / (n as f64).sqrt());
        // Octants: chi-square with 7 dof, 0.1% critical value 24.3.
        let mut counts = [0f64; 8];
        for x in &z {
            let k =
                (x[0] > c[0]) as usize + 2 * (x[1] > c[1]) as usize + 4 * (x[2] > c[2]) as usize;
            counts[k] += 1.0;
        }
        let e = n as f64 / 8.0;
        let chi2: f64 = counts.iter().map(|o| (o - e).powi(2) / e).sum();
        assert!(chi2 < 24.3, "chi2 {chi2}");
    }

    #[test]
    fn padded_cube_mass_inside_matches_steiner_and_every_sample_is_in_the_set() {
        let cube: Vec<V3> = (0..8)
            .map(|k| {
                [
                    (k & 1) as f64,
                    (k >> 1 & 1) as f64 * 0.5,
                    (k >> 2 & 1) as f64 * 0.2,
                ]
            })
            .collect();
        let eps = 0.1;
        let p = padded(&cube, eps);
        let vol = p.scaled_volume();
        // Steiner for a box a×b×c: abc + 2(ab+bc+ca)ε + π(a+b+c)ε² + 4/3 πε³.
        let (a, b, c) = (1.0, 0.5, 0.2);
        let pi = std::f64::consts::PI;
        let want = a * b * c
            + 2.0 * (a * b + b * c + c * a) * eps
            + pi * (a + b + c) * eps * eps
            + 4.0 / 3.0 * pi * eps.powi(3);
        assert!((vol - want).abs() < 1e-9);
        let s = PaddedSampler::new(p.hull(), p.radius(), GRID_CELLS);
        assert!(s.proposal_volume() >= vol);
        let n = 60_000;
        let (z, _) = s.sample(n, 3, 0);
        let mut inside = 0usize;
        for x in &z {
            assert!(p.hull().distance(*x) <= eps + 1e-12);
            if p.hull().distance(*x) == 0.0 {
                inside += 1;
            }
        }
        let frac = inside as f64 / n as f64;
        let q = a * b * c / want;
        let sd = (q * (1.0 - q) / n as f64).sqrt();
        assert!((frac - q).abs() < 4.0 * sd, "{frac} vs {q}");
    }

    #[test]
    fn grid_sampler_matches_naive_rejection_on_sub_boxes() {
        // A skewed tetrahedron-like hull; compare the two samplers on a 4×4×4 partition.
        let pts: Vec<V3> = vec![
            [0.0, 0.0, 0.0],
            [1.0, 0.1, 0.0],
            [0.2, 0.6, 0.05],
            [0.3, 0.2, 0.3],
            [0.9, 0.7, 0.1],
        ];
        let p = padded(&pts, 0.08);
        let n = 40_000;
        let (a, _) = PaddedSampler::new(p.hull(), p.radius(), 8000).sample(n, 1, 0);
        let b = sample_padded_naive(&p, n, 2);
        let (lo, hi) = p.hull().bounds();
        let bin = |x: &V3| -> usize {
            let mut id = 0;
            for i in 0..3 {
                let t = ((x[i] - lo[i] + 0.08) / (hi[i] - lo[i] + 0.16) * 4.0).floor() as usize;
                id = id * 4 + t.min(3);
            }
            id
        };
        let mut ca = [0f64; 64];
        let mut cb = [0f64; 64];
        for x in &a {
            ca[bin(x)] += 1.0;
        }
        for x in &b {
            cb[bin(x)] += 1.0;
        }
        // Two-sample chi-square (equal sizes): Σ (a−b)²/(a+b), dof ≤ 63, 0.1% critical 103.4.
        let mut chi2 = 0.0;
        for k in 0..64 {
            if ca[k] + cb[k] > 0.0 {
                chi2 += (ca[k] - cb[k]).powi(2) / (ca[k] + cb[k]);
            }
        }
        assert!(chi2 < 103.4, "chi2 {chi2}");
    }

    #[test]
    fn steiner_volume_matches_monte_carlo_for_a_random_hull() {
        let mut rng = seeded_rng(5, 0);
        let pts: Vec<V3> = (0..40)
            .map(|_| std::array::from_fn(|_| rng.random::<f64>()))
            .collect();
        let p = padded(&pts, 0.07);
        let (lo, hi) = p.hull().bounds();
        let r = p.radius();
        let n = 200_000;
        let mut hits = 0usize;
        for _ in 0..n {
            let z: V3 = std::array::from_fn(|i| {
                lo[i] - r + (hi[i] - lo[i] + 2.0 * r) * rng.random::<f64>()
            });
            hits += p.hull().within(z, r) as usize;
        }
        let bbox: f64 = (0..3).map(|i| hi[i] - lo[i] + 2.0 * r).product();
        let q = hits as f64 / n as f64;
        let est = q * bbox;
        let sd = bbox * (q * (1.0 - q) / n as f64).sqrt();
        assert!(
            (est - p.scaled_volume()).abs() < 4.0 * sd,
            "{est} vs {}",
            p.scaled_volume()
        );
    }

    #[test]
    fn results_do_not_depend_on_the_thread_count() {
        let p = padded(
            &[[0.0; 3], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 0.4]],
            0.05,
        );
        let b = BoxSet::new([0.0, 0.0, 4.0], [0.1, 0.2, 4.5]).unwrap();
        let run = |threads: usize| {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .unwrap();
            pool.install(|| {
                let s = PaddedSampler::new(p.hull(), p.radius(), 2000);
                (
                    s.sample(3 * CHUNK + 17, 4, 100),
                    sample_box(&b, 2 * CHUNK + 5, 4, 7),
                )
            })
        };
        let (one, two) = (run(1), run(3));
        assert_eq!(one.0, two.0);
        assert_eq!(one.1, two.1);
        for x in &one.1 {
            assert!(b.contains(*x));
        }
        let other = PaddedSampler::new(p.hull(), p.radius(), 2000)
            .sample(100, 5, 100)
            .0;
        assert_ne!(other[..], one.0 .0[..100]);
    }

    #[test]
    fn flat_and_degenerate_hulls_sample_their_padding() {
        // A planar polygon padded by ε: half the mass on each side of the plane.
        let flat: Vec<V3> = (0..6)
            .map(|k| {
                let a = k as f64 * std::f64::consts::PI / 3.0;
                [a.cos(), a.sin(), 0.5]
            })
            .collect();
        let p = padded(&flat, 0.02);
        let (z, _) = PaddedSampler::new(p.hull(), p.radius(), GRID_CELLS).sample(20_000, 8, 0);
        let above = z.iter().filter(|x| x[2] > 0.5).count() as f64 / 20_000.0;
        assert!((above - 0.5).abs() < 4.0 * (0.25f64 / 20_000.0).sqrt());
        for x in &z {
            assert!(p.hull().distance(*x) <= 0.02 + 1e-12);
        }
    }
}
