//! The fixed diagonal state scaling applied before hulls and padding.
//!
//! Metres and radians do not mix in a Euclidean ball: the engine computes hulls, the padding
//! B(ε) and the probability bounds in scaled coordinates `z = S x` with
//! `S = diag(position, position, heading)`. The theorem then holds in the scaled coordinates
//! (a linear change of variables preserves uniform sampling and convexity). Both position
//! coordinates share one factor so the projection of the padded set to the position plane is a
//! polygon padded by a *disc* of radius `ε / position`.

use std::borrow::Cow;

use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use super::error::ReachError;
use crate::dynamics::State;

/// `S = diag(position, position, heading)`; the identity by default.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Scaling {
    /// Factor of both position coordinates (> 0).
    pub position: f64,
    /// Factor of the heading (> 0).
    pub heading: f64,
}

impl Default for Scaling {
    fn default() -> Self {
        Self {
            position: 1.0,
            heading: 1.0,
        }
    }
}

impl Scaling {
    /// Checks both factors are finite and positive.
    pub fn validate(&self) -> Result<(), ReachError> {
        for (field, v) in [
            ("scaling.position", self.position),
            ("scaling.heading", self.heading),
        ] {
            if !(v.is_finite() && v > 0.0) {
                return Err(ReachError::param(field, "finite and > 0", v));
            }
        }
        Ok(())
    }

    /// The diagonal `(s_pos, s_pos, s_heading)`.
    pub fn diag(&self) -> [f64; 3] {
        [self.position, self.position, self.heading]
    }

    /// `S x`.
    #[inline]
    pub fn to_scaled(&self, x: State) -> [f64; 3] {
        [
            x[0] * self.position,
            x[1] * self.position,
            x[2] * self.heading,
        ]
    }

    /// `S x` of every point (in parallel), borrowed when `S` is the identity (`x · 1 = x`
    /// exactly, so nothing is copied: the hull stage of every step scales all samples).
    pub fn scaled_points<'a>(&self, x: &'a [State]) -> Cow<'a, [[f64; 3]]> {
        if self.position == 1.0 && self.heading == 1.0 {
            Cow::Borrowed(x)
        } else {
            Cow::Owned(x.par_iter().map(|p| self.to_scaled(*p)).collect())
        }
    }

    /// `S⁻¹ z`.
    #[inline]
    pub fn to_physical(&self, z: [f64; 3]) -> State {
        [
            z[0] / self.position,
            z[1] / self.position,
            z[2] / self.heading,
        ]
    }

    /// `|det S|`: volumes scale by this factor.
    pub fn det(&self) -> f64 {
        self.position * self.position * self.heading
    }

    /// `max(s) / min(s)`, the condition number of `S`.
    pub fn condition(&self) -> f64 {
        self.position.max(self.heading) / self.position.min(self.heading)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn round_trip_and_validation() {
        let s = Scaling {
            position: 2.0,
            heading: 0.25,
        };
        let x = [1.5, -0.5, 4.0];
        assert_eq!(s.to_scaled(x), [3.0, -1.0, 1.0]);
        let pts = [x, [-0.0, 2.0, f64::MAX]];
        assert_eq!(
            *s.scaled_points(&pts),
            [s.to_scaled(pts[0]), s.to_scaled(pts[1])]
        );
        let id = Scaling::default().scaled_points(&pts);
        assert!(matches!(id, Cow::Borrowed(_)));
        assert_eq!(*id, pts.map(|p| Scaling::default().to_scaled(p)));
        assert_eq!(s.to_physical(s.to_scaled(x)), x);
        assert_eq!(s.det(), 1.0);
        assert_eq!(s.condition(), 8.0);
        assert!(s.validate().is_ok());
        let bad = Scaling {
            position: 0.0,
            heading: 1.0,
        };
        assert!(matches!(
            bad.validate(),
            Err(ReachError::InvalidParam {
                field: "scaling.position",
                ..
            })
        ));
    }
}
