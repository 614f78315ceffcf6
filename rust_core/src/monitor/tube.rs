//! The certified tube: the certified sets of a strategy in step order, `sets[k]` certifying the
//! state after `first_step + k` steps, with the exact membership test of the reachability engine
//! and the distance outside a set in the certificate's scaled coordinates.

use super::{check_scaling, MonitorError};
use crate::dynamics::State;
use crate::reach::{BoxSet, ReachSet, Scaling};

/// A departure: the first step at which a state was outside its certified set, and by how much
/// (Euclidean distance to the set in scaled coordinates, > 0).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Alarm {
    /// The step t of the departure.
    pub step: usize,
    /// The distance of the state outside R̄_t (scaled coordinates).
    pub distance: f64,
}

/// The outcome of checking one state against the tube.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Check {
    /// The state lies in its certified set.
    Inside,
    /// The state lies outside its certified set, at this distance (> 0, scaled coordinates).
    Outside(f64),
    /// No certified set for this step (before the first or after the last certified step).
    Unchecked,
}

/// The certified sets of a strategy, in step order. See the module docs.
#[derive(Debug, Clone)]
pub struct CertifiedTube {
    sets: Vec<ReachSet>,
    first_step: usize,
    scaling: Scaling,
}

impl CertifiedTube {
    /// The tube `sets[k]` = R̄_{first_step + k}. Every padded hull must use `scaling` (the
    /// certificate's coordinates); boxes are measured in the same coordinates.
    pub fn new(
        sets: Vec<ReachSet>,
        first_step: usize,
        scaling: Scaling,
    ) -> Result<Self, MonitorError> {
        if sets.is_empty() {
            return Err(MonitorError::Empty);
        }
        check_scaling(&sets, scaling)?;
        Ok(Self {
            sets,
            first_step,
            scaling,
        })
    }

    /// The tube of a strategy: `initial` (R̄_0, e.g. the box X0; `None`: step 0 unchecked), then
    /// each leg's sets R̄_1..R̄_{H_k} in order. A leg starts from the previous leg's last set, so
    /// the global step of leg k's set j is `H_1 + … + H_{k−1} + j`: the sets concatenate.
    pub fn from_legs(
        initial: Option<ReachSet>,
        legs: impl IntoIterator<Item = Vec<ReachSet>>,
        scaling: Scaling,
    ) -> Result<Self, MonitorError> {
        let first_step = if initial.is_some() { 0 } else { 1 };
        let sets: Vec<ReachSet> = initial
            .into_iter()
            .chain(legs.into_iter().flatten())
            .collect();
        Self::new(sets, first_step, scaling)
    }

    /// The sets, in step order.
    pub fn sets(&self) -> &[ReachSet] {
        &self.sets
    }

    /// The first certified step.
    pub fn first_step(&self) -> usize {
        self.first_step
    }

    /// The last certified step (the horizon of the strategy when the tube starts at 0).
    pub fn last_step(&self) -> usize {
        self.first_step + self.sets.len() - 1
    }

    /// The scaling of the certificate's coordinates.
    pub fn scaling(&self) -> Scaling {
        self.scaling
    }

    /// R̄_t, or `None` when step `t` is not certified.
    pub fn set_at(&self, t: usize) -> Option<&ReachSet> {
        t.checked_sub(self.first_step)
            .and_then(|k| self.sets.get(k))
    }

    /// Whether `x` (physical) is in R̄_t by the engine's exact test, or outside at which
    /// distance, or unchecked. `x` must be finite (callers validate).
    pub fn check(&self, t: usize, x: State) -> Check {
        match self.set_at(t) {
            None => Check::Unchecked,
            Some(set) if set.contains(x) => Check::Inside,
            Some(set) => Check::Outside(distance_outside(set, x, self.scaling)),
        }
    }
}

