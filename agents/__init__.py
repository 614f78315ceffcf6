"""Skill training with stable-baselines3, export to the Rust core, and composite policies."""
