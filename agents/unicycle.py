"""The exact-discretised unicycle step in NumPy, for the teachers and the provable training.

Owns :func:`unicycle_step`: the same step as ``rust_core/src/dynamics/unicycle.rs`` (constant
inputs over ``tau``, heading advanced by half the turn for the chord), batched over states.
"""

from __future__ import annotations

import numpy as np

from skillweave._types import F64


def unicycle_step(states: F64, u: F64, noise: F64, tau: float) -> F64:
    """(N, 3) states after one step of the (N, 2) inputs ``u`` and the (N, 3) additive ``noise``."""
    z = 0.5 * u[:, 1] * tau
    sinc = np.where(np.abs(z) < 1e-9, 1.0, np.sin(z) / np.where(z == 0, 1.0, z))
    length = u[:, 0] * tau * sinc
    phi = states[:, 2] + z
    return np.asarray(
        states
        + np.stack([length * np.cos(phi), length * np.sin(phi), tau * u[:, 1]], axis=1)
        + noise,
        dtype=np.float64,
    )
