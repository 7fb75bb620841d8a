"""Repeated auctions (thesis 4.2.3, Algorithm 3, after Luo 2012).

Each free robot values every available task at the inverse distance (1/m) from its position;
its utility is value minus the task's current price. It bids on its best task: the price plus
the margin between its best and second-best utility plus a small ``epsilon`` (1/m), so prices
strictly rise. The second-best alternative includes staying idle (utility 0), so a winner
never pays more than the task is worth to it plus ``epsilon``. Prices are tracked per task
from the BID broadcasts; an outbid robot rebids, and the auction ends when the allocation is
stable: every robot holds a task or its best utility is negative (it stays idle until the
next auction).
Bids are simultaneous (Jacobi rounds: each task goes to its highest bid of the round, ties to
the lower robot index). A new auction, prices back at zero, runs at every decision point: a
task frees up (an inspection), completes, or arrives. Values use distances floored at
``min_distance`` (0.1 m).

Messages per decision: one BID per bid (every rebid counts; a BID carries the task id and the
price, so no separate PRICE broadcast), one ACCEPT per winner once the auction is stable, one
PERFORMED per inspection.

When robots stop (``retire=``, see :class:`~policies.common.snapshot.SnapshotAllocator`): by default
``"at_end"``: Algorithm 3 loops "while an incomplete task exists" (line 2), so a robot keeps
its controller (and its clock) running, idle, until all work is done.

Distributed mode (``coordination="distributed"``, :class:`policies.auction.robot.AuctionRobot`):
each robot keeps its own prices, tracked from the bids it hears ("tracked individually via
broadcast communication", 4.2.3). It bids ``BID (task, price)`` with price + best utility -
second utility + epsilon for its best task (utility 1/d - price); outbid, it re-bids at the new
prices; with no positive utility it passes (``BID (n, 0)``). When every bidder it holds owns
a task or passed, or its ``bid_window`` closes, owners claim (``ACCEPT``). Message by message,
with timeouts: :mod:`policies.common.rounds`.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from ..common.matching import MIN_DISTANCE, inverse_distances
from ..common.snapshot import Snapshot, SnapshotAllocator
from ..interface import Decision

__all__ = ["EPSILON", "AuctionAllocator", "AuctionResult", "auction_assign", "run_auction"]

EPSILON = 1e-3  # 1/m: the minimum price increment of a bid


class AuctionResult(NamedTuple):
    """``assignment`` (m,) task or -1, ``bids`` (m,) BID broadcasts per robot, ``price`` (n,)
    final prices (1/m), ``rounds`` bidding rounds until stable."""

    assignment: np.ndarray
    bids: np.ndarray
    price: np.ndarray
    rounds: int


def run_auction(values: np.ndarray, eligible: np.ndarray, epsilon: float = EPSILON
                ) -> AuctionResult:
    """Auction tasks to robots by ``values`` (m, n) over the ``eligible`` (m, n) pairs, prices
    starting at zero."""
    if not epsilon > 0:
        raise ValueError(f"epsilon must be > 0, got {epsilon}")
    eligible = np.asarray(eligible, dtype=bool)
    m, n = eligible.shape
    V = np.where(eligible, np.asarray(values, dtype=float), -np.inf)
    price = np.zeros(n)
    owner = np.full(n, -1, dtype=np.int64)
    assignment = np.full(m, -1, dtype=np.int64)
    bids = np.zeros(m, dtype=np.int64)
    active = np.flatnonzero(eligible.any(axis=1))
    rounds = 0
    while active.size:
        U = V[active] - price
        ar = np.arange(active.size)
        j1 = U.argmax(axis=1)
        u1 = U[ar, j1]
        U[ar, j1] = -np.inf
        u2 = U.max(axis=1) if n > 1 else np.full(active.size, -np.inf)
        go = u1 >= 0.0
        if not go.any():
            break
        bidder, task = active[go], j1[go]
        bid = price[task] + u1[go] - np.maximum(u2[go], 0.0) + epsilon
        bids[bidder] += 1
        order = np.lexsort((bidder, -bid, task))
        sorted_task = task[order]
        first = np.ones(order.size, dtype=bool)
        first[1:] = sorted_task[1:] != sorted_task[:-1]
        won_task, winner = sorted_task[first], bidder[order][first]
        displaced = owner[won_task]
        displaced = displaced[displaced >= 0]
        assignment[displaced] = -1
        owner[won_task] = winner
        assignment[winner] = won_task
        price[won_task] = bid[order][first]
        losers = bidder[assignment[bidder] < 0]
        active = np.sort(np.concatenate([losers, displaced]))
        rounds += 1
    return AuctionResult(assignment, bids, price, rounds)


def auction_assign(robot_xy: np.ndarray, task_xy: np.ndarray, eligible: np.ndarray,
                   epsilon: float = EPSILON, min_distance: float = MIN_DISTANCE,
                   scale: np.ndarray | None = None) -> AuctionResult:
    """One auction of Algorithm 3: robots (m, 2), tasks (n, 2) in metres, values the inverse
    distances (1/m), times ``scale`` (m, n) when given (robot speed x task weight: the
    inverse of the objective's cost; see :attr:`policies.common.snapshot.Snapshot.scale`)."""
    values = inverse_distances(robot_xy, task_xy, min_distance)
    if scale is not None:
        values = values * np.asarray(scale, dtype=float)
    return run_auction(values, eligible, epsilon)


class AuctionAllocator(SnapshotAllocator):
    """Algorithm 3 over the environment; ``epsilon`` (1/m) is the bid increment; ``retire``
    as in :class:`~policies.common.snapshot.SnapshotAllocator` (default ``"at_end"``)."""

    name = "auction"
    default_retire = "at_end"

    def __init__(self, epsilon: float = EPSILON, min_distance: float = MIN_DISTANCE,
                 retire: str | None = None, priority_aware: bool = True) -> None:
        super().__init__(retire=retire, priority_aware=priority_aware)
        if not epsilon > 0 or not min_distance > 0:
            raise ValueError(f"epsilon and min_distance must be > 0, got {epsilon}, "
                             f"{min_distance}")
        self.epsilon, self.min_distance = float(epsilon), float(min_distance)
        self.last: AuctionResult | None = None

    def _decide(self, snap: Snapshot) -> Decision:
        def core(robot_xy: np.ndarray, task_xy: np.ndarray, eligible: np.ndarray,
                 scale: np.ndarray | None = None) -> AuctionResult:
            self.last = auction_assign(robot_xy, task_xy, eligible, self.epsilon,
                                       self.min_distance, scale)
            return self.last

        return snap.decision(*snap.solve(core))
