//! The sets the engine propagates: an axis-aligned box of states (the initial sets) and an
//! ε-padded hull `H ⊕ B(ε)` in scaled coordinates (every estimated reachable set R̄_t).

use super::error::ReachError;
use super::hull::Hull;
use super::scaling::Scaling;
use super::vec3::V3;
use crate::dynamics::State;

/// An axis-aligned box of states `[lower, upper]` (physical coordinates), full-dimensional.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BoxSet {
    lower: State,
    upper: State,
}

impl BoxSet {
    /// The box `[lower, upper]`; every coordinate must be finite with `lower < upper`.
    pub fn new(lower: State, upper: State) -> Result<Self, ReachError> {
        let ok =
            (0..3).all(|i| lower[i].is_finite() && upper[i].is_finite() && lower[i] < upper[i]);
        if ok {
            Ok(Self { lower, upper })
        } else {
            Err(ReachError::InvalidBox { lower, upper })
        }
    }

    /// Lower corner.
    pub fn lower(&self) -> State {
        self.lower
    }

    /// Upper corner.
    pub fn upper(&self) -> State {
        self.upper
    }

    /// Whether `x` is in the (closed) box.
    pub fn contains(&self, x: State) -> bool {
        (0..3).all(|i| x[i] >= self.lower[i] && x[i] <= self.upper[i])
    }

    /// Side lengths in scaled coordinates.
    pub fn scaled_sides(&self, s: &Scaling) -> V3 {
        let d = s.diag();
        [
            (self.upper[0] - self.lower[0]) * d[0],
            (self.upper[1] - self.lower[1]) * d[1],
            (self.upper[2] - self.lower[2]) * d[2],
        ]
    }

    /// The 8 corners (physical).
    pub fn corners(&self) -> [State; 8] {
        std::array::from_fn(|k| {
            [
                if k & 1 == 1 {
                    self.upper[0]
                } else {
                    self.lower[0]
                },
                if k & 2 == 2 {
                    self.upper[1]
                } else {
                    self.lower[1]
                },
                if k & 4 == 4 {
                    self.upper[2]
                } else {
                    self.lower[2]
                },
            ]
        })
    }
}

/// `H ⊕ B(ε)` in scaled coordinates, with the scaling that maps states to those coordinates.
/// Membership uses the radius `ε + slack` ([`PaddedHull::radius`]), so the set contains every
/// sample the hull was computed from even where quickhull rounded.
#[derive(Debug, Clone)]
pub struct PaddedHull {
    hull: Hull,
    eps: f64,
    scaling: Scaling,
}

impl PaddedHull {
    /// `hull ⊕ B(eps)`; `eps` must be finite and positive.
    pub fn new(hull: Hull, eps: f64, scaling: Scaling) -> Result<Self, ReachError> {
        if !(eps.is_finite() && eps > 0.0) {
            return Err(ReachError::param("epsilon", "finite and > 0", eps));
        }
        scaling.validate()?;
        Ok(Self { hull, eps, scaling })
    }

    /// The hull (scaled coordinates).
    pub fn hull(&self) -> &Hull {
        &self.hull
    }

    /// The padding ε (scaled coordinates).
    pub fn epsilon(&self) -> f64 {
        self.eps
    }

    /// The effective padding radius `ε + slack`.
    pub fn radius(&self) -> f64 {
        self.eps + self.hull.slack()
    }

    /// The scaling.
    pub fn scaling(&self) -> Scaling {
        self.scaling
    }

    /// Whether the state `x` (physical) is in the padded set (exact distance test).
    pub fn contains(&self, x: State) -> bool {
        self.hull.within(self.scaling.to_scaled(x), self.radius())
    }

    /// Volume in scaled coordinates (Steiner's formula, exact for the polytope).
    pub fn scaled_volume(&self) -> f64 {
        self.hull.steiner().padded_volume(self.radius())
    }

    /// The signed distance of `x` (physical) to the padded set in scaled coordinates: the
    /// distance outside (> 0) or minus the distance to the boundary inside (exact outside the
    /// hull; inside the hull `max_f (n_f·z − b_f) − radius`, its exact depth). Convex in `x`, so
    /// over a box of `x` its maximum is at a corner.
    pub fn signed_distance(&self, x: State) -> f64 {
        let z = self.scaling.to_scaled(x);
        let v = self.hull.max_violation(z);
        if v <= 0.0 {
            v - self.radius()
        } else {
            self.hull.distance(z) - self.radius()
        }
    }

    /// The hull vertices in physical coordinates.
    pub fn physical_vertices(&self) -> Vec<State> {
        self.hull
            .vertices()
            .iter()
            .map(|z| self.scaling.to_physical(*z))
            .collect()
    }
}

/// A set of states: the input of a transition or an estimated reachable set.
#[derive(Debug, Clone)]
pub enum ReachSet {
    /// An axis-aligned box (physical coordinates).
    Box(BoxSet),
    /// An ε-padded hull (scaled coordinates).
    Padded(PaddedHull),
}

impl ReachSet {
    /// Whether the state `x` (physical) is in the set.
    pub fn contains(&self, x: State) -> bool {
        match self {
            Self::Box(b) => b.contains(x),
            Self::Padded(p) => p.contains(x),
        }
    }

    /// Volume in the coordinates scaled by `s` (for a padded hull, its own scaling is used and
    /// must equal `s` for the figure to mean the same thing).
    pub fn scaled_volume(&self, s: &Scaling) -> f64 {
        match self {
            Self::Box(b) => b.scaled_sides(s).iter().product(),
            Self::Padded(p) => p.scaled_volume(),
        }
    }

    /// The points whose convex hull, padded by [`ReachSet::position_padding`] in the position
    /// plane, is the set's projection: box corners, or hull vertices (physical coordinates).
    pub fn outline_points(&self) -> Vec<State> {
        match self {
            Self::Box(b) => b.corners().to_vec(),
            Self::Padded(p) => p.physical_vertices(),
        }
    }

    /// The smallest and largest heading of a state in the set (physical radians): the outline's
    /// range, widened by the padding radius over `s_heading` for a padded hull.
    pub fn heading_range(&self) -> (f64, f64) {
        let pad = match self {
            Self::Box(_) => 0.0,
            Self::Padded(p) => p.radius() / p.scaling().heading,
        };
        let (lo, hi) = self
            .outline_points()
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), x| {
                (lo.min(x[2]), hi.max(x[2]))
            });
        (lo - pad, hi + pad)
    }

    /// The radius of the disc the projected outline is padded by: 0 for a box, `(ε + slack) /
    /// s_pos` for a padded hull (projection of `H ⊕ B(ε)` = projection of `H` ⊕ disc).
    pub fn position_padding(&self) -> f64 {
        match self {
            Self::Box(_) => 0.0,
            Self::Padded(p) => p.radius() / p.scaling().position,
        }
    }
}
