//! Placeholder for the `dynamics` module; see `shared/notes/architecture.md`.
