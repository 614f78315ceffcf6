//! The layout of a scenario: the workspace and its named regions, with labelling `L(x)`,
//! collision and uniform sampling of the free workspace.

use rand_chacha::ChaCha8Rng;

use super::label::{Label, LabelRule, MAX_REGIONS};
use super::point::Point;
use super::region::{Region, RegionKind};
use super::workspace::Workspace;
use super::GeometryError;
use crate::dynamics::noise::uniform;

/// Candidates drawn per requested sample before [`Layout::sample_free`] gives up.
const TRIES_PER_SAMPLE: usize = 10_000;

/// Workspace plus regions (at most [`MAX_REGIONS`]) and whether leaving the workspace collides.
#[derive(Debug, Clone, PartialEq)]
pub struct Layout {
    workspace: Workspace,
    regions: Vec<Region>,
    outside_is_collision: bool,
    /// Bounding boxes `[xmin, xmax, ymin, ymax]` of the regions, for quick rejection.
    boxes: Vec<[f64; 4]>,
}

/// Whether `p` lies in the box `b` grown by `margin` on every side (a superset of the region
/// offset by `margin`, so `false` proves the point is outside it).
#[inline]
fn in_box(b: &[f64; 4], p: Point, margin: f64) -> bool {
    p[0] >= b[0] - margin && p[0] <= b[1] + margin && p[1] >= b[2] - margin && p[1] <= b[3] + margin
}

impl Layout {
    /// Assembles a layout (names and containment are validated by the scenario loader).
    pub fn new(
        workspace: Workspace,
        regions: Vec<Region>,
        outside_is_collision: bool,
    ) -> Result<Self, GeometryError> {
        if regions.len() > MAX_REGIONS {
            return Err(GeometryError::TooManyRegions {
                count: regions.len(),
                max: MAX_REGIONS,
            });
        }
        let boxes = regions.iter().map(|r| r.polygon().bounding_box()).collect();
        Ok(Self {
            workspace,
            regions,
            outside_is_collision,
            boxes,
        })
    }

    /// The workspace.
    pub fn workspace(&self) -> &Workspace {
        &self.workspace
    }

    /// The regions, in label-bit order.
    pub fn regions(&self) -> &[Region] {
        &self.regions
    }

    /// Whether being outside the (radius-shrunk) workspace counts as a collision.
    pub fn outside_is_collision(&self) -> bool {
        self.outside_is_collision
    }

    /// Region names in label-bit order.
    pub fn region_names(&self) -> Vec<String> {
        self.regions.iter().map(|r| r.name().to_string()).collect()
    }

    /// The index (label bit) of the region `name`.
    pub fn region_index(&self, name: &str) -> Result<usize, GeometryError> {
        self.regions
            .iter()
            .position(|r| r.name() == name)
            .ok_or_else(|| GeometryError::UnknownRegion {
                name: name.to_string(),
                known: self.region_names(),
            })
    }

    /// The region `name`.
    pub fn region(&self, name: &str) -> Result<&Region, GeometryError> {
        Ok(&self.regions[self.region_index(name)?])
    }

    /// The label with exactly the named regions.
    pub fn mask_of<S: AsRef<str>>(&self, names: &[S]) -> Result<Label, GeometryError> {
        names
            .iter()
            .try_fold(0, |m, n| Ok(m | 1u64 << self.region_index(n.as_ref())?))
    }

    /// The regions of the given kind.
    pub fn kind_mask(&self, kind: RegionKind) -> Label {
        self.regions
            .iter()
            .enumerate()
            .filter(|(_, r)| r.kind() == Some(kind))
            .fold(0, |m, (i, _)| m | 1u64 << i)
    }

    /// Names of the regions in `label`, in layout order.
    pub fn names_of(&self, label: Label) -> Vec<String> {
        super::label::label_indices(label)
            .filter(|&i| i < self.regions.len())
            .map(|i| self.regions[i].name().to_string())
            .collect()
    }

