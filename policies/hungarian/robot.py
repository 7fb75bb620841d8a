"""The offline Hungarian's broadcast schedules over the radio (thesis 4.2.1 in the distributed
mode).

**Offline Hungarian** (broadcast schedules, thesis 4.2.1): when the start-up ends, the master
(robot 0, or the lowest-index robot it believes in play) plans every inspection offline with
:func:`policies.hungarian.plan_schedule` from its belief (the robots' broadcast positions,
the tasks it knows) and broadcasts one ``PLAN (robot, (task, ...))`` per robot (``seq``: the
plan's number). Every robot executes the newest plan it has: when free, it claims the next
task of its schedule that it has not inspected and believes incomplete, when that task is
open (else it waits for a task-performed signal); a robot whose schedule is done retires
once no more tasks will arrive, every task has reached it (the team knows how many tasks
there are: the last may arrive an instant before its announcement reaches a robot) and it
believes every task it has not inspected complete (a re-plan around a lost teammate may still
need it; until then it asks for its plan every ``STAY_ASK`` windows, in case a ``PLAN`` was
lost); the master retires only once it believes every task complete (it holds the task list,
and the announcer re-broadcasts what it knows); one that knows of a task that came to its
knowledge after its plan and that no plan it holds covers (a late task) asks for the master's
new plan. A robot whose new schedule names a task it had already inspected (the master's
belief lost its ``PERFORMED``) **reports** it, ``BID (task, 0)`` with ``task < n``, once per
window until a schedule without it comes; the master takes the report as that inspection and
re-plans when its plan counted on it (without reports the task was left an inspection short
and the episode ran to ``max_time``: issue 32, 20 robots, loss 0.2, one failure).
A robot with no plan (or waiting so) asks with a pass ``BID (n, 0)`` at most once per window;
the master answers with that robot's ``PLAN``. When the master believes a teammate that
still had visits lost (silent past the heartbeat timeout), learns of tasks its plan lacks, or
hears a request from a teammate its plan left out, it re-plans the remainder over the robots
it believes in play and broadcasts the new plans. Before the start-up ends a robot only
listens (with radio latency it has not heard its teammates at t = 0).
"""

from __future__ import annotations

import math

import numpy as np

from mrta_env import MessageKind, Status

from ..common.messages import BID, PLAN
from ..common.protocol import RobotAct, RobotProtocol, RobotView
from ..interface import TeamSpec
from .schedule import plan_schedule

__all__ = ["ScheduleRobot", "schedule_robot"]


