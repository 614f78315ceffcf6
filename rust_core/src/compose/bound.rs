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
//!
//! From a computed set the bound also uses the headings (the first leg only: after a region the
//! heading is unknown). Take a supporting half-plane `{q : n·q ≤ c}` of a required region (one per
//! edge of the polygon) and a sample at gap `g = n·p − c > 0`. One step moves the position by
//! `u1·τ·sinc(·)·(cos ψ, sin ψ)` plus noise, with `ψ = θ + τu2/2`, so the progress towards the
//! half-plane is at most `τ·u1_max·|cos(ψ − φ)| + V(|n_x| + |n_y|)` (`φ` the direction of `−n`;
//! the absolute value because `u1` may be negative). After `t` steps a heading that started in
//! `[θ_lo, θ_hi]` lies within `t(τ·u2_max + V)` of it, so `ψ_t` lies within
//! `w_t = t(τ·u2_max + V) + τ·u2_max/2`; the largest `|cos|` over that interval bounds step `t`'s
//! progress. The first `k` whose summed progress reaches the smallest gap of the set is a lower
//! bound for every sample, hence for the leg. (In `step` mode each step may also move a sample
//! by the padding: `ε/s_pos` in position, `ε/s_heading` in heading.)

use crate::geometry::relation::convex_distance;
use crate::geometry::Point;

/// How far one step can move a sample (see the module docs).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Motion {
    /// `τ·u1_max`: the longest step without noise.
    pub step: f64,
    /// `τ·u2_max`: the largest turn of one step without noise.
    pub turn: f64,
    /// `V`: the bound of every noise component.
    pub noise: f64,
    /// Extra movement per step in position and heading (`step` mode: the padding re-applied).
    pub jump: [f64; 2],
}

impl Motion {
    /// The per-step speed bound of a position: `step + √2·V + jump[0]`.
    pub fn speed(&self) -> f64 {
        self.step + std::f64::consts::SQRT_2 * self.noise + self.jump[0]
    }
}

/// A cap on the steps the heading-aware bound counts (reached only by a robot that cannot move).
const MAX_STEPS: usize = 100_000;

/// `max |cos x|` over `x ∈ [lo, hi]`: 1 when the interval holds a multiple of π, else at an end.
fn max_abs_cos(lo: f64, hi: f64) -> f64 {
    let width = hi - lo;
    if width.is_nan() || width >= std::f64::consts::PI {
        return 1.0;
    }
    let k = (lo / std::f64::consts::PI).ceil();
    if k * std::f64::consts::PI <= hi {
        1.0
    } else {
        lo.cos().abs().max(hi.cos().abs())
    }
}

/// Per-edge data of the bound: the edges' endpoints, the regions each edge's set must end inside,
/// and the region polygons.
#[derive(Debug, Clone)]
pub struct SetBound {
    edges: Vec<(usize, usize)>,
    need: Vec<Vec<usize>>,
    regions: Vec<Vec<Point>>,
    accepting: Vec<bool>,
    motion: Motion,
    speed: f64,
    /// `after[e]`: the fewest sets needed after edge `e` (its target to acceptance).
    after: Vec<usize>,
}

