//! The noise of a validation rollout ([`NoiseKind`]): the model allows any `ν` with `|ν_i| ≤ V`
//! at every step, and i.i.d. uniform noise (what the reachability samples see) is only one such
//! process. The others probe the worst case:
//!
//! * `corners`: every component at `±V`, one corner drawn per rollout and held;
//! * `switching`: piecewise-constant corners, a new random corner at one random switch time per
//!   rollout (uniform over the strategy's steps);
//! * `adversarial`: per rollout and step, the corner of the noise box that pushes the state
//!   farthest outside (or least inside) its certified sets. One step ahead, the next state is
//!   `g(x, u) + ν` and the signed distance to a convex set is convex in `ν`, so its maximum over
//!   the box is attained at one of the eight corners: the greedy search over the corners is the
//!   exact one-step maximiser, and face or interior points can never do better. A one-step
//!   adversary is myopic, though, so the adversary plans each robot's noise through the whole
//!   leg ([`super::rollout_adversary`]: a receding-horizon corner plan, improved by coordinate
//!   sweeps over blocks of steps).
//!   It is a heuristic lower bound on the worst case, not the worst case.

use rand::RngExt;
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

use super::ComposeError;
use crate::dynamics::noise::{seeded_rng, uniform};
use crate::dynamics::State;

/// The noise process of a validation rollout (see the module docs).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum NoiseKind {
    /// No noise.
    None,
    /// Every component uniform in `[−V, V]`, independently at every step.
    #[default]
    Iid,
    /// One corner of the box per rollout, held.
    Corners,
    /// Piecewise-constant corners with one random switch time per rollout.
    Switching,
    /// At every step the corner pushing the next state farthest outside its certified set.
    Adversarial,
}

impl NoiseKind {
    /// Every kind, in the order of the docs.
    pub const ALL: [NoiseKind; 5] = [
        Self::None,
        Self::Iid,
        Self::Corners,
        Self::Switching,
        Self::Adversarial,
    ];

    /// The kind's name.
    pub fn as_str(self) -> &'static str {
        match self {
            Self::None => "none",
            Self::Iid => "iid",
            Self::Corners => "corners",
            Self::Switching => "switching",
            Self::Adversarial => "adversarial",
        }
    }

    /// Parses a name of [`NoiseKind::ALL`].
    pub fn parse(name: &str) -> Result<Self, ComposeError> {
        Self::ALL
            .into_iter()
            .find(|k| k.as_str() == name)
            .ok_or_else(|| {
                ComposeError::param(
                    "noise",
                    "one of none, iid, corners, switching, adversarial",
                    format!("{name:?}"),
                )
            })
    }
}

impl std::fmt::Display for NoiseKind {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.as_str())
    }
}

/// The eight corners of `[−V, V]³`.
pub fn corners(v: f64) -> [State; 8] {
    std::array::from_fn(|k| {
        let s = |bit: usize| if k >> bit & 1 == 1 { v } else { -v };
        [s(0), s(1), s(2)]
    })
}

/// One robot's noise process (all but the adversary, which needs the dynamics and the set).
#[derive(Debug, Clone)]
pub struct RobotNoise {
    kind: NoiseKind,
    bound: f64,
    rng: ChaCha8Rng,
    corner: State,
    after: State,
    switch_at: usize,
}

impl RobotNoise {
    /// Robot `robot`'s process of kind `kind`, bound `bound`, over `steps` steps, from
    /// `(seed, stream)`.
    pub fn new(kind: NoiseKind, bound: f64, steps: usize, seed: u64, stream: u64) -> Self {
        let mut rng = seeded_rng(seed, stream);
        let cs = corners(bound);
        let pick = |rng: &mut ChaCha8Rng| cs[rng.random_range(0..8usize)];
        let (corner, after, switch_at) = match kind {
            NoiseKind::Corners => (pick(&mut rng), [0.0; 3], usize::MAX),
            NoiseKind::Switching => {
                let a = pick(&mut rng);
                let b = pick(&mut rng);
                (a, b, rng.random_range(1..=steps.max(1)))
            }
            _ => ([0.0; 3], [0.0; 3], usize::MAX),
        };
        Self {
            kind,
            bound,
            rng,
            corner,
            after,
            switch_at,
        }
    }

    /// The noise of step `t` (1-based) for every kind but the adversary (zero for it).
    #[inline]
    pub fn at(&mut self, t: usize) -> State {
        let v = self.bound;
        match self.kind {
            NoiseKind::None | NoiseKind::Adversarial => [0.0; 3],
            NoiseKind::Iid if v == 0.0 => [0.0; 3],
            NoiseKind::Iid => [
                uniform(&mut self.rng, -v, v),
                uniform(&mut self.rng, -v, v),
                uniform(&mut self.rng, -v, v),
            ],
            NoiseKind::Corners => self.corner,
            NoiseKind::Switching if t < self.switch_at => self.corner,
            NoiseKind::Switching => self.after,
        }
    }
}

/// The adversary's choice: among `candidates`, the noise whose next state `next(ν)` has the
/// largest `score` (the signed distance to the certified set); the first on ties.
#[inline]
pub fn worst(
    candidates: &[State],
    next: impl Fn(State) -> State,
    score: impl Fn(State) -> f64,
) -> State {
    let mut best = (f64::NEG_INFINITY, [0.0; 3]);
    for &c in candidates {
        let s = score(next(c));
        if s > best.0 {
            best = (s, c);
        }
    }
    best.1
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn kinds_parse_and_name_the_allowed_values() {
        for k in NoiseKind::ALL {
            assert_eq!(NoiseKind::parse(k.as_str()).unwrap(), k);
        }
        let e = NoiseKind::parse("bogus").unwrap_err().to_string();
        assert!(e.contains("iid, corners, switching, adversarial") && e.contains("bogus"));
    }

    #[test]
    fn processes_stay_in_the_box_and_have_their_shape() {
        let v = 0.002;
        for k in NoiseKind::ALL {
            let mut n = RobotNoise::new(k, v, 40, 3, 1);
            let seq: Vec<State> = (1..=40).map(|t| n.at(t)).collect();
            assert!(seq.iter().flatten().all(|c| c.abs() <= v));
            let distinct = {
                let mut s: Vec<[u64; 3]> = seq.iter().map(|x| x.map(f64::to_bits)).collect();
                s.sort_unstable();
                s.dedup();
                s.len()
            };
            match k {
                NoiseKind::None | NoiseKind::Adversarial => assert_eq!(distinct, 1),
                NoiseKind::Iid => assert_eq!(distinct, 40),
                NoiseKind::Corners => {
                    assert_eq!(distinct, 1);
                    assert!(seq[0].iter().all(|c| c.abs() == v));
                }
                NoiseKind::Switching => {
                    assert!(distinct <= 2 && seq.iter().flatten().all(|c| c.abs() == v));
                }
            }
        }
    }

    #[test]
    fn the_adversary_picks_the_farthest_corner() {
        // Distance from the origin: the corner (+,+,+) added to (1, 1, 1) is farthest.
        let cs = corners(0.5);
        let w = worst(
            &cs,
            |n| [1.0 + n[0], 1.0 + n[1], 1.0 + n[2]],
            |x| x.iter().map(|c| c * c).sum::<f64>(),
        );
        assert_eq!(w, [0.5, 0.5, 0.5]);
    }
}
