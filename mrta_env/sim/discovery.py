"""Tasks found by exploring (``discovery.enabled``): the hidden tasks, the detection rule and
the shared coverage grid that free robots explore.

**Hidden tasks.** A task that has arrived (by the arrival process) is hidden: it is not on the
board, so no observation, mask, info or allocator sees it. It is *discovered* at the first
instant some robot in play is within its detection radius of the task's centroid
(:func:`detection_radii`: ``discovery.radius``, or per sensor type ``discovery.ranges``, a
robot seeing with the longest range among the sensor types it carries). The world then logs
``discovery`` (that robot: the nearest, ties to the lower index) and puts the task on the board
(``arrival``). The kinematic model finds the exact instant (:meth:`Discovery.first_contact`:
where a straight leg enters the detection disc), the physics model the first control tick at or
after it.

**Coverage.** The arena is cut into ``nx x ny`` equal square-ish cells of side at most
``discovery.cell`` (default: the team's shortest detection radius). A cell is *visited* when a
robot in play comes within ``tolerance = its radius - half diagonal`` of its centroid;
everything in the cell was then within the robot's radius, so every task in a visited cell
that had arrived by then is discovered. Cells whose centroid no robot can reach
(:mod:`mrta_env.sim.reach`: too near a wall or obstacle) are left out of the grid.

**Exploration** (:meth:`Discovery.targets`): in the ideal mode every free robot in play drives
to the centroid
of the nearest unvisited cell that no lower-indexed explorer is bound for (when all are taken,
the nearest unvisited one), ties to the lower cell index (cells row by row from the south-west
corner); it keeps its target until the cell is visited. When the sweep's every cell is visited
and tasks may still be hidden, a new sweep begins (all cells unvisited again) unless the sweep
began after the last arrival and no more tasks will arrive: then the search is *exhausted*
(:attr:`Discovery.exhausted`) and the episode ends with the tasks never found
(``end_reason="undiscovered"``). In the ideal mode the world knows when nothing is hidden and
nothing will arrive; robots then stop exploring and retire as in the thesis's world.

In the distributed mode a robot decides from what it knows: its own grid of the cells it
passed and those near the teammates' positions it heard in their pose broadcasts
(:meth:`Discovery.hear`); it goes to the nearest cell unvisited in its grid that is at least as
near to it as to every teammate's last heard position (else the nearest unvisited one), begins
a sweep of its own when its grid is full, and explores until the episode ends (it cannot know
that nothing is left to find). A discovered task is known to its finder, which broadcasts a
``TASK`` message; the others learn of it by radio. The end rule reads the true grid.

Coverage over time (:meth:`Discovery.coverage_series`): the fraction of the grid's cells
visited at least once, sampled every ``discovery.coverage_period`` seconds.
"""

from __future__ import annotations

import math

import numpy as np

from ..config import EnvConfig, TaskSpec
from .reach import Reachability

__all__ = ["Discovery", "detection_radii"]


def detection_radii(cfg: EnvConfig) -> np.ndarray:
    """(m,) m: each robot's detection radius, the longest range of its sensor types
    (``discovery.ranges``, else ``discovery.radius``; :attr:`EnvConfig.detection_radii`)."""
    return np.array(cfg.detection_radii, dtype=float)


def grid_centroids(width: float, height: float, side: float
                   ) -> tuple[np.ndarray, float, float]:
    """The centroids (k, 2) m of a grid of cells of side at most ``side`` (m) over a
    ``width`` x ``height`` m arena centred on the origin, row by row from the south-west, and
    the cells' sides (m) in x and y."""
    nx, ny = max(1, math.ceil(width / side - 1e-9)), max(1, math.ceil(height / side - 1e-9))
    sx, sy = width / nx, height / ny
    xs = -width / 2 + sx * (np.arange(nx) + 0.5)
    ys = -height / 2 + sy * (np.arange(ny) + 0.5)
    gx, gy = np.meshgrid(xs, ys)
    return np.column_stack([gx.ravel(), gy.ravel()]), sx, sy


