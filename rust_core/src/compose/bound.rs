//! Lower bounds on the number of estimated sets a strategy still needs before acceptance: the
//! admissible heuristic of [`super::search_best`].
//!
//! An edge leg ends when its whole set lies in the edge's checked guard; when every term of that
//! guard names a region positively, the set must then lie inside those regions (in the composer's
//! point-robot layout, [`super::labels`]). No position moves faster than `v` per step, with
//! `v = τ·u1_max + √2·V` (the unicycle step with `|sinc| ≤ 1`, plus the noise in both position
//! coordinates) and, in `step` mode, plus the position padding `ε / s_p` (fresh samples are
//! drawn from the padded set at every step). So a leg from a set at distance `d` from a required
//! region needs at least `⌈d / v⌉` sets (and every leg at least one), and the chain of the
//! remaining legs along the cheapest path of the DFA bounds the rest. These bounds never exceed
//! the true count, so best-first search with them still returns the optimum.

use crate::geometry::relation::convex_distance;
use crate::geometry::Point;

/// Per-edge data of the bound: the edges' endpoints, the regions each edge's set must end inside,
/// and the region polygons.
#[derive(Debug, Clone)]
pub struct SetBound {
    edges: Vec<(usize, usize)>,
    need: Vec<Vec<usize>>,
    regions: Vec<Vec<Point>>,
    accepting: Vec<bool>,
    speed: f64,
    /// `after[e]`: the fewest sets needed after edge `e` (its target to acceptance).
    after: Vec<usize>,
}

impl SetBound {
    /// The bound for `edges` (`(source, target)` per edge) whose checked guards need the regions
    /// `need[e]` (indices into `regions`, counter-clockwise polygons) at their last step, with the
    /// per-step speed bound `speed > 0`.
    pub fn new(
        edges: Vec<(usize, usize)>,
        need: Vec<Vec<usize>>,
        regions: Vec<Vec<Point>>,
        accepting: Vec<bool>,
        speed: f64,
    ) -> Self {
        let mut b = Self {
            after: vec![usize::MAX; edges.len()],
            edges,
            need,
            regions,
            accepting,
            speed,
        };
        // Bellman-Ford on the edge graph: after[e] = min over e' out of target(e) of
        // between(e, e') + after[e'], 0 at an accepting target; weights ≥ 1, no negative cycles.
        for (e, &(_, t)) in b.edges.iter().enumerate() {
            if b.accepting.get(t).copied().unwrap_or(false) {
                b.after[e] = 0;
            }
        }
        for _ in 0..b.edges.len() {
            let mut changed = false;
            for e in 0..b.edges.len() {
                if b.after[e] == 0 {
                    continue;
                }
                let t = b.edges[e].1;
                let best = (0..b.edges.len())
                    .filter(|&n| b.edges[n].0 == t && b.after[n] != usize::MAX)
                    .map(|n| b.between(e, n).saturating_add(b.after[n]))
                    .min()
                    .unwrap_or(usize::MAX);
                if best < b.after[e] {
                    b.after[e] = best;
                    changed = true;
                }
            }
            if !changed {
                break;
            }
        }
        b
    }

    fn steps(&self, d: f64) -> usize {
        if d.is_finite() && d > 0.0 {
            ((d / self.speed).ceil() as usize).max(1)
        } else {
            1
        }
    }

    /// Sets needed by edge `next` from a set inside the regions edge `prev` needs.
    fn between(&self, prev: usize, next: usize) -> usize {
        let d = self.need[next]
            .iter()
            .flat_map(|&b| {
                self.need[prev]
                    .iter()
                    .map(move |&a| convex_distance(&self.regions[a], &self.regions[b]))
            })
            .filter(|d| d.is_finite())
            .fold(0.0, f64::max);
        self.steps(d)
    }

    /// Sets needed by edge `e` from a set whose projection is `polygon` padded by `padding`.
    pub fn from_set(&self, e: usize, polygon: &[Point], padding: f64) -> usize {
        let d = self.need[e]
            .iter()
            .map(|&r| convex_distance(polygon, &self.regions[r]) - padding)
            .filter(|d| d.is_finite())
            .fold(0.0, f64::max);
        self.steps(d)
    }

    /// The fewest sets from a set (projection `polygon` ⊕ disc `padding`) in DFA state `q` to
    /// acceptance: 0 when `q` accepts; `usize::MAX` when no edge leads there.
    pub fn remaining(&self, q: usize, polygon: &[Point], padding: f64) -> usize {
        if self.accepting.get(q).copied().unwrap_or(false) {
            return 0;
        }
        (0..self.edges.len())
            .filter(|&e| self.edges[e].0 == q && self.after[e] != usize::MAX)
            .map(|e| {
                self.from_set(e, polygon, padding)
                    .saturating_add(self.after[e])
            })
            .min()
            .unwrap_or(usize::MAX)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn square(x: f64, y: f64) -> Vec<Point> {
        vec![[x, y], [x + 1.0, y], [x + 1.0, y + 1.0], [x, y + 1.0]]
    }

    #[test]
    fn chains_the_distances_along_the_cheapest_path() {
        // q0 -A-> q1 -B-> q2 (accepting), and a costly detour q0 -C-> q1.
        let regions = vec![square(2.0, 0.0), square(6.0, 0.0), square(0.0, 20.0)];
        let edges = vec![(0, 1), (1, 2), (0, 1)];
        let need = vec![vec![0], vec![1], vec![2]];
        let b = SetBound::new(edges, need, regions, vec![false, false, true], 0.5);
        // A to B: 3 m at 0.5 m per step.
        assert_eq!(b.after, vec![6, 0, 40]);
        // From a point at the origin: 2 m to A (4 sets), then 6.
        assert_eq!(b.remaining(0, &[[0.0, 0.0]], 0.0), 10);
        // Padding brings the set closer; overlap needs at least one set.
        assert_eq!(b.remaining(0, &[[0.0, 0.0]], 1.0), 8);
        assert_eq!(b.remaining(1, &square(6.0, 0.0), 0.0), 1);
        assert_eq!(b.remaining(2, &[[0.0, 0.0]], 0.0), 0);
    }

    #[test]
    fn an_edge_without_a_required_region_costs_one_set() {
        let b = SetBound::new(vec![(0, 1)], vec![vec![]], vec![], vec![false, true], 0.2);
        assert_eq!(b.remaining(0, &[[9.0, 9.0]], 0.0), 1);
        // A state with no way to acceptance.
        assert_eq!(b.remaining(5, &[[0.0, 0.0]], 0.0), usize::MAX);
    }
}
