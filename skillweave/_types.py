"""Shared type aliases for the Python packages (`skillweave`, `envs`, `agents`).

One place for the array aliases that annotate the public API: import them from here instead of
restating ``npt.NDArray[...]`` per module.
"""

from __future__ import annotations

from typing import Literal, TypeAlias

import numpy as np
import numpy.typing as npt

F64: TypeAlias = npt.NDArray[np.float64]
"""A float64 array (states, sets, boxes)."""

F32: TypeAlias = npt.NDArray[np.float32]
"""A float32 array (observations, network tensors)."""

I64: TypeAlias = npt.NDArray[np.int64]
"""An int64 array (indices, counts)."""

BoolArr: TypeAlias = npt.NDArray[np.bool_]
"""A boolean array (masks)."""

Precision: TypeAlias = Literal["f64", "f32"]
"""The arithmetic a skill's network is evaluated in (the core's ``precision`` argument)."""

__all__ = ["F64", "F32", "I64", "BoolArr", "Precision"]
