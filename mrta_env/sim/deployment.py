"""Where the robots start. The thesis deploys statically: the same poses every run.

Default layout for ``m`` robots: rows parallel to the south wall, ``spacing`` (m) apart along
the row and between rows, the first row ``margin`` (m) north of the south wall, each row
centred on x = 0 and filled west to east, every robot heading north (pi / 2). A 20 x 20 m
arena holds 19 robots per row at the default spacing of 1 m.
"""

from __future__ import annotations

import math

import numpy as np
from scipy.spatial import cKDTree

from ..config import ArenaConfig, ConfigError, RobotConfig
from .reach import obstacle_distance

Pose = tuple[float, float, float]


def default_poses(m: int, arena: ArenaConfig, robot: RobotConfig, spacing: float = 1.0,
                  margin: float = 0.8) -> list[Pose]:
    """Start poses (x, y, heading) in metres and radians for ``m`` robots."""
    spacing = max(spacing, 2 * robot.radius + 0.05)
    usable = arena.width - 2 * margin
    per_row = max(1, int(math.floor(usable / spacing)) + 1)
    rows = math.ceil(m / per_row)
    if margin + (rows - 1) * spacing > arena.height - margin:
        raise ConfigError(f"{m} robots (num_robots) do not fit the default deployment of a "
                          f"{arena.width} x {arena.height} m arena; give start_poses")
    poses: list[Pose] = []
    for i in range(m):
        row, col = divmod(i, per_row)
        in_row = min(per_row, m - row * per_row)
        x = (col - (in_row - 1) / 2) * spacing
        y = -arena.height / 2 + margin + row * spacing
        poses.append((round(x, 6), round(y, 6), math.pi / 2))
    return poses


def validate_poses(poses: list[Pose], arena: ArenaConfig, robot: RobotConfig,
                   given: bool = True) -> None:
    """Raise ConfigError when a pose leaves the floor, lies inside or against an obstacle, or
    two robots overlap. A robot counts as its circumscribed disk (``robot.radius``), so that
    it fits in any heading; ``given`` False words the message for the default deployment."""
    r = robot.radius
    name = "start_poses" if given else "default start pose"
    hint = "" if given else " (give start_poses)"
    for i, (x, y, _) in enumerate(poses):
        if abs(x) > arena.width / 2 - r or abs(y) > arena.height / 2 - r:
            raise ConfigError(f"{name}[{i}] at ({x}, {y}) is not inside the arena "
                              f"(robots need {r:.2f} m from the walls){hint}")
        for k, ob in enumerate(arena.obstacles):
            d = float(obstacle_distance(np.array([[x, y]]), ob)[0])
            if d < r - 1e-9:
                raise ConfigError(f"{name}[{i}] at ({x}, {y}) is {d:.3g} m from "
                                  f"arena.obstacles[{k}]: robots need {r:.2f} m (their "
                                  f"radius){hint}")
    pair = closest_overlap(np.array([p[:2] for p in poses], dtype=float).reshape(-1, 2),
                           2 * r)
    if pair is not None:
        i, j = pair
        raise ConfigError(f"{name}[{i}] and [{j}] overlap (closer than {2 * r:.2f} m, "
                          f"twice the robot's radius){hint}")


def closest_overlap(xy: np.ndarray, gap: float) -> tuple[int, int] | None:
    """The pair ``(i, j)``, ``i < j``, of points ``xy`` (k, 2) (m) closest to each other among
    those closer than ``gap`` (m), the first in (i, j) order on a tie; None when no two are.
    A k-d tree finds the candidate pairs, so memory grows with k and the overlaps, not k^2
    (an (m, m, 2) array of 100,000 robots took 149 GiB)."""
    if len(xy) < 2:
        return None
    # the tree's own distance may round the other way: take a hair more, decide below
    cand = cKDTree(xy).query_pairs(gap * (1 + 1e-9) + 1e-12, output_type="ndarray")
    if len(cand) == 0:
        return None
    i, j = cand[:, 0], cand[:, 1]
    d2 = ((xy[i] - xy[j]) ** 2).sum(-1)
    close = d2 < gap ** 2
    if not close.any():
        return None
    i, j, d2 = i[close], j[close], d2[close]
    best = np.lexsort((j, i, d2))[0]  # smallest distance, then first row, then column
    return int(i[best]), int(j[best])
