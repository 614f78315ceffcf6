//! DOT export (accepting states double circles, the sink dashed, an arrow into q0) and rendering
//! through the Graphviz `dot` program.

use std::io::Write;
use std::path::Path;
use std::process::{Command, Stdio};

use super::{Dfa, DfaError};

fn escape(s: &str) -> String {
    s.replace('\\', "\\\\").replace('"', "\\\"")
}

impl Dfa {
    /// The automaton in Graphviz DOT syntax; nodes are named `q0`, `q1`, ...
    pub fn to_dot(&self) -> String {
        let mut s = String::from("digraph dfa {\n  rankdir=LR;\n  node [shape=circle];\n");
        s.push_str("  __start [shape=point, label=\"\"];\n");
        for q in 0..self.num_states() {
            let mut attrs = format!("label=\"q{q}\"");
            if self.accepting[q] {
                attrs.push_str(", shape=doublecircle");
            }
            if Some(q) == self.sink {
                attrs.push_str(", style=dashed");
            }
            s.push_str(&format!("  q{q} [{attrs}];\n"));
        }
        s.push_str(&format!("  __start -> q{};\n", self.initial));
        for (src, dst, g) in self.transitions() {
            s.push_str(&format!(
                "  q{src} -> q{dst} [label=\"{}\"];\n",
                escape(&g.to_string())
            ));
        }
        s.push_str("}\n");
        s
    }

    /// Writes the drawing to `path`; the format follows the extension (`.png`, `.svg`, `.pdf`
    /// through Graphviz, `.dot` as text).
    pub fn render(&self, path: &Path) -> Result<(), DfaError> {
        let shown = path.display().to_string();
        let ext = path
            .extension()
            .and_then(|e| e.to_str())
            .map(str::to_ascii_lowercase);
        let fmt = match ext.as_deref() {
            Some("dot") => {
                return std::fs::write(path, self.to_dot()).map_err(|e| DfaError::Render {
                    path: shown,
                    message: e.to_string(),
                });
            }
            Some(f @ ("png" | "svg" | "pdf")) => f.to_string(),
            _ => return Err(DfaError::UnsupportedFormat { path: shown }),
        };
        let mut child = Command::new("dot")
            .arg(format!("-T{fmt}"))
            .arg("-o")
            .arg(path)
            .stdin(Stdio::piped())
            .stdout(Stdio::null())
            .stderr(Stdio::piped())
            .spawn()
            .map_err(|e| DfaError::GraphvizMissing {
                path: shown.clone(),
                source: e,
            })?;
        child
            .stdin
            .take()
            .expect("stdin piped")
            .write_all(self.to_dot().as_bytes())
            .map_err(|e| DfaError::Render {
                path: shown.clone(),
                message: e.to_string(),
            })?;
        let out = child.wait_with_output().map_err(|e| DfaError::Render {
            path: shown.clone(),
            message: e.to_string(),
        })?;
        if !out.status.success() {
            return Err(DfaError::Render {
                path: shown,
                message: format!(
                    "dot exited with {}: {}",
                    out.status,
                    String::from_utf8_lossy(&out.stderr).trim()
                ),
            });
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn dot_lists_every_state_and_edge() {
        let d = Dfa::parse("!o U g").unwrap();
        let dot = d.to_dot();
        assert_eq!(dot.matches("[label=\"q").count(), d.num_states());
        assert_eq!(dot.matches(" -> q").count(), d.transitions().len() + 1);
        assert!(dot.contains("shape=doublecircle"));
        assert!(dot.contains("style=dashed"));
        assert!(matches!(
            d.render(Path::new("/tmp/x.jpeg2000")),
            Err(DfaError::UnsupportedFormat { .. })
        ));
    }
}
