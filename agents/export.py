"""Export a stable-baselines3 actor to the skillweave skill format (one ``.safetensors`` file).

The file holds the deterministic actor as plain affine layers ``layers.{i}.weight`` (out x in,
float32) and ``layers.{i}.bias`` plus a JSON metadata document under the ``__metadata__`` key
``skillweave`` (schema: ``rust_core/src/policy/format.rs``). What is exported, per algorithm
(stable-baselines3 2.x module names):

- PPO / A2C (``ActorCriticPolicy``): ``mlp_extractor.policy_net`` then ``action_net``; the
  deterministic action is the Gaussian mean, which ``predict`` clips to the action box
  (``action.kind = "clip"``).
- SAC (``SACPolicy``): ``actor.latent_pi`` then ``actor.mu``; the deterministic action is
  ``tanh(mu)`` rescaled from [-1, 1] to the box (``action.kind = "tanh_squash"``).

Observation normalisation from a ``VecNormalize`` (``obs_rms.mean``, ``obs_rms.var``,
``clip_obs``, ``epsilon``) is stored so that the Rust core reproduces
``model.predict(vec_normalize.normalize_obs(obs), deterministic=True)`` from raw observations.
"""

from __future__ import annotations

import os
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import numpy.typing as npt
from gymnasium import spaces
from torch import nn

from skillweave._core import OBSERVATION_DIMS, SKILL_FORMAT_VERSION, Skill
from skillweave._types import F32

FORMAT_VERSION = SKILL_FORMAT_VERSION
"""The skill format's version (the core's; restated nowhere)."""


class ExportError(ValueError):
    """The model cannot be expressed in the skill format (unsupported layers, spaces or options)."""


@dataclass(frozen=True)
class ActorLayers:
    """The deterministic actor of a model as affine layers and its post-processing."""

    weights: list[F32]
    biases: list[F32]
    activation: str
    action_kind: str
    algorithm: str


@dataclass
class TrainingInfo:
    """Training summary stored in the metadata (``extra`` keys are kept verbatim)."""

    algorithm: str
    steps: int
    seed: int
    success_rate: float | None = None
    extra: dict[str, Any] = field(default_factory=dict)

    def to_json(self) -> dict[str, Any]:
        doc: dict[str, Any] = dict(self.extra)
        doc.update(algorithm=self.algorithm, steps=int(self.steps), seed=int(self.seed))
        if self.success_rate is not None:
            doc["success_rate"] = float(self.success_rate)
        return doc


_ACTIVATIONS: dict[type[nn.Module], str] = {nn.ReLU: "relu", nn.Tanh: "tanh"}


def _affine_chain(modules: Sequence[nn.Module], where: str) -> tuple[list[nn.Linear], str | None]:
    """Splits ``Linear, act, Linear, act, ...`` (SB3's ``create_mlp`` without output layer) into
    its linears and the shared activation; anything else cannot be expressed in the format."""
    kept = [(i, m) for i, m in enumerate(modules) if not isinstance(m, nn.Identity)]
    linears: list[nn.Linear] = []
    activation: str | None = None
    for pos, (i, m) in enumerate(kept):
        if pos % 2 == 0:
            if not isinstance(m, nn.Linear):
                raise ExportError(f"{where}[{i}]: expected Linear, found {type(m).__name__}")
            linears.append(m)
        else:
            name = _ACTIVATIONS.get(type(m))
            if name is None:
                raise ExportError(f"{where}[{i}]: unsupported module {type(m).__name__}")
            if activation not in (None, name):
                raise ExportError(f"{where}[{i}]: mixed activations {activation} and {name}")
            activation = name
    if len(kept) % 2 == 1:
        raise ExportError(f"{where}: the last Linear is not followed by an activation")
    return linears, activation


def _flatten_only(policy: Any, attr: str) -> None:
    from stable_baselines3.common.torch_layers import FlattenExtractor

    ext = getattr(policy, attr, None)
    if ext is not None and not isinstance(ext, FlattenExtractor):
        raise ExportError(f"{attr} is {type(ext).__name__}; only FlattenExtractor is supported")


def actor_layers(model: Any) -> ActorLayers:
    """Extracts the deterministic actor of a PPO, A2C or SAC model (MLP policy, Box spaces)."""
    from stable_baselines3.common.policies import ActorCriticPolicy
    from stable_baselines3.sac.policies import SACPolicy

    policy = model.policy
    if not isinstance(model.action_space, spaces.Box) or len(model.action_space.shape) != 1:
        raise ExportError(f"action space {model.action_space} is not a 1-D Box")
    if not isinstance(model.observation_space, spaces.Box):
        raise ExportError(f"observation space {model.observation_space} is not a Box")
    if getattr(model, "use_sde", False):
        raise ExportError("gSDE policies (use_sde=True) are not supported")
    if isinstance(policy, SACPolicy):
        _flatten_only(policy.actor, "features_extractor")
        hidden, act = _affine_chain(list(policy.actor.latent_pi), "actor.latent_pi")
        if not isinstance(policy.actor.mu, nn.Linear):
            raise ExportError(f"actor.mu is {type(policy.actor.mu).__name__}, expected Linear")
        linears = [*hidden, policy.actor.mu]
        kind, algo = "tanh_squash", type(model).__name__
    elif isinstance(policy, ActorCriticPolicy):
        _flatten_only(policy, "pi_features_extractor")
        if policy.squash_output:
            raise ExportError("squashed ActorCriticPolicy (gSDE squash) is not supported")
        hidden, act = _affine_chain(
            list(policy.mlp_extractor.policy_net), "mlp_extractor.policy_net"
        )
        if not isinstance(policy.action_net, nn.Linear):
            raise ExportError("action_net is not Linear")
        linears = [*hidden, policy.action_net]
        kind, algo = "clip", type(model).__name__
    else:
        raise ExportError(f"unsupported policy class {type(policy).__name__}")
    weights = [m.weight.detach().cpu().numpy().astype(np.float32) for m in linears]
    biases = [
        (m.bias.detach().cpu().numpy() if m.bias is not None else np.zeros(m.out_features)).astype(
            np.float32
        )
        for m in linears
    ]
    return ActorLayers(weights, biases, act or "relu", kind, algo)