/// The distance of `x` (physical, known to be outside `set`) to `set` in the coordinates scaled
/// by `scaling`; positive whenever [`ReachSet::contains`] is false.
fn distance_outside(set: &ReachSet, x: State, scaling: Scaling) -> f64 {
    match set {
        // `contains` is `dist(S x, H) ≤ ε + slack`, so the difference is > 0 when it is false.
        ReachSet::Padded(p) => p.hull().distance(p.scaling().to_scaled(x)) - p.radius(),
        ReachSet::Box(b) => box_distance(b, x, scaling),
    }
}

/// Euclidean distance from `S x` to the scaled box `S b`, from the physical excess per axis (so
/// it is > 0 exactly when [`BoxSet::contains`] is false) and without underflow in the squares.
fn box_distance(b: &BoxSet, x: State, scaling: Scaling) -> f64 {
    let (lo, hi, d) = (b.lower(), b.upper(), scaling.diag());
    let excess: [f64; 3] = std::array::from_fn(|i| {
        let e = (lo[i] - x[i]).max(x[i] - hi[i]).max(0.0);
        // A positive excess stays positive after the (positive) scaling.
        if e > 0.0 {
            (e * d[i]).max(f64::MIN_POSITIVE)
        } else {
            0.0
        }
    });
    let m = excess[0].max(excess[1]).max(excess[2]);
    if m == 0.0 {
        return 0.0;
    }
    m * excess.iter().map(|e| (e / m) * (e / m)).sum::<f64>().sqrt()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::reach::{Hull, PaddedHull};

    /// The unit cube `[0, 1]³` (scaled coordinates) padded by `eps`.
    pub(crate) fn padded_cube(eps: f64, scaling: Scaling) -> ReachSet {
        let corners: Vec<[f64; 3]> = (0..8)
            .map(|k| [(k & 1) as f64, ((k >> 1) & 1) as f64, ((k >> 2) & 1) as f64])
            .collect();
        let hull = Hull::of_points(&corners).unwrap();
        ReachSet::Padded(PaddedHull::new(hull, eps, scaling).unwrap())
    }

    #[test]
    fn padded_cube_distances_are_the_closed_form() {
        let s = Scaling::default();
        let tube = CertifiedTube::new(vec![padded_cube(0.1, s)], 0, s).unwrap();
        assert_eq!(tube.check(0, [0.5, 0.5, 0.5]), Check::Inside);
        // Within ε of a face, of an edge and of a vertex: inside.
        assert_eq!(tube.check(0, [1.09, 0.5, 0.5]), Check::Inside);
        assert_eq!(tube.check(0, [1.07, 1.07, 0.5]), Check::Inside);
        assert_eq!(tube.check(0, [1.05, 1.05, 1.05]), Check::Inside);
        let cases = [
            ([1.3, 0.5, 0.5], 0.2),
            ([1.1, 1.1, 0.5], 0.02f64.sqrt() - 0.1),
            ([-0.2, -0.2, -0.2], 0.12f64.sqrt() - 0.1),
            ([0.5, 0.5, -1.0], 0.9),
        ];
        for (x, want) in cases {
            match tube.check(0, x) {
                // The hull pads by ε + its slack (≥ 1e-12 × the bounding-box diagonal, see
                // reach::hull), so distances are exact up to that slack.
                Check::Outside(d) => assert!((d - want).abs() < 1e-11, "{x:?}: {d} vs {want}"),
                other => panic!("{x:?}: {other:?}"),
            }
        }
    }

    #[test]
    fn distances_are_in_scaled_coordinates() {
        // Positions scaled by 2, heading by 0.5: the physical cube is [0, ½]² × [0, 2].
        let s = Scaling {
            position: 2.0,
            heading: 0.5,
        };
        let tube = CertifiedTube::new(vec![padded_cube(0.1, s)], 0, s).unwrap();
        assert_eq!(tube.check(0, [0.25, 0.25, 1.9]), Check::Inside);
        // 0.1 beyond the face x1 = ½ physically is 0.2 scaled: 0.1 outside the padding.
        match tube.check(0, [0.6, 0.25, 1.0]) {
            Check::Outside(d) => assert!((d - 0.1).abs() < 1e-11, "{d}"), // up to the hull slack
            other => panic!("{other:?}"),
        }
        // 0.4 above θ = 2 physically is 0.2 scaled.
        match tube.check(0, [0.25, 0.25, 2.4]) {
            Check::Outside(d) => assert!((d - 0.1).abs() < 1e-11, "{d}"), // up to the hull slack
            other => panic!("{other:?}"),
        }
    }

    #[test]
    fn boxes_are_measured_in_the_tube_scaling() {
        let s = Scaling {
            position: 3.0,
            heading: 1.0,
        };
        let b = ReachSet::Box(BoxSet::new([0.0, 0.0, 0.0], [1.0, 1.0, 1.0]).unwrap());
        let tube = CertifiedTube::new(vec![b], 5, s).unwrap();
        assert_eq!(tube.check(5, [1.0, 0.0, 0.5]), Check::Inside);
        match tube.check(5, [1.1, -0.1, 1.5]) {
            Check::Outside(d) => assert!((d - (0.09f64 + 0.09 + 0.25).sqrt()).abs() < 1e-12),
            other => panic!("{other:?}"),
        }
        // A state a hair outside is outside, with a positive distance.
        let hair = 1.0 + f64::EPSILON;
        assert!(matches!(tube.check(5, [hair, 0.5, 0.5]), Check::Outside(d) if d > 0.0));
    }

    #[test]
    fn steps_outside_the_certified_range_are_unchecked() {
        let s = Scaling::default();
        let tube = CertifiedTube::new(vec![padded_cube(0.1, s); 3], 2, s).unwrap();
        assert_eq!((tube.first_step(), tube.last_step()), (2, 4));
        let far = [9.0, 9.0, 9.0];
        assert_eq!(tube.check(1, far), Check::Unchecked);
        assert_eq!(tube.check(5, far), Check::Unchecked);
        assert!(matches!(tube.check(4, far), Check::Outside(_)));
        assert!(tube.set_at(0).is_none() && tube.set_at(2).is_some());
    }

    #[test]
    fn legs_concatenate_after_the_initial_set() {
        let s = Scaling::default();
        let b = ReachSet::Box(BoxSet::new([-1.0; 3], [-0.5; 3]).unwrap());
        let legs = vec![vec![padded_cube(0.1, s); 2], vec![padded_cube(0.2, s); 3]];
        let tube = CertifiedTube::from_legs(Some(b), legs.clone(), s).unwrap();
        assert_eq!((tube.first_step(), tube.last_step()), (0, 5));
        assert!(matches!(tube.set_at(0), Some(ReachSet::Box(_))));
        // Steps 1-2 from the first leg (ε = 0.1), 3-5 from the second (ε = 0.2).
        let x = [1.15, 0.5, 0.5];
        let inside: Vec<bool> = (1..=5).map(|t| tube.check(t, x) == Check::Inside).collect();
        assert_eq!(inside, [false, false, true, true, true]);
        let tail = CertifiedTube::from_legs(None, legs, s).unwrap();
        assert_eq!((tail.first_step(), tail.last_step()), (1, 5));
        assert_eq!(tail.check(0, [9.0; 3]), Check::Unchecked);
    }

    #[test]
    fn construction_errors_name_the_bad_set() {
        let s = Scaling::default();
        assert_eq!(
            CertifiedTube::new(vec![], 0, s).unwrap_err(),
            MonitorError::Empty
        );
        let other = Scaling {
            position: 2.0,
            heading: 1.0,
        };
        let err = CertifiedTube::new(vec![padded_cube(0.1, s), padded_cube(0.1, other)], 0, s)
            .unwrap_err();
        assert!(matches!(
            err,
            MonitorError::ScalingMismatch {
                index: 1,
                got_position,
                ..
            } if got_position == 2.0
        ));
        let bad = Scaling {
            position: -1.0,
            heading: 1.0,
        };
        assert!(matches!(
            CertifiedTube::new(vec![padded_cube(0.1, s)], 0, bad),
            Err(MonitorError::Scaling(_))
        ));
    }
}
