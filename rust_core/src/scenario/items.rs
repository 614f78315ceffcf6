//! The named items of a scenario besides regions: initial sets, tasks and skill references.

use std::path::PathBuf;

use rand_chacha::ChaCha8Rng;

use crate::dynamics::noise::uniform;
use crate::dynamics::State;

/// A box of initial states `lower ≤ x ≤ upper` in `(x1, x2, θ)` (a point when equal).
#[derive(Debug, Clone, PartialEq)]
pub struct InitialSet {
    /// Its name.
    pub name: String,
    /// Lower corner.
    pub lower: State,
    /// Upper corner.
    pub upper: State,
}

impl InitialSet {
    /// One state uniform in the box.
    #[inline]
    pub fn sample_one(&self, rng: &mut ChaCha8Rng) -> State {
        [
            uniform(rng, self.lower[0], self.upper[0]),
            uniform(rng, self.lower[1], self.upper[1]),
            uniform(rng, self.lower[2], self.upper[2]),
        ]
    }

    /// `n` states uniform in the box, from stream 0 of `seed`.
    pub fn sample(&self, n: usize, seed: u64) -> Vec<State> {
        let mut rng = crate::dynamics::noise::seeded_rng(seed, 0);
        (0..n).map(|_| self.sample_one(&mut rng)).collect()
    }

    /// Whether `x` lies in the (closed) box.
    pub fn contains(&self, x: State) -> bool {
        (0..3).all(|i| self.lower[i] <= x[i] && x[i] <= self.upper[i])
    }
}

/// A named co-safe LTL task: its formula text (parsed by the `ltl` module) and initial set.
#[derive(Debug, Clone, PartialEq)]
pub struct Task {
    /// Its name.
    pub name: String,
    /// The formula text, over region names.
    pub formula: String,
    /// The name of its initial set.
    pub init: String,
    /// Free text.
    pub description: String,
}

/// A skill shipped with the scenario: where its weights are and which region it reaches.
#[derive(Debug, Clone, PartialEq)]
pub struct SkillRef {
    /// Its name.
    pub name: String,
    /// The path as written in the file.
    pub path: String,
    /// The path resolved against the scenario file's directory.
    pub resolved: PathBuf,
    /// The region it drives the robot into.
    pub goal: String,
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn samples_fill_the_box_reproducibly() {
        let s = InitialSet {
            name: "a".into(),
            lower: [3.2, 3.2, 4.24],
            upper: [3.3, 3.3, 4.26],
        };
        let xs = s.sample(5000, 1);
        assert_eq!(xs, s.sample(5000, 1));
        assert_ne!(xs, s.sample(5000, 2));
        assert!(xs.iter().all(|x| s.contains(*x)));
        for i in 0..3 {
            let lo = xs.iter().map(|x| x[i]).fold(f64::INFINITY, f64::min);
            let hi = xs.iter().map(|x| x[i]).fold(f64::NEG_INFINITY, f64::max);
            let w = s.upper[i] - s.lower[i];
            assert!(lo - s.lower[i] < 0.01 * w && s.upper[i] - hi < 0.01 * w);
        }
        let point = InitialSet {
            name: "p".into(),
            lower: [1.0, 2.0, 3.0],
            upper: [1.0, 2.0, 3.0],
        };
        assert_eq!(point.sample(2, 0), vec![[1.0, 2.0, 3.0]; 2]);
    }
}
