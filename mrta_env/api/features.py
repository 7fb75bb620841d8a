"""Count-independent observation features (the learned allocator's observation).

Every robot sees the same fixed-size vector whatever the team size (5 to 20) and task count
(6 to 24): its own state and a few team-level numbers, the ``k_tasks`` nearest tasks it may
claim (nearest first) and the ``k_mates`` nearest teammates in play. The policy's action is a
slot: ``0`` = no new assignment, ``j >= 1`` = claim the task in slot ``j - 1``;
:meth:`FeatureBuilder.to_env_actions` maps slots back to the env's ``Discrete(max_tasks + 1)``.

Everything is computed from what the allocators may read (the shared
:class:`mrta_env.sim.views.BoardView` and each robot's action mask), never from ``env.world``.
The elements of each block, with their scales, are declared once in
:data:`FEATURE_OWN_ELEMENTS`, :data:`FEATURE_TASK_ELEMENTS` and :data:`FEATURE_MATE_ELEMENTS`
(the env's docstring and the documentation print them as a table:
:func:`mrta_env.api.tables.feature_table`).

Slots are ordered nearest first; empty slots are zeros. Every value is clipped into
[-10, 10].

Why these: the scripted allocators that do best rank robot-task pairs by distance, and a
claim lost to a nearer robot leaves the loser idle until the next event, so each slot carries
both the distance and the competition for that task (how many free robots are nearer, by how
much). Inspections left and the density of nearby tasks (the spatial queue's look-ahead) let
the policy prefer tasks that keep robots busy and finish the long tasks first.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..config.observation import FEATURE_MATE, FEATURE_OWN, FEATURE_TASK, FeatureConfig
from ..sim.geometry import distances
from ..sim.records import Status
from ..sim.views import BoardView

__all__ = ["FEATURE_MATE_ELEMENTS", "FEATURE_MATE_NAMES", "FEATURE_OWN_ELEMENTS",
           "FEATURE_OWN_NAMES", "FEATURE_TASK_ELEMENTS", "FEATURE_TASK_NAMES", "FeatureBuilder",
           "FeatureConfig", "Features", "observe"]

FAR = 40.0  # m: stands in for "no such robot" in distance features (> the 28 m diagonal)
CLIP = 10.0  # every feature is clipped into [-CLIP, CLIP]

OWN, TASK, MATE = FEATURE_OWN, FEATURE_TASK, FEATURE_MATE
# (name, meaning, scale) of each element of each block, in vector order
FEATURE_OWN_ELEMENTS: tuple[tuple[str, str, str], ...] = (
    ("free", "free (may claim now)", "0/1"),
    ("x", "own GPS x", "/ half_extent (10 m)"),
    ("y", "own GPS y", "/ half_extent (10 m)"),
    ("claimable_tasks", "tasks I may claim", "/ 24"),
    ("free_robots", "free robots in play", "/ 20"),
    ("robots", "robots in play", "/ 20"),
    ("tasks_on_board", "tasks on the board", "/ 24"),
    ("inspections_left", "inspections left on the board", "/ 100"),
    ("time", "simulation time", "/ 300 s"),
    ("more_arrivals", "more tasks will arrive", "0/1"),
)
FEATURE_TASK_ELEMENTS: tuple[tuple[str, str, str], ...] = (
    ("filled", "the slot holds a task (the k_tasks nearest I may claim)", "0/1"),
    ("dx", "x from me to the task", "/ 10 m"),
    ("dy", "y from me to the task", "/ 10 m"),
    ("distance", "distance to the task", "/ 20 m"),
    ("remaining", "inspections left", "/ 5"),
    ("nearer_free_robots", "free robots that may claim it and are nearer than me (at most 4)",
     "/ 4"),
    ("distance_gap", "my distance minus the nearest other such robot's (+-20 m; -20 m if "
     "none)", "/ 10 m"),
    ("contenders", "free robots that may claim it", "/ 20"),
    ("density", "sum of 1 / max(d, 1 m) over the other tasks on the board", "/ 5"),
)
FEATURE_MATE_ELEMENTS: tuple[tuple[str, str, str], ...] = (
    ("filled", "the slot holds a teammate (the k_mates nearest in play)", "0/1"),
    ("dx", "x from me to it", "/ 10 m"),
    ("dy", "y from me to it", "/ 10 m"),
    ("distance", "distance to it", "/ 20 m"),
    ("free", "it is free", "0/1"),
    ("nearest_task_distance", "its distance to the nearest task it may claim (40 m if none)",
     "/ 20 m"),
)
FEATURE_OWN_NAMES = tuple(name for name, _, _ in FEATURE_OWN_ELEMENTS)
FEATURE_TASK_NAMES = tuple(name for name, _, _ in FEATURE_TASK_ELEMENTS)
FEATURE_MATE_NAMES = tuple(name for name, _, _ in FEATURE_MATE_ELEMENTS)
SLOT_NEARER = 5  # index in a task slot: free robots nearer than me, / 4


@dataclass(frozen=True)
class Features:
    """One decision's features for m robots: ``obs`` (m, size) float32, ``slots`` (m, k_tasks)
    task id per slot or -1, ``masks`` (m, k_tasks + 1) bool policy action masks."""

    obs: np.ndarray
    slots: np.ndarray
    masks: np.ndarray


class FeatureBuilder:
    """Builds :class:`Features` from a board view and the env's action masks."""

    def __init__(self, config: FeatureConfig | None = None) -> None:
        self.config = config or FeatureConfig()

    def build(self, board: BoardView, env_masks: np.ndarray, alive: np.ndarray) -> Features:
        """``env_masks`` (m, max_tasks + 1) the env's action masks (rows of robots out of
        play are ignored), ``alive`` (m,) bool robots in play. Robots out of play get a zero
        observation whose only valid action is 0."""
        cfg = self.config
        m = len(alive)
        alive = np.asarray(alive, dtype=bool)
        xy = np.asarray(board.poses[:, :2], dtype=float)
        eligible = np.asarray(env_masks[:, 1:], dtype=bool) & alive[:, None]
        free = (board.status == Status.FREE) & alive
        eligible &= free[:, None]
        d = distances(xy, board.task_xy)  # (m, n) m
        obs = np.zeros((m, cfg.size), dtype=np.float32)
        slots = np.full((m, cfg.k_tasks), -1, dtype=np.int64)
        masks = np.zeros((m, cfg.n_actions), dtype=bool)
        masks[:, 0] = True
        obs[:, :OWN] = self._own(board, xy, eligible, free, alive)
        task_block = self._tasks(board, d, eligible, slots, masks)
        obs[:, OWN:OWN + TASK * cfg.k_tasks] = task_block
        if cfg.k_mates:
            obs[:, OWN + TASK * cfg.k_tasks:] = self._mates(xy, d, eligible, free, alive)
        obs[~alive] = 0.0
        np.clip(obs, -CLIP, CLIP, out=obs)
        return Features(obs=obs, slots=slots, masks=masks)

    def _own(self, board: BoardView, xy: np.ndarray, eligible: np.ndarray, free: np.ndarray,
             alive: np.ndarray) -> np.ndarray:
        h = self.config.half_extent
        m = len(alive)
        on = np.asarray(board.on_board, dtype=bool)
        team = np.array([free.sum() / 20.0, alive.sum() / 20.0, on.sum() / 24.0,
                         board.remaining[on].sum() / 100.0, board.time / 300.0,
                         float(board.more_arrivals)])
        out = np.zeros((m, OWN))
        out[:, 0] = free
        out[:, 1:3] = xy / h
        out[:, 3] = eligible.sum(axis=1) / 24.0
        out[:, 4:] = team
        return out

    def _tasks(self, board: BoardView, d: np.ndarray, eligible: np.ndarray, slots: np.ndarray,
               masks: np.ndarray) -> np.ndarray:
        cfg = self.config
        m, n = d.shape
        k = cfg.k_tasks
        h = cfg.half_extent
        out = np.zeros((m, k, TASK))
        if n == 0 or not eligible.any():
            return out.reshape(m, -1)
        # competition: among the free robots that may claim task j, how many are nearer
        dj = np.where(eligible, d, np.inf)
        key = dj + np.arange(m)[:, None] * 1e-9  # ties to the lower robot index, as the env
        nearer = (key[None, :, :] < key[:, None, :]).sum(axis=1)  # (m, n)
        order = np.sort(dj, axis=0)
        best, second = order[0], order[1] if m > 1 else np.full(n, np.inf)
        other = np.where(nearer == 0, second[None, :], best[None, :])  # nearest other (m)
        gap = np.clip(d - other, -2 * h, 2 * h)  # no other robot: -20 m, far ahead
        contenders = eligible.sum(axis=0)
        txy = board.task_xy
        on = np.asarray(board.on_board, dtype=bool)
        dt = distances(txy, txy)
        inv = np.where(on[None, :] & ~np.eye(n, dtype=bool), 1.0 / np.maximum(dt, 1.0), 0.0)
        density = inv.sum(axis=1)
        rank = np.argsort(np.where(eligible, d, np.inf), axis=1, kind="stable")[:, :k]
        for slot in range(min(k, n)):
            task = rank[:, slot]
            ok = eligible[np.arange(m), task]
            r = np.flatnonzero(ok)
            t = task[r]
            slots[r, slot] = t
            masks[r, slot + 1] = True
            rel = txy[t] - board.poses[r, :2]
            out[r, slot] = np.column_stack([
                np.ones(len(r)), rel[:, 0] / h, rel[:, 1] / h, d[r, t] / (2 * h),
                board.remaining[t] / 5.0, np.minimum(nearer[r, t], 4) / 4.0,
                gap[r, t] / h, contenders[t] / 20.0, density[t] / 5.0])
        return out.reshape(m, -1)

    def _mates(self, xy: np.ndarray, d: np.ndarray, eligible: np.ndarray, free: np.ndarray,
               alive: np.ndarray) -> np.ndarray:
        cfg = self.config
        m = len(alive)
        h = cfg.half_extent
        out = np.zeros((m, cfg.k_mates, MATE))
        dr = distances(xy, xy)
        dr = np.where(alive[None, :] & ~np.eye(m, dtype=bool), dr, np.inf)
        nearest_task = np.where(eligible, d, np.inf).min(axis=1) if d.shape[1] else \
            np.full(m, np.inf)
        nearest_task = np.minimum(nearest_task, FAR)
        order = np.argsort(dr, axis=1, kind="stable")
        for slot in range(min(cfg.k_mates, m - 1)):
            mate = order[:, slot]
            r = np.flatnonzero(np.isfinite(dr[np.arange(m), mate]))
            j = mate[r]
            rel = xy[j] - xy[r]
            out[r, slot] = np.column_stack([
                np.ones(len(r)), rel[:, 0] / h, rel[:, 1] / h, dr[r, j] / (2 * h),
                free[j].astype(float), nearest_task[j] / (2 * h)])
        return out.reshape(m, -1)

    @staticmethod
    def to_env_actions(slot_actions: np.ndarray, features: Features, invalid: str = "raise"
                       ) -> np.ndarray:
        """Env actions (m,) from policy slot actions (m,): 0 stays 0, slot j claims task
        ``slots[:, j - 1]`` (env action ``task + 1``). A masked slot raises ``ValueError``
        (``invalid="raise"``) or counts as 0, no new assignment (``invalid="wait"``)."""
        a = np.asarray(slot_actions, dtype=np.int64).reshape(-1)
        m = len(features.slots)
        if a.shape != (m,) or (a < 0).any() or (a >= features.masks.shape[1]).any():
            raise ValueError(f"expected {m} slot actions in [0, {features.masks.shape[1] - 1}],"
                             f" got {a.tolist()}")
        bad = ~features.masks[np.arange(m), a]
        if bad.any():
            if invalid != "wait":
                raise ValueError(f"masked slot action(s) {a[bad].tolist()} for robot(s) "
                                 f"{np.flatnonzero(bad).tolist()}")
            a = np.where(bad, 0, a)
        out = np.zeros(m, dtype=np.int64)
        go = a > 0
        out[go] = features.slots[np.flatnonzero(go), a[go] - 1] + 1
        return out


def observe(builder: FeatureBuilder, agents: Sequence[str], max_tasks: int,
            observations: Mapping[str, Any], infos: Mapping[str, Any],
            in_play: Iterable[str] | None = None) -> Features:
    """Features of one env decision: ``agents`` all robot names in index order,
    ``observations`` / ``infos`` as the env returned them, ``in_play`` the robots to treat as
    in play (default: those with an observation)."""
    m = len(agents)
    masks = np.zeros((m, max_tasks + 1), dtype=np.int8)
    masks[:, 0] = 1
    alive = np.zeros(m, dtype=bool)
    playing = set(observations if in_play is None else in_play)
    for i, agent in enumerate(agents):
        if agent in playing and agent in observations:
            alive[i] = True
            masks[i] = observations[agent]["action_mask"]
    board = next(iter(infos.values()))["board"]
    return builder.build(board, masks, alive)
