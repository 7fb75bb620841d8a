"""Leader-computed assignments over the radio: the distributed online Hungarian and the
offline Hungarian's broadcast schedules.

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

**Offline Hungarian** (broadcast schedules, thesis 4.2.1): when the start-up ends, the master
(robot 0, or the lowest-index robot it believes in play) plans every inspection offline with
:func:`policies.hungarian.plan_schedule` from its belief (the robots' broadcast positions,
the tasks it knows) and broadcasts one ``PLAN (robot, (task, ...))`` per robot (``seq``: the
plan's number). Every robot executes the newest plan it has: when free, it claims the next
task of its schedule that it has not inspected and believes incomplete, when that task is
open (else it waits for a task-performed signal); a robot whose schedule is done retires.
A robot with no plan asks with a pass ``BID (n, 0)`` every window; the master answers with
that robot's ``PLAN``. When the master believes a teammate that still had visits lost
(silent past the heartbeat timeout), or learns of tasks its plan lacks, it re-plans the
remainder over the robots it believes in play and broadcasts the new plans.
"""

from __future__ import annotations

import math

import numpy as np

from mrta_env import Status

from ..hungarian import plan_schedule
from ..matching import distances, hungarian_assign
from .protocol import RobotAct, RobotProtocol, RobotView

__all__ = ["OnlineHungarianRobot", "ScheduleRobot"]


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
            if msg.kind == "BID" and int(msg.payload[0]) < n:
                self.heard[msg.sender] = msg.sent
            elif msg.kind == "PLAN" and int(msg.payload[0]) == self.index and msg.payload[1]:
                plan = int(msg.payload[1][0])
            elif msg.kind == "ACCEPT":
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

    def _announce(self, view: RobotView) -> RobotAct:
        self.round += 1
        self.bidding_since = view.time
        d = distances(view.xy, view.board.task_xy)[0]
        task = int(np.argmin(np.where(view.mask, d, np.inf)))
        return RobotAct(messages=[("BID", (task, float(d[task])), self.round)],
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
                act.messages.append(("PLAN", (r, (int(task),)), self.round))
        self.bidding_since, self.heard = math.inf, {}
        return act


class ScheduleRobot(RobotProtocol):
    """The offline Hungarian's broadcast schedules, executed rigidly; re-planned by the
    master around lost teammates. ``speed`` (m/s) and ``dwell`` (s) are the planning
    model's."""

    def __init__(self, index: int, m: int, rng: np.random.Generator, speed: float = 0.5,
                 dwell: float = 0.0) -> None:
        super().__init__(index, m, rng)
        self.speed, self.dwell = speed, dwell
        self.plans: dict[int, tuple[int, ...]] = {}
        self.version = -1
        self.planned_tasks: set[int] = set()
        self.started = False

    def act(self, view: RobotView) -> RobotAct:
        act = RobotAct()
        requests = []
        for msg in view.inbox:
            if msg.kind == "PLAN" and msg.seq >= self.version:
                if msg.seq > self.version:
                    self.version, self.plans = msg.seq, {}
                self.plans[int(msg.payload[0])] = tuple(int(t) for t in msg.payload[1])
            elif msg.kind == "BID" and int(msg.payload[0]) >= len(view.mask):
                requests.append(msg.sender)
        if self._is_master(view) and (not self.started or self._must_replan(view)):
            act.messages += self._plan(view)
        elif self._is_master(view):
            act.messages += [("PLAN", (r, self.plans.get(r, ())), self.version)
                             for r in requests]
        self.started = self.started or view.timer
        if not view.free:
            return act
        mine = self.plans.get(self.index)
        if mine is None:
            if self.started:
                act.messages.append(("BID", (len(view.mask), 0.0), 0))
                act.wake = self.later(view, view.bid_window)
            return act
        nxt = self._next(view, mine)
        if nxt is None:
            act.retire = not view.board.more_arrivals
        elif view.mask[nxt]:
            act.claim = nxt
        return act

    def _is_master(self, view: RobotView) -> bool:
        alive = np.flatnonzero(view.teammates_in_play())
        return not len(alive) or self.index < int(alive[0])

    def _next(self, view: RobotView, schedule: tuple[int, ...]) -> int | None:
        b = view.board
        for task in schedule:
            if not b.inspected[self.index, task] and not b.complete[task]:
                return task
        return None

    def _must_replan(self, view: RobotView) -> bool:
        b = view.board
        known = set(np.flatnonzero(b.on_board).tolist())
        if not known <= self.planned_tasks:
            return True
        lost = np.flatnonzero(b.status > Status.INSPECTING).tolist()
        return any(r != self.index and r in self.plans and self._next(view, self.plans[r])
                   is not None for r in lost)

    def _plan(self, view: RobotView) -> list[tuple[str, tuple, int]]:
        b = view.board
        self.started = True
        alive = b.status <= Status.INSPECTING
        holding = np.where((b.status == Status.ASSIGNED) | (b.status == Status.INSPECTING),
                           b.task, -1)
        schedule = plan_schedule(b.poses[:, :2], b.task_xy, b.remaining, inspected=b.inspected,
                                 holding=holding, alive=alive, speed=self.speed,
                                 dwell=self.dwell, start_time=view.time)
        self.version += 1
        self.plans = {r: tuple(schedule.tasks(r)) for r in range(self.m)}
        self.planned_tasks = set(np.flatnonzero(b.on_board).tolist())
        return [("PLAN", (r, self.plans[r]), self.version) for r in range(self.m)
                if r != self.index and alive[r]]
