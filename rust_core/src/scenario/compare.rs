//! Naming what differs between two scenarios' physical content (the part [`Scenario::hash`]
//! digests): [`Scenario::difference`] answers in words such as ``region `table` (regions[3]):
//! `rect` changed from [1, 1.5, 0.5, 1] to [1.05, 1.55, 0.5, 1]``, so that a hash mismatch (a
//! skill trained for another layout, a certificate checked against an edited file) can say what
//! changed.

use super::Scenario;
use crate::geometry::Shape;

fn nums(xs: &[f64]) -> String {
    let parts: Vec<String> = xs.iter().map(|x| format!("{x:?}")).collect();
    format!("[{}]", parts.join(", "))
}

fn shape_text(s: &Shape) -> (&'static str, String) {
    match s {
        Shape::Rect(b) => ("rect", nums(b)),
        Shape::Polygon(p) => (
            "polygon",
            format!(
                "[{}]",
                p.iter().map(|v| nums(v)).collect::<Vec<_>>().join(", ")
            ),
        ),
    }
}

impl Scenario {
    /// The first physical difference from `other` (workspace, robot, regions in order: name,
    /// kind, shape) in words, `None` when both have the same physical content (the same
    /// [`Scenario::hash`]). `self` is the old value, `other` the new one.
    pub fn difference(&self, other: &Scenario) -> Option<String> {
        let (a, b) = (
            self.layout.workspace().bounds(),
            other.layout.workspace().bounds(),
        );
        for (i, key) in ["xmin", "xmax", "ymin", "ymax"].iter().enumerate() {
            if a[i] != b[i] {
                return Some(format!(
                    "`workspace.{key}` changed from {:?} to {:?}",
                    a[i], b[i]
                ));
            }
        }
        let (oa, ob) = (
            self.layout.outside_is_collision(),
            other.layout.outside_is_collision(),
        );
        if oa != ob {
            return Some(format!(
                "`workspace.outside_is_collision` changed from {oa} to {ob}"
            ));
        }
        let (r, s) = (&self.robot, &other.robot);
        for (key, x, y) in [
            ("u1_max", r.u1_max, s.u1_max),
            ("u2_max", r.u2_max, s.u2_max),
            ("tau", r.tau, s.tau),
            ("noise_bound", r.noise_bound, s.noise_bound),
            ("radius", r.radius, s.radius),
        ] {
            if x != y {
                return Some(format!("`robot.{key}` changed from {x:?} to {y:?}"));
            }
        }
        let (ra, rb) = (self.layout.regions(), other.layout.regions());
        for (i, (p, q)) in ra.iter().zip(rb).enumerate() {
            if p.name() != q.name() {
                return Some(format!(
                    "`regions[{i}].name` changed from {:?} to {:?}",
                    p.name(),
                    q.name()
                ));
            }
            let kind = |k: Option<crate::geometry::RegionKind>| k.map_or("none", |k| k.as_str());
            if p.kind() != q.kind() {
                return Some(format!(
                    "region `{}` (regions[{i}]): `kind` changed from {} to {}",
                    p.name(),
                    kind(p.kind()),
                    kind(q.kind())
                ));
            }
            let ((ka, va), (kb, vb)) = (shape_text(p.shape()), shape_text(q.shape()));
            if ka != kb || va != vb {
                let what = if ka == kb {
                    format!("`{ka}` changed from {va} to {vb}")
                } else {
                    format!("shape changed from `{ka}` = {va} to `{kb}` = {vb}")
                };
                return Some(format!("region `{}` (regions[{i}]): {what}", p.name()));
            }
        }
        if ra.len() != rb.len() {
            let names = |rs: &[crate::geometry::Region]| -> Vec<String> {
                rs.iter().map(|r| r.name().to_string()).collect()
            };
            return Some(format!(
                "the regions changed from {:?} to {:?}",
                names(ra),
                names(rb)
            ));
        }
        None
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const BASE: &str = r#"
        [workspace]
        xmin = 0.0
        xmax = 4.0
        ymin = 0.0
        ymax = 4.0
        [[regions]]
        name = "dock"
        kind = "target"
        rect = [0.2, 0.8, 0.2, 0.8]
        [[regions]]
        name = "table"
        kind = "obstacle"
        rect = [1.5, 2.5, 1.5, 2.0]
    "#;

    fn sc(text: &str) -> Scenario {
        Scenario::from_toml(text, "<test>").unwrap()
    }

    #[test]
    fn names_the_changed_field() {
        let a = sc(BASE);
        assert_eq!(a.difference(&a), None);
        let moved = sc(&BASE.replace("[1.5, 2.5, 1.5, 2.0]", "[1.55, 2.55, 1.5, 2.0]"));
        let d = a.difference(&moved).unwrap();
        assert!(d.contains("region `table` (regions[1]): `rect` changed from [1.5, 2.5, 1.5, 2.0] to [1.55, 2.55, 1.5, 2.0]"), "{d}");
        let wider = sc(&BASE.replace("xmax = 4.0", "xmax = 5.0"));
        assert!(a
            .difference(&wider)
            .unwrap()
            .contains("`workspace.xmax` changed from 4.0 to 5.0"));
        let robot = sc(&format!("{BASE}\n[robot]\nradius = 0.25\n"));
        let d = a.difference(&robot).unwrap();
        let was = format!("{:?}", a.robot().radius);
        assert!(
            d.contains(&format!("`robot.radius` changed from {was} to 0.25")),
            "{d}"
        );
        let kind = sc(&BASE.replace("kind = \"obstacle\"", ""));
        assert!(a
            .difference(&kind)
            .unwrap()
            .contains("`kind` changed from obstacle to none"));
        let fewer = sc(&BASE[..BASE.find("[[regions]]\n        name = \"table\"").unwrap()]);
        assert!(a
            .difference(&fewer)
            .unwrap()
            .contains("the regions changed from"));
        // Tasks, names and descriptions are not physical content.
        let named = sc(&format!("name = \"other\"\n{BASE}"));
        assert_eq!(a.difference(&named), None);
        assert_eq!(a.hash(), named.hash());
    }
}
