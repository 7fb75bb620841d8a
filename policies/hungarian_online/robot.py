"""The distributed online Hungarian: leader-computed assignments over the radio.

**Online Hungarian** (leader-computed): a free robot with a task it may claim broadcasts
``BID (task, value)`` — its nearest open task and the distance (m): "I am available" — and
sets its timer to the end of the window. The leader of the round is the lowest-index robot
among those it heard bid (itself included): when it has heard every teammate it believes free
and in play, or when its window closes, it solves the minimum-distance assignment
(``linear_sum_assignment``) of those bidders (positions: their pose broadcasts) to the tasks
open in its belief that each has not inspected, broadcasts one ``PLAN (robot, (task,))`` per
bidder and claims its own task. A bidder claims the task of a ``PLAN`` for it (if still open
in its belief); a bidder whose window closes with no plan opens a new round. Robots that do
not hear each other each lead their own round (and may send a task twice: a conflict).
"""

from __future__ import annotations

import math

import numpy as np

from mrta_env.sim.messages import ACCEPT

from ..common.matching import distances, hungarian_assign
from ..common.messages import BID, PLAN
from ..common.protocol import RobotAct, RobotProtocol, RobotView
from ..interface import TeamSpec

__all__ = ["OnlineHungarianRobot", "online_hungarian_robot"]


class OnlineHungarianRobot(RobotProtocol):
    """The distributed online Hungarian: leader-computed assignments."""

    def __init__(self, index: int, m: int, rng: np.random.Generator) -> None:
        super().__init__(index, m, rng)
        self.round = 0
        self.bidding_since = math.inf
        self.heard: dict[int, float] = {}  # bidder -> time of its latest availability bid

    def act(self, view: RobotView) -> RobotAct:
        n = len(view.mask)
        plan = -1
        for msg in view.inbox:
            if msg.kind == BID.name and int(msg.payload[0]) < n:
                self.heard[msg.sender] = msg.sent
            elif msg.kind == PLAN.name and int(msg.payload[0]) == self.index and msg.payload[1]:
                plan = int(msg.payload[1][0])
            elif msg.kind == ACCEPT.name:
                self.heard.pop(msg.sender, None)
        if not view.free:
            self.bidding_since, self.heard = math.inf, {}
            return RobotAct(wake=math.inf)
        if plan >= 0 and view.mask[plan]:
            self.bidding_since = math.inf
            return RobotAct(claim=plan, wake=math.inf)
        if not view.mask.any():
            self.bidding_since = math.inf
            return RobotAct()
        window_closed = view.timer and math.isfinite(self.bidding_since)
        if not math.isfinite(self.bidding_since) or (window_closed
                                                    and self._leader(view) != self.index):
            act = self._announce(view)  # a new round (a previous one gave me no plan)
            if self._heard_all(view) and self._leader(view) == self.index:
                led = self._lead(view)
                led.messages[:0] = act.messages
                return led
            return act
        if window_closed or self._heard_all(view):
            return self._lead(view) if self._leader(view) == self.index else RobotAct()
        return RobotAct()

    def window_budget(self, n: int) -> int:
        """``2 (m + n) + 8`` per window: one availability bid per round it opens (a round
        closes with its window, or with a plan, a claim or a refusal) and, leading, one PLAN
        per bidder."""
        return 2 * (self.m + n) + 8

    def _announce(self, view: RobotView) -> RobotAct:
        self.round += 1
        self.bidding_since = view.time
        d = distances(view.xy, view.board.task_xy)[0]
        task = int(np.argmin(np.where(view.mask, d, np.inf)))
        return RobotAct(messages=[(BID, (task, float(d[task])), self.round)],
                        wake=self.later(view, view.bid_window))

    def _bidders(self, view: RobotView) -> list[int]:
        free = view.teammates_free()
        since = self.bidding_since - view.bid_window
        return sorted({s for s, t in self.heard.items() if free[s] and t >= since - 1e-9}
                      | {self.index})

    def _leader(self, view: RobotView) -> int:
        return self._bidders(view)[0] if math.isfinite(self.bidding_since) else -1

    def _heard_all(self, view: RobotView) -> bool:
        bidders = set(self._bidders(view))
        return all(s in bidders for s in np.flatnonzero(view.teammates_free()).tolist())

    def _lead(self, view: RobotView) -> RobotAct:
        """Solve the round and broadcast the plans; claim my own task."""
        b = view.board
        robots = np.array(self._bidders(view))
        open_tasks = b.on_board & (b.assigned < 0)
        eligible = open_tasks[None, :] & ~b.inspected[robots]
        assignment = hungarian_assign(distances(b.poses[robots, :2], b.task_xy), eligible)
        act = RobotAct(wake=math.inf)
        for r, task in zip(robots.tolist(), assignment.tolist()):
            if task < 0:
                continue
            if r == self.index:
                act.claim = int(task) if view.mask[task] else -1
            else:
                act.messages.append((PLAN, (r, (int(task),)), self.round))
        self.bidding_since, self.heard = math.inf, {}
        return act


def online_hungarian_robot(allocator: object, index: int, team: TeamSpec,
                           rng: np.random.Generator) -> OnlineHungarianRobot:
    """Robot ``index``'s protocol (the spec's robot factory)."""
    return OnlineHungarianRobot(index, len(team.agents), rng)