def segment_distances(a: np.ndarray, b: np.ndarray, points: np.ndarray) -> np.ndarray:
    """(r, k) m: the distance from each segment ``a[i] -> b[i]`` ((r, 2) m each) to each of
    ``points`` (k, 2)."""
    d = b - a
    dd = np.einsum("ij,ij->i", d, d)
    rel = points[None, :, :] - a[:, None, :]
    u = np.einsum("ikj,ij->ik", rel, d) / np.where(dd > 0, dd, 1.0)[:, None]
    u = np.clip(np.where(dd[:, None] > 0, u, 0.0), 0.0, 1.0)
    near = a[:, None, :] + u[..., None] * d[:, None, :]
    return np.hypot(points[None, :, 0] - near[..., 0], points[None, :, 1] - near[..., 1])


class Discovery:
    """The hidden tasks and the coverage grid of one episode (see the module docstring).

    ``discovered_at`` and ``arrived_at`` (capacity,) s (NaN: not yet), ``discovered_by``
    (capacity,) robot (-1: not yet), ``centroids`` (k, 2) m, ``visited`` (k,) in this sweep,
    ``ever`` (k,) at least once, ``sweeps`` begun, ``target`` (m,) each explorer's cell
    (-1: none)."""

    def __init__(self, cfg: EnvConfig, capacity: int, reach: Reachability) -> None:
        self.radii = detection_radii(cfg)
        side = cfg.discovery.cell_side(tuple(self.radii.tolist()))
        cells, sx, sy = grid_centroids(cfg.arena.width, cfg.arena.height, side)
        # (m,) m: a robot this near a cell's centroid has seen the whole cell
        self.tolerance = self.radii - 0.5 * math.hypot(sx, sy)
        self.centroids = cells[reach.reachable(cells)] if len(cells) else cells
        self.period = float(cfg.discovery.coverage_period)
        k = len(self.centroids)
        self.visited = np.zeros(k, dtype=bool)
        self.ever = np.zeros(k, dtype=bool)
        self.sweeps = 1
        self.sweep_began = 0.0
        self.last_arrival = 0.0
        self.exhausted = k == 0
        self.hidden: dict[int, TaskSpec] = {}
        self.discovered_at = np.full(capacity, np.nan)
        self.arrived_at = np.full(capacity, np.nan)
        self.discovered_by = np.full(capacity, -1, dtype=np.int64)
        self.target = np.full(cfg.num_robots, -1, dtype=np.int64)
        m = cfg.num_robots
        # distributed: what each robot knows of the grid (its own path and the positions it
        # heard in teammates' pose broadcasts), and the heard broadcasts already counted
        self.known = (np.zeros((m, k), dtype=bool) if cfg.coordination == "distributed"
                      else None)
        self._heard = np.full((m, m), -np.inf)
        self._ever_log: list[tuple[float, int]] = [(0.0, 0)]  # (time s, cells ever visited)

    # ----------------------------------------------------------------- hidden tasks
    def hide(self, task: int, spec: TaskSpec, time: float) -> None:
        """``task`` arrived at ``time`` (s), hidden."""
        self.hidden[task] = spec
        self.arrived_at[task] = time
        self.last_arrival = time
        if self.exhausted and len(self.centroids):  # a search that had ended begins again
            self.exhausted = False
            self._new_sweep(time)

    def _new_sweep(self, time: float) -> None:
        """Every cell unvisited again from ``time`` (s) on."""
        self.visited[:] = False
        self.sweeps += 1
        self.sweep_began = time

    def hidden_xy(self) -> np.ndarray:
        """(h, 2) m: the centroids of the hidden tasks, in task order."""
        return np.array([(self.hidden[j].x, self.hidden[j].y) for j in sorted(self.hidden)],
                        dtype=float).reshape(-1, 2)

    @property
    def n_hidden(self) -> int:
        """Tasks that arrived and are not discovered yet."""
        return len(self.hidden)

    def found(self, xy: np.ndarray, alive: np.ndarray, slack: float = 1e-9
              ) -> list[tuple[int, int]]:
        """The hidden tasks within a robot's radius (+ ``slack`` m) of the positions ``xy``
        (m, 2) of the ``alive`` robots, as ``(task, robot)`` in task order, the robot the
        nearest (ties to the lower index). They stay hidden until :meth:`reveal`."""
        if not self.hidden or not np.count_nonzero(alive):
            return []
        ids = sorted(self.hidden)
        pts = self.hidden_xy()
        d = np.hypot(xy[:, None, 0] - pts[None, :, 0], xy[:, None, 1] - pts[None, :, 1])
        d = np.where(alive[:, None], d, np.inf)
        inside = d <= self.radii[:, None] + slack
        out = []
        for col in np.flatnonzero(inside.any(axis=0)).tolist():
            dist = np.where(inside[:, col], d[:, col], np.inf)
            out.append((ids[col], int(np.argmin(dist))))
        return out

    def reveal(self, task: int, robot: int, time: float) -> TaskSpec:
        """``robot`` discovered ``task`` at ``time`` (s); returns its spec."""
        self.discovered_at[task] = time
        self.discovered_by[task] = robot
        return self.hidden.pop(task)

    def first_contact(self, start: np.ndarray, velocity: np.ndarray, t0: np.ndarray,
                      t1: np.ndarray, now: float) -> float:
        """The earliest time (s, inf: none) at which a robot moving from ``start`` (m, 2) m
        at time ``t0`` (m,) s with ``velocity`` (m, 2) m/s until ``t1`` (m,) s (inf: not
        moving) comes within its radius of a hidden task, at or after ``now``."""
        moving = np.isfinite(t1)
        if not self.hidden or not np.count_nonzero(moving):
            return math.inf
        rows = np.flatnonzero(moving)
        pts = np.array([(s.x, s.y) for s in self.hidden.values()])
        p = start[rows, None, :] - pts[None, :, :]  # (r, h, 2) relative at t0
        v = velocity[rows, None, :]
        a = np.einsum("rhj,rhj->rh", v, v) + np.zeros(p.shape[:2])
        b = 2 * np.einsum("rhj,rhj->rh", p, v)
        c = np.einsum("rhj,rhj->rh", p, p) - self.radii[rows, None] ** 2
        disc = b * b - 4 * a * c
        ok = (a > 0) & (disc >= 0)
        root = np.where(ok, (-b - np.sqrt(np.maximum(disc, 0.0))) / np.where(a > 0, 2 * a, 1.0),
                        np.inf)
        t = t0[rows, None] + root
        start_t = np.maximum(t0[rows, None], now)
        t = np.where(ok & (t <= t1[rows, None]) & (t >= start_t - 1e-9), t, np.inf)
        return float(max(t.min(), now)) if np.isfinite(t.min()) else math.inf

    # ----------------------------------------------------------------- coverage
    def visit(self, a: np.ndarray, b: np.ndarray, alive: np.ndarray, time: float) -> None:
        """The ``alive`` robots moved from ``a`` to ``b`` (m, 2) m (straight), arriving at
        ``time`` (s): the cells they passed within the tolerance of are visited."""
        rows = np.flatnonzero(alive)
        if not len(rows) or not len(self.centroids):
            return
        each = (segment_distances(a[rows], b[rows], self.centroids)
                <= self.tolerance[rows, None] + 1e-9)
        if self.known is not None:
            self.known[rows] |= each
        near = each.any(axis=0)
        if not np.count_nonzero(near & ~self.visited):
            return
        self.visited |= near
        if np.count_nonzero(near & ~self.ever):
            self.ever |= near
            self._ever_log.append((time, int(np.count_nonzero(self.ever))))
        self.target[(self.target >= 0) & self.visited[np.maximum(self.target, 0)]] = -1
        if self.visited.all():
            self._sweep_over(time)

    def _sweep_over(self, time: float) -> None:
        """Every cell of the sweep is visited at ``time`` (s): begin another sweep while
        tasks may still be hidden, else the search is exhausted."""
        if self.hidden and self.sweep_began >= self.last_arrival:
            self.exhausted = True
            return
        self._new_sweep(time)

    def hear(self, known_pose: np.ndarray, known_time: np.ndarray) -> None:
        """Distributed: each receiver marks the cells near the positions of the pose
        broadcasts it received since the last call (``known_pose[receiver, sender]``, x and y
        in m, and ``known_time`` s: the radio's tables) as visited in its own grid."""
        if self.known is None or not len(self.centroids):
            return
        new = known_time > self._heard
        if not np.count_nonzero(new):
            return
        self._heard = np.maximum(self._heard, known_time)
        for r, j in zip(*np.nonzero(new)):
            x, y = known_pose[r, j, 0], known_pose[r, j, 1]
            self.known[r] |= np.hypot(self.centroids[:, 0] - x,
                                      self.centroids[:, 1] - y) <= self.tolerance[j] + 1e-9

    def targets(self, robots: np.ndarray, xy: np.ndarray,
                mates: np.ndarray | None = None) -> dict[int, np.ndarray]:
        """The goal (2,) m of each explorer of ``robots`` (indices, in order) at ``xy`` (m, 2)
        m: its kept target, else the nearest unvisited cell no explorer before it is bound for
        (else the nearest unvisited one); none once the search is exhausted."""
        out: dict[int, np.ndarray] = {}
        if self.exhausted or not len(self.centroids) or self.visited.all():
            return out
        keep = set(robots.tolist())
        self.target[[r for r in range(len(self.target)) if r not in keep]] = -1
        taken = np.zeros(len(self.centroids), dtype=bool)
        for r in robots.tolist():
            if self.target[r] >= 0:
                taken[self.target[r]] = True
        for r in robots.tolist():
            if self.target[r] < 0:
                open_ = ~self.visited & ~taken
                if not open_.any():
                    open_ = ~self.visited
                d = np.hypot(*(self.centroids - xy[r]).T)
                cell = int(np.argmin(np.where(open_, d, np.inf)))
                self.target[r] = cell
                taken[cell] = True
            out[r] = self.centroids[self.target[r]]
        return out

    def _own_targets(self, robots: np.ndarray, xy: np.ndarray, mates: np.ndarray
                     ) -> dict[int, np.ndarray]:
        """:meth:`targets` of the distributed mode: from each robot's own grid."""
        out: dict[int, np.ndarray] = {}
        if self.exhausted or not len(self.centroids):
            return out
        keep = set(robots.tolist())
        self.target[[r for r in range(len(self.target)) if r not in keep]] = -1
        heard = np.isfinite(self._heard)
        for r in robots.tolist():
            mine = self.known[r]
            if mine.all():
                mine[:] = False  # its own new sweep
            if self.target[r] >= 0 and mine[self.target[r]]:
                self.target[r] = -1
            if self.target[r] < 0:
                d = np.hypot(*(self.centroids - xy[r]).T)
                others = [j for j in range(len(self.target)) if j != r and heard[r, j]]
                open_ = ~mine
                if others:
                    pts = mates[r, others, :2]
                    d_mate = np.hypot(self.centroids[:, None, 0] - pts[None, :, 0],
                                      self.centroids[:, None, 1] - pts[None, :, 1]).min(axis=1)
                    if np.count_nonzero(open_ & (d <= d_mate)):
                        open_ = open_ & (d <= d_mate)
                self.target[r] = int(np.argmin(np.where(open_, d, np.inf)))
            out[r] = self.centroids[self.target[r]]
        return out

    def coverage(self) -> float:
        """The fraction of the grid's cells visited at least once (1 for an empty grid)."""
        return float(self.ever.mean()) if len(self.ever) else 1.0

    def coverage_series(self, end: float) -> list[tuple[float, float]]:
        """``(t, fraction of cells visited at least once by t)`` every ``coverage_period``
        seconds from 0 to ``end`` (s), and at ``end``."""
        k = max(len(self.ever), 1)
        times = list(np.arange(0.0, end, self.period)) + [end]
        log_t = np.array([t for t, _ in self._ever_log])
        log_n = np.array([n for _, n in self._ever_log])
        out = []
        for t in times:
            i = int(np.searchsorted(log_t, t + 1e-9, side="right")) - 1
            out.append((float(t), float(log_n[max(i, 0)]) / k if len(self.ever) else 1.0))
        return out
