//! The structural diff of two certificate documents (as JSON values): the first path at which
//! they differ, with both values. Floats inside the recorded sets (`strategy[k].steps[j]`:
//! polygons, paddings, clearances, hull vertices) agree within [`SET_TOLERANCE`] (relative, with
//! an absolute floor of the same size); every other value must be equal exactly (integers as
//! integers, floats bit for bit after the JSON round trip). Fields that measure the machine and
//! not the verification ([`IGNORED`]) are skipped. A key on one side only is a difference (an
//! unknown key in the document, or a key it lacks).

use serde::{Deserialize, Serialize};
use serde_json::Value;

/// The relative tolerance (and absolute floor) of floats in recorded sets.
pub const SET_TOLERANCE: f64 = 1e-9;

/// Paths not compared (`*` matches any list index): wall-clock seconds, and cache statistics,
/// which depend on what the writing session had computed before.
pub const IGNORED: &[&str] = &[
    "timings.total_seconds",
    "timings.cache_hits",
    "timings.cache_misses",
    "strategy[*].timings",
    "attempts[*].cached",
];

/// The first difference between a document and its regeneration.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct Mismatch {
    /// The field's path, e.g. `strategy[1].steps[4].hull_vertices` or `bound.value`.
    pub field: String,
    /// The document's value (`(absent)` when it lacks the key), shortened.
    pub found: String,
    /// The regenerated value (`(absent)` for a key the document must not have), shortened.
    pub expected: String,
}

impl Mismatch {
    /// A mismatch with both values as text (shortened for display).
    pub fn new(field: impl Into<String>, found: impl ToString, expected: impl ToString) -> Self {
        Self {
            field: field.into(),
            found: shorten(&found.to_string()),
            expected: shorten(&expected.to_string()),
        }
    }
}

impl std::fmt::Display for Mismatch {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "{}: found {}, expected {}",
            self.field, self.found, self.expected
        )
    }
}

const SHOWN: usize = 240;

fn shorten(s: &str) -> String {
    if s.chars().count() <= SHOWN {
        s.to_string()
    } else {
        let head: String = s.chars().take(SHOWN).collect();
        format!("{head}… ({} characters)", s.chars().count())
    }
}

fn show(v: Option<&Value>) -> String {
    v.map_or_else(|| "(absent)".into(), |v| v.to_string())
}

/// Whether `path` (with concrete indices) matches the pattern `pat` (with `*` indices).
fn matches(path: &str, pat: &str) -> bool {
    let (mut p, mut q) = (path.as_bytes(), pat.as_bytes());
    while let (Some(&a), Some(&b)) = (p.first(), q.first()) {
        if b == b'*' && a.is_ascii_digit() {
            let n = p.iter().take_while(|c| c.is_ascii_digit()).count();
            p = &p[n..];
            q = &q[1..];
        } else if a == b {
            p = &p[1..];
            q = &q[1..];
        } else {
            return false;
        }
    }
    p.is_empty() && q.is_empty()
}

fn ignored(path: &str) -> bool {
    IGNORED.iter().any(|pat| matches(path, pat))
}

fn in_sets(path: &str) -> bool {
    path.starts_with("strategy[") && path.contains("].steps[")
}

fn numbers_equal(a: &serde_json::Number, b: &serde_json::Number, tolerant: bool) -> bool {
    if let (Some(x), Some(y)) = (a.as_u64(), b.as_u64()) {
        return x == y;
    }
    if let (Some(x), Some(y)) = (a.as_i64(), b.as_i64()) {
        return x == y;
    }
    if a.is_f64() != b.is_f64() && !tolerant {
        // An integer against a float: equal only when the float is that integer.
        return a.as_f64() == b.as_f64();
    }
    match (a.as_f64(), b.as_f64()) {
        (Some(x), Some(y)) if tolerant => {
            (x - y).abs() <= SET_TOLERANCE * x.abs().max(y.abs()).max(1.0)
        }
        (Some(x), Some(y)) => x.to_bits() == y.to_bits() || x == y,
        _ => false,
    }
}

fn join(path: &str, key: &str) -> String {
    if path.is_empty() {
        key.into()
    } else {
        format!("{path}.{key}")
    }
}

/// The first path at which `found` differs from `expected` (see the module docs); `None` when
/// they agree.
pub fn first_difference(found: &Value, expected: &Value) -> Option<Mismatch> {
    walk("", found, expected)
}

