//! DOT export (accepting states double circles, the sink dashed, an arrow into q0) and rendering
//! through the Graphviz `dot` program.

use std::io::Write;
use std::path::Path;
use std::process::{Command, Stdio};

use super::{Dfa, DfaError};
use crate::limits::write_atomic;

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
    /// through Graphviz, `.dot` as text). The file is written atomically (a temporary file in
    /// the same folder, synced and renamed): it appears whole or not at all.
    pub fn render(&self, path: &Path) -> Result<(), DfaError> {
        let shown = path.display().to_string();
        let failed = |message: String| DfaError::Render {
            path: shown.clone(),
            message,
        };
        let ext = path
            .extension()
            .and_then(|e| e.to_str())
            .map(str::to_ascii_lowercase);
        let fmt = match ext.as_deref() {
            Some("dot") => {
                return write_atomic(path, self.to_dot().as_bytes())
                    .map_err(|e| failed(e.to_string()));
            }
            Some(f @ ("png" | "svg" | "pdf")) => f.to_string(),
            _ => return Err(DfaError::UnsupportedFormat { path: shown }),
        };
        let mut child = Command::new("dot")
            .arg(format!("-T{fmt}"))
            .stdin(Stdio::piped())
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .map_err(|e| DfaError::GraphvizMissing {
                path: shown.clone(),
                source: e,
            })?;
        let dot = self.to_dot();
        let mut stdin = child.stdin.take().expect("stdin piped");
        // Fed from a thread: dot may fill its stdout pipe before it has read all its input.
        let feeder = std::thread::spawn(move || stdin.write_all(dot.as_bytes()));
        let out = child
            .wait_with_output()
            .map_err(|e| failed(e.to_string()))?;
        feeder
            .join()
            .unwrap_or_else(|_| Err(std::io::Error::other("the writer thread panicked")))
            .map_err(|e| failed(e.to_string()))?;
        if !out.status.success() {
            return Err(failed(format!(
                "dot exited with {}: {}",
                out.status,
                String::from_utf8_lossy(&out.stderr).trim()
            )));
        }
        write_atomic(path, &out.stdout).map_err(|e| failed(e.to_string()))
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

    #[test]
    fn render_writes_the_whole_file_and_no_temporary() {
        let d = Dfa::parse("!o U g").unwrap();
        let dir = std::env::temp_dir().join(format!("skillweave-dot-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("task.dot");
        d.render(&path).unwrap();
        assert_eq!(std::fs::read_to_string(&path).unwrap(), d.to_dot());
        let left: Vec<_> = std::fs::read_dir(&dir).unwrap().collect();
        assert_eq!(left.len(), 1, "only task.dot: {left:?}");
        let missing = dir.join("absent").join("task.dot");
        assert!(matches!(d.render(&missing), Err(DfaError::Render { .. })));
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
