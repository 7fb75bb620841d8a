"""Array-level assignment cores shared by the allocators (pure numpy / scipy, no env).

Every core takes (m, n) arrays for m robots and n tasks and returns ``assignment`` (m,), the
task index each robot gets or -1. Work over robot-task pairs is vectorised; the Python loops
run over rounds only.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from scipy.optimize import linear_sum_assignment

from mrta_env.sim.geometry import distances

__all__ = ["MIN_DISTANCE", "RoundResult", "distances", "greedy_matching", "hungarian_assign",
           "inverse_distances"]

MIN_DISTANCE = 0.1  # m: distances below this count as this, so inverse distances are finite


class RoundResult(NamedTuple):
    """One allocation round: ``assignment`` (m,) task index or -1, ``bids`` (m,) how many BID
    broadcasts each robot sent (first bid plus rebids)."""

    assignment: np.ndarray
    bids: np.ndarray


def inverse_distances(a_xy: np.ndarray, b_xy: np.ndarray, min_distance: float = MIN_DISTANCE
                      ) -> np.ndarray:
    """(len(a), len(b)) inverse distances (1/m), distances floored at ``min_distance`` (m)."""
    return 1.0 / np.maximum(distances(a_xy, b_xy), min_distance)


def greedy_matching(key: np.ndarray, eligible: np.ndarray, maximize: bool = False
                    ) -> RoundResult:
    """Sequential greedy matching: repeatedly award the best remaining eligible (robot, task)
    pair (lowest ``key``, or highest with ``maximize``), ties to the lower robot, then the
    lower task index.

    This is the outcome of the bid chain of Algorithms 1 and 2: every robot bids its best
    available task, the best bid proceeds first, and a robot whose task was awarded to a
    better bid moves down its queue and rebids. It is computed in rounds of locally dominant
    pairs (a robot's best task whose best robot is that robot), which yield the same matching
    as the sequential order. ``bids`` counts one BID per robot per target it bid for: the
    first bid, plus a rebid each time its target was awarded to another robot; a robot left
    with no available task stops bidding (it waits for a task-performed signal).
    """
    key = np.asarray(key, dtype=float)
    eligible = np.asarray(eligible, dtype=bool)
    m, n = key.shape
    assignment = np.full(m, -1, dtype=np.int64)
    bids = np.zeros(m, dtype=np.int64)
    if m == 0 or n == 0:
        return RoundResult(assignment, bids)
    rows = np.flatnonzero(eligible.any(axis=1))
    cols = np.flatnonzero(eligible.any(axis=0))
    if len(rows) == 1 or len(cols) == 1:  # most decision points: one round settles them
        return _one_round(key, eligible, rows, cols, maximize, assignment, bids)
    sub = key[rows][:, cols]
    W = np.where(eligible[rows][:, cols], -sub if maximize else sub, np.inf)
    last = np.full(len(rows), -1, dtype=np.int64)
    while W.size:
        k = W.shape[0]
        ar = np.arange(k)
        best = W.argmin(axis=1)
        live = np.isfinite(W[ar, best])
        target = cols[best]
        rebid = live & (target != last)
        bids[rows[rebid]] += 1
        last = target
        won = live & (W.argmin(axis=0)[best] == ar)
        assignment[rows[won]] = target[won]
        keep_r = live & ~won
        keep_c = np.ones(W.shape[1], dtype=bool)
        keep_c[best[won]] = False
        W = W[keep_r][:, keep_c]
        rows, cols, last = rows[keep_r], cols[keep_c], last[keep_r]
    return RoundResult(assignment, bids)


def _one_round(key: np.ndarray, eligible: np.ndarray, rows: np.ndarray, cols: np.ndarray,
               maximize: bool, assignment: np.ndarray, bids: np.ndarray) -> RoundResult:
    """:func:`greedy_matching` where one robot or one task is eligible: the first round of
    its loop settles it (the same argmins, ties to the lower index, the same bids)."""
    W = np.where(eligible[rows][:, cols], -key[rows][:, cols] if maximize
                 else key[rows][:, cols], np.inf)
    if len(rows) == 1:  # one robot: its best task, if that is finite
        k = int(W[0].argmin())
        if np.isfinite(W[0, k]):
            assignment[rows[0]] = cols[k]
            bids[rows[0]] = 1
        return RoundResult(assignment, bids)
    col = W[:, 0]  # one task: every robot with a finite key bids once, the best one wins
    live = np.isfinite(col)
    if live.any():
        bids[rows[live]] = 1
        assignment[rows[int(np.where(live, col, np.inf).argmin())]] = cols[0]
    return RoundResult(assignment, bids)


def hungarian_assign(cost: np.ndarray, eligible: np.ndarray) -> np.ndarray:
    """Minimum-cost assignment over the eligible pairs (``scipy.optimize.linear_sum_assignment``,
    rectangular allowed): as many robots as possible get distinct eligible tasks, and among
    those assignments the total ``cost`` is least. Returns (m,) task index or -1."""
    cost = np.asarray(cost, dtype=float)
    eligible = np.asarray(eligible, dtype=bool)
    m = cost.shape[0]
    assignment = np.full(m, -1, dtype=np.int64)
    rows = np.flatnonzero(eligible.any(axis=1))
    cols = np.flatnonzero(eligible.any(axis=0))
    if len(rows) == 0:
        return assignment
    sub = cost[rows][:, cols]
    ok = eligible[rows][:, cols]
    real = sub[ok]
    shifted = sub - real.min()
    # a forbidden pair costs more than any whole assignment of allowed pairs, so the solver
    # uses as few as it can; they are dropped afterwards
    big = (float(real.max() - real.min()) + 1.0) * (min(sub.shape) + 1)
    r, c = linear_sum_assignment(np.where(ok, shifted, big))
    good = ok[r, c]
    assignment[rows[r[good]]] = cols[c[good]]
    return assignment
