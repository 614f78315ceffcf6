//! Realisable labels: every set σ of regions such that some point of the workspace lies in exactly
//! the regions of σ (regions closed, exact rule: no radius).
//!
//! Exact for convex polygons by enumerating the cells of the arrangement formed by all region
//! edges and the workspace boundary. The label is constant on each cell (vertex, open edge piece,
//! open face), so one point per cell suffices:
//!
//! - **vertices**: polygon vertices, workspace corners and all pairwise edge intersections;
//! - **edge pieces**: the midpoints between consecutive arrangement vertices along each edge;
//! - **faces**: every face of a bounded polygonal arrangement has an arrangement vertex on its
//!   boundary, and near a vertex `v` the arrangement is a fan of wedges bounded by the edges
//!   through `v`. Within the distance `δ_v` (a quarter of the distance from `v` to the nearest
//!   edge not through `v`) nothing else is met, so the point `v + δ_v·b` on each wedge's bisector
//!   `b` lies in the face of that wedge.
//!
//! Vertex and edge-piece points lie on boundaries, where a tolerance (`1e-9` relative to the
//! workspace size) absorbs rounding; face points are classified exactly.

use super::label::{Label, LabelRule};
use super::layout::Layout;
use super::point::{dist, dist_to_segment, segment_intersection, sub, Point};

fn boundary_label(layout: &Layout, p: Point, tol: f64) -> Label {
    layout
        .regions()
        .iter()
        .enumerate()
        .filter(|(_, r)| r.signed_distance(p) <= tol)
        .fold(0, |m, (i, _)| m | 1 << i)
}

