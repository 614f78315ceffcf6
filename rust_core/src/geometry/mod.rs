//! Placeholder for the `geometry` module; see `shared/notes/architecture.md`.
