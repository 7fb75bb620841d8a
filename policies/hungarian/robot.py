"""The offline Hungarian's broadcast schedules over the radio (thesis 4.2.1 in the distributed
mode).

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

import numpy as np

from mrta_env import Status

from ..common.messages import BID, PLAN
from ..common.protocol import RobotAct, RobotProtocol, RobotView
from ..interface import TeamSpec
from .schedule import plan_schedule

__all__ = ["ScheduleRobot", "schedule_robot"]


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
            if msg.kind == PLAN.name and msg.seq >= self.version:
                if msg.seq > self.version:
                    self.version, self.plans = msg.seq, {}
                self.plans[int(msg.payload[0])] = tuple(int(t) for t in msg.payload[1])
            elif msg.kind == BID.name and int(msg.payload[0]) >= len(view.mask):
                requests.append(msg.sender)
        if self._is_master(view) and (not self.started or self._must_replan(view)):
            act.messages += self._plan(view)
        elif self._is_master(view):
            act.messages += [(PLAN, (r, self.plans.get(r, ())), self.version)
                             for r in requests]
        self.started = self.started or view.timer
        if not view.free:
            return act
        mine = self.plans.get(self.index)
        if mine is None:
            if self.started:
                act.messages.append((BID, (len(view.mask), 0.0), 0))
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
        return [(PLAN, (r, self.plans[r]), self.version) for r in range(self.m)
                if r != self.index and alive[r]]


def schedule_robot(allocator: object, index: int, team: TeamSpec, rng: np.random.Generator
                   ) -> ScheduleRobot:
    """Robot ``index``'s protocol, planning with the team's speed and dwell time."""
    return ScheduleRobot(index, len(team.agents), rng, team.speed, team.dwell_time)
