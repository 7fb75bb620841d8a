"""Where a robot can be: the reachability test behind task and start-pose checks.

A robot is treated as its circumscribed disk of radius ``R = RobotConfig.radius`` (0.25 m
for the 0.40 x 0.30 m Corobot), so that it fits wherever its centre is at least ``R`` from
every wall and every obstacle edge, whatever its heading. That free region is the
*clearance* test. A task is **reachable** when

1. its centroid itself has clearance ``R``: a robot can stand on it in any heading. This is
   stricter than "some point with clearance ``R`` lies within ``inspection.radius``", on
   purpose: the obstacle-avoidance layer steers robots away from walls before their centre
   gets that close (a task 0.1 m from a corner is geometrically within reach and is never
   inspected), so only the stricter test guarantees that the controller gets there; and
2. with obstacles, it lies in the same connected part of the free region as some start
   pose: found on a grid of square cells (5 cm, or a 400th of the arena's longer side when
   that is more) whose every point has clearance ``R``; a point joins the free cells within
   two cells of it. The test is conservative: a gap less than about two cells wider than
   the robot may count as closed.

Distances to an obstacle are exact for its rotated rectangle (not its enclosing circle).
The check is geometric: it does not promise that every allocator finds a way through a
narrow passage, only that a way exists for a robot of this size.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from ..config import ArenaConfig, Obstacle

__all__ = ["Reachability", "obstacle_distance", "wall_distance"]

MAX_CELLS = 400  # cells along the longer side of the arena, at most
MIN_CELL = 0.05  # m


def obstacle_distance(xy: np.ndarray, ob: Obstacle) -> np.ndarray:
    """(k,) distance (m) from each point of ``xy`` (k, 2) to the rotated rectangle ``ob``
    (0 inside it)."""
    c, s = math.cos(ob.angle), math.sin(ob.angle)
    dx, dy = xy[:, 0] - ob.x, xy[:, 1] - ob.y
    lx, ly = c * dx + s * dy, -s * dx + c * dy  # the point in the obstacle's frame
    ox = np.maximum(np.abs(lx) - ob.width / 2, 0.0)
    oy = np.maximum(np.abs(ly) - ob.height / 2, 0.0)
    return np.hypot(ox, oy)


def wall_distance(xy: np.ndarray, arena: ArenaConfig) -> np.ndarray:
    """(k,) distance (m) from each point to the nearest wall (negative outside the floor)."""
    return np.minimum(arena.width / 2 - np.abs(xy[:, 0]), arena.height / 2 - np.abs(xy[:, 1]))


class Reachability:
    """The free region of an arena for robots of radius ``radius`` (m), and its parts
    connected to the start positions ``start_xy`` (m, k x 2)."""

    def __init__(self, arena: ArenaConfig, radius: float,
                 start_xy: Sequence[Sequence[float]]) -> None:
        self.arena = arena
        self.radius = float(radius)
        self._labels: np.ndarray | None = None
        self._start_labels: set[int] = set()
        if arena.obstacles:
            self._build_grid(np.asarray(start_xy, dtype=float).reshape(-1, 2))

    def clearance(self, xy: np.ndarray) -> np.ndarray:
        """(k,) distance (m) from each point to the nearest wall or obstacle edge."""
        xy = np.asarray(xy, dtype=float).reshape(-1, 2)
        d = wall_distance(xy, self.arena)
        for ob in self.arena.obstacles:
            d = np.minimum(d, obstacle_distance(xy, ob))
        return d

    def fits(self, xy: np.ndarray) -> np.ndarray:
        """(k,) bool: a robot centred there touches no wall and no obstacle."""
        return self.clearance(xy) >= self.radius - 1e-9

    def reachable(self, xy: np.ndarray) -> np.ndarray:
        """(k,) bool: a robot can stand on each point and get there from a start pose."""
        xy = np.asarray(xy, dtype=float).reshape(-1, 2)
        ok = self.fits(xy)
        if self._labels is not None and ok.any():
            ok &= np.array([bool(self._component(p) & self._start_labels) for p in xy])
        return ok

    def why_not(self, x: float, y: float) -> str | None:
        """Why a robot cannot reach ``(x, y)`` (a phrase), or None when it can."""
        p = np.array([[x, y]], dtype=float)
        wall = float(wall_distance(p, self.arena)[0])
        near = [(float(obstacle_distance(p, ob)[0]), k)
                for k, ob in enumerate(self.arena.obstacles)]
        r = self.radius
        if wall < r - 1e-9:
            return (f"is {max(wall, 0.0):.3g} m from a wall: a robot's centre stays at least "
                    f"{r:.3g} m (its radius) from the walls, so it cannot reach a point that "
                    "close to a wall or in a corner")
        for d, k in sorted(near):
            if d < r - 1e-9:
                where = "inside" if d == 0 else f"{d:.3g} m from"
                return (f"lies {where} arena.obstacles[{k}]: a robot's centre stays at least "
                        f"{r:.3g} m (its radius) from an obstacle")
        if not self.reachable(p)[0]:
            return ("is walled off by obstacles: no path wide enough for a robot leads there "
                    "from the start poses")
        return None

    # ------------------------------------------------------------------ the grid
    def _build_grid(self, start_xy: np.ndarray) -> None:
        from scipy import ndimage

        hw, hh = self.arena.width / 2, self.arena.height / 2
        cell = max(MIN_CELL, max(hw, hh) * 2 / MAX_CELLS)
        nx, ny = max(1, int(math.ceil(2 * hw / cell))), max(1, int(math.ceil(2 * hh / cell)))
        xs = -hw + (np.arange(nx) + 0.5) * (2 * hw / nx)
        ys = -hh + (np.arange(ny) + 0.5) * (2 * hh / ny)
        gx, gy = np.meshgrid(xs, ys, indexing="ij")
        centres = np.column_stack([gx.ravel(), gy.ravel()])
        # a cell is free when every point of it has clearance R: its centre has R + half diag
        half_diag = math.hypot(2 * hw / nx, 2 * hh / ny) / 2
        free = (self.clearance(centres) >= self.radius + half_diag).reshape(nx, ny)
        self._labels, _ = ndimage.label(free)
        self._origin, self._cell = np.array([-hw, -hh]), np.array([2 * hw / nx, 2 * hh / ny])
        for p in start_xy:
            self._start_labels |= self._component(p)

    def _component(self, p: np.ndarray) -> set[int]:
        """Labels of the free cells within two cells of point ``p``."""
        assert self._labels is not None
        i, j = np.floor((p - self._origin) / self._cell).astype(int)
        nx, ny = self._labels.shape
        block = self._labels[max(i - 2, 0):min(i + 3, nx), max(j - 2, 0):min(j + 3, ny)]
        return {int(v) for v in np.unique(block) if v > 0}
