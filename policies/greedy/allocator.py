"""Decentralized greedy allocation (thesis 4.2.2, Algorithm 2; after vacancy chains).

Every free robot bids the distance to its closest available task (on the board, unheld, not
inspected by it). The lowest bid proceeds first and broadcasts ACCEPT; each next-lowest bidder
checks that its task was not awarded before it, and if it was, rebids the distance to its next
closest available task. Robots left without an available task wait for a task-performed
signal and bid again at the next decision.

Messages per decision: one BID per bid (first bid and every rebid), one ACCEPT per robot
awarded a task, one PERFORMED per inspection. As in the thesis's text, a robot rebids only
when its task was taken, not after every ACCEPT it hears.

When robots stop (``retire=``, see :class:`~policies.common.snapshot.SnapshotAllocator`): by default
``"at_end"``: Algorithm 2 loops "while an incomplete task exists" (line 2), so a robot keeps
its controller (and its clock) running, idle, until all work is done.

Distributed mode (``coordination="distributed"``, :class:`policies.greedy.robot.GreedyRobot`):
each robot runs Algorithm 2 alone on its belief. Free with a task it may claim, it broadcasts
``BID (task, distance)`` for its nearest open task and waits up to ``bid_window`` s (or until
it has heard every teammate it believes free and in play); the bids it holds resolve nearest
first (ties to the lower robot index); the winner claims and its robot broadcasts ``ACCEPT
(task)``, a loser re-bids its next nearest task. On an ACCEPT for its task it re-bids at once;
a free robot with nothing to bid answers a round once with a pass ``BID (n, 0)``. Message by
message, with timeouts: :mod:`policies.common.rounds`.
"""

from __future__ import annotations

import numpy as np

from ..common.matching import RoundResult, distances, greedy_matching
from ..common.snapshot import Snapshot, SnapshotAllocator
from ..interface import Decision

__all__ = ["GreedyAllocator", "greedy_assign"]


def greedy_assign(robot_xy: np.ndarray, task_xy: np.ndarray, eligible: np.ndarray
                  ) -> RoundResult:
    """One round of Algorithm 2 for robots (m, 2) and tasks (n, 2) in metres with ``eligible``
    (m, n) bool: closest pairs first, ties to the lower robot then task index."""
    return greedy_matching(distances(robot_xy, task_xy), eligible)


class GreedyAllocator(SnapshotAllocator):
    """Algorithm 2 over the environment; ``retire`` as in
    :class:`~policies.common.snapshot.SnapshotAllocator` (default ``"at_end"``)."""

    name = "greedy"
    default_retire = "at_end"

    def _decide(self, snap: Snapshot) -> Decision:
        # the snapshot's greedy round (closest eligible pairs first over its distances): the
        # same assignment and BID counts as greedy_assign on the robots and tasks with an
        # eligible pair, computed once for the decision and its statistics
        return snap.decision(snap.greedy.assignment, snap.greedy.bids)