    /// `L(p)`: the regions containing `p` under `rule` with robot radius `radius`.
    #[inline]
    pub fn label(&self, p: Point, rule: LabelRule, radius: f64) -> Label {
        let margin = rule.margin(radius);
        let mut label = 0;
        for (i, (r, b)) in self.regions.iter().zip(&self.boxes).enumerate() {
            if in_box(b, p, margin) && r.contains(p, margin) {
                label |= 1 << i;
            }
        }
        label
    }

    /// `L(p)` with the radius applied by kind, as in the paper's experiments: targets shrunk by
    /// the radius (`Reach`), obstacles inflated by it (`Avoid`), regions without a kind exact.
    #[inline]
    pub fn label_by_kind(&self, p: Point, radius: f64) -> Label {
        let mut label = 0;
        for (i, r) in self.regions.iter().enumerate() {
            let rule = match r.kind() {
                Some(RegionKind::Target) => LabelRule::Reach,
                Some(RegionKind::Obstacle) => LabelRule::Avoid,
                None => LabelRule::Exact,
            };
            if r.contains(p, rule.margin(radius)) {
                label |= 1 << i;
            }
        }
        label
    }

    /// Collision of a robot of radius `radius` at `p`: inside a region of `avoid` inflated by the
    /// radius, or (when `outside_is_collision`) outside the workspace shrunk by the radius.
    #[inline]
    pub fn in_collision(&self, p: Point, avoid: Label, radius: f64) -> bool {
        if self.outside_is_collision && !self.workspace.contains(p, -radius) {
            return true;
        }
        self.regions
            .iter()
            .zip(&self.boxes)
            .enumerate()
            .any(|(i, (r, b))| avoid >> i & 1 == 1 && in_box(b, p, radius) && r.contains(p, radius))
    }

    /// Whether `p` is free: not in collision and not in an `exclude` region shrunk by the radius.
    #[inline]
    pub fn is_free(&self, p: Point, avoid: Label, exclude: Label, radius: f64) -> bool {
        !self.in_collision(p, avoid, radius)
            && !self
                .regions
                .iter()
                .enumerate()
                .any(|(i, r)| exclude >> i & 1 == 1 && r.contains(p, -radius))
    }

    /// `n` states uniform over the free positions of the workspace (rejection sampling; see
    /// [`Layout::is_free`]), heading uniform in `[−π, π)`.
    pub fn sample_free(
        &self,
        rng: &mut ChaCha8Rng,
        n: usize,
        avoid: Label,
        exclude: Label,
        radius: f64,
    ) -> Result<Vec<[f64; 3]>, GeometryError> {
        let mut out = Vec::with_capacity(n);
        let mut tries = 0;
        let limit = TRIES_PER_SAMPLE.saturating_mul(n.max(1));
        while out.len() < n {
            if tries >= limit {
                return Err(GeometryError::NoFreeSpace {
                    wanted: n,
                    found: out.len(),
                    tries,
                });
            }
            tries += 1;
            if let Some(s) = self.try_sample_free(rng, avoid, exclude, radius) {
                out.push(s);
            }
        }
        Ok(out)
    }

