"""Random task placement by the thesis's rules (section 4.3), and how many tasks can fit.

Coordinates are rounded to the hundredths, at least ``wall_margin`` (m) from the walls and at
least ``min_separation`` (m) from every other task; inspections are uniform in a range. An
optional ``allowed`` test (for example :meth:`mrta_env.sim.reach.Reachability.reachable`)
rejects positions a robot cannot reach; without one the draws are exactly those of earlier
versions (the shipped worlds are reproduced byte for byte).
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np

from ..config import ConfigError, TaskSpec

MAX_TRIES_PER_TASK = 10_000
CHECK_CHUNK = 4  # candidates checked together (the first passing one wins: same answer)
UNBOUNDED = 2**31  # what packing_bound answers for "no practical limit"
Allowed = Callable[[np.ndarray], np.ndarray]  # (k, 2) positions (m) -> (k,) bool


class PlacementError(ConfigError):
    """Tasks cannot be placed under the given rules (the arena is too crowded)."""


def packing_bound(half_extent: tuple[float, float], wall_margin: float,
                  min_separation: float) -> int:
    """An upper bound on how many points ``min_separation`` (m) apart fit in the rectangle
    ``wall_margin`` (m) inside the walls of an arena with half sizes ``half_extent`` (m):
    Oler's inequality (1961) for a convex region of area ``A`` and perimeter ``P``,
    ``n <= 2 A / (sqrt(3) d^2) + P / (2 d) + 1``. The thesis's 20 x 20 m arena (1 m margin,
    2 m apart) holds at most 112; a 6 x 6 m one at most 9, which a 3 x 3 lattice reaches.
    Capped at ``2**31`` (also the answer for a separation under a micron)."""
    a = max(0.0, 2 * (half_extent[0] - wall_margin))
    b = max(0.0, 2 * (half_extent[1] - wall_margin))
    d = float(min_separation)
    if d < 1e-6:
        return UNBOUNDED
    bound = 2 * a * b / (math.sqrt(3) * d * d) + (a + b) / d + 1 + 1e-9
    return int(min(math.floor(bound), UNBOUNDED))


def find_position(
    rng: np.random.Generator,
    half_extent: tuple[float, float],
    wall_margin: float,
    min_separation: float,
    existing: np.ndarray,
    allowed: Allowed | None = None,
    tries: int = MAX_TRIES_PER_TASK,
) -> tuple[float, float] | None:
    """One position (m) at least ``wall_margin`` from the walls of an arena with half sizes
    ``half_extent``, ``min_separation`` from every row of ``existing`` (k x 2) and passing
    ``allowed`` (which judges each point on its own); None when no position is found in
    ``tries`` draws (drawn in batches of 64, checked with numpy a few at a time, in order:
    the first that passes is the answer)."""
    hx, hy = half_extent[0] - wall_margin, half_extent[1] - wall_margin
    if hx < 0 or hy < 0:
        raise PlacementError(f"wall margin {wall_margin} m leaves no room in the arena")
    existing = np.asarray(existing, dtype=float).reshape(-1, 2)
    ex, ey = existing[:, 0].copy(), existing[:, 1].copy()
    low, high = np.array([-hx, -hy]), np.array([hx, hy])
    span = high - low
    drawn = 0
    while drawn < tries:
        # rng.uniform(low, high, (64, 2)) computes low + (high - low) * random(): the same
        # doubles, without its per-call argument broadcasting (a third of a placement's time)
        cand = (low + span * rng.random((64, 2))).round(2)
        cand.clip(low, high, out=cand)
        drawn += 64
        for lo in range(0, len(cand), CHECK_CHUNK):
            chunk = cand[lo:lo + CHECK_CHUNK]
            ok = np.ones(len(chunk), dtype=bool)
            if len(existing):
                dx = chunk[:, 0, None] - ex[None, :]
                dy = chunk[:, 1, None] - ey[None, :]
                d2 = (dx * dx + dy * dy).min(axis=1)
                ok &= d2 >= min_separation**2 - 1e-12
            if allowed is not None and ok.any():
                ok &= allowed(chunk)
            hits = np.flatnonzero(ok)
            if len(hits):
                x, y = chunk[hits[0]]
                return float(x), float(y)
    return None


def sample_position(
    rng: np.random.Generator,
    half_extent: tuple[float, float],
    wall_margin: float,
    min_separation: float,
    existing: np.ndarray,
    allowed: Allowed | None = None,
) -> tuple[float, float]:
    """:func:`find_position`, raising :class:`PlacementError` when no position is found in
    ``MAX_TRIES_PER_TASK`` draws."""
    found = find_position(rng, half_extent, wall_margin, min_separation, existing, allowed)
    if found is None:
        n = len(np.asarray(existing).reshape(-1, 2))
        raise PlacementError(
            f"could not place a task {min_separation} m from {n} others and "
            f"{wall_margin} m from the walls after {MAX_TRIES_PER_TASK} tries")
    return found


def sample_tasks(
    rng: np.random.Generator,
    n: int,
    half_extent: tuple[float, float] = (10.0, 10.0),
    wall_margin: float = 1.0,
    min_separation: float = 2.0,
    inspections_range: tuple[int, int] = (3, 5),
) -> list[TaskSpec]:
    """``n`` tasks at t = 0 placed by the thesis's rules. Raises :class:`PlacementError` when
    ``n`` exceeds :func:`packing_bound` (no placement exists) or random placement gets stuck
    (random sequential placement fills only about half of what a lattice holds)."""
    bound = packing_bound(half_extent, wall_margin, min_separation)
    if n > bound:
        raise PlacementError(
            f"{n} tasks cannot fit {min_separation} m apart and {wall_margin} m from the "
            f"walls of a {2 * half_extent[0]:g} x {2 * half_extent[1]:g} m arena: at most "
            f"{bound} do (Oler's packing bound)")
    xy = np.zeros((0, 2))
    tasks = []
    for _ in range(n):
        x, y = sample_position(rng, half_extent, wall_margin, min_separation, xy)
        xy = np.vstack([xy, (x, y)])
        k = int(rng.integers(inspections_range[0], inspections_range[1] + 1))
        tasks.append(TaskSpec(x=x, y=y, inspections=k))
    return tasks
