"""Skill training with stable-baselines3, export to the Rust core, and composite policies.

The public names are re-exported here (``agents.CompositePolicy``, ``agents.TrainConfig``, ...)
and imported on first use, so that ``import agents`` stays cheap and pulls in neither torch nor
stable-baselines3 (only the training names need them: the ``train`` extra).
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from agents.composite import CompositePolicy, run_episode
    from agents.evaluate import SuccessReport, success_report
    from agents.manifest import Manifest, ManifestError, read_manifest
    from agents.monitor import MonitoredPolicy, MonitoredRun, monitored_rollout
    from agents.skill_gate import InteropError, ParityError, ParityReport
    from agents.skills_table import EvalSettings, evaluate_skills, skills_table
    from agents.train import RewardSpec, SkillResult, TrainConfig, train_all, train_skill

_EXPORTS = {
    "CompositePolicy": "agents.composite",
    "run_episode": "agents.composite",
    "SuccessReport": "agents.evaluate",
    "success_report": "agents.evaluate",
    "Manifest": "agents.manifest",
    "ManifestError": "agents.manifest",
    "read_manifest": "agents.manifest",
    "MonitoredPolicy": "agents.monitor",
    "MonitoredRun": "agents.monitor",
    "monitored_rollout": "agents.monitor",
    "InteropError": "agents.skill_gate",
    "ParityError": "agents.skill_gate",
    "ParityReport": "agents.skill_gate",
    "EvalSettings": "agents.skills_table",
    "evaluate_skills": "agents.skills_table",
    "skills_table": "agents.skills_table",
    "RewardSpec": "agents.train",
    "SkillResult": "agents.train",
    "TrainConfig": "agents.train",
    "train_all": "agents.train",
    "train_skill": "agents.train",
}
"""Public name -> the module that defines it."""

__all__ = [
    "CompositePolicy",
    "EvalSettings",
    "InteropError",
    "Manifest",
    "ManifestError",
    "MonitoredPolicy",
    "MonitoredRun",
    "ParityError",
    "ParityReport",
    "RewardSpec",
    "SkillResult",
    "SuccessReport",
    "TrainConfig",
    "evaluate_skills",
    "monitored_rollout",
    "read_manifest",
    "run_episode",
    "skills_table",
    "success_report",
    "train_all",
    "train_skill",
]


def __getattr__(name: str) -> Any:
    """Imports a re-exported name's module on first use (PEP 562)."""
    module = _EXPORTS.get(name)
    if module is None:
        raise AttributeError(f"module 'agents' has no attribute {name!r}")
    value = getattr(importlib.import_module(module), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted({*globals(), *_EXPORTS})
