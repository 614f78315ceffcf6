//! Placeholder for the `dfa` module; see `shared/notes/architecture.md`.
