"""Bidding rounds over the radio, message by message: the distributed greedy (Algorithm 2),
spatial queue (Algorithm 1) and repeated auction (Algorithm 3).

Every free robot with a task it may claim (by its belief) takes part in a round. One robot's
handlers:

- **opening or joining**: free, with something to claim and no bid of its own in the current
  round, it broadcasts ``BID (task, value)``: its preferred task and its value for it
  (``seq``: its round number, the same for every re-bid of the round) and sets its timer to
  the end of the collection window (``bid_window`` s). A free robot with nothing to claim
  that hears a bid answers once with a pass, ``BID (n, 0)`` (task id ``n``, the task
  capacity, means "nothing to bid for"), so that nobody waits for it.
- **on a BID** from a teammate: it keeps the teammate's latest bid (or pass).
- **on an ACCEPT**: the sender holds the task (its belief knows it) and has left the round;
  if that was the task it bid for, it re-bids at once (next entry of its queue).
- **deciding**: when it has a bid, newer than its last decision, from every teammate it
  believes free and in play, or when its timer fires (the window closed), it resolves the
  round from the bids it holds, the same way every robot does:

  * greedy and spatial queue (*chain*): bids in order (greedy: lowest distance first;
    spatial queue: highest score first; ties to the lower robot index), each wins its task
    unless a better bid took it. A winner claims its task (its robot broadcasts ``ACCEPT``);
    a loser re-bids its next best task not taken, and a new window starts.
  * auction: per task the highest bid is the provisional owner and sets the task's price
    (prices are tracked from the bids, starting at 0 in each auction). An outbid robot
    re-bids with the new prices (price + best utility - second utility + epsilon; utility =
    1/d - price, the idle alternative worth 0), or passes when no utility is positive. When
    every bidder it holds owns a task or passed, the allocation is stable: owners claim. An
    owner whose round does not look stable repeats its bid every window and claims anyway
    after :data:`PATIENCE` windows (with lost bids a round may never look stable to anyone).
    A task's price is forgotten when no live bid backs it (an auction that ended unseen).
- **on its own inspection, a refusal or abandonment**: it is free again and opens a round.

A robot that misses messages decides on fewer bids than its teammates: two robots may then
both "win" one task (a conflict, which the world resolves when they get there).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from mrta_env.sim.messages import ACCEPT, PERFORMED, TASK

from .messages import BID
from .protocol import RobotAct, RobotProtocol, RobotView

__all__ = ["PATIENCE", "Bid", "BidRounds"]

PATIENCE = 4  # windows an owner waits for a round to look stable before it claims anyway


@dataclass
class Bid:
    """A teammate's latest bid: ``task`` (-1: a pass), ``value``, sent at ``time`` (s)."""

    task: int
    value: float
    time: float


