//! Scenarios: the TOML schema (workspace, robot, regions, initial sets, tasks, skills), its
//! validation with field-precise errors, the canonical serialisation and content hash, and the
//! built-in scenarios.
//!
//! Files: [`schema`] (reading the TOML table into raw values, each with its field path),
//! [`validate`] (semantic checks, building a [`Scenario`]), [`items`] ([`InitialSet`], [`Task`],
//! [`SkillRef`]), [`canonical`] (`to_toml` and the SHA-256 content hash), [`compare`] (what differs
//! between two scenarios' physical content, in words), [`builtin`] (scenarios compiled into the
//! crate, e.g. `paper`).
//!
//! # File format
//!
//! ```toml
//! name = "example"                 # optional (default: the file stem)
//! description = "..."              # optional
//! [workspace]                      # required
//! xmin = 0.0
//! xmax = 5.0
//! ymin = 0.0
//! ymax = 5.0
//! outside_is_collision = true      # optional, default true
//! [robot]                          # optional; each field defaults to the paper's value
//! u1_max = 0.22
//! u2_max = 0.15
//! tau = 1.0
//! noise_bound = 0.002
//! radius = 0.1
//! [[regions]]
//! name = "l1"                      # an identifier: it is the region's atomic proposition
//! kind = "target"                  # optional: "target" or "obstacle"
//! rect = [1.0, 1.5, 0.5, 1.0]      # [xmin, xmax, ymin, ymax], or:
//! # polygon = [[x, y], ...]        # a convex polygon, either orientation
//! [initial_sets.start]
//! lower = [3.2, 3.2, 4.24]         # (x1, x2, θ)
//! upper = [3.3, 3.3, 4.26]
//! [tasks.visit]
//! formula = "F l1"
//! init = "start"                   # an initial set
//! description = "..."              # optional
//! [skills.reach_l1]
//! path = "skills/l1.safetensors"   # relative to the scenario file
//! goal = "l1"                      # a region
//! ```
//! Unknown fields are errors.

pub mod builtin;
pub mod canonical;
pub mod compare;
pub mod items;
pub mod schema;
pub mod validate;

use std::collections::BTreeMap;
use std::path::Path;

use crate::dynamics::{DynamicsError, RobotParams};
use crate::geometry::{GeometryError, Label, LabelRule, Layout, Region, RegionKind};

pub use items::{InitialSet, SkillRef, Task};

/// Errors of the scenario module. Each names the source (file or `<string>`), the field path
/// (e.g. `regions[3].polygon`) and the offending value.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ScenarioError {
    /// The file could not be read.
    #[error("{file}: cannot read: {message}")]
    Io {
        /// The file.
        file: String,
        /// The OS error.
        message: String,
    },
    /// The text is not valid TOML.
    #[error("{file}:{line}:{column}: invalid TOML: {message}")]
    Syntax {
        /// The file.
        file: String,
        /// 1-based line.
        line: usize,
        /// 1-based column.
        column: usize,
        /// The parser's message.
        message: String,
    },
    /// A field not in the schema.
    #[error("{file}: unknown field `{path}`; allowed here: {allowed:?}")]
    UnknownField {
        /// The file.
        file: String,
        /// Path of the unknown field.
        path: String,
        /// The fields allowed in that table.
        allowed: Vec<&'static str>,
    },
    /// A required field is absent.
    #[error("{file}: missing field `{path}`")]
    MissingField {
        /// The file.
        file: String,
        /// Path of the missing field.
        path: String,
    },
    /// A field has the wrong type.
    #[error("{file}: `{path}` must be {expected}, got {value}")]
    WrongType {
        /// The file.
        file: String,
        /// Path of the field.
        path: String,
        /// The type expected.
        expected: &'static str,
        /// The value found (as TOML).
        value: String,
    },
    /// A value is out of range or inconsistent.
    #[error("{file}: `{path}` = {value}: {reason}")]
    InvalidValue {
        /// The file.
        file: String,
        /// Path of the field.
        path: String,
        /// The value (as TOML).
        value: String,
        /// What is wrong.
        reason: String,
    },
    /// A region shape is geometrically invalid.
    #[error("{file}: `{path}` = {value}: {source}")]
    Geometry {
        /// The file.
        file: String,
        /// Path of the field.
        path: String,
        /// The value (as TOML).
        value: String,
        /// The geometric problem.
        source: Box<GeometryError>,
    },
    /// A robot parameter is invalid.
    #[error("{file}: `{path}` = {value}: {source}")]
    Dynamics {
        /// The file.
        file: String,
        /// Path of the field.
        path: String,
        /// The value.
        value: String,
        /// The problem.
        source: DynamicsError,
    },
    /// Two items share a name.
    #[error("{file}: `{path}`: duplicate name {name:?} (first at `{first}`)")]
    Duplicate {
        /// The file.
        file: String,
        /// Path of the second occurrence.
        path: String,
        /// The name.
        name: String,
        /// Path of the first occurrence.
        first: String,
    },
    /// A reference to an initial set or region that does not exist.
    #[error("{file}: `{path}` = {name:?} names no {what}; known: {known:?}")]
    UnknownReference {
        /// The file.
        file: String,
        /// Path of the field.
        path: String,
        /// The name given.
        name: String,
        /// What it should name (`initial set`, `region`).
        what: &'static str,
        /// The names known.
        known: Vec<String>,
    },
    /// No built-in scenario of that name.
    #[error("no built-in scenario {name:?}; built-in: {known:?}")]
    UnknownBuiltin {
        /// The name asked for.
        name: String,
        /// The built-in names.
        known: Vec<&'static str>,
    },
    /// A lookup in a loaded scenario failed (unknown region, initial set or task).
    #[error("scenario {scenario:?} has no {what} {name:?}; known: {known:?}")]
    NotFound {
        /// The scenario's name.
        scenario: String,
        /// What was looked up.
        what: &'static str,
        /// The name asked for.
        name: String,
        /// The names known.
        known: Vec<String>,
    },
}

