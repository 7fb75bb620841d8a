"""Progress bars of ``mrta train`` (tqdm, on stderr): the behaviour-cloning warm start's
teacher episodes and fitting epochs, and the PPO steps.

PPO collects whole rollouts (``n_steps`` steps of every sub-env, one per robot of every env
copy), so a run takes its step count rounded up to whole rollouts; :func:`planned_steps` says
how many, the bar's total is that count and the bar ends there.
"""

from __future__ import annotations

import sys
from typing import Any

from stable_baselines3.common.callbacks import BaseCallback

__all__ = ["PpoProgress", "bar", "planned_steps"]


def bar(total: int, desc: str, unit: str, enabled: bool = True) -> Any:
    """A tqdm bar on stderr, or None when disabled or tqdm is missing."""
    if not enabled:
        return None
    try:
        from tqdm import tqdm
    except ImportError:  # tqdm is in the train extra; without it, no bar
        return None
    return tqdm(total=total, desc=desc, unit=unit, file=sys.stderr, dynamic_ncols=True,
                smoothing=0.1)


def planned_steps(steps: int, rollout: int) -> int:
    """``steps`` robot decisions rounded up to whole rollouts of ``rollout`` steps (0 stays
    0)."""
    return -(-max(0, int(steps)) // int(rollout)) * int(rollout)


class PpoProgress(BaseCallback):
    """A bar over ``total`` PPO steps (robot decisions), advanced by the number of sub-envs at
    every vector step; it ends at ``total`` when training runs to the end."""

    def __init__(self, total: int) -> None:
        super().__init__()
        self.total = int(total)
        self.pbar: Any = None

    def _on_training_start(self) -> None:
        self.pbar = bar(self.total, "PPO", "step")

    def _on_step(self) -> bool:
        if self.pbar is not None:
            self.pbar.update(min(self.training_env.num_envs, self.total - self.pbar.n))
        return True

    def _on_training_end(self) -> None:
        if self.pbar is not None:
            self.pbar.close()
