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
use crate::geometry::{ConvexPolygon, Layout, Point, SetRelation};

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

/// The exact answer for one region: inside the region shrunk by `radius`, disjoint from it
/// inflated by `radius`, or undetermined.
fn region_answer(pts: &[Point], pad: f64, poly: &ConvexPolygon, radius: f64) -> RegionAnswer {
    if relation(pts, pad, poly, -radius) == SetRelation::Inside {
        RegionAnswer::Inside
    } else if relation(pts, pad, poly, radius) == SetRelation::Outside {
        RegionAnswer::Disjoint
    } else {
        RegionAnswer::Undetermined
    }
}

/// Classifies the projected set against every region and the workspace.
pub fn check_set(layout: &Layout, radius: f64, set: &Projection) -> SetChecks {
    let (pts, pad) = (&set.polygon, set.padding);
    let answers = layout
        .regions()
        .iter()
        .map(|region| region_answer(pts, pad, region.polygon(), radius))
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

/// As [`check_set`] without the clearances (left empty), for callers that check many small
/// sets (the proof engine's pieces): a region whose bounding box, inflated by `radius`, is
/// disjoint from the set's padded bounding box is [`RegionAnswer::Disjoint`] without the exact
/// test (the inflated region lies in its inflated box); every other region gets the exact
/// answers of [`check_set`].
pub fn check_answers(layout: &Layout, radius: f64, set: &Projection) -> SetChecks {
    let (pts, pad) = (&set.polygon, set.padding);
    let mut sb = [
        f64::INFINITY,
        f64::NEG_INFINITY,
        f64::INFINITY,
        f64::NEG_INFINITY,
    ];
    for p in pts {
        sb = [
            sb[0].min(p[0]),
            sb[1].max(p[0]),
            sb[2].min(p[1]),
            sb[3].max(p[1]),
        ];
    }
    let answers = layout
        .regions()
        .iter()
        .map(|region| {
            let poly = region.polygon();
            let rb = poly.bounding_box();
            let m = radius.max(0.0) + pad;
            let apart =
                sb[0] - m > rb[1] || rb[0] > sb[1] + m || sb[2] - m > rb[3] || rb[2] > sb[3] + m;
            if apart {
                RegionAnswer::Disjoint
            } else {
                region_answer(pts, pad, poly, radius)
            }
        })
        .collect();
    let in_workspace = layout
        .outside_is_collision()
        .then(|| relation(pts, pad, layout.workspace().polygon(), -radius) == SetRelation::Inside);
    SetChecks {
        answers,
        clearances: vec![],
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scenario::Scenario;

    /// The bounding-box shortcut never changes an answer.
    #[test]
    fn answers_agree_with_the_full_check() {
        let sc = Scenario::builtin("paper").unwrap();
        let layout = sc.layout();
        let mut differing = 0;
        for i in 0..40 {
            for j in 0..40 {
                let (x, y) = (0.05 + 0.125 * i as f64, 0.05 + 0.125 * j as f64);
                let w = 0.02 + 0.01 * ((i * j) % 7) as f64;
                let set = Projection {
                    polygon: vec![[x, y], [x + w, y], [x + w, y + w], [x, y + w]],
                    padding: 0.01,
                };
                for r in [0.0, 0.1] {
                    let (a, b) = (check_answers(layout, r, &set), check_set(layout, r, &set));
                    assert_eq!(a.answers, b.answers, "({x}, {y}) w {w} r {r}");
                    assert_eq!(a.in_workspace, b.in_workspace);
                    differing += (a.clearances != b.clearances) as usize;
                }
            }
        }
        assert!(differing > 0, "clearances are left out");
    }
}
