//! Scenario loading: malformed files are rejected with the field path and value in the error;
//! valid files round-trip through `to_toml`; the content hash ignores formatting.

use skillweave_core::geometry::GeometryError;
use skillweave_core::scenario::{Scenario, ScenarioError};

const BASE: &str = r#"
name = "t"
[workspace]
xmin = 0.0
xmax = 4.0
ymin = 0.0
ymax = 4.0
[robot]
radius = 0.1
[[regions]]
name = "a"
kind = "target"
rect = [0.5, 1.0, 0.5, 1.0]
[[regions]]
name = "b"
kind = "obstacle"
polygon = [[2.0, 2.0], [3.0, 2.0], [2.5, 3.0]]
[initial_sets.s]
lower = [3.0, 3.0, 0.0]
upper = [3.5, 3.5, 0.1]
[tasks.t]
formula = "F a"
init = "s"
[skills.go_a]
path = "skills/a.safetensors"
goal = "a"
"#;

fn err(text: &str) -> ScenarioError {
    Scenario::from_toml(text, "case.toml").expect_err("should be rejected")
}

/// Replaces the first occurrence of `from` in BASE (which must occur).
fn with(from: &str, to: &str) -> String {
    assert!(BASE.contains(from), "{from:?} not in BASE");
    BASE.replacen(from, to, 1)
}

fn assert_path(e: &ScenarioError, path: &str) {
    assert_eq!(e.path(), Some(path), "{e}");
    let msg = e.to_string();
    assert!(msg.contains("case.toml"), "file missing in {msg:?}");
    assert!(msg.contains(path), "path missing in {msg:?}");
}

#[test]
fn base_is_valid() {
    let s = Scenario::from_toml(BASE, "dir/case.toml").unwrap();
    assert_eq!(s.regions().len(), 2);
    assert_eq!(s.robot().radius, 0.1);
    assert_eq!(s.robot().u1_max, 0.22); // default
    assert_eq!(
        s.skills()["go_a"].resolved,
        std::path::Path::new("dir/skills/a.safetensors")
    );
}

#[test]
fn inverted_workspace() {
    let e = err(&with("xmax = 4.0", "xmax = -1.0"));
    assert_path(&e, "workspace");
    assert!(e.to_string().contains("-1.0"));
}

#[test]
fn unknown_fields_are_named() {
    assert_path(
        &err(&with("radius = 0.1", "radius = 0.1\nspeed = 2")),
        "robot.speed",
    );
    assert_path(
        &err(&with("name = \"t\"", "name = \"t\"\ncolour = 1")),
        "colour",
    );
    assert_path(
        &err(&with("kind = \"target\"", "kind = \"target\"\nheight = 1")),
        "regions[0].height",
    );
    let e = err(&with("init = \"s\"", "init = \"s\"\nhorizon = 3"));
    assert_path(&e, "tasks.t.horizon");
    assert!(matches!(e, ScenarioError::UnknownField { .. }));
}

#[test]
fn negative_radius_and_bounds() {
    let e = err(&with("radius = 0.1", "radius = -0.2"));
    assert_path(&e, "robot.radius");
    assert!(e.to_string().contains("-0.2"));
    assert_path(
        &err(&with("radius = 0.1", "noise_bound = -1e-3")),
        "robot.noise_bound",
    );
    assert_path(&err(&with("radius = 0.1", "tau = 0")), "robot.tau");
}

#[test]
fn non_convex_polygon() {
    let e = err(&with(
        "[[2.0, 2.0], [3.0, 2.0], [2.5, 3.0]]",
        "[[2.0, 2.0], [3.0, 2.0], [2.5, 2.3], [3.0, 3.0], [2.0, 3.0]]",
    ));
    assert_path(&e, "regions[1].polygon");
    assert!(matches!(
        &e,
        ScenarioError::Geometry { source, .. }
            if matches!(**source, GeometryError::NonConvex { index: 2, .. })
    ));
    assert!(e.to_string().contains("2.3"), "{e}");
}

#[test]
fn self_intersecting_polygon() {
    let e = err(&with(
        "[[2.0, 2.0], [3.0, 2.0], [2.5, 3.0]]",
        "[[2.0, 2.0], [3.0, 3.0], [3.0, 2.0], [2.0, 3.0]]",
    ));
    assert_path(&e, "regions[1].polygon");
    assert!(matches!(
        &e,
        ScenarioError::Geometry { source, .. }
            if matches!(**source, GeometryError::SelfIntersecting { .. })
    ));
}

#[test]
fn region_outside_workspace() {
    let e = err(&with(
        "rect = [0.5, 1.0, 0.5, 1.0]",
        "rect = [3.5, 4.5, 0.5, 1.0]",
    ));
    assert_path(&e, "regions[0].rect");
    assert!(e.to_string().contains("4.5"));
}

#[test]
fn empty_or_malformed_rect() {
    assert_path(
        &err(&with(
            "rect = [0.5, 1.0, 0.5, 1.0]",
            "rect = [0.5, 0.5, 0.5, 1.0]",
        )),
        "regions[0].rect",
    );
    assert_path(
        &err(&with(
            "rect = [0.5, 1.0, 0.5, 1.0]",
            "rect = [0.5, 1.0, 0.5]",
        )),
        "regions[0].rect",
    );
    assert_path(
        &err(&with(
            "rect = [0.5, 1.0, 0.5, 1.0]",
            "rect = [0.5, \"x\", 0.5, 1.0]",
        )),
        "regions[0].rect[1]",
    );
}

#[test]
fn duplicate_region_names() {
    let e = err(&with("name = \"b\"", "name = \"a\""));
    assert_path(&e, "regions[1].name");
    assert!(matches!(&e, ScenarioError::Duplicate { first, .. } if first == "regions[0].name"));
}

