//! The TOML schema: reads the document into raw values, each with its field path, rejecting
//! unknown fields, missing required fields and wrong types. Semantic checks are in
//! [`super::validate`].

use toml::{Table, Value};

use super::ScenarioError;

/// A region as written: exactly one of `rect` and `polygon` is checked later.
#[derive(Debug, Clone, PartialEq)]
pub struct RawRegion {
    /// Field path, e.g. `regions[2]`.
    pub path: String,
    /// `name`.
    pub name: String,
    /// `kind`, unparsed.
    pub kind: Option<String>,
    /// `rect`.
    pub rect: Option<Vec<f64>>,
    /// `polygon`.
    pub polygon: Option<Vec<Vec<f64>>>,
}

/// An initial set as written.
#[derive(Debug, Clone, PartialEq)]
pub struct RawInitialSet {
    /// Field path, e.g. `initial_sets.sec5`.
    pub path: String,
    /// Its name (the table key).
    pub name: String,
    /// `lower`.
    pub lower: Vec<f64>,
    /// `upper`.
    pub upper: Vec<f64>,
}

/// A task as written.
#[derive(Debug, Clone, PartialEq)]
pub struct RawTask {
    /// Field path.
    pub path: String,
    /// Its name.
    pub name: String,
    /// `formula`.
    pub formula: String,
    /// `init`.
    pub init: String,
    /// `description`.
    pub description: String,
}

/// A skill reference as written.
#[derive(Debug, Clone, PartialEq)]
pub struct RawSkill {
    /// Field path.
    pub path: String,
    /// Its name.
    pub name: String,
    /// `path` (the file).
    pub file: String,
    /// `goal`.
    pub goal: String,
}

/// `[robot]` as written (absent fields take the defaults later).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct RawRobot {
    /// `u1_max`.
    pub u1_max: Option<f64>,
    /// `u2_max`.
    pub u2_max: Option<f64>,
    /// `tau`.
    pub tau: Option<f64>,
    /// `noise_bound`.
    pub noise_bound: Option<f64>,
    /// `radius`.
    pub radius: Option<f64>,
}

/// The whole document as written.
#[derive(Debug, Clone, PartialEq)]
pub struct RawScenario {
    /// `name`.
    pub name: Option<String>,
    /// `description`.
    pub description: Option<String>,
    /// `[workspace]` xmin, xmax, ymin, ymax.
    pub workspace: [f64; 4],
    /// `workspace.outside_is_collision` (default true).
    pub outside_is_collision: bool,
    /// `[robot]`.
    pub robot: RawRobot,
    /// `[[regions]]`, in file order.
    pub regions: Vec<RawRegion>,
    /// `[initial_sets.*]`, by name.
    pub initial_sets: Vec<RawInitialSet>,
    /// `[tasks.*]`, by name.
    pub tasks: Vec<RawTask>,
    /// `[skills.*]`, by name.
    pub skills: Vec<RawSkill>,
}

/// A table being read: knows its path and the fields it allows.
struct Fields<'a> {
    file: &'a str,
    path: String,
    table: &'a Table,
}

fn join(path: &str, key: &str) -> String {
    if path.is_empty() {
        key.to_string()
    } else {
        format!("{path}.{key}")
    }
}