class ScheduleRobot(RobotProtocol):
    """The offline Hungarian's broadcast schedules, executed rigidly; re-planned by the
    master around lost teammates and late tasks. ``speed`` (m/s) and ``dwell`` (s) are the
    planning model's.

    Before the start-up ends (its first timer) a robot only listens: it neither plans nor
    retires, so that a robot that has not heard its teammates yet (radio latency) does not
    take itself for the master. A robot asks for its plan (a pass ``BID``) at most once per
    window, however much mail it gets."""

    def __init__(self, index: int, m: int, rng: np.random.Generator, speed: float = 0.5,
                 dwell: float = 0.0) -> None:
        super().__init__(index, m, rng)
        self.speed, self.dwell = speed, dwell
        self.plans: dict[int, tuple[int, ...]] = {}
        self.version = -1
        self.planned_tasks: set[int] = set()  # master: the tasks its plan covers
        self.planned_robots: set[int] = set()  # master: the robots its plan uses
        self.known_at_plan: set[int] = set()  # the tasks I knew when my plan last came
        self.started = False
        self.asked_at = -math.inf  # s: when I last asked for a plan
        self.stale: set[int] = set()  # tasks my schedule gives me that I had inspected
        self.reported_at = -math.inf  # s: when I last reported them
        self.reported: set[tuple[int, int]] = set()  # master: (robot, task) inspections heard

    def act(self, view: RobotView) -> RobotAct:
        act = RobotAct()
        requests = []
        mine_came = False
        before = (self.version, self.plans.get(self.index))
        for msg in view.inbox:
            if msg.kind == PLAN.name and msg.seq >= self.version:
                if msg.seq > self.version:
                    self.version, self.plans = msg.seq, {}
                robot = int(msg.payload[0])
                self.plans[robot] = tuple(int(t) for t in msg.payload[1])
                mine_came |= robot == self.index
            elif msg.kind == BID.name:
                task = int(msg.payload[0])
                if task < len(view.mask):  # a report: the sender inspected the task
                    self.reported.add((msg.sender, task))
                requests.append(msg.sender)
        if mine_came:
            self.known_at_plan = self._known(view)
            if (self.version, self.plans[self.index]) != before:  # a new schedule for me
                done = view.board.inspected[self.index]
                self.stale = {t for t in self.plans[self.index] if done[t]}
        if view.timer and not self.started:  # the start-up ended: allocation begins
            self.started = True
            self.asked_at = view.time  # give the master's plan one window to come
        if not self.started:
            return act
        if self._is_master(view):
            if self.version < 0 or self._must_replan(view, requests):
                act.messages += self._plan(view)
            else:
                act.messages += [(PLAN, (r, self.plans.get(r, ())), self.version)
                                 for r in sorted(set(requests))]
        self._report(view, act)
        if not view.free:
            return act
        mine = self.plans.get(self.index)
        nxt = None if mine is None else self._next(view, mine, self.index)
        if mine is None or (nxt is None and self._unplanned(view)):
            self._ask(view, act)
        elif nxt is None:
            # done: retire once every task has arrived and reached me (else wait, silently:
            # the last one may have arrived an instant before its announcement reaches me)
            act.retire = self._may_retire(view)
            if not act.retire and not self._is_master(view):
                # still needed, by my belief: ask now and then (a lost PLAN)
                self._ask(view, act, windows=self.STAY_ASK)
        elif view.mask[nxt]:
            act.claim = nxt
        return act

    def _report(self, view: RobotView, act: RobotAct) -> None:
        """Tell the master of the inspections its plan for me missed (``BID (task, 0)``, one
        per task, once per window until a plan without them comes): its belief lost my
        ``PERFORMED``, and a plan that counts on me for a task I inspected leaves the task
        an inspection short."""
        self.stale = {t for t in self.stale if not view.board.complete[t]}
        if not self.stale or self._is_master(view):
            return
        if view.time < self.reported_at + view.bid_window - 1e-9:
            return
        act.messages += [(BID, (task, 0.0), 0) for task in sorted(self.stale)]
        self.reported_at = view.time
        wake = self.later(view, view.bid_window)
        act.wake = wake if act.wake is None else min(act.wake, wake)

    @staticmethod
    def _known(view: RobotView) -> set[int]:
        """The tasks this robot believes open."""
        return set(np.flatnonzero(view.board.on_board).tolist())

    @staticmethod
    def _heard_all(view: RobotView) -> bool:
        """Whether I know every task slot (the team knows how many tasks there are, not
        what they are until they are announced)."""
        return bool(np.count_nonzero(view.board.required) == len(view.mask))

    def _may_retire(self, view: RobotView) -> bool:
        """Whether my schedule being done lets me retire: every task has arrived and reached
        me, I believe every task I have not inspected complete (a re-plan after a teammate's
        loss may still need me), and, as the master, every task complete (the master holds
        the task list: the announcer re-broadcasts what it knows, and a master that retired
        would hand the announcing to a teammate that may have missed a task)."""
        b = view.board
        if b.more_arrivals or not self._heard_all(view):
            return False
        left = np.asarray(b.on_board, dtype=bool)
        if not self._is_master(view):
            left = left & ~np.asarray(b.inspected[self.index], dtype=bool)
        return not left.any()

    def _unplanned(self, view: RobotView) -> bool:
        """Whether I know of a task that came to my knowledge after my plan did and that no
        plan I hold covers (a late task: the master re-plans when it hears of it, so I wait
        for the new plan instead of retiring)."""
        covered = set().union(*self.plans.values()) if self.plans else set()
        return bool(self._known(view) - self.known_at_plan - covered)

    STAY_ASK = 4.0  # windows between the requests of a robot whose schedule is done

    def _ask(self, view: RobotView, act: RobotAct, windows: float = 1.0) -> None:
        """Ask the master for my plan, at most once per ``windows`` bid windows (and wake to
        ask again)."""
        every = windows * view.bid_window
        if view.time >= self.asked_at + every - 1e-9:
            act.messages.append((BID, (len(view.mask), 0.0), 0))
            self.asked_at = view.time
        wake = self.later(view, max(self.asked_at + every - view.time, 0.0))
        act.wake = wake if act.wake is None else min(act.wake, wake)

    def _is_master(self, view: RobotView) -> bool:
        alive = np.flatnonzero(view.teammates_in_play())
        return not len(alive) or self.index < int(alive[0])

    def _next(self, view: RobotView, schedule: tuple[int, ...], robot: int) -> int | None:
        """The first task of ``robot``'s ``schedule`` it has not inspected (by my belief and
        its reports) and that I believe incomplete; None: the schedule is done."""
        b = view.board
        for task in schedule:
            if not (b.inspected[robot, task] or (robot, task) in self.reported
                    or b.complete[task]):
                return task
        return None

    def _must_replan(self, view: RobotView, requests: list[int]) -> bool:
        """The plan lacks tasks I know, uses a teammate I believe lost that had visits
        left, or lacks a teammate that asks for a plan (one I believed lost)."""
        b = view.board
        if not self._known(view) <= self.planned_tasks:
            return True
        if any(r not in self.planned_robots for r in requests):
            return True
        lost = np.flatnonzero(b.status > Status.INSPECTING).tolist()
        if any(r != self.index and r in self.plans and self._next(view, self.plans[r], r)
               is not None for r in lost):
            return True
        # a teammate reported an inspection my plan still counts on it for
        return any(task in self.plans.get(r, ()) and not b.complete[task]
                   for r, task in self.reported)

    def _plan(self, view: RobotView) -> list[tuple[MessageKind, tuple, int]]:
        b = view.board
        alive = b.status <= Status.INSPECTING
        holding = np.where((b.status == Status.ASSIGNED) | (b.status == Status.INSPECTING),
                           b.task, -1)
        inspected = np.array(b.inspected, dtype=bool)
        for r, task in self.reported:
            inspected[r, task] = True
        schedule = plan_schedule(b.poses[:, :2], b.task_xy, b.remaining, inspected=inspected,
                                 holding=holding, alive=alive, speed=self.speed,
                                 dwell=self.dwell, start_time=view.time)
        self.version += 1
        self.plans = {r: tuple(schedule.tasks(r)) for r in range(self.m)}
        self.planned_tasks = self._known(view)
        self.planned_robots = set(np.flatnonzero(alive).tolist())
        self.known_at_plan = set(self.planned_tasks)
        return [(PLAN, (r, self.plans[r]), self.version) for r in range(self.m)
                if r != self.index and alive[r]]

    def window_budget(self, n: int) -> int:
        """A master re-plans on news (a late task, a lost or found teammate) and answers one
        request per teammate per window: a plan for everyone a few times over, beside its
        own requests."""
        return 4 * self.m + 2 * n + 8


def schedule_robot(allocator: object, index: int, team: TeamSpec, rng: np.random.Generator
                   ) -> ScheduleRobot:
    """Robot ``index``'s protocol, planning with the team's speed and dwell time."""
    return ScheduleRobot(index, len(team.agents), rng, team.speed, team.dwell_time)
