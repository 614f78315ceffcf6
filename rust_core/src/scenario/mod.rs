//! Placeholder for the `scenario` module; see `shared/notes/architecture.md`.
