"""Random task placement by the thesis's rules (section 4.3).

Coordinates are rounded to the hundredths, at least ``wall_margin`` (m) from the walls and at
least ``min_separation`` (m) from every other task; inspections are uniform in a range.
"""

from __future__ import annotations

import numpy as np

from ..config import TaskSpec

MAX_TRIES_PER_TASK = 10_000


class PlacementError(ValueError):
    """Tasks cannot be placed under the given rules (the arena is too crowded)."""


def sample_position(
    rng: np.random.Generator,
    half_extent: tuple[float, float],
    wall_margin: float,
    min_separation: float,
    existing: np.ndarray,
) -> tuple[float, float]:
    """One position (m) at least ``wall_margin`` from the walls of an arena with half sizes
    ``half_extent`` and ``min_separation`` from every row of ``existing`` (k x 2).

    Candidates are drawn in batches and checked with numpy; raises :class:`PlacementError`
    when no position is found in ``MAX_TRIES_PER_TASK`` draws.
    """
    hx, hy = half_extent[0] - wall_margin, half_extent[1] - wall_margin
    if hx < 0 or hy < 0:
        raise PlacementError(f"wall margin {wall_margin} m leaves no room in the arena")
    existing = np.asarray(existing, dtype=float).reshape(-1, 2)
    drawn = 0
    while drawn < MAX_TRIES_PER_TASK:
        cand = np.round(rng.uniform((-hx, -hy), (hx, hy), size=(64, 2)), 2)
        cand = np.clip(cand, (-hx, -hy), (hx, hy))
        drawn += 64
        if len(existing):
            d2 = ((cand[:, None, :] - existing[None, :, :]) ** 2).sum(-1).min(axis=1)
            ok = np.flatnonzero(d2 >= min_separation**2 - 1e-12)
        else:
            ok = np.arange(len(cand))
        if len(ok):
            x, y = cand[ok[0]]
            return float(x), float(y)
    raise PlacementError(
        f"could not place a task {min_separation} m from {len(existing)} others and "
        f"{wall_margin} m from the walls after {MAX_TRIES_PER_TASK} tries"
    )


def sample_tasks(
    rng: np.random.Generator,
    n: int,
    half_extent: tuple[float, float] = (10.0, 10.0),
    wall_margin: float = 1.0,
    min_separation: float = 2.0,
    inspections_range: tuple[int, int] = (3, 5),
) -> list[TaskSpec]:
    """``n`` tasks at t = 0 placed by the thesis's rules."""
    xy = np.zeros((0, 2))
    tasks = []
    for _ in range(n):
        x, y = sample_position(rng, half_extent, wall_margin, min_separation, xy)
        xy = np.vstack([xy, (x, y)])
        k = int(rng.integers(inspections_range[0], inspections_range[1] + 1))
        tasks.append(TaskSpec(x=x, y=y, inspections=k))
    return tasks
