"""Task arrival processes: static (all at t = 0), scheduled (times from the task list) and a
seeded Poisson process that places tasks by the thesis's rules."""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from ..config import ArrivalConfig, TaskSpec
from .placement import find_position
from .scenario import PoissonPlan


class ListArrivals:
    """Tasks from a list; ids are list positions. ``scheduled=False`` puts all at t = 0."""

    def __init__(self, tasks: Sequence[TaskSpec], scheduled: bool) -> None:
        self.tasks = list(tasks)
        self.times = np.array([t.arrival_time if scheduled else 0.0 for t in self.tasks])
        self.capacity = len(self.tasks)
        self._order = np.argsort(self.times, kind="stable")
        self._next = 0
        self.deferred = 0  # a list never waits for room

    def reset(self, rng: np.random.Generator) -> None:
        self._next = 0

    @property
    def next_time(self) -> float:
        """Time (s) of the next arrival, ``inf`` when none is left."""
        if self._next >= len(self._order):
            return math.inf
        return float(self.times[self._order[self._next]])

    def pop_due(self, time: float, board_xy: np.ndarray) -> list[tuple[int, TaskSpec]]:
        """(id, spec) of every task due at or before ``time`` (s), in arrival order."""
        out = []
        while self._next < len(self._order) and self.times[self._order[self._next]] <= time:
            i = int(self._order[self._next])
            out.append((i, self.tasks[i]))
            self._next += 1
        return out


class PoissonArrivals:
    """``max_tasks`` tasks, ``initial`` of them at t = 0 and the rest as a Poisson process of
    ``rate`` tasks per second. Each position is drawn when the task arrives, at least
    ``min_separation`` (m) from the tasks still on the board, ``wall_margin`` (m) from the
    walls and where a robot can reach it (``plan.reach``: outside obstacles, at least the
    robot's radius from walls and obstacles, connected to the start poses); ids are in
    arrival order.

    A full board: when no such position is found (the tasks on the board leave no room), the
    arrival waits, and so do the ones due after it, until a task completes and frees room;
    it then arrives at that later time (its ``arrival_time`` in the board and the metrics).
    :attr:`deferred` counts the arrivals that waited. Nothing is dropped and ``step`` never
    raises for a crowded board."""

    def __init__(self, cfg: ArrivalConfig, half_extent: tuple[float, float],
                 plan: PoissonPlan | None = None) -> None:
        self.cfg = cfg
        self.half_extent = half_extent
        self.capacity = cfg.max_tasks
        self._allowed = None if plan is None else plan.reach.reachable
        self._times = np.zeros(0)
        self._next = 0
        self._blocked_at: int | None = None  # tasks on the board when placement last failed
        self._waiting = 0  # arrivals with a smaller index were due while the board was full
        self.deferred = 0
        self._rng = np.random.default_rng(0)

    def reset(self, rng: np.random.Generator) -> None:
        self._rng = rng
        n_later = self.cfg.max_tasks - self.cfg.initial
        gaps = rng.exponential(1.0 / self.cfg.rate, size=n_later)
        self._times = np.concatenate([np.zeros(self.cfg.initial), np.cumsum(gaps)])
        self._next = 0
        self._blocked_at = None
        self._waiting = 0
        self.deferred = 0

    @property
    def next_time(self) -> float:
        return math.inf if self._next >= len(self._times) else float(self._times[self._next])

    def pop_due(self, time: float, board_xy: np.ndarray) -> list[tuple[int, TaskSpec]]:
        """Arrivals due at or before ``time``; ``board_xy`` holds the active tasks (k x 2).
        A due arrival that finds no room stays due (see the class docstring)."""
        out: list[tuple[int, TaskSpec]] = []
        xy = np.asarray(board_xy, dtype=float).reshape(-1, 2)
        if self._blocked_at is not None:
            self._waiting = max(self._waiting,
                                int(np.searchsorted(self._times, time, side="right")))
            if len(xy) >= self._blocked_at:
                return out  # no task left the board since the last try: still no room
        self._blocked_at = None
        lo, hi = self.cfg.inspections_range
        margin = self.cfg.wall_margin
        while self._next < len(self._times) and self._times[self._next] <= time:
            found = find_position(self._rng, self.half_extent, margin,
                                  self.cfg.min_separation, xy, self._allowed)
            if found is None:
                self._blocked_at = len(xy)
                self._waiting = max(self._waiting,
                                    int(np.searchsorted(self._times, time, side="right")))
                break
            x, y = found
            k = int(self._rng.integers(lo, hi + 1))
            due = float(self._times[self._next])
            self.deferred += self._next < self._waiting
            spec = TaskSpec(x=x, y=y, inspections=k, arrival_time=due)
            out.append((self._next, spec))
            xy = np.vstack([xy, (x, y)])
            self._next += 1
        return out


ArrivalProcess = ListArrivals | PoissonArrivals


def make_arrivals(cfg: ArrivalConfig, tasks: Sequence[TaskSpec] | PoissonPlan | None,
                  half_extent: tuple[float, float]) -> ArrivalProcess:
    """The arrival process for a config: a list (static / scheduled) or a Poisson process
    (``tasks`` is then the scenario's :class:`~mrta_env.sim.scenario.PoissonPlan`)."""
    if cfg.mode == "poisson":
        return PoissonArrivals(cfg, half_extent, tasks if isinstance(tasks, PoissonPlan)
                               else None)
    assert tasks is not None and not isinstance(tasks, PoissonPlan)
    return ListArrivals(tasks, scheduled=cfg.mode == "scheduled")
