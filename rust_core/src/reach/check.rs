//! Exact three-valued checks of a set against the scenario's regions, and the guard test.
//!
//! For region `j` (a convex polygon) and the projected set `P ⊕ disc(ρ)` ([`super::project`]):
//! *inside* iff it lies in region `j` shrunk by the robot radius `r`, *disjoint* iff it misses
//! region `j` inflated by `r`, otherwise *undetermined*. Both tests are
//! [`crate::geometry::relation::relation`] (exact: vertex signed distances and polygon
//! distances, no sampling). When the layout makes leaving the workspace a collision, the set must
//! lie in the workspace shrunk by `r`; if that cannot be shown no guard holds on the set.

use super::guard::{evaluate, Guard, GuardOutcome, RegionAnswer};
use super::project::Projection;
use crate::geometry::relation::{clearance, relation};
use crate::geometry::{Layout, SetRelation};

/// The answers for one set.
#[derive(Debug, Clone, PartialEq)]
pub struct SetChecks {
    /// One answer per region, in layout order.
    pub answers: Vec<RegionAnswer>,
    /// Per region, in layout order: the distance by which the padded set misses the region
    /// inflated by the robot radius ([`clearance`]; `≤ 0` when they meet). Positive when the
    /// answer is [`RegionAnswer::Disjoint`] (the same distance decides both, up to the rounding
    /// of one subtraction at the boundary).
    pub clearances: Vec<f64>,
    /// Whether the set lies in the workspace shrunk by the radius; `None` when leaving the
    /// workspace is not a collision (not checked).
    pub in_workspace: Option<bool>,
}

/// Classifies the projected set against every region and the workspace.
pub fn check_set(layout: &Layout, radius: f64, set: &Projection) -> SetChecks {
    let (pts, pad) = (&set.polygon, set.padding);
    let answers = layout
        .regions()
        .iter()
        .map(|region| {
            let poly = region.polygon();
            if relation(pts, pad, poly, -radius) == SetRelation::Inside {
                RegionAnswer::Inside
            } else if relation(pts, pad, poly, radius) == SetRelation::Outside {
                RegionAnswer::Disjoint
            } else {
                RegionAnswer::Undetermined
            }
        })
        .collect();
    let clearances = layout
        .regions()
        .iter()
        .map(|region| clearance(pts, pad, region.polygon(), radius))
        .collect();
    let in_workspace = layout
        .outside_is_collision()
        .then(|| relation(pts, pad, layout.workspace().polygon(), -radius) == SetRelation::Inside);
    SetChecks {
        answers,
        clearances,
        in_workspace,
    }
}

/// The outcome of a guard on a checked set.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum GuardCheck {
    /// The guard holds on the whole set.
    Holds,
    /// The set may leave the workspace (a collision in this layout).
    LeavesWorkspace,
    /// The guard fails (or could not be decided) on the set.
    Fails(GuardOutcome),
}

impl GuardCheck {
    /// Whether the guard holds.
    pub fn holds(&self) -> bool {
        matches!(self, Self::Holds)
    }
}

/// Whether `guard` holds on a set with these checks.
pub fn guard_on_set(guard: &dyn Guard, checks: &SetChecks) -> GuardCheck {
    if checks.in_workspace == Some(false) {
        return GuardCheck::LeavesWorkspace;
    }
    match evaluate(guard, &checks.answers) {
        GuardOutcome::Holds => GuardCheck::Holds,
        other => GuardCheck::Fails(other),
    }
}
