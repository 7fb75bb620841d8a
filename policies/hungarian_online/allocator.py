"""Online Hungarian allocation: at every decision point, the minimum-distance assignment of the
free robots to the tasks each may claim, solved afresh from the current positions
(``scipy.optimize.linear_sum_assignment``). A free robot left over (more robots than tasks)
waits for the next decision point.

Every robot can solve the same problem locally (positions from the pose broadcasts, tasks from
the shared list), so there are no bids. Messages per decision: one ACCEPT per robot given a
task (telling the team the task is occupied), one PERFORMED per inspection.

When robots stop (``retire=``, see :class:`~policies.common.snapshot.SnapshotAllocator`): by default
``"when_useless"``. The thesis has no online Hungarian, so no text to follow; a robot that
can inspect nothing more is never given a task again and answers no bids (there are none), so
keeping it running adds only idle time and an obstacle; this is the rule of the thesis's own
online method (Algorithm 1, "from the perspective of an individual"), and it keeps this
reference allocator's rows (and the learned allocator's comparison against it) as they were.

Distributed mode (``coordination="distributed"``,
:class:`policies.hungarian_online.robot.OnlineHungarianRobot`): leader-computed. A free robot
with a task it may claim broadcasts ``BID (task, distance)`` ("I am available"); the
lowest-index bidder it heard leads the round: after hearing every teammate it believes free (or
when ``bid_window`` closes) it solves the assignment over the bidders and the tasks open in its
belief and broadcasts one ``PLAN (robot, (task,))`` per bidder; bidders claim their planned
task. Message by message, with timeouts: :mod:`policies.hungarian_online.robot`.
"""

from __future__ import annotations

import numpy as np

from ..common.matching import distances, hungarian_assign
from ..common.snapshot import Snapshot, SnapshotAllocator
from ..interface import Decision

__all__ = ["HungarianOnlineAllocator", "hungarian_online_assign"]


def hungarian_online_assign(robot_xy: np.ndarray, task_xy: np.ndarray, eligible: np.ndarray,
                            scale: np.ndarray | None = None) -> np.ndarray:
    """Minimum total distance (m) assignment of robots (m, 2) to tasks (n, 2) over the
    ``eligible`` (m, n) pairs, as many robots as possible; (m,) task index or -1. With ``scale``
    (m, n: robot speed x task weight, :attr:`policies.common.snapshot.Snapshot.scale`) the
    cost of a pair is its distance divided by its scale."""
    cost = distances(robot_xy, task_xy)
    if scale is not None:
        cost = cost / np.asarray(scale, dtype=float)
    return hungarian_assign(cost, eligible)


class HungarianOnlineAllocator(SnapshotAllocator):
    """Re-solves the assignment of the free robots at every decision point; ``retire`` as in
    :class:`~policies.common.snapshot.SnapshotAllocator` (default ``"when_useless"``)."""

    name = "hungarian_online"

    def _decide(self, snap: Snapshot) -> Decision:
        return snap.decision(*snap.solve(hungarian_online_assign))