fn walk(path: &str, found: &Value, expected: &Value) -> Option<Mismatch> {
    if ignored(path) {
        return None;
    }
    match (found, expected) {
        (Value::Object(f), Value::Object(e)) => {
            for (k, ev) in e {
                let p = join(path, k);
                match f.get(k) {
                    None if !ignored(&p) => return Some(Mismatch::new(p, "(absent)", ev)),
                    None => {}
                    Some(fv) => {
                        if let Some(m) = walk(&p, fv, ev) {
                            return Some(m);
                        }
                    }
                }
            }
            f.iter().find(|(k, _)| !e.contains_key(*k)).map(|(k, v)| {
                Mismatch::new(
                    join(path, k),
                    v,
                    "(absent: not a field of this schema version)",
                )
            })
        }
        (Value::Array(f), Value::Array(e)) => {
            let tolerant = in_sets(path);
            for (i, (fv, ev)) in f.iter().zip(e).enumerate() {
                // A list of numbers (a vertex, a polygon row) is reported as a whole.
                let leaf = matches!(ev, Value::Number(_)) && matches!(fv, Value::Number(_));
                if leaf {
                    if let (Value::Number(a), Value::Number(b)) = (fv, ev) {
                        if !numbers_equal(a, b, tolerant) {
                            return Some(Mismatch::new(path, found, expected));
                        }
                    }
                    continue;
                }
                if let Some(m) = walk(&format!("{path}[{i}]"), fv, ev) {
                    // Inside a set, name the whole list of vertices or points.
                    return Some(if tolerant && m.field.ends_with(']') && !path.is_empty() {
                        let list = m
                            .field
                            .rfind('[')
                            .map_or(m.field.as_str(), |i| &m.field[..i]);
                        if list == path {
                            Mismatch::new(path, found, expected)
                        } else {
                            m
                        }
                    } else {
                        m
                    });
                }
            }
            (f.len() != e.len()).then(|| {
                Mismatch::new(
                    path,
                    format!("{} items: {}", f.len(), show(Some(found))),
                    format!("{} items: {}", e.len(), show(Some(expected))),
                )
            })
        }
        (Value::Number(a), Value::Number(b)) => {
            (!numbers_equal(a, b, in_sets(path))).then(|| Mismatch::new(path, found, expected))
        }
        (f, e) => (f != e).then(|| Mismatch::new(path, show(Some(f)), show(Some(e)))),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde_json::json;

    #[test]
    fn names_the_first_differing_path_with_both_values() {
        let e = json!({"bound": {"value": 0.98, "kind": "paper_convention"}, "strategy": [
            {"horizon": 3, "seed": 18446744073709551615u64,
             "steps": [{"hull_vertices": [[0.0, 1.0, 2.0], [1.0, 1.0, 1.0]], "padding": 0.03}]}]});
        assert_eq!(first_difference(&e, &e), None);
        let mut f = e.clone();
        f["bound"]["value"] = json!(0.999999);
        let m = first_difference(&f, &e).unwrap();
        assert_eq!(m.field, "bound.value");
        assert_eq!(
            (m.found.as_str(), m.expected.as_str()),
            ("0.999999", "0.98")
        );
        let mut f = e.clone();
        f["strategy"][0]["seed"] = json!(18446744073709551614u64);
        assert_eq!(first_difference(&f, &e).unwrap().field, "strategy[0].seed");
        // Within the set tolerance: equal; beyond it: the whole vertex list is named.
        let mut f = e.clone();
        f["strategy"][0]["steps"][0]["hull_vertices"][1][0] = json!(1.0 + 1e-12);
        assert_eq!(first_difference(&f, &e), None);
        f["strategy"][0]["steps"][0]["hull_vertices"][1][0] = json!(1.0 + 1e-6);
        let m = first_difference(&f, &e).unwrap();
        assert_eq!(m.field, "strategy[0].steps[0].hull_vertices");
        // Outside the sets, floats are exact.
        let mut f = e.clone();
        f["bound"]["value"] = json!(0.98 + 1e-15);
        assert_eq!(first_difference(&f, &e).unwrap().field, "bound.value");
        // Unknown and missing keys, list lengths.
        let mut f = e.clone();
        f["strategy"][0]["extra"] = json!(1);
        assert_eq!(first_difference(&f, &e).unwrap().field, "strategy[0].extra");
        let mut f = e.clone();
        f["bound"].as_object_mut().unwrap().remove("kind");
        let m = first_difference(&f, &e).unwrap();
        assert_eq!(
            (m.field.as_str(), m.found.as_str()),
            ("bound.kind", "(absent)")
        );
        let mut f = e.clone();
        f["strategy"][0]["steps"][0]["hull_vertices"]
            .as_array_mut()
            .unwrap()
            .pop();
        assert_eq!(
            first_difference(&f, &e).unwrap().field,
            "strategy[0].steps[0].hull_vertices"
        );
    }

    #[test]
    fn ignored_paths_are_skipped() {
        let e = json!({"timings": {"total_seconds": 1.0, "runs": 2},
                       "strategy": [{"timings": {"total": 1.0}}]});
        let f = json!({"timings": {"total_seconds": 9.0, "runs": 2},
                       "strategy": [{"timings": {"total": 3.0}}]});
        assert_eq!(first_difference(&f, &e), None);
        let g = json!({"timings": {"total_seconds": 9.0, "runs": 3},
                       "strategy": [{"timings": {"total": 3.0}}]});
        assert_eq!(first_difference(&g, &e).unwrap().field, "timings.runs");
        assert!(matches("attempts[12].cached", "attempts[*].cached"));
        assert!(!matches("attempts[12].kind", "attempts[*].cached"));
    }
}
