"""The second-generation learned allocator's observation: one robot's view as sets.

For each deciding robot ``i`` the observation is its own state (a vector), the tasks on the
board as a set of tokens (one per task, in task-id order, any count) and its teammates in
play as a set of tokens (any count); a model over it (:mod:`policies.learned.net`) attends
over the sets with no per-slot weights, so one model serves any team size and task count.
Everything is computed from one :class:`~mrta_env.BoardView` (the truth in the ideal mode,
the robot's own belief in the distributed mode: teammates' poses are their last broadcasts,
their statuses and holdings what the robot was told) and the robot's own action mask; never
from the world.

Whether a teammate ``k`` may claim task ``j`` is read from the board (``k`` free and in
play, ``j`` on the board, unheld, not inspected by ``k``), the same rule as the env's masks.
A task's *claimants* are the free robots in play that have not inspected it, whether or not
it is held now: for a held task, those that may take it once its holder is done (its queue;
the look-ahead planner's robots often wait for a held task near them).
Distances in m (scaled by 1/10 or 1/20), counts as fractions or ``log1p(count) / 5``.

| block | # | element | scale |
|-------|---|---------|-------|
| own (12) | 0 | free | 0/1 |
| | 1, 2 | own GPS x, y | / 10 m |
| | 3 | share of the board's tasks I may claim | 0..1 |
| | 4 | share of the robots in play that are free | 0..1 |
| | 5, 6, 7 | robots in play, tasks on the board, inspections left | log1p / 5 |
| | 8 | more tasks will arrive | 0/1 |
| | 9 | waiting is allowed (a teammate holds a task, or more will arrive) | 0/1 |
| | 10 | distance to my nearest claimable task | / 20 m (2 if none) |
| | 11 | inspections left per robot in play | / 5 |
| task (15 each) | 0 | I may claim it | 0/1 |
| | 1, 2, 3 | dx, dy to it; distance | / 10 m; / 20 m |
| | 4 | inspections left | / 5 |
| | 5 | held by a teammate | 0/1 |
| | 6 | its holder's distance to it (the time until it is released, x speed) | / 20 m |
| | 7 | inspected by me | 0/1 |
| | 8 | its claimants nearer than me (at most 4) | / 4 |
| | 9 | my distance minus the nearest other claimant's (+-20 m; -20 m if none) | / 10 m |
| | 10 | the nearest other claimant's distance | / 20 m (2 if none) |
| | 11 | share of the free robots in play that are its claimants | 0..1 |
| | 12 | a busy teammate's way here: to its own task, then on (the nearest) | / 20 m (2 if none) |
| | 13 | inspections left nearby: sum over the other tasks of remaining x exp(-d / 3 m) | / 10 |
| | 14 | distance to the nearest other task on the board | / 20 m (2 if none) |
| mate (8 each) | 0, 1, 2 | dx, dy to it; distance | / 10 m; / 20 m |
| | 3 | free | 0/1 |
| | 4, 5 | dx, dy from me to the task it holds (0 if none) | / 10 m |
| | 6 | its distance to the task it holds | / 20 m (0 if none) |
| | 7 | its distance to its nearest claimable task | / 20 m (2 if none) |

Every value is clipped into [-10, 10]. Actions: ``0`` wait (no new assignment), ``j + 1``
claim task ``j``. Waiting is allowed only for a free robot while a teammate holds a task or
more tasks will arrive (otherwise nothing on the board could change and a deterministic
policy would stall); a robot that is not free, or has nothing to claim, may only wait.

**Queue actions** (``queue=True``): ``j + 1`` is also valid for a task ``j`` that a teammate
holds, that still needs an inspection after the holder's and that the robot has not
inspected (:func:`queueable`): "my next task is ``j``, after its holder", which the deciding
allocator carries out as waiting. A network trained on them imitates the look-ahead planner's
plan (the first task of each robot's list, held or not) rather than only its claims, so
"wait" is no longer one class standing for every reason the planner had to hold a robot back.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from mrta_env import BoardView, Status

__all__ = ["CLIP", "FAR", "MATE_FEATURES", "OWN_FEATURES", "TASK_FEATURES", "SetObservation",
           "build_sets", "queueable", "wait_allowed"]

OWN_FEATURES = ("free", "x", "y", "claimable_share", "free_share", "log_robots", "log_tasks",
                "log_inspections", "more_arrivals", "wait_allowed", "nearest_claimable",
                "inspections_per_robot")
TASK_FEATURES = ("claimable", "dx", "dy", "distance", "remaining", "held", "holder_distance",
                 "inspected_by_me", "nearer_free", "gap", "nearest_free_other", "contenders",
                 "busy_reach", "nearby_work", "nearest_task")
MATE_FEATURES = ("dx", "dy", "distance", "free", "task_dx", "task_dy", "task_distance",
                 "nearest_claimable")
CLIP = 10.0
FAR = 40.0  # m: "none" in distance features (beyond the 28 m diagonal of the arena)
H = 10.0  # m: the position scale (half the arena's side)
NEARBY = 3.0  # m: the length scale of the nearby-work kernel


@dataclass(frozen=True)
class SetObservation:
    """The observations of ``r`` deciding robots over ``n`` task tokens and ``k`` teammate
    tokens: ``own`` (r, 12), ``tasks`` (r, n, 15), ``task_valid`` (r, n) bool (the task is
    on the board), ``mates`` (r, k, 8), ``mate_valid`` (r, k) bool, ``mask`` (r, n + 1)
    bool valid actions (0 = wait), all float32 / bool."""

    own: np.ndarray
    tasks: np.ndarray
    task_valid: np.ndarray
    mates: np.ndarray
    mate_valid: np.ndarray
    mask: np.ndarray


def wait_allowed(board: BoardView, alive: np.ndarray, robot: int) -> bool:
    """Whether ``robot`` may wait: a teammate in play holds a task, or more will arrive."""
    holding = (board.status == Status.ASSIGNED) | (board.status == Status.INSPECTING)
    holding = holding & alive
    holding[robot] = False
    return bool(board.more_arrivals or holding.any())


def queueable(board: BoardView, rows: np.ndarray) -> np.ndarray:
    """(len(rows), n) bool: the tasks each robot of ``rows`` may queue for (the module
    docstring's queue actions): the robot free and in play, the task on the board and held by
    a teammate, with at least one inspection left after the holder's (``remaining`` counts the
    one under way), not inspected by the robot."""
    rows = np.asarray(rows, dtype=np.int64)
    status = np.asarray(board.status)
    free = (status == Status.FREE)[rows]
    assigned = np.asarray(board.assigned)
    held = (assigned[None, :] >= 0) & (assigned[None, :] != rows[:, None])
    left = (np.asarray(board.remaining) >= 2) & np.asarray(board.on_board, dtype=bool)
    return free[:, None] & held & left[None, :] & ~np.asarray(board.inspected, bool)[rows]


def build_sets(board: BoardView, claimable: np.ndarray, rows: np.ndarray | None = None,
               queue: bool = False) -> SetObservation:
    """The observations of the robots ``rows`` (default: every robot) from ``board`` and
    ``claimable`` ((len(rows), n) bool: each deciding robot's own action mask over the tasks,
    as the env or its belief gives it). Robots out of play, or not free, get a mask that
    allows only waiting (their tokens are still filled). ``queue``: the mask also allows the
    queue actions (the module docstring)."""
    m = len(board.status)
    rows = np.arange(m) if rows is None else np.asarray(rows, dtype=np.int64)
    r = len(rows)
    n = len(board.remaining)
    status = np.asarray(board.status)
    alive = status <= Status.INSPECTING
    free = (status == Status.FREE) & alive
    xy = np.asarray(board.poses[:, :2], dtype=float)
    txy = np.asarray(board.task_xy, dtype=float)
    on = np.asarray(board.on_board, dtype=bool)
    held = np.asarray(board.assigned) >= 0
    inspected = np.asarray(board.inspected, dtype=bool)
    remaining = np.asarray(board.remaining, dtype=float)
    mine = np.asarray(claimable, dtype=bool).reshape(r, n) & free[rows, None]
    # who else may claim what, by the board (the env's mask rule)
    able = free[:, None] & (on & ~held)[None, :] & ~inspected  # (m, n)
    able[rows] = mine
    d = np.sqrt(((xy[:, None, :] - txy[None, :, :]) ** 2).sum(-1))  # (m, n) m
    dr = d[rows]  # (r, n)
    own = np.zeros((r, len(OWN_FEATURES)))
    tasks = np.zeros((r, n, len(TASK_FEATURES)))
    n_alive = max(int(alive.sum()), 1)
    n_on = int(on.sum())
    left = float(remaining[on].sum())
    claim_d = np.where(mine, dr, np.inf).min(axis=1) if n else np.full(r, np.inf)
    holding = (status == Status.ASSIGNED) | (status == Status.INSPECTING)
    holding &= alive
    others_holding = holding.sum() - holding[rows]
    wait_ok = free[rows] & (bool(board.more_arrivals) | (others_holding > 0))
    own[:, 0] = free[rows]
    own[:, 1:3] = xy[rows] / H
    own[:, 3] = mine.sum(axis=1) / max(n_on, 1)
    own[:, 4] = free.sum() / n_alive
    own[:, 5] = np.log1p(alive.sum()) / 5.0
    own[:, 6] = np.log1p(n_on) / 5.0
    own[:, 7] = np.log1p(left) / 5.0
    own[:, 8] = float(board.more_arrivals)
    own[:, 9] = wait_ok
    own[:, 10] = np.minimum(claim_d, FAR) / (2 * H)
    own[:, 11] = left / n_alive / 5.0
    if n:
        _task_tokens(tasks, rows, d, xy, txy, on, held, inspected, remaining, able, free,
                     alive, board)
    tasks[~np.broadcast_to(on, (r, n))] = 0.0
    mates, mate_valid = _mate_tokens(rows, xy, txy, d, able, free, alive, board)
    mask = np.zeros((r, n + 1), dtype=bool)
    mask[:, 1:] = mine & on[None, :]
    mask[:, 0] = wait_ok | ~mask[:, 1:].any(axis=1)
    if queue:
        mask[:, 1:] |= queueable(board, rows)
    out = [np.clip(a, -CLIP, CLIP).astype(np.float32) for a in (own, tasks, mates)]
    return SetObservation(own=out[0], tasks=out[1],
                          task_valid=np.broadcast_to(on, (r, n)).copy(), mates=out[2],
                          mate_valid=mate_valid, mask=mask)


def _task_tokens(tasks: np.ndarray, rows: np.ndarray, d: np.ndarray, xy: np.ndarray,
                 txy: np.ndarray, on: np.ndarray, held: np.ndarray, inspected: np.ndarray,
                 remaining: np.ndarray, able: np.ndarray, free: np.ndarray, alive: np.ndarray,
                 board: BoardView) -> None:
    """Fill the task tokens ``tasks`` (r, n, 15) in place (see the module table)."""
    m, n = d.shape
    r = len(rows)
    dr = d[rows]
    assigned = np.asarray(board.assigned)
    holder_d = np.where(held, d[np.maximum(assigned, 0), np.arange(n)], 0.0)
    # competition among the free robots that may claim each task (ties to the lower index)
    # (claimants: free robots in play that have not inspected it, held or not: for a held
    # task, those that could take it when its holder is done, its queue)
    would = free[:, None] & on[None, :] & ~inspected
    key = np.where(would, d, np.inf) + np.arange(m)[:, None] * 1e-9
    # per task, the claimants' keys in order: how many others are nearer than me (strictly:
    # my own key is my distance plus my index's tie-break, so it never counts), and the
    # nearest other's key (the second in order when the first is me)
    order = np.sort(key, axis=0)
    nearer = (key[:, None, :] < dr[None, :, :]).sum(axis=0)  # (r, n)
    first = np.argmin(key, axis=0)
    second = order[1] if m > 1 else np.full(n, np.inf)
    nearest_other = np.where(first[None, :] == rows[:, None], second[None, :], order[0][None, :])
    gap = np.where(np.isfinite(nearest_other), dr - nearest_other, -2 * H)
    contenders = would.sum(axis=0) / max(int(free.sum()), 1)
    # a busy teammate that has not inspected j: its distance to its task, then on to j
    task_of = np.asarray(board.task)
    busy = alive & ~free & (task_of >= 0)
    reach = np.full((m, n), np.inf)
    if busy.any():
        b = np.flatnonzero(busy)
        own_leg = d[b, task_of[b]]
        onward = np.sqrt(((txy[task_of[b]][:, None, :] - txy[None, :, :]) ** 2).sum(-1))
        reach[b] = own_leg[:, None] + onward
        reach[b] = np.where(inspected[b] | (np.arange(n)[None, :] == task_of[b][:, None]),
                            np.inf, reach[b])
    # (a deciding robot is free, so it is never among the busy ones)
    reach_r = np.broadcast_to(reach.min(axis=0), (r, n))
    dt = np.sqrt(((txy[:, None, :] - txy[None, :, :]) ** 2).sum(-1))
    other_on = on[None, :] & ~np.eye(n, dtype=bool)
    nearby = (np.where(other_on, np.exp(-dt / NEARBY), 0.0) * remaining[None, :]).sum(axis=1)
    nearest_task = np.where(other_on, dt, np.inf).min(axis=1)
    me = np.asarray(rows)
    rel = txy[None, :, :] - xy[me][:, None, :]
    held_other = held[None, :] & (assigned[None, :] != me[:, None])
    tasks[..., 0] = able[rows]
    tasks[..., 1] = rel[..., 0] / H
    tasks[..., 2] = rel[..., 1] / H
    tasks[..., 3] = dr / (2 * H)
    tasks[..., 4] = remaining[None, :] / 5.0
    tasks[..., 5] = held_other
    tasks[..., 6] = np.where(held_other, holder_d[None, :], 0.0) / (2 * H)
    tasks[..., 7] = inspected[rows]
    tasks[..., 8] = np.minimum(nearer, 4) / 4.0
    tasks[..., 9] = np.clip(gap, -2 * H, 2 * H) / H
    tasks[..., 10] = np.minimum(nearest_other, FAR) / (2 * H)
    tasks[..., 11] = contenders[None, :]
    tasks[..., 12] = np.minimum(reach_r, FAR) / (2 * H)
    tasks[..., 13] = nearby[None, :] / 10.0
    tasks[..., 14] = np.minimum(nearest_task, FAR)[None, :] / (2 * H)


def _mate_tokens(rows: np.ndarray, xy: np.ndarray, txy: np.ndarray, d: np.ndarray,
                 able: np.ndarray, free: np.ndarray, alive: np.ndarray, board: BoardView
                 ) -> tuple[np.ndarray, np.ndarray]:
    """Teammate tokens (r, m - 1, 8) of each deciding robot (the other robots in index
    order, itself left out) and their validity (in play)."""
    m = len(xy)
    r = len(rows)
    k = max(m - 1, 0)
    ks = np.arange(k)
    others = ks[None, :] + (ks[None, :] >= rows[:, None])  # every robot but the row's own
    task_of = np.asarray(board.task)
    holds = (task_of >= 0) & (len(txy) > 0)
    if holds.any():
        t_xy = np.where(holds[:, None], txy[np.maximum(task_of, 0)], xy)
        t_d = np.where(holds, d[np.arange(m), np.maximum(task_of, 0)], 0.0)
    else:
        t_xy, t_d = xy, np.zeros(m)
    near = np.minimum(np.where(able, d, np.inf).min(axis=1), FAR) if d.shape[1] else \
        np.full(m, FAR)
    rel = xy[others] - xy[rows][:, None, :]
    trel = t_xy[others] - xy[rows][:, None, :]
    mates = np.zeros((r, k, len(MATE_FEATURES)))
    mates[..., 0] = rel[..., 0] / H
    mates[..., 1] = rel[..., 1] / H
    mates[..., 2] = np.sqrt((rel ** 2).sum(-1)) / (2 * H)
    mates[..., 3] = free[others]
    mates[..., 4] = np.where(holds[others], trel[..., 0], 0.0) / H
    mates[..., 5] = np.where(holds[others], trel[..., 1], 0.0) / H
    mates[..., 6] = t_d[others] / (2 * H)
    mates[..., 7] = near[others] / (2 * H)
    valid = alive[others]
    mates[~valid] = 0.0
    return mates, valid
