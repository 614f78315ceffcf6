//! Semantic validation: turns a [`RawScenario`] into a [`Scenario`], checking boxes, polygons,
//! containment in the workspace, robot parameters, names (identifiers, no duplicates) and
//! references (task → initial set, skill → region). Every error names the field path and value.

use std::collections::{BTreeMap, HashMap};
use std::path::Path;

use super::items::{InitialSet, SkillRef, Task};
use super::schema::{RawRegion, RawScenario};
use super::{Scenario, ScenarioError};
use crate::dynamics::{DynamicsError, RobotParams};
use crate::geometry::{GeometryError, Layout, Region, RegionKind, Shape, Workspace, MAX_REGIONS};

/// Words a region may not be called: they are operators or constants of the LTL syntax.
pub const RESERVED_NAMES: &[&str] = &[
    "true", "false", "TRUE", "FALSE", "F", "G", "X", "U", "R", "W", "M", "and", "or", "not",
];

/// Whether `name` is a valid region / item name: `[A-Za-z_][A-Za-z0-9_]*`, not reserved.
pub fn is_valid_name(name: &str) -> bool {
    let mut chars = name.chars();
    let first_ok = chars
        .next()
        .is_some_and(|c| c.is_ascii_alphabetic() || c == '_');
    first_ok
        && chars.all(|c| c.is_ascii_alphanumeric() || c == '_')
        && !RESERVED_NAMES.contains(&name)
}

struct Ctx<'a> {
    file: &'a str,
}

impl Ctx<'_> {
    fn invalid(&self, path: String, value: String, reason: impl Into<String>) -> ScenarioError {
        ScenarioError::InvalidValue {
            file: self.file.to_string(),
            path,
            value,
            reason: reason.into(),
        }
    }

    fn geometry(&self, path: String, value: String, source: GeometryError) -> ScenarioError {
        ScenarioError::Geometry {
            file: self.file.to_string(),
            path,
            value,
            source: Box::new(source),
        }
    }

    fn region(&self, raw: &RawRegion, ws: &Workspace) -> Result<Region, ScenarioError> {
        let name_path = format!("{}.name", raw.path);
        if !is_valid_name(&raw.name) {
            return Err(self.invalid(
                name_path,
                format!("{:?}", raw.name),
                "a region name must be an identifier [A-Za-z_][A-Za-z0-9_]* and not an LTL keyword",
            ));
        }
        let kind = match raw.kind.as_deref() {
            None => None,
            Some("target") => Some(RegionKind::Target),
            Some("obstacle") => Some(RegionKind::Obstacle),
            Some(other) => {
                return Err(self.invalid(
                    format!("{}.kind", raw.path),
                    format!("{other:?}"),
                    "kind must be \"target\" or \"obstacle\"",
                ))
            }
        };
        let (path, value, shape) = match (&raw.rect, &raw.polygon) {
            (Some(r), None) => {
                let path = format!("{}.rect", raw.path);
                let value = format!("{r:?}");
                let Ok(b) = <[f64; 4]>::try_from(r.as_slice()) else {
                    return Err(self.invalid(path, value, "rect must be [xmin, xmax, ymin, ymax]"));
                };
                (path, value, Shape::Rect(b))
            }
            (None, Some(pts)) => {
                let path = format!("{}.polygon", raw.path);
                let value = format!("{pts:?}");
                let mut points = Vec::with_capacity(pts.len());
                for (i, p) in pts.iter().enumerate() {
                    let Ok(q) = <[f64; 2]>::try_from(p.as_slice()) else {
                        return Err(self.invalid(
                            format!("{path}[{i}]"),
                            format!("{p:?}"),
                            "a polygon vertex must be [x, y]",
                        ));
                    };
                    points.push(q);
                }
                (path, value, Shape::Polygon(points))
            }
            (Some(_), Some(_)) => {
                return Err(self.invalid(
                    raw.path.clone(),
                    format!("{:?}", raw.name),
                    "give either `rect` or `polygon`, not both",
                ))
            }
            (None, None) => {
                return Err(ScenarioError::MissingField {
                    file: self.file.to_string(),
                    path: format!("{}.rect", raw.path),
                })
            }
        };
        let region = Region::new(raw.name.clone(), kind, shape)
            .map_err(|e| self.geometry(path.clone(), value.clone(), e))?;
        if !ws.contains_polygon(region.polygon()) {
            return Err(self.invalid(
                path,
                value,
                format!(
                    "region lies (partly) outside the workspace {:?}",
                    ws.bounds()
                ),
            ));
        }
        Ok(region)
    }

    fn robot(&self, raw: &RawScenario) -> Result<RobotParams, ScenarioError> {
        let d = RobotParams::default();
        let r = &raw.robot;
        let params = RobotParams {
            u1_max: r.u1_max.unwrap_or(d.u1_max),
            u2_max: r.u2_max.unwrap_or(d.u2_max),
            tau: r.tau.unwrap_or(d.tau),
            noise_bound: r.noise_bound.unwrap_or(d.noise_bound),
            radius: r.radius.unwrap_or(d.radius),
        };
        params.validate().map_err(|e| {
            let (field, value) = match &e {
                DynamicsError::InvalidParam { field, value, .. } => (*field, *value),
                _ => ("", f64::NAN),
            };
            ScenarioError::Dynamics {
                file: self.file.to_string(),
                path: format!("robot.{field}"),
                value: value.to_string(),
                source: e,
            }
        })?;
        Ok(params)
    }
}

