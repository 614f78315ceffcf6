//! Canonical serialisation: [`Scenario::to_toml`] writes a scenario back as TOML (it loads to an
//! equal scenario), and [`Scenario::hash`] digests its physical content.
//!
//! The hash is the SHA-256 hex digest of a canonical text of what a skill is bound to: the
//! workspace, `outside_is_collision`, the robot parameters and the regions in order (name, kind,
//! shape as written). Numbers are written in Rust's shortest round-trip form, so the digest does
//! not depend on TOML formatting, comments, key order or number spelling (`1` vs `1.0`). Names,
//! descriptions, initial sets, tasks and skill paths are not part of it (skills refer to the hash,
//! so including them would be circular).

use sha2::{Digest, Sha256};
use toml::{Table, Value};

use super::Scenario;
use crate::geometry::Shape;

fn num(x: f64) -> String {
    // +0.0 and -0.0 are the same position.
    let x = if x == 0.0 { 0.0 } else { x };
    format!("{x:?}")
}

fn floats(xs: &[f64]) -> Value {
    Value::Array(xs.iter().map(|x| Value::Float(*x)).collect())
}

impl Scenario {
    /// The canonical text hashed by [`Scenario::hash`].
    pub fn canonical_text(&self) -> String {
        let [x0, x1, y0, y1] = self.layout.workspace().bounds();
        let r = &self.robot;
        let mut s = format!(
            "skillweave-scenario-v1\nworkspace {} {} {} {} outside_is_collision={}\n\
             robot u1_max={} u2_max={} tau={} noise_bound={} radius={}\n",
            num(x0),
            num(x1),
            num(y0),
            num(y1),
            self.layout.outside_is_collision(),
            num(r.u1_max),
            num(r.u2_max),
            num(r.tau),
            num(r.noise_bound),
            num(r.radius),
        );
        for region in self.layout.regions() {
            let kind = region.kind().map_or("none", |k| k.as_str());
            let shape = match region.shape() {
                Shape::Rect(b) => format!("rect {}", b.map(num).join(" ")),
                Shape::Polygon(p) => format!(
                    "polygon {}",
                    p.iter()
                        .map(|v| format!("{},{}", num(v[0]), num(v[1])))
                        .collect::<Vec<_>>()
                        .join(" ")
                ),
            };
            s.push_str(&format!("region {:?} {kind} {shape}\n", region.name()));
        }
        s
    }

    /// SHA-256 hex digest (64 characters) of [`Scenario::canonical_text`].
    pub fn hash(&self) -> String {
        let digest = Sha256::digest(self.canonical_text().as_bytes());
        digest.iter().map(|b| format!("{b:02x}")).collect()
    }

    /// The scenario as TOML (without comments); [`Scenario::from_toml`] reads it back to an equal
    /// scenario (skill paths stay as written).
    pub fn to_toml(&self) -> String {
        let mut doc = Table::new();
        doc.insert("name".into(), Value::String(self.name.clone()));
        doc.insert(
            "description".into(),
            Value::String(self.description.clone()),
        );
        let [x0, x1, y0, y1] = self.layout.workspace().bounds();
        let mut ws = Table::new();
        for (k, v) in [("xmin", x0), ("xmax", x1), ("ymin", y0), ("ymax", y1)] {
            ws.insert(k.into(), Value::Float(v));
        }
        ws.insert(
            "outside_is_collision".into(),
            Value::Boolean(self.layout.outside_is_collision()),
        );
        doc.insert("workspace".into(), Value::Table(ws));
        let r = &self.robot;
        let mut robot = Table::new();
        for (k, v) in [
            ("u1_max", r.u1_max),
            ("u2_max", r.u2_max),
            ("tau", r.tau),
            ("noise_bound", r.noise_bound),
            ("radius", r.radius),
        ] {
            robot.insert(k.into(), Value::Float(v));
        }
        doc.insert("robot".into(), Value::Table(robot));
        let regions = self
            .layout
            .regions()
            .iter()
            .map(|reg| {
                let mut t = Table::new();
                t.insert("name".into(), Value::String(reg.name().into()));
                if let Some(k) = reg.kind() {
                    t.insert("kind".into(), Value::String(k.as_str().into()));
                }
                match reg.shape() {
                    Shape::Rect(b) => t.insert("rect".into(), floats(b)),
                    Shape::Polygon(p) => t.insert(
                        "polygon".into(),
                        Value::Array(p.iter().map(|v| floats(v)).collect()),
                    ),
                };
                Value::Table(t)
            })
            .collect();
        doc.insert("regions".into(), Value::Array(regions));
        let mut sets = Table::new();
        for (name, s) in &self.initial_sets {
            let mut t = Table::new();
            t.insert("lower".into(), floats(&s.lower));
            t.insert("upper".into(), floats(&s.upper));
            sets.insert(name.clone(), Value::Table(t));
        }
        doc.insert("initial_sets".into(), Value::Table(sets));
        let mut tasks = Table::new();
        for (name, task) in &self.tasks {
            let mut t = Table::new();
            t.insert("formula".into(), Value::String(task.formula.clone()));
            t.insert("init".into(), Value::String(task.init.clone()));
            t.insert(
                "description".into(),
                Value::String(task.description.clone()),
            );
            tasks.insert(name.clone(), Value::Table(t));
        }
        doc.insert("tasks".into(), Value::Table(tasks));
        let mut skills = Table::new();
        for (name, skill) in &self.skills {
            let mut t = Table::new();
            t.insert("path".into(), Value::String(skill.path.clone()));
            t.insert("goal".into(), Value::String(skill.goal.clone()));
            skills.insert(name.clone(), Value::Table(t));
        }
        doc.insert("skills".into(), Value::Table(skills));
        // A table of strings, finite floats, booleans, arrays and tables always serialises; the
        // fallback only keeps a panic impossible.
        toml::to_string(&doc).unwrap_or_default()
    }
}