impl SetBound {
    /// The bound for `edges` (`(source, target)` per edge) whose checked guards need the regions
    /// `need[e]` (indices into `regions`, counter-clockwise polygons) at their last step, for a
    /// robot moving as `motion` allows (its speed must be > 0).
    pub fn new(
        edges: Vec<(usize, usize)>,
        need: Vec<Vec<usize>>,
        regions: Vec<Vec<Point>>,
        accepting: Vec<bool>,
        motion: Motion,
    ) -> Self {
        let mut b = Self {
            after: vec![usize::MAX; edges.len()],
            edges,
            need,
            regions,
            accepting,
            speed: motion.speed(),
            motion,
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

    /// Sets needed to bring every state of a set (projection `polygon` ⊕ disc `padding`,
    /// headings in `heading`) inside the convex `region`, by the heading-aware argument of the
    /// module docs, over the half-planes of the region's edges.
    fn aligned_steps(
        &self,
        polygon: &[Point],
        padding: f64,
        heading: (f64, f64),
        region: &[Point],
    ) -> usize {
        let m = self.motion;
        let widen = m.turn + m.noise + m.jump[1];
        let k = region.len();
        let mut most = 0;
        for i in 0..k {
            let (a, b) = (region[i], region[(i + 1) % k]);
            let len = (b[0] - a[0]).hypot(b[1] - a[1]);
            if len.is_nan() || len <= 0.0 {
                continue;
            }
            // Outward normal of a counter-clockwise edge.
            let n = [(b[1] - a[1]) / len, -(b[0] - a[0]) / len];
            let c = n[0] * a[0] + n[1] * a[1];
            let gap = polygon
                .iter()
                .map(|v| n[0] * v[0] + n[1] * v[1])
                .fold(f64::INFINITY, f64::min)
                - c
                - padding;
            if !(gap > 0.0 && gap.is_finite()) {
                continue;
            }
            let phi = (-n[1]).atan2(-n[0]);
            let drift = m.noise * (n[0].abs() + n[1].abs()) + m.jump[0];
            let (mut progress, mut t) = (0.0, 0);
            while progress < gap && t < MAX_STEPS {
                let w = t as f64 * widen + 0.5 * m.turn;
                progress += m.step * max_abs_cos(heading.0 - w - phi, heading.1 + w - phi) + drift;
                t += 1;
            }
            most = most.max(t);
        }
        most
    }

    /// Sets needed by edge `e` from a set whose projection is `polygon` padded by `padding` and
    /// whose headings lie in `heading` (`(-∞, ∞)` when unknown).
    pub fn from_set(
        &self,
        e: usize,
        polygon: &[Point],
        padding: f64,
        heading: (f64, f64),
    ) -> usize {
        let d = self.need[e]
            .iter()
            .map(|&r| convex_distance(polygon, &self.regions[r]) - padding)
            .filter(|d| d.is_finite())
            .fold(0.0, f64::max);
        let aligned = self.need[e]
            .iter()
            .map(|&r| self.aligned_steps(polygon, padding, heading, &self.regions[r]))
            .max()
            .unwrap_or(0);
        self.steps(d).max(aligned)
    }

    /// The fewest sets from a set (projection `polygon` ⊕ disc `padding`, headings in `heading`)
    /// in DFA state `q` to acceptance: 0 when `q` accepts; `usize::MAX` when no edge leads there.
    pub fn remaining(
        &self,
        q: usize,
        polygon: &[Point],
        padding: f64,
        heading: (f64, f64),
    ) -> usize {
        if self.accepting.get(q).copied().unwrap_or(false) {
            return 0;
        }
        (0..self.edges.len())
            .filter(|&e| self.edges[e].0 == q && self.after[e] != usize::MAX)
            .map(|e| {
                self.from_set(e, polygon, padding, heading)
                    .saturating_add(self.after[e])
            })
            .min()
            .unwrap_or(usize::MAX)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::dynamics::noise::{seeded_rng, uniform};
    use crate::dynamics::unicycle::step_projected;
    use crate::dynamics::RobotParams;

    const ANY: (f64, f64) = (f64::NEG_INFINITY, f64::INFINITY);

    fn square(x: f64, y: f64) -> Vec<Point> {
        vec![[x, y], [x + 1.0, y], [x + 1.0, y + 1.0], [x, y + 1.0]]
    }

    /// Straight-line motion at `speed` per step, no noise.
    fn straight(speed: f64) -> Motion {
        Motion {
            step: speed,
            turn: std::f64::consts::PI,
            noise: 0.0,
            jump: [0.0; 2],
        }
    }

    #[test]
    fn chains_the_distances_along_the_cheapest_path() {
        // q0 -A-> q1 -B-> q2 (accepting), and a costly detour q0 -C-> q1.
        let regions = vec![square(2.0, 0.0), square(6.0, 0.0), square(0.0, 20.0)];
        let edges = vec![(0, 1), (1, 2), (0, 1)];
        let need = vec![vec![0], vec![1], vec![2]];
        let b = SetBound::new(
            edges,
            need,
            regions,
            vec![false, false, true],
            straight(0.5),
        );
        // A to B: 3 m at 0.5 m per step.
        assert_eq!(b.after, vec![6, 0, 40]);
        // From a point at the origin: 2 m to A (4 sets), then 6.
        assert_eq!(b.remaining(0, &[[0.0, 0.0]], 0.0, ANY), 10);
        // Padding brings the set closer; overlap needs at least one set.
        assert_eq!(b.remaining(0, &[[0.0, 0.0]], 1.0, ANY), 8);
        assert_eq!(b.remaining(1, &square(6.0, 0.0), 0.0, ANY), 1);
        assert_eq!(b.remaining(2, &[[0.0, 0.0]], 0.0, ANY), 0);
    }

    #[test]
    fn an_edge_without_a_required_region_costs_one_set() {
        let b = SetBound::new(
            vec![(0, 1)],
            vec![vec![]],
            vec![],
            vec![false, true],
            straight(0.2),
        );
        assert_eq!(b.remaining(0, &[[9.0, 9.0]], 0.0, ANY), 1);
        // A state with no way to acceptance.
        assert_eq!(b.remaining(5, &[[0.0, 0.0]], 0.0, ANY), usize::MAX);
    }

    #[test]
    fn max_abs_cos_over_intervals() {
        use std::f64::consts::PI;
        assert_eq!(max_abs_cos(-0.1, 0.1), 1.0);
        assert_eq!(max_abs_cos(PI - 0.1, PI + 0.2), 1.0);
        assert_eq!(max_abs_cos(0.0, 10.0), 1.0);
        assert!((max_abs_cos(0.5, 1.0) - 0.5f64.cos()).abs() < 1e-15);
        assert!((max_abs_cos(2.0, 2.5) - 2.5f64.cos().abs()).abs() < 1e-15);
        assert!((max_abs_cos(-2.5, -2.0) - 2.5f64.cos().abs()).abs() < 1e-15);
    }

    /// A robot facing sideways gains little at first: the heading-aware count exceeds the
    /// distance count, and facing the region (or away: it may reverse) it does not.
    #[test]
    fn headings_matter_only_when_misaligned() {
        let m = Motion {
            step: 0.22,
            turn: 0.15,
            noise: 0.0,
            jump: [0.0; 2],
        };
        let b = SetBound::new(
            vec![(0, 1)],
            vec![vec![0]],
            vec![square(2.0, -0.5)],
            vec![false, true],
            m,
        );
        let p = [[0.0, 0.0]];
        let ahead = b.remaining(0, &p, 0.0, (0.0, 0.0));
        assert_eq!(ahead, 10); // 2 m at 0.22 m per step
        assert_eq!(
            b.remaining(0, &p, 0.0, (std::f64::consts::PI, std::f64::consts::PI)),
            10
        );
        let side = b.remaining(0, &p, 0.0, (1.5, 1.6));
        assert!(side >= ahead + 3, "{side}");
        // Unknown headings: the distance count.
        assert_eq!(b.remaining(0, &p, 0.0, ANY), 10);
    }

    /// Admissibility against the dynamics: from random states outside a region, controllers
    /// that steer for it (forwards, backwards, turn-then-drive, random), with the noise always
    /// pushing towards it, never arrive in fewer steps than the bound says.
    #[test]
    fn never_exceeds_the_steps_of_steering_controllers() {
        let robot = RobotParams {
            u1_max: 0.22,
            u2_max: 0.15,
            tau: 1.0,
            noise_bound: 0.002,
            radius: 0.0,
        };
        let m = Motion {
            step: robot.tau * robot.u1_max,
            turn: robot.tau * robot.u2_max,
            noise: robot.noise_bound,
            jump: [0.0; 2],
        };
        let region = vec![[2.0, 2.0], [3.0, 2.2], [2.8, 3.0], [2.1, 2.8]];
        let b = SetBound::new(
            vec![(0, 1)],
            vec![vec![0]],
            vec![region.clone()],
            vec![false, true],
            m,
        );
        let poly = crate::geometry::ConvexPolygon::new(&region).unwrap();
        let centre = [2.5, 2.5];
        let mut rng = seeded_rng(11, 0);
        let v = robot.noise_bound;
        for trial in 0..400 {
            let x0 = [
                uniform(&mut rng, -1.0, 6.0),
                uniform(&mut rng, -1.0, 6.0),
                uniform(&mut rng, -4.0, 4.0),
            ];
            if poly.signed_distance([x0[0], x0[1]]) <= 0.0 {
                continue;
            }
            let bound = b.remaining(0, &[[x0[0], x0[1]]], 0.0, (x0[2], x0[2]));
            for policy in 0..4 {
                let mut x = x0;
                let mut steps = 0;
                while poly.signed_distance([x[0], x[1]]) > 0.0 && steps < 400 {
                    let (dx, dy) = (centre[0] - x[0], centre[1] - x[1]);
                    let err = dy.atan2(dx) - x[2];
                    let (s, c) = err.sin_cos();
                    let u = match policy {
                        0 => [robot.u1_max * c, robot.u2_max * (s * c).signum()],
                        1 => [robot.u1_max * c.signum(), (s / c).atan().clamp(-0.15, 0.15)],
                        2 => [
                            if c > 0.9 { robot.u1_max } else { 0.0 },
                            s.atan2(c).clamp(-0.15, 0.15),
                        ],
                        _ => [
                            uniform(&mut rng, -0.22, 0.22),
                            uniform(&mut rng, -0.15, 0.15),
                        ],
                    };
                    let d = dx.hypot(dy).max(1e-12);
                    let noise = [v * (dx / d).signum(), v * (dy / d).signum(), v * s.signum()];
                    x = step_projected(x, u, noise, &robot);
                    steps += 1;
                }
                if steps < 400 {
                    assert!(
                        steps >= bound,
                        "trial {trial} policy {policy}: {steps} < {bound}"
                    );
                }
            }
        }
    }
}
