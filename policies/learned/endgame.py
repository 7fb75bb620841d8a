"""The learned allocator's endgame rule (``retire_idle``, ideal mode): once no more tasks will
arrive, a free robot that the network leaves without a task, and that the team can spare,
leaves play.

The look-ahead planner, the teacher the network imitates, retires a free robot whose plan is
empty once no more tasks are expected (:mod:`policies.lookahead.allocator`, ``retire=
"when_useless"``). The network has no plan to read that from; its nearest counterpart is a
free robot that claims nothing at this decision and whose settled walk
(:func:`policies.learned.allocator.chain_claims`) did not end at a queue action (a held task
it means to take next: :func:`queued_rows`); a free robot with nothing it may claim counts
too. Such a robot retires when the team can spare it (:func:`spare_robots`):

- **enough robots stay for every task**: for every task on the board, the robots left in play
  that have not inspected it (with sensor rules, that carry what it needs) are at least its
  inspections left (the env's rule for a task that can still be completed:
  :meth:`mrta_env.sim.tasks.TaskBoard.short_of`);
- **it is surplus**: more free robots stay than there are inspections left that nobody holds
  or claims now (at most that many free robots can ever work again), so retiring it takes no
  work away from the team that a free robot could do;
- **no task will want it soon**: it is not among the ``k + 1`` robots in play nearest to any
  task with ``k`` inspections left that can still inspect it (the ones a task's next
  inspections would come from, and one in reserve);
- the candidates go **farthest first** from any work they could still do (the distance to
  the nearest task with inspections left that they have not inspected).

In the kinematic model a robot standing idle costs nothing, so the rule changes little (a
retired robot can no longer take a task it would have been the best one for); in physics a
retired robot is lifted off the floor (``retired_robots="remove"``, the default) and stops
being an obstacle that the others drive around. Measured with the shipped model on the
thesis grid (16 points x 10 worlds, the grid's seeds; mean over points of learned /
lookahead), with ``retire_idle=False`` and with the rule: physics 1.111 and 1.084, kinematic
1.089 and 1.090; on 80 other generated worlds (seed 4242, physics) 1.110 with the rule
against 1.136 for the model as it decided before this rule and the chain's tie-break by
distance. Without the third condition (the reserve) an earlier form of the rule took one
world at 50 robots x 50 tasks (kinematic, :mod:`train.scale`) to 91.3 s against 61.6 s
without it (the robots left were all far or waiting). ``train/RESULTS.md`` has the figures of
the final code. Not applied with confidence rules (``board.gain`` set: inspections are not
counted there) nor in the distributed mode (each robot retires there only when useless: it
knows neither its teammates' choices nor, under loss, the board for sure; applying the rule
to itself from its own belief stranded a task under loss, :mod:`policies.learned.robot`).
"""

from __future__ import annotations

import numpy as np

from mrta_env import BoardView, Status

from ..common.matching import distances

__all__ = ["queued_rows", "spare_robots"]


def queued_rows(logp: np.ndarray, choice: np.ndarray, stop: np.ndarray | None = None
                ) -> np.ndarray:
    """(r,) bool: the robots whose walk in :func:`~policies.learned.allocator.chain_claims`
    ended at a queue action (a stop). ``logp`` (r, n + 1) and ``stop`` (r, n + 1) as given
    to the chain, ``choice`` (r,) its actions. A robot that claims nothing walked its
    actions, most likely first, past the tasks that surer robots keep (those are held at the
    end: a task once kept is always kept by someone); its walk ended at the first other
    action: waiting, a stop or an invalid one."""
    logp = np.asarray(logp, dtype=float)
    choice = np.asarray(choice, dtype=np.int64)
    out = np.zeros(len(logp), dtype=bool)
    rows = np.flatnonzero(choice == 0)
    if stop is None or not len(rows):
        return out
    order = np.argsort(-logp[rows], axis=1, kind="stable")
    kept = set(choice[choice > 0].tolist())
    for i, ranked in zip(rows.tolist(), order.tolist()):
        for a in ranked:
            if a == 0 or not np.isfinite(logp[i, a]):
                break
            if stop[i, a]:
                out[i] = True
                break
            if a not in kept:
                break
    return out


def spare_robots(board: BoardView, candidates: np.ndarray, assignment: np.ndarray,
                 dist: np.ndarray | None = None) -> np.ndarray:
    """The robots of ``candidates`` (indices of free robots in play) that may leave play now
    (the module docstring's rule), farthest first; ``assignment`` (m,) this decision's claims
    (task or -1), which count as held; ``dist`` (m, n) the robot-task distances (m) when the
    caller has them (else computed from the poses). Returns robot indices (int64)."""
    none = np.zeros(0, dtype=np.int64)
    candidates = np.asarray(candidates, dtype=np.int64)
    if not len(candidates):
        return none
    assignment = np.asarray(assignment, dtype=np.int64)
    status = np.asarray(board.status)
    left = np.where(np.asarray(board.on_board, dtype=bool), np.asarray(board.remaining), 0)
    held = np.asarray(board.assigned) >= 0
    held[assignment[assignment >= 0]] = True
    unheld = int(left.sum() - np.count_nonzero(held & (left > 0)))
    free = int(np.count_nonzero(status == Status.FREE)) - int(np.count_nonzero(assignment >= 0))
    if free <= unheld:
        return none
    able = ~np.asarray(board.inspected, dtype=bool) & (status <= Status.INSPECTING)[:, None]
    if board.able is not None:
        able &= np.asarray(board.able, dtype=bool)
    cover = able.sum(axis=0)
    if dist is None:
        dist = distances(np.asarray(board.poses)[:, :2], board.task_xy)
    # each robot's distance to the work it could still do (inf: none)
    d = np.where(able & (left > 0)[None, :], dist, np.inf)
    reach = d[candidates].min(axis=1, initial=np.inf)
    # the robots each task would take next: the left + 1 nearest that can inspect it
    rank = np.argsort(np.argsort(d, axis=0, kind="stable"), axis=0, kind="stable")
    needed = ((rank <= left[None, :]) & np.isfinite(d)).any(axis=1)
    out: list[int] = []
    for r in candidates[np.argsort(-reach, kind="stable")].tolist():
        if free - len(out) <= unheld:
            break
        after = cover - able[r]
        if not needed[r] and np.all(after >= left):
            cover = after
            out.append(r)
    return np.array(out, dtype=np.int64)