    /// One candidate of [`Layout::sample_free`]: `Some(state)` if its position is free.
    #[inline]
    pub fn try_sample_free(
        &self,
        rng: &mut ChaCha8Rng,
        avoid: Label,
        exclude: Label,
        radius: f64,
    ) -> Option<[f64; 3]> {
        let [x0, x1, y0, y1] = self.workspace.bounds();
        let p = [uniform(rng, x0, x1), uniform(rng, y0, y1)];
        let theta = uniform(rng, -std::f64::consts::PI, std::f64::consts::PI);
        self.is_free(p, avoid, exclude, radius)
            .then_some([p[0], p[1], theta])
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::dynamics::noise::seeded_rng;
    use crate::geometry::region::Shape;

    fn layout() -> Layout {
        let ws = Workspace::new(0.0, 4.0, 0.0, 4.0).unwrap();
        let a = Region::new(
            "a",
            Some(RegionKind::Target),
            Shape::Rect([0.5, 1.5, 0.5, 1.5]),
        )
        .unwrap();
        let b = Region::new(
            "b",
            Some(RegionKind::Obstacle),
            Shape::Rect([1.0, 2.0, 1.0, 2.0]),
        )
        .unwrap();
        let c = Region::new(
            "c",
            Some(RegionKind::Obstacle),
            Shape::Polygon(vec![[3.0, 3.0], [3.5, 3.0], [3.0, 3.5]]),
        )
        .unwrap();
        Layout::new(ws, vec![a, b, c], true).unwrap()
    }

    #[test]
    fn labels_follow_the_rule() {
        let l = layout();
        assert_eq!(l.label([1.2, 1.2], LabelRule::Exact, 0.1), 0b011);
        assert_eq!(l.label([1.2, 1.2], LabelRule::Reach, 0.25), 0b001);
        assert_eq!(l.label([0.45, 1.0], LabelRule::Exact, 0.1), 0);
        assert_eq!(l.label([0.45, 1.0], LabelRule::Avoid, 0.1), 0b001);
        assert_eq!(l.names_of(0b101), vec!["a", "c"]);
        assert_eq!(l.mask_of(&["c", "a"]).unwrap(), 0b101);
        assert!(matches!(
            l.mask_of(&["z"]),
            Err(GeometryError::UnknownRegion { .. })
        ));
        assert_eq!(l.kind_mask(RegionKind::Obstacle), 0b110);
        // By kind: target a shrunk, obstacle b inflated.
        assert_eq!(l.label_by_kind([0.55, 1.0], 0.1), 0);
        assert_eq!(l.label_by_kind([0.65, 1.0], 0.1), 0b001);
        assert_eq!(l.label_by_kind([0.95, 1.2], 0.1), 0b011);
    }

    #[test]
    fn collision_inflates_obstacles_and_shrinks_the_workspace() {
        let l = layout();
        let obs = l.kind_mask(RegionKind::Obstacle);
        assert!(l.in_collision([2.05, 1.5], obs, 0.1));
        assert!(!l.in_collision([2.15, 1.5], obs, 0.1));
        assert!(!l.in_collision([0.7, 0.7], obs, 0.1)); // inside target a only
        assert!(l.in_collision([0.05, 2.0], obs, 0.1));
        assert!(!l.in_collision([0.05, 2.0], obs, 0.0));
        let open = Layout::new(l.workspace().clone(), l.regions().to_vec(), false).unwrap();
        assert!(!open.in_collision([-1.0, 2.0], obs, 0.1));
    }

    #[test]
    fn free_sampling_is_uniform_free_and_reproducible() {
        let l = layout();
        let obs = l.kind_mask(RegionKind::Obstacle);
        let a = l.mask_of(&["a"]).unwrap();
        let s1 = l
            .sample_free(&mut seeded_rng(9, 0), 20_000, obs, a, 0.1)
            .unwrap();
        let s2 = l
            .sample_free(&mut seeded_rng(9, 0), 20_000, obs, a, 0.1)
            .unwrap();
        assert_eq!(s1, s2);
        let mut right = 0;
        for s in &s1 {
            assert!(l.is_free([s[0], s[1]], obs, a, 0.1));
            assert!((-std::f64::consts::PI..std::f64::consts::PI).contains(&s[2]));
            right += usize::from(s[0] > 2.5);
        }
        // Free area: the strip x > 2.5 of the shrunk workspace is 1.4 x 3.8 minus the inflated
        // triangle c; the whole free area is computed by a fine grid (uniformity check).
        let (mut free, mut free_right) = (0usize, 0usize);
        let m = 800;
        for i in 0..m {
            for j in 0..m {
                let p = [
                    4.0 * (i as f64 + 0.5) / m as f64,
                    4.0 * (j as f64 + 0.5) / m as f64,
                ];
                if l.is_free(p, obs, a, 0.1) {
                    free += 1;
                    free_right += usize::from(p[0] > 2.5);
                }
            }
        }
        let expect = free_right as f64 / free as f64;
        let got = right as f64 / s1.len() as f64;
        assert!((got - expect).abs() < 0.015, "{got} vs {expect}");
        assert!(matches!(
            l.sample_free(&mut seeded_rng(1, 0), 3, obs, a, 3.0),
            Err(GeometryError::NoFreeSpace { .. })
        ));
    }
}