impl ScenarioError {
    /// The field path the error is about (`None` for I/O and lookup errors).
    pub fn path(&self) -> Option<&str> {
        match self {
            Self::UnknownField { path, .. }
            | Self::MissingField { path, .. }
            | Self::WrongType { path, .. }
            | Self::InvalidValue { path, .. }
            | Self::Geometry { path, .. }
            | Self::Dynamics { path, .. }
            | Self::Duplicate { path, .. }
            | Self::UnknownReference { path, .. } => Some(path),
            _ => None,
        }
    }
}

/// A validated scenario.
#[derive(Debug, Clone, PartialEq)]
pub struct Scenario {
    pub(crate) name: String,
    pub(crate) description: String,
    pub(crate) source: String,
    pub(crate) layout: Layout,
    pub(crate) robot: RobotParams,
    pub(crate) initial_sets: BTreeMap<String, InitialSet>,
    pub(crate) tasks: BTreeMap<String, Task>,
    pub(crate) skills: BTreeMap<String, SkillRef>,
}

impl Scenario {
    /// Parses and validates TOML text; `source` names it in errors and anchors relative skill
    /// paths (its parent directory) when it is a file path.
    pub fn from_toml(text: &str, source: &str) -> Result<Self, ScenarioError> {
        if text.len() as u64 > crate::limits::MAX_SCENARIO_BYTES {
            return Err(ScenarioError::Io {
                file: source.into(),
                message: crate::limits::LimitError::fixed(
                    "scenario text size (bytes)",
                    text.len() as u128,
                    crate::limits::MAX_SCENARIO_BYTES as u128,
                    "no scenario of at most 64 regions is that large",
                )
                .to_string(),
            });
        }
        let raw = schema::parse(text, source)?;
        validate::build(raw, source)
    }

    /// Reads and validates a scenario file.
    pub fn load(path: &Path) -> Result<Self, ScenarioError> {
        let file = path.display().to_string();
        let text = crate::limits::read_regular_text(
            path,
            "scenario file",
            crate::limits::MAX_SCENARIO_BYTES,
        )
        .map_err(|e| ScenarioError::Io {
            file: file.clone(),
            message: e.to_string(),
        })?;
        Self::from_toml(&text, &file)
    }

    /// A built-in scenario by name (see [`builtin::names`]).
    pub fn builtin(name: &str) -> Result<Self, ScenarioError> {
        builtin::load(name)
    }

    /// The scenario's name.
    pub fn name(&self) -> &str {
        &self.name
    }

    /// Its description.
    pub fn description(&self) -> &str {
        &self.description
    }

    /// Where it was read from (a path, `builtin:NAME` or `<string>`).
    pub fn source(&self) -> &str {
        &self.source
    }

    /// Workspace and regions.
    pub fn layout(&self) -> &Layout {
        &self.layout
    }

    /// The robot parameters.
    pub fn robot(&self) -> &RobotParams {
        &self.robot
    }

    /// Initial sets by name.
    pub fn initial_sets(&self) -> &BTreeMap<String, InitialSet> {
        &self.initial_sets
    }

    /// Tasks by name.
    pub fn tasks(&self) -> &BTreeMap<String, Task> {
        &self.tasks
    }

    /// Skills by name.
    pub fn skills(&self) -> &BTreeMap<String, SkillRef> {
        &self.skills
    }

    /// The regions in label-bit order.
    pub fn regions(&self) -> &[Region] {
        self.layout.regions()
    }

    /// The region `name`.
    pub fn region(&self, name: &str) -> Result<&Region, ScenarioError> {
        self.layout
            .region(name)
            .map_err(|_| self.not_found("region", name, self.layout.region_names()))
    }

    /// The initial set `name`.
    pub fn initial_set(&self, name: &str) -> Result<&InitialSet, ScenarioError> {
        self.initial_sets.get(name).ok_or_else(|| {
            self.not_found(
                "initial set",
                name,
                self.initial_sets.keys().cloned().collect(),
            )
        })
    }

    /// The task `name`.
    pub fn task(&self, name: &str) -> Result<&Task, ScenarioError> {
        self.tasks
            .get(name)
            .ok_or_else(|| self.not_found("task", name, self.tasks.keys().cloned().collect()))
    }

    /// The label of the named regions.
    pub fn mask_of<S: AsRef<str>>(&self, names: &[S]) -> Result<Label, ScenarioError> {
        for n in names {
            self.region(n.as_ref())?;
        }
        Ok(self.layout.mask_of(names).unwrap_or(0))
    }

    /// The regions of kind obstacle (the default avoid set).
    pub fn obstacle_mask(&self) -> Label {
        self.layout.kind_mask(RegionKind::Obstacle)
    }

    /// `L(p)` under `rule` with this robot's radius.
    #[inline]
    pub fn label(&self, p: [f64; 2], rule: LabelRule) -> Label {
        self.layout.label(p, rule, self.robot.radius)
    }

    /// Collision with the `avoid` regions (inflated by the radius) or the workspace boundary.
    #[inline]
    pub fn in_collision(&self, p: [f64; 2], avoid: Label) -> bool {
        self.layout.in_collision(p, avoid, self.robot.radius)
    }

    fn not_found(&self, what: &'static str, name: &str, known: Vec<String>) -> ScenarioError {
        ScenarioError::NotFound {
            scenario: self.name.clone(),
            what,
            name: name.to_string(),
            known,
        }
    }
}
