"""Two physics-model remedies for robots that block each other (``inspection`` section):

- :func:`clear_spot`: where a robot retiring with ``retired_robots="stay"`` parks so that it
  does not stand in front of a task still to be done (at least ``park_clearance`` m from
  every such task);
- :class:`ProgressWatch`: the progress watchdog (``give_up_after`` s) that finds holders
  whose distance to their task has stopped shrinking.
"""

from __future__ import annotations

import numpy as np

from ..config import ArenaConfig
from . import fmath
from .reach import obstacle_distance, wall_distance

__all__ = ["PROGRESS_STEP", "ProgressWatch", "clear_spot"]

PROGRESS_STEP = 0.1  # m: a holder makes progress when it gets this much closer than before
RINGS = np.arange(0.25, 4.01, 0.25)  # m: candidate parking distances from the robot
BEARINGS = np.linspace(0.0, 2.0 * np.pi, 24, endpoint=False)  # rad


def clear_spot(xy: np.ndarray, tasks_xy: np.ndarray, others_xy: np.ndarray,
               arena: ArenaConfig, radius: float, clearance: float) -> np.ndarray | None:
    """The nearest candidate point (rings of :data:`RINGS` m x :data:`BEARINGS` around the
    robot at ``xy`` (2,) m) at least ``clearance`` (m) from every task of ``tasks_xy`` (k, 2),
    two robot radii clear of ``others_xy`` (robots, (j, 2)), of the walls and of the
    obstacles; None when ``xy`` is already clear or no candidate is."""
    xy = np.asarray(xy, dtype=float)
    if len(tasks_xy) == 0 or clearance <= 0:
        return None
    if np.hypot(*(tasks_xy - xy).T).min() >= clearance:
        return None
    ring = np.repeat(RINGS, len(BEARINGS))
    angle = np.tile(BEARINGS, len(RINGS))
    cand = xy + np.column_stack([ring * fmath.cos(angle), ring * fmath.sin(angle)])
    ok = wall_distance(cand, arena) >= 2.0 * radius
    for ob in arena.obstacles:
        ok &= obstacle_distance(cand, ob) >= 2.0 * radius
    d_task = np.hypot(cand[:, None, 0] - tasks_xy[None, :, 0],
                      cand[:, None, 1] - tasks_xy[None, :, 1]).min(axis=1)
    ok &= d_task >= clearance
    if len(others_xy):
        d_bot = np.hypot(cand[:, None, 0] - others_xy[None, :, 0],
                         cand[:, None, 1] - others_xy[None, :, 1]).min(axis=1)
        ok &= d_bot >= 2.0 * radius + 0.05
    if not ok.any():
        return None
    return cand[int(np.flatnonzero(ok)[0])]  # rings are in increasing distance


class ProgressWatch:
    """Per holder, the closest it came to its task (m) and when (s)."""

    def __init__(self, m: int, timeout: float) -> None:
        self.timeout = float(timeout)
        self.best = np.full(m, np.inf)
        self.since = np.zeros(m)

    def start(self, robot: int, time: float) -> None:
        """``robot`` claimed a task at ``time`` (s)."""
        self.best[robot] = np.inf
        self.since[robot] = time

    def stuck(self, going: np.ndarray, dist: np.ndarray, time: float) -> np.ndarray:
        """The robots of ``going`` (indices; ``dist`` their distances to their tasks, m) that
        made no progress for longer than the timeout at ``time`` (s)."""
        better = dist < self.best[going] - PROGRESS_STEP
        self.best[going[better]] = dist[better]
        self.since[going[better]] = time
        return going[time - self.since[going] > self.timeout]
