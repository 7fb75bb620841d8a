"""Per-episode measurements behind the report's explanations, from ``env.metrics()``.

Every number is computed from what happened in one episode: each robot's start pose and its
inspections in order (``metrics["robots"][i]["start"]`` and ``["visits"]``), the tasks'
positions and completion times (``metrics["tasks"]``). Distances are straight lines between
the points a robot was sent to (its start, then the tasks it inspected, in order), not the
path it drove (which adds turns, back-offs and detours around robots).

- **Legs**: a robot's k-th leg runs from its (k-1)-th inspected task (its start pose for the
  first) to its k-th. ``last_leg`` is the mean length (m) of each robot's final leg, over the
  robots that inspected anything; ``endgame_leg`` the mean length (m) of the legs that ended
  in the endgame.
- **Endgame**: from the moment ``ENDGAME_TASKS`` (3) or fewer of the episode's tasks are left
  incomplete (the completion of the (n-3)-th task; the start, t = 0, when n <= 3) to the
  completion of the last: ``endgame_time`` (s). NaN when a task was left incomplete.
- **Tour excess**: for each robot that inspected two tasks or more, its straight-line path
  from its start through its tasks in its actual order against the shortest path from its
  start through the same tasks in the best order (an open path: it may end anywhere).
  ``tour_excess`` is the mean over those robots of ``actual / best - 1``, ``tour_extra`` the
  mean over all robots of ``actual - best`` (m). The best order is exact (Held-Karp dynamic
  programming) for up to ``EXACT_MAX`` (12) tasks; above that it is the shortest of local
  searches (2-opt and moving single tasks, from the nearest-neighbour order and from the
  actual order), a length no shorter than the best (and no longer than the actual path):
  there the excess is a lower bound. (Measured on 100 random 12-task paths in the arena:
  the local search found the best order in 81, and was 0.5% longer on average, 6.3% at
  most.)
  ``tour_heuristic`` counts the robots bounded that way.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

__all__ = ["ENDGAME_TASKS", "EXACT_MAX", "MEASURE_COLUMNS", "best_path", "endgame_start",
           "episode_measures", "held_karp_path", "leg_lengths", "local_search_path",
           "path_length"]

ENDGAME_TASKS = 3  # the endgame starts when this many tasks or fewer are left
EXACT_MAX = 12  # tasks per robot up to which the best visiting order is exact
SLACK = 1e-9  # m: how far the local search's O(1) estimate of a move may err (rounding only)
MEASURE_COLUMNS = ("last_leg", "endgame_leg", "endgame_time", "tour_excess", "tour_extra",
                   "tour_heuristic")


def _dist(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    return np.hypot(a[..., 0] - b[..., 0], a[..., 1] - b[..., 1])


def leg_lengths(start: Sequence[float], points: np.ndarray) -> np.ndarray:
    """(k,) lengths (m) of the legs from ``start`` (x, y) through ``points`` (k, 2) in order."""
    pts = np.asarray(points, dtype=float).reshape(-1, 2)
    prev = np.vstack([np.asarray(start, dtype=float)[:2], pts[:-1]]) if len(pts) else pts
    return _dist(prev, pts)


def path_length(start: Sequence[float], points: np.ndarray,
                order: Sequence[int] | None = None) -> float:
    """Length (m) of the open path from ``start`` through ``points`` (in ``order``)."""
    pts = np.asarray(points, dtype=float).reshape(-1, 2)
    if order is not None:
        pts = pts[list(order)]
    return float(leg_lengths(start, pts).sum())


def held_karp_path(start: Sequence[float], points: np.ndarray) -> float:
    """The shortest open path (m) from ``start`` through every one of ``points`` (k, 2), by
    dynamic programming over subsets (Held-Karp): ``best[S, j]`` is the shortest path from
    the start through the set S ending at j. O(2^k k^2) time, O(2^k k) memory."""
    pts = np.asarray(points, dtype=float).reshape(-1, 2)
    k = len(pts)
    if k == 0:
        return 0.0
    D = _dist(pts[:, None, :], pts[None, :, :])
    best = np.full((1 << k, k), np.inf)
    best[1 << np.arange(k), np.arange(k)] = _dist(np.asarray(start, float)[:2], pts)
    for sets, ends, without in _levels(k):
        best[sets, ends] = (best[without] + D.T[ends]).min(axis=1)
    return float(best[-1].min())


@functools.lru_cache(maxsize=EXACT_MAX + 1)
def _levels(k: int) -> tuple[tuple[np.ndarray, np.ndarray, np.ndarray], ...]:
    """Held-Karp's order of work for ``k`` points, one entry per subset size from 2 up:
    ``(sets, ends, without)``, every pair of a set of that size and an end point ``j`` in it,
    with the set less ``j`` (the same for every path of ``k`` points, so computed once per
    ``k``; one array operation per size, each entry the same sum and minimum as a loop over
    the pairs would give)."""
    masks = np.arange(1 << k)
    size = np.array([bin(s).count("1") for s in masks])
    out = []
    for n in range(2, k + 1):
        level = masks[size == n]
        sets, ends = [], []
        for j in range(k):
            held = level[(level >> j) & 1 == 1]
            sets.append(held)
            ends.append(np.full(len(held), j))
        s_arr, e_arr = np.concatenate(sets), np.concatenate(ends)
        out.append((s_arr, e_arr, s_arr ^ (1 << e_arr)))
    return tuple(out)


def _length(D: list[list[float]], path: list[int]) -> float:
    return sum(D[a][b] for a, b in zip(path, path[1:]))


def _improve(D: list[list[float]], path: list[int]) -> list[int]:
    """Local search on an open path (node 0, the start, fixed first; ``D`` the distances):
    reverse a segment (2-opt) or move one task elsewhere, while either shortens the path by
    more than 1e-12 m."""
    k = len(path) - 1
    improved = True
    while improved:
        improved = False
        for i in range(1, k):
            for j in range(i + 1, k + 1):
                a, b, c = path[i - 1], path[i], path[j]
                delta = D[a][c] - D[a][b]
                if j < k:
                    delta += D[b][path[j + 1]] - D[c][path[j + 1]]
                if delta < -1e-12:
                    path = path[:i] + path[i:j + 1][::-1] + path[j + 1:]
                    improved = True
        best = _length(D, path)
        for i in range(1, k + 1):
            x = path[i]
            rest = path[:i] + path[i + 1:]
            # the change of length of moving x, in O(1) per place: a filter only, so that
            # the exact sum decides as before; it differs from the exact change by rounding
            # (k terms of at most a few tens of metres: far below SLACK)
            prev, nxt = path[i - 1], path[i + 1] if i < k else -1
            removed = -D[prev][x] + ((D[prev][nxt] - D[x][nxt]) if nxt >= 0 else 0.0)
            for j in range(1, k + 1):
                a = rest[j - 1]
                added = D[a][x] + ((D[x][rest[j]] - D[a][rest[j]]) if j < k else 0.0)
                if removed + added >= -1e-12 + SLACK:
                    continue  # cannot pass the exact test below
                cand = rest[:j] + [x] + rest[j:]
                length = _length(D, cand)
                if length < best - 1e-12:
                    path, best, improved = cand, length, True
                    break
    return path


def local_search_path(start: Sequence[float], points: np.ndarray,
                      orders: Sequence[Sequence[int]] = ()) -> float:
    """An upper bound (m) on the shortest open path from ``start`` through ``points``: the
    shortest local optimum (:func:`_improve`) from the nearest-neighbour order and from each
    of ``orders`` (task indices)."""
    pts = np.vstack([np.asarray(start, dtype=float)[:2],
                     np.asarray(points, dtype=float).reshape(-1, 2)])
    D = _dist(pts[:, None, :], pts[None, :, :]).tolist()
    left, nn = set(range(1, len(pts))), [0]
    while left:
        nxt = min(left, key=lambda j: (D[nn[-1]][j], j))
        nn.append(nxt)
        left.remove(nxt)
    starts = [nn, *([0, *(int(t) + 1 for t in o)] for o in orders)]
    return min(_length(D, _improve(D, p)) for p in starts)


def best_path(start: Sequence[float], points: np.ndarray) -> tuple[float, bool]:
    """``(length m, exact)``: the shortest open path through ``points`` in any order; exact up
    to :data:`EXACT_MAX` points, else the local-search bound (never shorter than the best)
    started from the given order among others."""
    pts = np.asarray(points, dtype=float).reshape(-1, 2)
    if len(pts) <= EXACT_MAX:
        return held_karp_path(start, pts), True
    return local_search_path(start, pts, [list(range(len(pts)))]), False


def endgame_start(completion_times: Sequence[float], left: int = ENDGAME_TASKS) -> float:
    """The time (s) from which ``left`` or fewer of these tasks are incomplete: the
    completion of the (n - left)-th task, or 0 when n <= left."""
    times = sorted(completion_times)
    return 0.0 if len(times) <= left else float(times[len(times) - left - 1])


def _mean(values: Sequence[float]) -> float:
    return float(np.mean(values)) if len(values) else math.nan


def episode_measures(metrics: Mapping[str, Any]) -> dict[str, float | int]:
    """:data:`MEASURE_COLUMNS` of one episode from its ``env.metrics()``."""
    xy = {int(t["task"]): (float(t["x"]), float(t["y"])) for t in metrics.get("tasks", [])}
    done = [t["completion_time"] for t in metrics.get("tasks", [])]
    complete = bool(done) and all(t is not None for t in done)
    start_end = endgame_start(done) if complete else math.nan
    last, endgame, excess, extra, heuristic = [], [], [], [], 0
    for robot in metrics.get("robots", []):
        visits = robot.get("visits", [])
        if not visits:
            extra.append(0.0)
            continue
        pts = np.array([xy[int(task)] for task, _ in visits])
        legs = leg_lengths(robot["start"], pts)
        last.append(float(legs[-1]))
        endgame += [float(leg) for leg, (_, t) in zip(legs, visits) if t >= start_end]
        actual = float(legs.sum())
        best, exact = best_path(robot["start"], pts) if len(pts) > 1 else (actual, True)
        heuristic += not exact
        extra.append(actual - best)
        if len(pts) > 1 and best > 0:
            excess.append(actual / best - 1.0)
    return {"last_leg": _mean(last), "endgame_leg": _mean(endgame) if complete else math.nan,
            "endgame_time": (float(max(done)) - start_end) if complete else math.nan,
            "tour_excess": _mean(excess), "tour_extra": _mean(extra),
            "tour_heuristic": int(heuristic)}