/// The realisable labels of `layout`, sorted ascending and without duplicates.
pub fn realisable_labels(layout: &Layout) -> Vec<Label> {
    let ws = layout.workspace();
    let [x0, x1, y0, y1] = ws.bounds();
    let diam = (x1 - x0).hypot(y1 - y0);
    let tol = 1e-9 * diam;

    let mut segments: Vec<(Point, Point)> = ws.polygon().edges().collect();
    for r in layout.regions() {
        segments.extend(r.polygon().edges());
    }
    let mut vertices: Vec<Point> = segments.iter().map(|s| s.0).collect();
    for i in 0..segments.len() {
        for j in (i + 1)..segments.len() {
            let ((a, b), (c, d)) = (segments[i], segments[j]);
            if let Some(p) = segment_intersection(a, b, c, d) {
                vertices.push(p);
            }
        }
    }
    vertices.retain(|v| ws.signed_distance(*v) <= tol);

    let mut labels: Vec<Label> = Vec::new();
    let inside_ws = |p: Point| ws.signed_distance(p) < 0.0;
    for &v in &vertices {
        labels.push(boundary_label(layout, v, tol));
        let mut angles = Vec::new();
        let mut clearance = 0.01 * diam;
        for &(a, b) in &segments {
            if dist_to_segment(v, a, b) <= tol {
                for end in [a, b] {
                    if dist(end, v) > tol {
                        let e = sub(end, v);
                        angles.push(e[1].atan2(e[0]));
                    }
                }
            } else {
                clearance = clearance.min(0.25 * dist_to_segment(v, a, b));
            }
        }
        angles.sort_by(f64::total_cmp);
        for k in 0..angles.len() {
            let lo = angles[k];
            let hi = if k + 1 < angles.len() {
                angles[k + 1]
            } else {
                angles[0] + std::f64::consts::TAU
            };
            if hi - lo < 1e-12 {
                continue;
            }
            let m = 0.5 * (lo + hi);
            let q = [v[0] + clearance * m.cos(), v[1] + clearance * m.sin()];
            if inside_ws(q) {
                labels.push(layout.label(q, LabelRule::Exact, 0.0));
            }
        }
    }
    // Edge pieces between consecutive arrangement vertices.
    for &(a, b) in &segments {
        let ab = sub(b, a);
        let len2 = ab[0] * ab[0] + ab[1] * ab[1];
        let mut ts: Vec<f64> = vertices
            .iter()
            .filter(|v| dist_to_segment(**v, a, b) <= tol)
            .map(|v| ((v[0] - a[0]) * ab[0] + (v[1] - a[1]) * ab[1]) / len2)
            .collect();
        ts.sort_by(f64::total_cmp);
        for w in ts.windows(2) {
            if w[1] - w[0] > 1e-12 {
                let t = 0.5 * (w[0] + w[1]);
                let p = [a[0] + t * ab[0], a[1] + t * ab[1]];
                if ws.signed_distance(p) <= tol {
                    labels.push(boundary_label(layout, p, tol));
                }
            }
        }
    }
    labels.sort_unstable();
    labels.dedup();
    labels
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::dynamics::noise::{seeded_rng, uniform};
    use crate::geometry::region::{Region, Shape};
    use crate::geometry::workspace::Workspace;

    fn rect_layout(rects: &[[f64; 4]]) -> Layout {
        let regions = rects
            .iter()
            .enumerate()
            .map(|(i, r)| Region::new(format!("r{i}"), None, Shape::Rect(*r)).unwrap())
            .collect();
        Layout::new(Workspace::new(0.0, 4.0, 0.0, 4.0).unwrap(), regions, true).unwrap()
    }

    #[test]
    fn disjoint_nested_and_touching_regions() {
        // Disjoint: singletons and the empty label.
        let l = rect_layout(&[[0.5, 1.0, 0.5, 1.0], [2.0, 3.0, 2.0, 3.0]]);
        assert_eq!(realisable_labels(&l), vec![0, 1, 2]);
        // Nested: {outer}, {outer, inner}, but never {inner} alone.
        let l = rect_layout(&[[0.5, 3.0, 0.5, 3.0], [1.0, 2.0, 1.0, 2.0]]);
        assert_eq!(realisable_labels(&l), vec![0, 1, 3]);
        // Touching along an edge: the shared edge is in both (closed regions).
        let l = rect_layout(&[[0.5, 1.0, 0.5, 1.0], [1.0, 2.0, 0.5, 1.0]]);
        assert_eq!(realisable_labels(&l), vec![0, 1, 2, 3]);
        // Region filling the workspace: no empty label.
        let l = rect_layout(&[[0.0, 4.0, 0.0, 4.0]]);
        assert_eq!(realisable_labels(&l), vec![1]);
    }

    /// Random rectangles on a 0.25 lattice: every cell (vertex, edge piece, face) of the
    /// arrangement contains a point of the 0.125 grid, so the grid labels are the exact answer.
    #[test]
    fn random_lattice_rectangles_match_the_grid_oracle() {
        let mut rng = seeded_rng(42, 0);
        for case in 0..40 {
            let n = 1 + case % 6;
            let rects: Vec<[f64; 4]> = (0..n)
                .map(|_| {
                    let a = (uniform(&mut rng, 0.0, 16.0) as i32) as f64 * 0.25;
                    let b = (uniform(&mut rng, 0.0, 16.0) as i32) as f64 * 0.25;
                    let c = (uniform(&mut rng, 0.0, 16.0) as i32) as f64 * 0.25;
                    let d = (uniform(&mut rng, 0.0, 16.0) as i32) as f64 * 0.25;
                    [a.min(b), a.max(b) + 0.25, c.min(d), c.max(d) + 0.25]
                })
                .map(|[a, b, c, d]| [a, b.min(4.0), c, d.min(4.0)])
                .filter(|r| r[0] < r[1] && r[2] < r[3])
                .collect();
            let l = rect_layout(&rects);
            let mut grid = Vec::new();
            for i in 0..=32 {
                for j in 0..=32 {
                    let p = [i as f64 * 0.125, j as f64 * 0.125];
                    grid.push(boundary_label(&l, p, 0.0));
                }
            }
            grid.sort_unstable();
            grid.dedup();
            assert_eq!(realisable_labels(&l), grid, "case {case}: {rects:?}");
        }
    }

    /// Random convex polygons (triangles and quadrilaterals): dense-grid labels are all found, and
    /// each label found is witnessed (checked by the face/edge/vertex construction itself).
    #[test]
    fn random_polygons_contain_every_grid_label() {
        let mut rng = seeded_rng(7, 0);
        for case in 0..15 {
            let mut regions = Vec::new();
            while regions.len() < 4 {
                let c = [uniform(&mut rng, 0.8, 3.2), uniform(&mut rng, 0.8, 3.2)];
                let k = 3 + regions.len() % 2;
                let rad = uniform(&mut rng, 0.3, 0.8);
                let phase = uniform(&mut rng, 0.0, 6.0);
                let pts: Vec<Point> = (0..k)
                    .map(|j| {
                        let a = phase + j as f64 * std::f64::consts::TAU / k as f64;
                        [c[0] + rad * a.cos(), c[1] + rad * a.sin()]
                    })
                    .collect();
                let name = format!("p{}", regions.len());
                regions.push(Region::new(name, None, Shape::Polygon(pts)).unwrap());
            }
            let l =
                Layout::new(Workspace::new(0.0, 4.0, 0.0, 4.0).unwrap(), regions, true).unwrap();
            let exact = realisable_labels(&l);
            let m = 400;
            for i in 0..m {
                for j in 0..m {
                    let p = [
                        4.0 * (i as f64 + 0.5) / m as f64,
                        4.0 * (j as f64 + 0.5) / m as f64,
                    ];
                    let lab = l.label(p, LabelRule::Exact, 0.0);
                    assert!(
                        exact.binary_search(&lab).is_ok(),
                        "case {case}: grid label {lab:#b} missing"
                    );
                }
            }
        }
    }
}