impl<'a> Fields<'a> {
    fn new(
        file: &'a str,
        path: String,
        table: &'a Table,
        allowed: &'static [&'static str],
    ) -> Result<Self, ScenarioError> {
        if let Some(key) = table.keys().find(|k| !allowed.contains(&k.as_str())) {
            return Err(ScenarioError::UnknownField {
                file: file.to_string(),
                path: join(&path, key),
                allowed: allowed.to_vec(),
            });
        }
        Ok(Self { file, path, table })
    }

    fn at(&self, key: &str) -> String {
        join(&self.path, key)
    }

    fn wrong(&self, path: String, expected: &'static str, v: &Value) -> ScenarioError {
        ScenarioError::WrongType {
            file: self.file.to_string(),
            path,
            expected,
            value: v.to_string(),
        }
    }

    fn missing(&self, key: &str) -> ScenarioError {
        ScenarioError::MissingField {
            file: self.file.to_string(),
            path: self.at(key),
        }
    }

    fn number(&self, path: String, v: &Value) -> Result<f64, ScenarioError> {
        match v {
            Value::Float(f) => Ok(*f),
            Value::Integer(i) => Ok(*i as f64),
            _ => Err(self.wrong(path, "a number", v)),
        }
    }

    fn f64_opt(&self, key: &str) -> Result<Option<f64>, ScenarioError> {
        self.table
            .get(key)
            .map(|v| self.number(self.at(key), v))
            .transpose()
    }

    fn f64_req(&self, key: &str) -> Result<f64, ScenarioError> {
        self.f64_opt(key)?.ok_or_else(|| self.missing(key))
    }

    fn bool_opt(&self, key: &str) -> Result<Option<bool>, ScenarioError> {
        match self.table.get(key) {
            None => Ok(None),
            Some(Value::Boolean(b)) => Ok(Some(*b)),
            Some(v) => Err(self.wrong(self.at(key), "a boolean", v)),
        }
    }

    fn str_opt(&self, key: &str) -> Result<Option<String>, ScenarioError> {
        match self.table.get(key) {
            None => Ok(None),
            Some(Value::String(s)) => Ok(Some(s.clone())),
            Some(v) => Err(self.wrong(self.at(key), "a string", v)),
        }
    }

    fn str_req(&self, key: &str) -> Result<String, ScenarioError> {
        self.str_opt(key)?.ok_or_else(|| self.missing(key))
    }

    fn numbers(&self, path: String, v: &Value) -> Result<Vec<f64>, ScenarioError> {
        match v {
            Value::Array(items) => items
                .iter()
                .enumerate()
                .map(|(i, x)| self.number(format!("{path}[{i}]"), x))
                .collect(),
            _ => Err(self.wrong(path, "an array of numbers", v)),
        }
    }

    fn numbers_opt(&self, key: &str) -> Result<Option<Vec<f64>>, ScenarioError> {
        self.table
            .get(key)
            .map(|v| self.numbers(self.at(key), v))
            .transpose()
    }

    fn numbers_req(&self, key: &str) -> Result<Vec<f64>, ScenarioError> {
        self.numbers_opt(key)?.ok_or_else(|| self.missing(key))
    }

    fn points_opt(&self, key: &str) -> Result<Option<Vec<Vec<f64>>>, ScenarioError> {
        match self.table.get(key) {
            None => Ok(None),
            Some(Value::Array(items)) => items
                .iter()
                .enumerate()
                .map(|(i, x)| self.numbers(format!("{}[{i}]", self.at(key)), x))
                .collect::<Result<Vec<_>, _>>()
                .map(Some),
            Some(v) => Err(self.wrong(self.at(key), "an array of [x, y] points", v)),
        }
    }

    fn table_opt(&self, key: &str) -> Result<Option<&'a Table>, ScenarioError> {
        match self.table.get(key) {
            None => Ok(None),
            Some(Value::Table(t)) => Ok(Some(t)),
            Some(v) => Err(self.wrong(self.at(key), "a table", v)),
        }
    }

    /// The entries of a table of tables (`[initial_sets.NAME]`), each as a table.
    fn named_tables(&self, key: &str) -> Result<Vec<(String, String, &'a Table)>, ScenarioError> {
        let Some(t) = self.table_opt(key)? else {
            return Ok(Vec::new());
        };
        t.iter()
            .map(|(name, v)| {
                let path = format!("{}.{name}", self.at(key));
                match v {
                    Value::Table(inner) => Ok((name.clone(), path, inner)),
                    _ => Err(self.wrong(path, "a table", v)),
                }
            })
            .collect()
    }
}

fn line_col(text: &str, offset: usize) -> (usize, usize) {
    let before = &text[..offset.min(text.len())];
    let line = before.matches('\n').count() + 1;
    let column = before.len() - before.rfind('\n').map_or(0, |i| i + 1) + 1;
    (line, column)
}

