"""The training progress bar: one per skill and phase, naming both.

Owns :class:`PhaseBar`, a stable-baselines3 callback that draws a ``tqdm`` bar on stderr over the
env steps of one ``learn`` call, labelled with the skill's name and the phase (e.g. ``reach_l1
warm-up 1/2``). It replaces SB3's own ``progress_bar=True`` bar, which names neither.
"""

from __future__ import annotations

import sys
from typing import Any

from stable_baselines3.common.callbacks import BaseCallback


class PhaseBar(BaseCallback):
    """A progress bar over ``total`` env steps labelled ``"{skill} {phase}"``."""

    def __init__(self, skill: str, phase: str, total: int) -> None:
        super().__init__()
        self.label = f"{skill} {phase}"
        self.total = int(total)
        self.bar: Any = None

    def _on_training_start(self) -> None:
        from tqdm.auto import tqdm

        interactive = sys.stderr.isatty()
        self.bar = tqdm(
            total=self.total,
            desc=self.label,
            unit="step",
            unit_scale=True,
            file=sys.stderr,
            mininterval=0.2 if interactive else 5.0,
            dynamic_ncols=interactive,
        )

    def _on_step(self) -> bool:
        if self.bar is not None:
            self.bar.update(self.training_env.num_envs)
        return True

    def _on_training_end(self) -> None:
        if self.bar is not None:
            self.bar.close()
            self.bar = None
