//! Placeholder for the `envcore` module; see `shared/notes/architecture.md`.
