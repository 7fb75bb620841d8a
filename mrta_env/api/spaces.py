"""The env's spaces: one observation and one action space object per agent (PettingZoo's API
test expects the same object at every call) and the global state space.

The spaces are kept on the instance, built on first use: a ``functools.cache`` on the env's
methods would keep every env ever made alive.
"""

from __future__ import annotations

import gymnasium
import numpy as np

from ..config import EnvConfig
from .modes import ObservationMode

__all__ = ["ACTION_SPACES", "SpaceBook"]

# (config, action space, meaning) of each kind of action: what :meth:`SpaceBook.action` builds
ACTION_SPACES: tuple[tuple[str, str, str], ...] = (
    ("``action_mode=\"allocate\"`` (default)", "``Discrete(max_tasks + 1)``",
     "0: no new assignment (carry on, or stay free); k: claim task id k - 1 (ids in arrival "
     "order; for a task file, its row order)"),
    ("``observation=\"features\"``", "``Discrete(k_tasks + 1)`` (7 by default)",
     "0: no new assignment; j: claim the task in slot j - 1 of the last observation "
     "(``infos[agent][\"slots\"]``), whatever the team and task count"),
    ("``action_mode=\"wheels\"``", "``Box(-v, v, (2,), float32)``, v = "
     "``robot.max_wheel_speed`` (0.5)",
     "left and right wheel rim speeds (m/s), controller bypassed; a free robot that drives "
     "onto a claimable task claims and inspects it"),
)


class SpaceBook:
    """Spaces of one env: ``m`` robots observed through ``mode``."""

    def __init__(self, config: EnvConfig, mode: ObservationMode, m: int) -> None:
        self.config, self.mode, self.m = config, mode, m
        self._observation: dict[str, gymnasium.spaces.Space] = {}
        self._action: dict[str, gymnasium.spaces.Space] = {}
        self._state: gymnasium.spaces.Box | None = None

    @property
    def mask_key(self) -> str:
        """``action_mask`` (allocate mode) or ``claimable`` (wheels mode)."""
        return "action_mask" if self.config.action_mode == "allocate" else "claimable"

    def observation(self, agent: str) -> gymnasium.spaces.Space:
        space = self._observation.get(agent)
        if space is None:
            space = self._observation[agent] = gymnasium.spaces.Dict({
                "observation": self.mode.box,
                self.mask_key: gymnasium.spaces.Box(0, 1, (self.mode.n_actions,),
                                                    dtype=np.int8),
            })
        return space

    def action(self, agent: str) -> gymnasium.spaces.Space:
        space = self._action.get(agent)
        if space is None:
            if self.config.action_mode == "wheels":
                top = self.config.robot.max_wheel_speed
                space = gymnasium.spaces.Box(-top, top, (2,), dtype=np.float32)
            else:
                space = gymnasium.spaces.Discrete(self.mode.n_actions)
            self._action[agent] = space
        return space

    @property
    def state(self) -> gymnasium.spaces.Box:
        """Every robot's observation vector, concatenated in index order: ``(m * D,)``."""
        if self._state is None:
            box = self.mode.box
            self._state = gymnasium.spaces.Box(np.tile(box.low, self.m),
                                               np.tile(box.high, self.m), dtype=np.float32)
        return self._state
