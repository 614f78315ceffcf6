//! Placeholder for the `ltl` module; see `shared/notes/architecture.md`.
