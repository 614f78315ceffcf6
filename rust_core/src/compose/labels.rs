//! The label semantics the composer verifies against, as a point-robot layout.
//!
//! A trajectory's labels are read *by kind* ([`crate::geometry::Layout::label_by_kind`], the
//! envs' rule): a target `ℓ` holds when the whole robot disc lies in `ℓ` (the position is in `ℓ`
//! shrunk by the radius `r`), an obstacle when the disc touches it (the position is in the
//! obstacle inflated by `r`), a region without kind at the position itself. The engine's
//! three-valued check ([`crate::reach::check_set`]) tests "inside the region shrunk by `r`" and
//! "outside it inflated by `r`" for every region, which is sound for any reading but leaves a
//! band of width `2r` around each target undetermined: a set must then cross that band in one
//! step to go from "not in ℓ" to "in ℓ", which this robot cannot (0.22 m per step versus
//! `2r = 0.2 m` plus the set's width). So the composer hands the engine a point-robot layout
//! (radius 0) whose regions *are* the by-kind label regions:
//!
//! * targets: the region eroded by `r` (exact for convex polygons,
//!   [`crate::geometry::relation::erode`]);
//! * obstacles: the region dilated by the disc, over-approximated by the Minkowski sum with a
//!   regular 32-gon circumscribing the disc (circumradius `r / cos(π/32)`, at most 0.5 % of `r`
//!   larger): "disjoint from the obstacle" stays sound; "inside the obstacle" (used only by a
//!   guard naming an obstacle positively) errs by at most that 0.5 % of `r`;
//! * regions without kind: unchanged; the workspace shrunk by `r` (exact for a box).

use super::ComposeError;
use crate::dynamics::RobotParams;
use crate::geometry::relation::{convex_hull, erode};
use crate::geometry::{Layout, Region, RegionKind, Shape, Workspace};
use crate::scenario::Scenario;

/// Sides of the polygon circumscribing the robot disc.
pub const DISC_SIDES: usize = 32;

/// The point-robot layout and robot (radius 0) equivalent to `scenario`'s by-kind labels.
pub fn verification_layout(scenario: &Scenario) -> Result<(Layout, RobotParams), ComposeError> {
    let layout = scenario.layout();
    let r = scenario.robot().radius;
    let bad = |what: String| ComposeError::Param {
        field: "scenario",
        value: what,
        requirement: "regions and workspace wider than the robot",
    };
    let mut regions = vec![];
    for region in layout.regions() {
        let poly = region.polygon();
        let points = match region.kind() {
            _ if r == 0.0 => poly.vertices().to_vec(),
            Some(RegionKind::Target) => erode(poly, r),
            Some(RegionKind::Obstacle) => {
                let rc = r / (std::f64::consts::PI / DISC_SIDES as f64).cos();
                let mut pts = vec![];
                for v in poly.vertices() {
                    for k in 0..DISC_SIDES {
                        let a = 2.0 * std::f64::consts::PI * k as f64 / DISC_SIDES as f64;
                        pts.push([v[0] + rc * a.cos(), v[1] + rc * a.sin()]);
                    }
                }
                convex_hull(&pts)
            }
            None => poly.vertices().to_vec(),
        };
        let built =
            Region::new(region.name(), region.kind(), Shape::Polygon(points)).map_err(|e| {
                bad(format!(
                    "region {:?} with robot radius {r}: {e}",
                    region.name()
                ))
            })?;
        regions.push(built);
    }
    let [x0, x1, y0, y1] = layout.workspace().bounds();
    let ws = Workspace::new(x0 + r, x1 - r, y0 + r, y1 - r)
        .map_err(|e| bad(format!("workspace with robot radius {r}: {e}")))?;
    let out = Layout::new(ws, regions, layout.outside_is_collision())
        .map_err(|e| bad(format!("layout: {e}")))?;
    let robot = RobotParams {
        radius: 0.0,
        ..*scenario.robot()
    };
    Ok((out, robot))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::dynamics::noise::{seeded_rng, uniform};

    #[test]
    fn point_labels_match_by_kind_labels() {
        let sc = Scenario::builtin("paper").unwrap();
        let (lay, robot) = verification_layout(&sc).unwrap();
        assert_eq!(robot.radius, 0.0);
        let r = sc.robot().radius;
        let mut rng = seeded_rng(5, 0);
        let slack = r * (1.0 / (std::f64::consts::PI / DISC_SIDES as f64).cos() - 1.0) + 1e-9;
        let mut differ = 0;
        for _ in 0..200_000 {
            let p = [uniform(&mut rng, 0.0, 5.0), uniform(&mut rng, 0.0, 5.0)];
            let want = sc.layout().label_by_kind(p, r);
            let got = lay.label(p, crate::geometry::LabelRule::Exact, 0.0);
            if want != got {
                differ += 1;
                // Only obstacles, and only within the polygon's slack of the inflated boundary.
                for (i, reg) in sc.layout().regions().iter().enumerate() {
                    if (want ^ got) >> i & 1 == 1 {
                        assert_eq!(reg.kind(), Some(RegionKind::Obstacle));
                        assert!(got >> i & 1 == 1, "the obstacle is over-approximated");
                        assert!(reg.signed_distance(p) <= r + slack);
                    }
                }
            }
            let inside = sc.layout().workspace().contains(p, -r);
            assert_eq!(lay.workspace().contains(p, 0.0), inside);
        }
        assert!(differ < 200, "{differ}");
    }
}