fn check_unique<'a>(
    file: &str,
    items: impl Iterator<Item = (&'a str, String)>,
) -> Result<(), ScenarioError> {
    let mut seen: HashMap<&str, String> = HashMap::new();
    for (name, path) in items {
        if let Some(first) = seen.get(name) {
            return Err(ScenarioError::Duplicate {
                file: file.to_string(),
                path,
                name: name.to_string(),
                first: first.clone(),
            });
        }
        seen.insert(name, path);
    }
    Ok(())
}

fn state_box(ctx: &Ctx, path: String, v: &[f64]) -> Result<[f64; 3], ScenarioError> {
    let value = format!("{v:?}");
    let b = <[f64; 3]>::try_from(v)
        .map_err(|_| ctx.invalid(path.clone(), value.clone(), "must be [x1, x2, theta]"))?;
    if b.iter().any(|x| !x.is_finite()) {
        return Err(ctx.invalid(path, value, "must be finite"));
    }
    Ok(b)
}

/// Validates `raw` (read from `file`) into a [`Scenario`].
pub fn build(raw: RawScenario, file: &str) -> Result<Scenario, ScenarioError> {
    let ctx = Ctx { file };
    let [x0, x1, y0, y1] = raw.workspace;
    let ws = Workspace::new(x0, x1, y0, y1)
        .map_err(|e| ctx.geometry("workspace".into(), format!("{:?}", raw.workspace), e))?;
    let robot = ctx.robot(&raw)?;

    if raw.regions.len() > MAX_REGIONS {
        return Err(ctx.invalid(
            "regions".into(),
            raw.regions.len().to_string(),
            format!("at most {MAX_REGIONS} regions are supported"),
        ));
    }
    let regions = raw
        .regions
        .iter()
        .map(|r| ctx.region(r, &ws))
        .collect::<Result<Vec<_>, _>>()?;
    check_unique(
        file,
        raw.regions
            .iter()
            .map(|r| (r.name.as_str(), format!("{}.name", r.path))),
    )?;
    let layout = Layout::new(ws, regions, raw.outside_is_collision)
        .map_err(|e| ctx.geometry("regions".into(), raw.regions.len().to_string(), e))?;

    let mut initial_sets = BTreeMap::new();
    for s in &raw.initial_sets {
        let lower = state_box(&ctx, format!("{}.lower", s.path), &s.lower)?;
        let upper = state_box(&ctx, format!("{}.upper", s.path), &s.upper)?;
        if let Some(i) = (0..3).find(|&i| lower[i] > upper[i]) {
            return Err(ctx.invalid(
                s.path.clone(),
                format!("lower = {lower:?}, upper = {upper:?}"),
                format!("inverted box: lower[{i}] > upper[{i}]"),
            ));
        }
        for corner in [[lower[0], lower[1]], [upper[0], upper[1]]] {
            if !layout.workspace().contains(corner, 0.0) {
                return Err(ctx.invalid(
                    s.path.clone(),
                    format!("lower = {lower:?}, upper = {upper:?}"),
                    format!(
                        "positions outside the workspace {:?}",
                        layout.workspace().bounds()
                    ),
                ));
            }
        }
        initial_sets.insert(
            s.name.clone(),
            InitialSet {
                name: s.name.clone(),
                lower,
                upper,
            },
        );
    }

    let mut tasks = BTreeMap::new();
    for t in &raw.tasks {
        if t.formula.trim().is_empty() {
            return Err(ctx.invalid(
                format!("{}.formula", t.path),
                "\"\"".into(),
                "empty formula",
            ));
        }
        if !initial_sets.contains_key(&t.init) {
            return Err(ScenarioError::UnknownReference {
                file: file.to_string(),
                path: format!("{}.init", t.path),
                name: t.init.clone(),
                what: "initial set",
                known: initial_sets.keys().cloned().collect(),
            });
        }
        tasks.insert(
            t.name.clone(),
            Task {
                name: t.name.clone(),
                formula: t.formula.clone(),
                init: t.init.clone(),
                description: t.description.clone(),
            },
        );
    }

    let base = if file.starts_with('<') || file.starts_with("builtin:") {
        None
    } else {
        Path::new(file).parent()
    };
    let mut skills = BTreeMap::new();
    for s in &raw.skills {
        if layout.region_index(&s.goal).is_err() {
            return Err(ScenarioError::UnknownReference {
                file: file.to_string(),
                path: format!("{}.goal", s.path),
                name: s.goal.clone(),
                what: "region",
                known: layout.region_names(),
            });
        }
        let resolved = match base {
            Some(dir) => dir.join(&s.file),
            None => Path::new(&s.file).to_path_buf(),
        };
        skills.insert(
            s.name.clone(),
            SkillRef {
                name: s.name.clone(),
                path: s.file.clone(),
                resolved,
                goal: s.goal.clone(),
            },
        );
    }

    let name = raw.name.clone().unwrap_or_else(|| {
        let stem = file.strip_prefix("builtin:").unwrap_or(file);
        if stem.starts_with('<') {
            "scenario".to_string()
        } else {
            Path::new(stem)
                .file_stem()
                .map_or("scenario".to_string(), |s| s.to_string_lossy().into_owned())
        }
    });
    Ok(Scenario {
        name,
        description: raw.description.clone().unwrap_or_default(),
        source: file.to_string(),
        layout,
        robot,
        initial_sets,
        tasks,
        skills,
    })
}
