//! Placeholder for the `observation` module; see `shared/notes/architecture.md`.
