"""Is the thesis's offline Hungarian schedule (4.2.1, "an optimal schedule was computed
offline") an optimum? Measured on tiny worlds against exhaustive enumeration.

The planning model is the schedule's own (:func:`policies.hungarian.plan_schedule`): robots
move in straight lines at ``speed``, inspections take no time, a robot holds a task from the
moment it leaves for it until it arrives (one robot per task at a time), and the makespan is
the time of the last inspection. :func:`best_makespan` tries every assignment of distinct
robots to each task's inspections and every visiting order of each robot, each executed by
:func:`execute` (the robot able to leave first goes first, ties to the lower index), and
keeps the shortest makespan. :func:`compare` counts the tiny worlds on which the Hungarian
schedule's makespan equals it.
"""

from __future__ import annotations

import functools
import itertools
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from policies.hungarian import plan_schedule

__all__ = ["HungarianCheck", "best_makespan", "compare", "execute", "tiny_world"]

TOLERANCE = 1e-9  # s: a schedule within this of the best is optimal


def execute(orders: Sequence[Sequence[int]], robot_xy: np.ndarray, task_xy: np.ndarray,
            speed: float = 1.0) -> float:
    """Makespan (s) of per-robot visiting ``orders`` (task indices): each robot drives in
    straight lines at ``speed`` m/s and leaves for its next task when it is there and the
    task is not held (a robot holds a task from leaving for it until it arrives); among
    robots waiting to leave, the one able to leave first goes first."""
    pos = [np.asarray(p, dtype=float) for p in robot_xy]
    txy = np.asarray(task_xy, dtype=float)
    nxt, ready = [0] * len(orders), [0.0] * len(orders)
    free_at: dict[int, float] = {}
    while True:
        waiting = [r for r in range(len(orders)) if nxt[r] < len(orders[r])]
        if not waiting:
            return max(ready, default=0.0)

        def leave(r: int) -> float:
            return max(ready[r], free_at.get(orders[r][nxt[r]], 0.0))

        r = min(waiting, key=lambda r: (leave(r), r))
        task, t0 = orders[r][nxt[r]], leave(r)
        ready[r] = free_at[task] = t0 + float(np.hypot(*(txy[task] - pos[r]))) / speed
        pos[r] = txy[task]
        nxt[r] += 1


def best_makespan(robot_xy: np.ndarray, task_xy: np.ndarray, required: Sequence[int],
                  speed: float = 1.0) -> float:
    """The shortest makespan (s) over every choice of ``required[j]`` distinct robots for
    each task j and every visiting order of each robot (exhaustive: tiny worlds only)."""
    m, n = len(robot_xy), len(task_xy)
    best = np.inf
    for pick in itertools.product(*(itertools.combinations(range(m), int(k))
                                    for k in required)):
        mine = [[j for j in range(n) if r in pick[j]] for r in range(m)]
        for orders in itertools.product(*(itertools.permutations(s) for s in mine)):
            best = min(best, execute(orders, robot_xy, task_xy, speed))
    return float(best)


def tiny_world(seed: int, robots: int = 3, tasks: int = 3
               ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """A tiny world of ``numpy.random.default_rng(seed)``: robot and task positions uniform
    in a 10 x 10 m square (to 0.1 m), 1 to 3 inspections per task."""
    rng = np.random.default_rng(seed)
    robot_xy = np.round(rng.uniform(-5, 5, (robots, 2)), 1)
    task_xy = np.round(rng.uniform(-5, 5, (tasks, 2)), 1)
    return robot_xy, task_xy, rng.integers(1, min(3, robots) + 1, tasks)


@dataclass(frozen=True)
class HungarianCheck:
    """``optimal`` of ``worlds`` tiny worlds (seeds ``first`` ..) where the Hungarian
    schedule's makespan equals the best; its mean and largest ratio to the best."""

    worlds: int
    first: int
    optimal: int
    mean_ratio: float
    max_ratio: float

    def sentence(self) -> str:
        """The finding in one line of Markdown."""
        return (f"the offline schedule reaches the optimal makespan on only {self.optimal} "
                f"of {self.worlds} tiny worlds (3 robots, 3 tasks, 1-3 inspections; seeds "
                f"{self.first}-{self.first + self.worlds - 1}); its makespan is "
                f"{self.mean_ratio:.2f}x the optimum on average and up to "
                f"{self.max_ratio:.2f}x")


@functools.lru_cache(maxsize=8)
def compare(worlds: int = 30, first: int = 1) -> HungarianCheck:
    """Plan the Hungarian schedule (speed 1 m/s) on the tiny worlds of seeds ``first`` ..
    ``first + worlds - 1`` and compare each makespan with :func:`best_makespan`."""
    ratios = []
    for seed in range(first, first + worlds):
        robot_xy, task_xy, required = tiny_world(seed)
        plan = plan_schedule(robot_xy, task_xy, required, speed=1.0).makespan
        ratios.append(plan / best_makespan(robot_xy, task_xy, required))
    r = np.asarray(ratios)
    return HungarianCheck(worlds, first, int((r <= 1.0 + TOLERANCE).sum()), float(r.mean()),
                          float(r.max()))