def normalize_spec(vec_normalize: Any) -> dict[str, Any] | None:
    """The ``observation.normalize`` entry of a ``VecNormalize`` (None if it does not norm obs)."""
    if vec_normalize is None or not getattr(vec_normalize, "norm_obs", False):
        return None
    rms = vec_normalize.obs_rms
    if isinstance(rms, Mapping):
        raise ExportError("dict observation spaces are not supported")
    return {
        "mean": [float(x) for x in np.asarray(rms.mean, dtype=np.float64).ravel()],
        "var": [float(x) for x in np.asarray(rms.var, dtype=np.float64).ravel()],
        "clip": float(vec_normalize.clip_obs),
        "epsilon": float(vec_normalize.epsilon),
    }


def skill_metadata(
    actor: ActorLayers,
    *,
    goal: str,
    goal_xy: tuple[float, float],
    scenario_hash: str,
    action_low: Sequence[float],
    action_high: Sequence[float],
    training: TrainingInfo,
    normalize: dict[str, Any] | None = None,
    observation_id: str = "goal_relative_v1",
) -> dict[str, Any]:
    """The metadata document for an extracted actor."""
    sizes = [int(actor.weights[0].shape[1])] + [int(w.shape[0]) for w in actor.weights]
    obs: dict[str, Any] = {
        "id": observation_id,
        "dim": sizes[0],
        "params": {"goal_x": float(goal_xy[0]), "goal_y": float(goal_xy[1])},
    }
    if normalize is not None:
        obs["normalize"] = normalize
    return {
        "format_version": FORMAT_VERSION,
        "activation": actor.activation,
        "layer_sizes": sizes,
        "observation": obs,
        "action": {
            "kind": actor.action_kind,
            "low": [float(x) for x in action_low],
            "high": [float(x) for x in action_high],
        },
        "goal": goal,
        "scenario_hash": scenario_hash,
        "training": training.to_json(),
    }


def skill_from_layers(
    weights: Sequence[npt.ArrayLike],
    biases: Sequence[npt.ArrayLike],
    metadata: Mapping[str, Any],
) -> Skill:
    """The validated core skill of layers and a metadata document (the core writes the format:
    float32 tensors, the document under its metadata key)."""
    return Skill.from_arrays(list(weights), list(biases), dict(metadata))


def skill_bytes(
    weights: Sequence[npt.ArrayLike],
    biases: Sequence[npt.ArrayLike],
    metadata: Mapping[str, Any],
) -> bytes:
    """The bytes of a skill file holding layers and a metadata document (float32 tensors)."""
    return skill_from_layers(weights, biases, metadata).to_bytes()


def write_skill(
    path: str | os.PathLike[str],
    weights: Sequence[npt.ArrayLike],
    biases: Sequence[npt.ArrayLike],
    metadata: Mapping[str, Any],
) -> Path:
    """Writes layers and a metadata document as a skill file (float32 tensors), whole or not at
    all; the document is validated by the core first."""
    return Path(skill_from_layers(weights, biases, metadata).save(Path(path)))


def export_skill(
    model: Any,
    path: str | os.PathLike[str],
    *,
    goal: str,
    goal_xy: tuple[float, float],
    scenario_hash: str,
    vec_normalize: Any = None,
    training: TrainingInfo | None = None,
    observation_id: str = "goal_relative_v1",
) -> Path:
    """Writes the deterministic actor of an SB3 ``model`` (PPO, A2C or SAC) as a skill file.

    ``vec_normalize``: the ``VecNormalize`` the model was trained under, if any. ``training``
    defaults to the algorithm name, ``model.num_timesteps`` and ``model.seed`` (0 when unset).
    The observation transform must be ``observation_id`` with the goal point ``goal_xy``.
    """
    actor = actor_layers(model)
    expected = OBSERVATION_DIMS.get(observation_id)
    obs_dim = int(actor.weights[0].shape[1])
    if expected is not None and obs_dim != expected:
        raise ExportError(f"network input {obs_dim} != {observation_id} dimension {expected}")
    space = model.action_space
    if training is None:
        training = TrainingInfo(
            algorithm=actor.algorithm,
            steps=int(getattr(model, "num_timesteps", 0)),
            seed=int(model.seed) if getattr(model, "seed", None) is not None else 0,
        )
    meta = skill_metadata(
        actor,
        goal=goal,
        goal_xy=goal_xy,
        scenario_hash=scenario_hash,
        action_low=np.asarray(space.low, dtype=np.float64).tolist(),
        action_high=np.asarray(space.high, dtype=np.float64).tolist(),
        training=training,
        normalize=normalize_spec(vec_normalize),
        observation_id=observation_id,
    )
    return write_skill(path, actor.weights, actor.biases, meta)