#[test]
fn invalid_region_names_and_kinds() {
    assert_path(
        &err(&with("name = \"b\"", "name = \"2b\"")),
        "regions[1].name",
    );
    assert_path(
        &err(&with("name = \"b\"", "name = \"F\"")),
        "regions[1].name",
    );
    assert_path(
        &err(&with("kind = \"obstacle\"", "kind = \"wall\"")),
        "regions[1].kind",
    );
}

#[test]
fn unknown_references() {
    let e = err(&with("init = \"s\"", "init = \"nowhere\""));
    assert_path(&e, "tasks.t.init");
    assert!(e.to_string().contains("nowhere"));
    let e = err(&with("goal = \"a\"", "goal = \"zz\""));
    assert_path(&e, "skills.go_a.goal");
    assert!(e.to_string().contains("zz"));
}

#[test]
fn inverted_or_outside_initial_set() {
    let e = err(&with("upper = [3.5, 3.5, 0.1]", "upper = [3.5, 2.5, 0.1]"));
    assert_path(&e, "initial_sets.s");
    assert!(e.to_string().contains("2.5"));
    assert_path(
        &err(&with("upper = [3.5, 3.5, 0.1]", "upper = [3.5, 4.5, 0.1]")),
        "initial_sets.s",
    );
    assert_path(
        &err(&with("upper = [3.5, 3.5, 0.1]", "upper = [3.5, 3.5]")),
        "initial_sets.s.upper",
    );
}

#[test]
fn wrong_types_and_missing_fields() {
    let e = err(&with("xmax = 4.0", "xmax = \"four\""));
    assert_path(&e, "workspace.xmax");
    assert!(e.to_string().contains("four"));
    assert_path(&err(&with("xmax = 4.0", "")), "workspace.xmax");
    assert_path(&err(&with("name = \"a\"", "")), "regions[0].name");
    assert_path(
        &err(&with("rect = [0.5, 1.0, 0.5, 1.0]", "")),
        "regions[0].rect",
    );
    assert_path(
        &err(&with("formula = \"F a\"", "formula = 3")),
        "tasks.t.formula",
    );
}

#[test]
fn syntax_errors_carry_the_line() {
    let e = err("[workspace]\nxmin = 0.0\nxmax = = 4\n");
    match e {
        ScenarioError::Syntax { line, file, .. } => {
            assert_eq!(line, 3);
            assert_eq!(file, "case.toml");
        }
        other => panic!("expected a syntax error, got {other:?}"),
    }
}

#[test]
fn hash_ignores_formatting_and_tracks_content() {
    let a = Scenario::from_toml(BASE, "a.toml").unwrap();
    // Same content: integers for floats, comments, another key order, tasks and names changed.
    let reformatted = r#"
# a comment
name = "other"
[robot]
radius = 0.10
[workspace]
ymax = 4
ymin = 0
xmax = 4
xmin = 0
[[regions]]
rect = [0.5, 1, 0.5, 1]
kind = "target"
name = "a"
[[regions]]
polygon = [ [2, 2], [3, 2], [2.5, 3] ]
name = "b"
kind = "obstacle"
"#;
    let b = Scenario::from_toml(reformatted, "b.toml").unwrap();
    assert_eq!(a.hash(), b.hash());
    assert_eq!(a.hash().len(), 64);
    assert!(a.hash().chars().all(|c| c.is_ascii_hexdigit()));
    let moved =
        Scenario::from_toml(&with("0.5, 1.0, 0.5, 1.0", "0.5, 1.0, 0.5, 1.1"), "c").unwrap();
    assert_ne!(a.hash(), moved.hash());
    let wider = Scenario::from_toml(&with("radius = 0.1", "radius = 0.11"), "d").unwrap();
    assert_ne!(a.hash(), wider.hash());
}

#[test]
fn to_toml_round_trips() {
    for s in [
        Scenario::from_toml(BASE, "<string>").unwrap(),
        Scenario::builtin("paper").unwrap(),
    ] {
        let back = Scenario::from_toml(&s.to_toml(), "<string>").unwrap();
        assert_eq!(back.hash(), s.hash());
        assert_eq!(back.regions(), s.regions());
        assert_eq!(back.initial_sets(), s.initial_sets());
        assert_eq!(back.tasks(), s.tasks());
        assert_eq!(back.name(), s.name());
    }
}

#[test]
fn builtin_paper_is_complete() {
    let s = Scenario::builtin("paper").unwrap();
    assert_eq!(
        s.layout().region_names(),
        ["l1", "l2", "l3", "l4", "l5", "l6"]
    );
    assert_eq!(s.source(), "builtin:paper");
    for n in ["sec5", "appendix_b", "hardware"] {
        assert_eq!(s.task(n).unwrap().init, n);
        assert!(s.initial_set(n).is_ok());
    }
    assert_eq!(s.initial_set("sec5").unwrap().lower, [3.2, 3.2, 4.24]);
    assert_eq!(s.initial_set("appendix_b").unwrap().upper, [3.8, 3.6, 4.04]);
    assert_eq!(s.initial_set("hardware").unwrap().lower, [2.95, 2.95, 3.92]);
    assert!(matches!(
        Scenario::builtin("nope"),
        Err(ScenarioError::UnknownBuiltin { .. })
    ));
    // The regions are pairwise disjoint: the only realisable labels are singletons and empty.
    let labels = skillweave_core::geometry::realisable_labels(s.layout());
    assert_eq!(labels, vec![0, 1, 2, 4, 8, 16, 32]);
}