class BidRounds(RobotProtocol):
    """The round engine; subclasses say how a robot values tasks and how a round resolves."""

    maximize = False  # whether higher bid values are better

    def __init__(self, index: int, m: int, rng: np.random.Generator) -> None:
        super().__init__(index, m, rng)
        self.round = 0
        self.bids: dict[int, Bid] = {}
        self.mine: Bid | None = None
        self.decided_at = -math.inf
        self.passed = False
        self.in_round = False
        self.owner_since: float | None = None  # when this robot became an unstable owner
        self.passed_at = -math.inf  # when this robot last passed (s)

    def window_budget(self, n: int) -> int:
        """``2 (m + n) + 8`` per window: a robot bids once per round it opens or joins,
        re-bids once per decision it loses (each needs a teammate's bid or claim), passes
        once per round it hears of and repeats an unstable ownership once per window. An
        auction's bidding war at one instant (each bid raising a price by at least
        ``epsilon``) may need more: the rest then waits for the next window."""
        return 2 * (self.m + n) + 8

    # ----------------------------------------------------------------- valuation
    def values(self, view: RobotView) -> np.ndarray:
        """(n,) this robot's value of each task now (the bid it would make)."""
        raise NotImplementedError

    def better(self, a: float, b: float) -> bool:
        """Whether bid value ``a`` beats ``b``."""
        return a > b if self.maximize else a < b

    # ----------------------------------------------------------------- handlers
    def act(self, view: RobotView) -> RobotAct:
        n = len(view.mask)
        for msg in view.inbox:
            if msg.kind == BID.name:
                task, value = int(msg.payload[0]), float(msg.payload[1])
                self.bids[msg.sender] = Bid(-1 if task >= n else task, value, msg.sent)
            elif msg.kind == ACCEPT.name:
                self.bids.pop(msg.sender, None)
        if not view.free:
            self._leave()
            return RobotAct(wake=math.inf)
        act = RobotAct()
        if not view.mask.any():
            # nothing to bid for: pass once per round, i.e. again when a bid newer than my
            # last pass opens one (a pass counts only for the round it answers)
            if self._open_bids(view, after=self.passed_at):
                act.messages.append((BID, (n, 0.0), self.round))
                self.passed, self.passed_at = True, view.time
            self.mine = None
            return act
        self.passed, self.passed_at = False, -math.inf
        if self.mine is not None and self.mine.task < 0:
            # I passed in this round (every task I may claim went to a better bid): wait
            # for a change (a claim, an inspection, a new task) or the end of my window
            news = view.timer or any(msg.kind in (ACCEPT.name, PERFORMED.name, TASK.name)
                                     for msg in view.inbox)
            if not news:
                return act
            self.mine = None
        if self.mine is not None and self.mine.task >= 0 and not view.mask[self.mine.task]:
            self.mine = None  # taken (an ACCEPT) or no longer open: re-bid
        if self.mine is None:
            act = self._bid(view, taken=set())
            if not self._ready(view, window_closed=False):
                return act
            decided = self._decide(view)  # my bid completed the round: decide at once
            decided.messages[:0] = act.messages
            return decided
        if self._ready(view, window_closed=view.timer):
            return self._decide(view)
        return act

    def _leave(self) -> None:
        self.mine, self.in_round, self.passed = None, False, False
        self.owner_since, self.passed_at = None, -math.inf
        self.bids.clear()
        self.decided_at = -math.inf

    def _open_bids(self, view: RobotView, after: float = -math.inf) -> bool:
        """Whether a teammate's bid for a task, sent within the last window and after
        ``after`` (s), is waiting for an answer."""
        return any(b.time >= view.time - view.bid_window and b.time > after and b.task >= 0
                   for b in self.bids.values())

    def _bid(self, view: RobotView, taken: set[int]) -> RobotAct:
        """Bid for the best task still open (or pass): a message and a window."""
        if not self.in_round:
            self.round += 1
            self.in_round = True
        values = self.values(view)
        ok = view.mask.copy()
        for t in taken:
            ok[t] = False
        if not ok.any():
            self.mine = Bid(-1, 0.0, view.time)
            return RobotAct(messages=[(BID, (len(ok), 0.0), self.round)],
                            wake=self.later(view, view.bid_window))
        keyed = np.where(ok, -values if self.maximize else values, np.inf)
        task = int(np.argmin(keyed))
        self.mine = Bid(task, float(values[task]), view.time)
        return RobotAct(messages=[(BID, (task, float(values[task])), self.round)],
                        wake=self.later(view, view.bid_window))

    def _ready(self, view: RobotView, window_closed: bool) -> bool:
        """Every teammate believed free and in play has bid since the last decision (or
        passed in this round), or the window of my bid closed (my timer fired)."""
        if window_closed:
            return True
        assert self.mine is not None
        # a teammate's bid counts when it belongs to this round: sent within the window
        # before my bid (the bids :meth:`_current` resolves), not before my last decision,
        # and for a task still open in my belief (a bid for a task taken since will be
        # replaced by a re-bid: wait for it)
        since = self.mine.time - view.bid_window - 1e-9
        b_open = view.board.on_board & (view.board.assigned < 0)
        for s in np.flatnonzero(view.teammates_free()).tolist():
            b = self.bids.get(s)
            if b is None or b.time < since:
                return False
            if b.task >= 0 and (b.time < self.decided_at or not b_open[b.task]):
                return False
            if b.task < 0 and b.time < self.mine.time - 1e-9:
                return False  # a pass from before my bid answered an earlier round
        return True

    def _current(self, view: RobotView) -> dict[int, Bid]:
        """The bids of this round: mine and teammates' sent within the window before my
        last bid, from teammates still believed free."""
        assert self.mine is not None
        free = view.teammates_free()
        since = self.mine.time - view.bid_window
        out = {s: b for s, b in self.bids.items() if free[s] and b.time >= since - 1e-9}
        out[self.index] = self.mine
        return out

    def _decide(self, view: RobotView) -> RobotAct:
        bids = self._current(view)
        self.decided_at = view.time
        winners = self.resolve(bids)
        me = self.mine
        assert me is not None
        if me.task >= 0 and winners.get(me.task) == self.index and self.final(bids, winners):
            self._leave()
            return RobotAct(claim=me.task, wake=math.inf)
        if me.task >= 0 and winners.get(me.task) == self.index:
            # the owner of a round that is not stable yet: it repeats its bid every window (a
            # teammate may have lost it), and after PATIENCE windows it claims anyway (lost
            # bids can keep a round from ever looking stable; the world sorts out a conflict)
            first = self.owner_since is None
            if first:
                self.owner_since = view.time
            if view.time - self.owner_since >= PATIENCE * view.bid_window - 1e-9:
                self._leave()
                return RobotAct(claim=me.task, wake=math.inf)
            if view.timer:  # my window closed on an unstable round: say my bid again
                return RobotAct(messages=[(BID, (me.task, me.value), self.round)],
                                wake=self.later(view, view.bid_window))
            # woken by mail: wait for my window (answering mail with bids would loop)
            return RobotAct(wake=self.later(view, view.bid_window)) if first else RobotAct()
        self.owner_since = None
        taken = {t for t, r in winners.items() if r != self.index}
        return self._rebid(view, bids, taken)

    def _rebid(self, view: RobotView, bids: dict[int, Bid], taken: set[int]) -> RobotAct:
        return self._bid(view, taken)

    # ----------------------------------------------------------------- resolution
    def resolve(self, bids: dict[int, Bid]) -> dict[int, int]:
        """task -> winning robot, by the chain: bids in order, each wins unless taken."""
        order = sorted(((b.value if not self.maximize else -b.value, s, b.task)
                        for s, b in bids.items() if b.task >= 0))
        winners: dict[int, int] = {}
        for _, s, task in order:
            winners.setdefault(task, s)
        return winners

    def final(self, bids: dict[int, Bid], winners: dict[int, int]) -> bool:
        """Whether a winner may claim now (the chain's awards are final)."""
        return True
