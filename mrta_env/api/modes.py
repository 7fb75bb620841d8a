"""Observation modes of the env: what an agent observes, its action space and its action mask,
and how its actions become claims.

Three modes share one interface (:class:`ObservationMode`):

- :class:`FlatMode` (``observation="full"`` or ``"own"``): the flat SI vectors of
  :mod:`mrta_env.api.observations`; actions are env actions (0 = no new assignment,
  k = claim task id k - 1) over ``Discrete(max_tasks + 1)``.
- :class:`MaskMode` (``observation="none"``): no observation vector (an empty one, shape
  ``(0,)``), only the action mask, with env actions: for allocators that read the board
  view (every scripted allocator of :mod:`policies`), at a fraction of the cost.
- :class:`FeatureMode` (``observation="features"``): the count-independent vectors of
  :mod:`mrta_env.api.features`; actions are slot actions (0 = no new assignment, j = claim
  the task in slot j - 1) over ``Discrete(k_tasks + 1)``, whatever the team and task count.

Every mode builds the observations of all m robots at once; a robot that is not observed
(out of play) gets a zero vector whose mask allows only action 0.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any, Protocol

import gymnasium
import numpy as np

from ..sim.core import World
from ..sim.records import IN_PLAY
from ..sim.views import BoardView
from .features import (
    CLIP,
    FEATURE_MATE_NAMES,
    FEATURE_OWN_NAMES,
    FEATURE_TASK_NAMES,
    FeatureBuilder,
    Features,
)
from .observations import MATE_FEATURES, TASK_FEATURES, ObservationBuilder

__all__ = ["FeatureMode", "FlatMode", "MaskMode", "ObservationMode", "make_mode"]


class ObservationMode(Protocol):
    """What the env needs of an observation mode."""

    box: gymnasium.spaces.Box  # one robot's observation vector
    n_actions: int  # Discrete(n_actions); also the action mask's length
    slot_actions: bool  # actions name feature slots (else task ids + 1)

    def observe(self, board: BoardView, observed: np.ndarray,
                belief: Callable[[int], BoardView] | None = None
                ) -> tuple[np.ndarray, np.ndarray]:
        """``(obs (m, D) float32, masks (m, n_actions) int8)`` of every robot; rows of robots
        not ``observed`` are zeros with only action 0 allowed. ``belief`` (distributed mode)
        gives robot i's own view, from which its row is built instead of the truth
        ``board``."""

    def task_of(self, robot: int, action: int) -> int:
        """The task id that a non-zero action of ``robot`` names under the last observation,
        or -1 when it names none (an empty or masked feature slot); the env then checks that
        the robot may claim that task now."""

    def layout(self) -> dict[str, Any]:
        """Names and offsets of the observation vector's blocks."""


def _env_masks(world: World, observed: np.ndarray, n_actions: int
               ) -> tuple[np.ndarray, np.ndarray]:
    """``(claimable (m, n) bool of the observed robots, masks (m, n_actions) int8)`` for env
    actions (0 = no new assignment, k = claim task k - 1)."""
    claimable = world.claimable()
    claimable &= observed[:, None]
    masks = np.empty((world.m, n_actions), dtype=np.int8)
    masks[:, 0] = 1
    masks[:, 1:] = claimable
    return claimable, masks


class FlatMode:
    """The flat SI observation (``"full"`` or ``"own"``) with env actions."""

    slot_actions = False

    def __init__(self, world: World) -> None:
        self.world = world
        self.builder = ObservationBuilder(world)
        self.box = gymnasium.spaces.Box(self.builder.low, self.builder.high, dtype=np.float32)
        self.n_actions = world.capacity + 1

    def observe(self, board: BoardView, observed: np.ndarray,
                belief: Callable[[int], BoardView] | None = None
                ) -> tuple[np.ndarray, np.ndarray]:
        # the builder reads the world, and each robot's belief there in the distributed mode
        claimable, masks = _env_masks(self.world, observed, self.n_actions)
        obs = self.builder.build(claimable)
        if np.count_nonzero(observed) < len(observed):
            obs[~observed] = 0.0
        return obs, masks

    def task_of(self, robot: int, action: int) -> int:
        return action - 1  # the env checks that the robot may claim it now

    def layout(self) -> dict[str, Any]:
        lay = self.builder.layout
        return {"own": lay.own_names, "task_offset": lay.task_offset,
                "task_features": TASK_FEATURES, "n_task_slots": lay.n_tasks,
                "mate_offset": lay.mate_offset, "mate_features": MATE_FEATURES,
                "size": lay.size}