/// Parses the TOML text of `file` into a [`RawScenario`].
pub fn parse(text: &str, file: &str) -> Result<RawScenario, ScenarioError> {
    let doc: Table = toml::from_str(text).map_err(|e| {
        let (line, column) = e.span().map_or((0, 0), |s| line_col(text, s.start));
        ScenarioError::Syntax {
            file: file.to_string(),
            line,
            column,
            message: e.message().to_string(),
        }
    })?;
    let top = Fields::new(
        file,
        String::new(),
        &doc,
        &[
            "name",
            "description",
            "workspace",
            "robot",
            "regions",
            "initial_sets",
            "tasks",
            "skills",
        ],
    )?;
    let ws_table = top
        .table_opt("workspace")?
        .ok_or_else(|| top.missing("workspace"))?;
    let ws = Fields::new(
        file,
        "workspace".into(),
        ws_table,
        &["xmin", "xmax", "ymin", "ymax", "outside_is_collision"],
    )?;
    let workspace = [
        ws.f64_req("xmin")?,
        ws.f64_req("xmax")?,
        ws.f64_req("ymin")?,
        ws.f64_req("ymax")?,
    ];
    let outside_is_collision = ws.bool_opt("outside_is_collision")?.unwrap_or(true);

    let robot = match top.table_opt("robot")? {
        None => RawRobot::default(),
        Some(t) => {
            let r = Fields::new(
                file,
                "robot".into(),
                t,
                &["u1_max", "u2_max", "tau", "noise_bound", "radius"],
            )?;
            RawRobot {
                u1_max: r.f64_opt("u1_max")?,
                u2_max: r.f64_opt("u2_max")?,
                tau: r.f64_opt("tau")?,
                noise_bound: r.f64_opt("noise_bound")?,
                radius: r.f64_opt("radius")?,
            }
        }
    };

    let mut regions = Vec::new();
    match doc.get("regions") {
        None => {}
        Some(Value::Array(items)) => {
            for (i, item) in items.iter().enumerate() {
                let path = format!("regions[{i}]");
                let Value::Table(t) = item else {
                    return Err(top.wrong(path, "a table", item));
                };
                let f = Fields::new(file, path.clone(), t, &["name", "kind", "rect", "polygon"])?;
                regions.push(RawRegion {
                    path,
                    name: f.str_req("name")?,
                    kind: f.str_opt("kind")?,
                    rect: f.numbers_opt("rect")?,
                    polygon: f.points_opt("polygon")?,
                });
            }
        }
        Some(v) => return Err(top.wrong("regions".into(), "an array of tables", v)),
    }

    let mut initial_sets = Vec::new();
    for (name, path, t) in top.named_tables("initial_sets")? {
        let f = Fields::new(file, path.clone(), t, &["lower", "upper"])?;
        initial_sets.push(RawInitialSet {
            lower: f.numbers_req("lower")?,
            upper: f.numbers_req("upper")?,
            path,
            name,
        });
    }
    let mut tasks = Vec::new();
    for (name, path, t) in top.named_tables("tasks")? {
        let f = Fields::new(file, path.clone(), t, &["formula", "init", "description"])?;
        tasks.push(RawTask {
            formula: f.str_req("formula")?,
            init: f.str_req("init")?,
            description: f.str_opt("description")?.unwrap_or_default(),
            path,
            name,
        });
    }
    let mut skills = Vec::new();
    for (name, path, t) in top.named_tables("skills")? {
        let f = Fields::new(file, path.clone(), t, &["path", "goal"])?;
        skills.push(RawSkill {
            file: f.str_req("path")?,
            goal: f.str_req("goal")?,
            path,
            name,
        });
    }
    Ok(RawScenario {
        name: top.str_opt("name")?,
        description: top.str_opt("description")?,
        workspace,
        outside_is_collision,
        robot,
        regions,
        initial_sets,
        tasks,
        skills,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn line_and_column_are_one_based() {
        assert_eq!(line_col("ab\ncd", 4), (2, 2));
        assert_eq!(line_col("ab", 0), (1, 1));
    }

    #[test]
    fn integers_are_numbers_and_defaults_apply() {
        let raw = parse(
            "[workspace]\nxmin = 0\nxmax = 5\nymin = 0\nymax = 4.5\n",
            "t",
        )
        .unwrap();
        assert_eq!(raw.workspace, [0.0, 5.0, 0.0, 4.5]);
        assert!(raw.outside_is_collision);
        assert_eq!(raw.robot, RawRobot::default());
        assert!(raw.regions.is_empty());
    }
}
