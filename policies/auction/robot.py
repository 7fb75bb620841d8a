"""The distributed auction robot (Algorithm 3 over the radio): bidding rounds of
:mod:`policies.common.rounds` with prices tracked from the bids each robot hears."""

from __future__ import annotations

import numpy as np

from ..common.matching import MIN_DISTANCE, distances
from ..common.messages import BID
from ..common.protocol import RobotAct, RobotView
from ..common.rounds import Bid, BidRounds
from ..interface import TeamSpec
from .allocator import AuctionAllocator

__all__ = ["AuctionRobot", "auction_robot"]


class AuctionRobot(BidRounds):
    """Algorithm 3: value 1/d (1/m) minus the task's price; bid price + best - second +
    epsilon; the highest bid owns a task; stable when no bidder is outbid."""

    maximize = True

    def __init__(self, index: int, m: int, rng: np.random.Generator,
                 epsilon: float = 1e-3, min_distance: float = MIN_DISTANCE) -> None:
        super().__init__(index, m, rng)
        self.epsilon, self.min_distance = epsilon, min_distance
        self.price: dict[int, float] = {}

    def window_budget(self, n: int) -> int:
        """``4 (m + n) + 16`` per window, twice the rounds' (see
        :meth:`~policies.common.rounds.BidRounds.window_budget`): outbid robots re-bid at
        once, and two robots wanting the same two tasks raise each other's prices bid by bid
        (a bidding war, several dozen bids at one instant without latency); a war longer
        than that goes on in the next window."""
        return 4 * (self.m + n) + 16

    def _leave(self) -> None:
        super()._leave()
        self.price = {}

    def _expire_prices(self, view: RobotView) -> None:
        """Forget the price of a task that no live bid backs any more (its owner claimed it,
        or the bids are older than two windows or from teammates not believed free): a new
        auction of it starts at 0. Without this a robot that missed the end of an auction
        kept its last price for ever and never bid for that task again."""
        free = view.teammates_free()
        recent = view.time - 2.0 * view.bid_window - 1e-9
        live = {b.task for s, b in self.bids.items()
                if b.task >= 0 and free[s] and b.time >= recent}
        if self.mine is not None and self.mine.task >= 0:
            live.add(self.mine.task)
        self.price = {t: p for t, p in self.price.items() if t in live}

    def values(self, view: RobotView) -> np.ndarray:
        self._expire_prices(view)
        worth = 1.0 / np.maximum(distances(view.xy, view.board.task_xy)[0], self.min_distance)
        price = np.zeros(len(worth))
        for task, p in self.price.items():
            price[task] = p
        utility = np.where(view.mask, worth - price, -np.inf)
        best = np.argsort(-utility, kind="stable")
        u1 = utility[best[0]] if len(best) else -np.inf
        u2 = max(utility[best[1]] if len(best) > 1 else -np.inf, 0.0)
        bids = np.full(len(worth), -np.inf)
        if np.isfinite(u1) and u1 >= 0:
            bids[best[0]] = price[best[0]] + u1 - u2 + self.epsilon
        return bids

    def _bid(self, view: RobotView, taken: set[int]) -> RobotAct:
        values = self.values(view)
        if not np.isfinite(values).any():  # no positive utility: stay idle (a pass)
            if not self.in_round:
                self.round += 1
                self.in_round = True
            self.mine = Bid(-1, 0.0, view.time)
            return RobotAct(messages=[(BID, (len(values), 0.0), self.round)],
                            wake=self.later(view, view.bid_window))
        return super()._bid(view, taken)

    def resolve(self, bids: dict[int, Bid]) -> dict[int, int]:
        winners: dict[int, int] = {}
        best: dict[int, tuple[float, int]] = {}
        for s, b in sorted(bids.items()):
            if b.task >= 0 and (b.task not in best or b.value > best[b.task][0]):
                best[b.task] = (b.value, s)
        for task, (value, s) in best.items():
            winners[task] = s
            self.price[task] = max(self.price.get(task, 0.0), value)
        return winners

    def final(self, bids: dict[int, Bid], winners: dict[int, int]) -> bool:
        owners = set(winners.values())
        return all(s in owners or b.task < 0 for s, b in bids.items())

    def _rebid(self, view: RobotView, bids: dict[int, Bid], taken: set[int]) -> RobotAct:
        return self._bid(view, set())  # outbid: bid again at the new prices


def auction_robot(allocator: AuctionAllocator, index: int, team: TeamSpec,
                  rng: np.random.Generator) -> AuctionRobot:
    """Robot ``index``'s protocol, with the allocator's ``epsilon`` and ``min_distance``."""
    return AuctionRobot(index, len(team.agents), rng, allocator.epsilon, allocator.min_distance)