class MaskMode:
    """No observation vector (shape ``(0,)``), the action masks of env actions."""

    slot_actions = False

    def __init__(self, world: World) -> None:
        self.world = world
        empty = np.zeros(0, dtype=np.float32)
        self.box = gymnasium.spaces.Box(empty, empty, dtype=np.float32)
        self.n_actions = world.capacity + 1
        self._obs = np.zeros((world.m, 0), dtype=np.float32)

    def observe(self, board: BoardView, observed: np.ndarray,
                belief: Callable[[int], BoardView] | None = None
                ) -> tuple[np.ndarray, np.ndarray]:
        return self._obs, _env_masks(self.world, observed, self.n_actions)[1]

    def task_of(self, robot: int, action: int) -> int:
        return action - 1  # the env checks that the robot may claim it now

    def layout(self) -> dict[str, Any]:
        return {"own": (), "task_offset": 0, "task_features": (), "n_task_slots": 0,
                "mate_offset": 0, "mate_features": (), "size": 0}


class FeatureMode:
    """The count-independent features with slot actions."""

    slot_actions = True

    def __init__(self, world: World) -> None:
        self.world = world
        self.config = world.cfg.features
        self.builder = FeatureBuilder(self.config)
        self.box = gymnasium.spaces.Box(-CLIP, CLIP, (self.config.size,), dtype=np.float32)
        self.n_actions = self.config.n_actions
        self.features: Features | None = None

    def observe(self, board: BoardView, observed: np.ndarray,
                belief: Callable[[int], BoardView] | None = None
                ) -> tuple[np.ndarray, np.ndarray]:
        w = self.world
        env_masks = np.zeros((w.m, w.capacity + 1), dtype=bool)
        env_masks[:, 0] = True
        env_masks[:, 1:] = w.claimable()
        feats = self.builder.build(board, env_masks, observed) if belief is None else \
            self._from_beliefs(env_masks, observed, belief)
        self.features = feats
        return feats.obs, feats.masks.astype(np.int8)

    def _from_beliefs(self, env_masks: np.ndarray, observed: np.ndarray,
                      belief: Callable[[int], BoardView]) -> Features:
        """Each observed robot's row built from its own belief (teammates it believes in
        play, tasks it knows of); the others are zeros."""
        m, cfg = self.world.m, self.config
        out = Features(obs=np.zeros((m, cfg.size), dtype=np.float32),
                       slots=np.full((m, cfg.k_tasks), -1, dtype=np.int64),
                       masks=np.zeros((m, cfg.n_actions), dtype=bool))
        out.masks[:, 0] = True
        for i in np.flatnonzero(observed).tolist():
            view = belief(i)
            alive = np.asarray(view.status) <= IN_PLAY
            alive[i] = True
            row = self.builder.build(view, env_masks, alive)
            out.obs[i], out.slots[i], out.masks[i] = row.obs[i], row.slots[i], row.masks[i]
        return out

    def task_of(self, robot: int, action: int) -> int:
        feats = self.features
        if feats is None or not feats.masks[robot, action]:
            return -1
        return int(feats.slots[robot, action - 1])

    def layout(self) -> dict[str, Any]:
        cfg, own = self.config, len(FEATURE_OWN_NAMES)
        return {"own": FEATURE_OWN_NAMES, "task_offset": own,
                "task_features": FEATURE_TASK_NAMES, "n_task_slots": cfg.k_tasks,
                "mate_offset": own + len(FEATURE_TASK_NAMES) * cfg.k_tasks,
                "mate_features": FEATURE_MATE_NAMES, "size": cfg.size}

    @property
    def slots(self) -> np.ndarray:
        """(m, k_tasks) task id in each slot of the last observation, -1 when empty."""
        if self.features is None:
            return np.full((self.world.m, self.config.k_tasks), -1, dtype=np.int64)
        return self.features.slots


def make_mode(world: World) -> ObservationMode:
    """The observation mode of ``world.cfg.observation``."""
    kind = world.cfg.observation
    if kind == "features":
        return FeatureMode(world)
    return MaskMode(world) if kind == "none" else FlatMode(world)
