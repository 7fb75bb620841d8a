"""Offline Hungarian schedules (thesis 4.2.1), executed rigidly in the simulation.

Planning, before the run (:mod:`policies.hungarian.schedule`), with straight-line kinematics
(every robot at ``speed`` m/s, an inspection taking ``dwell_time`` s): a first Hungarian call
(``linear_sum_assignment`` on the robot-task distances) assigns robots to tasks; then each
iteration is the closure of the minimum robot-task pair, whose travel time is subtracted from
every other active pair (we keep absolute finish times, which is the same); idle robots at their
last task are assigned again by a Hungarian call over the tasks still needing unscheduled
inspections, not held by a robot (one robot per task at a time) and not already visited by that
robot (distinct robots per task). A robot with no such task waits idle until the next closure.
The loop runs until every inspection is scheduled and closed. The result is one schedule per
robot, with its idle waits.

Execution: each robot claims the tasks of its schedule in order; when its next task is held by
another robot it waits (two robots wanting the same task at once: the earlier planned visit
goes first). A robot whose schedule is done retires (``Decision.retire``): "Since the robots
in the Hungarian implementation are following a schedule they can terminate immediately upon
completing their assigned tasks" (4.4). That is ``retire="when_useless"``, the default (a
robot that can inspect nothing more has its schedule done, and the env retires it at once);
``retire="at_end"`` keeps every robot running until all work is done. That rigidity is the
thesis's finding and is kept: the plan does not react to the physics.

Lost teammates: when a robot that still had visits to make is out of play (it failed), the
whole unexecuted remainder is re-planned over the robots still in play, as for late arrivals.

Late arrivals: the plan only knows the tasks on the board (it must not know the future). When
tasks arrive that the plan does not cover, the whole unexecuted remainder is re-planned from
the current state (robots at their GPS positions, a robot holding a task finishes it first,
inspections already done count). Which retire rule applies when tasks arrive over time:
while more arrivals are expected (the arrival schedule is public), a robot whose schedule is
done waits instead of retiring, so a re-plan can use it; once the last task has arrived, the
thesis's rule applies and a robot whose schedule is done retires at once. A retired robot is
not called back: when a teammate fails afterwards, the re-plan has only the robots still in
play, and a task that needs more inspections than they can give is left (the episode ends
with ``end_reason="stranded"``, ``stranded_by=["failures", "retirements"]``; about 1 in 30 of
the fuzzer's small random worlds with failures). ``retire="at_end"`` keeps every robot in
play to the end, and such tasks get done.

Messages: one ACCEPT per claim (occupancy), one PERFORMED per inspection; no bids.

Distributed mode (``coordination="distributed"``, :class:`policies.hungarian.robot.ScheduleRobot`):
the master (robot 0, or the lowest-index robot it believes in play) plans from its belief when
the start-up ends and broadcasts one ``PLAN (robot, (task, ...))`` per robot; each robot
executes the newest plan it holds (the next task of its schedule it believes open). A robot
without a plan asks every ``bid_window`` with a pass ``BID (n, 0)`` and the master re-sends its
plan; when the master believes a teammate with visits left has failed (heartbeat timeout) or
hears of tasks its plan lacks, it re-plans the remainder and broadcasts the new plans.
Message by message: :mod:`policies.hungarian.robot`.
"""

from __future__ import annotations

import numpy as np

from mrta_env import Status

from ..common.snapshot import Snapshot, SnapshotAllocator
from ..interface import Decision, TeamSpec
from .schedule import Schedule, Visit, plan_schedule

__all__ = ["HungarianAllocator", "execute_schedule", "next_visit"]


class HungarianAllocator(SnapshotAllocator):
    """Executes offline Hungarian schedules; re-plans the remainder when tasks arrive;
    ``retire`` as in :class:`~policies.common.snapshot.SnapshotAllocator` (default
    ``"when_useless"``: a robot whose schedule is done retires)."""

    name = "hungarian"

    def __init__(self, retire: str | None = None, priority_aware: bool = True) -> None:
        super().__init__(retire=retire, priority_aware=priority_aware)
        self.schedule: Schedule | None = None
        self.plans = 0
        self._known: frozenset[int] = frozenset()

    def reset(self, team: TeamSpec, seed: int | None = None) -> None:
        super().reset(team, seed)
        self.schedule, self.plans, self._known = None, 0, frozenset()

    def _plan(self, snap: Snapshot) -> None:
        b, team = snap.board, self.team
        assert team is not None
        alive = b.status <= Status.INSPECTING
        holding = np.where((b.status == Status.ASSIGNED) | (b.status == Status.INSPECTING),
                           b.task, -1)
        self.schedule = plan_schedule(snap.robot_xy, snap.task_xy, b.remaining,
                                      inspected=b.inspected, holding=holding, alive=alive,
                                      speed=team.speed, dwell=team.dwell_time,
                                      start_time=b.time, weight=snap.weights,
                                      speeds=snap.speeds, gain=b.gain,
                                      confidence_left=b.confidence_left,
                                      sensor_left=b.sensor_left, carries=b.carries)
        self._known = frozenset(np.flatnonzero(b.on_board).tolist())
        self.plans += 1

    def _lost_teammate(self, snap: Snapshot) -> bool:
        """A robot out of play (failed) still had visits to make: the remainder must be
        re-planned around it."""
        assert self.schedule is not None
        out = np.flatnonzero(snap.board.status > Status.INSPECTING)
        return any(next_visit(self.schedule, snap, int(r)) is not None for r in out)

    def _decide(self, snap: Snapshot) -> Decision:
        b = snap.board
        if (self.schedule is None or not set(np.flatnonzero(b.on_board).tolist()) <= self._known
                or self._lost_teammate(snap)):
            self._plan(snap)
        assert self.schedule is not None
        assignment, retire = execute_schedule(self.schedule, snap, self.retire)
        return Decision(actions=snap.actions(assignment),
                        messages=snap.performed() + snap.accepts(assignment),
                        retire=retire)


def next_visit(schedule: Schedule, snap: Snapshot, robot: int) -> Visit | None:
    """The first visit of ``robot``'s schedule it has not performed yet (by the board), of a
    task not complete and not gone from the board unfinished (expired at its deadline)."""
    b = snap.board
    for v in schedule.visits[robot]:
        gone = b.required[v.task] > 0 and not b.on_board[v.task]  # arrived, left the board
        if not b.inspected[robot, v.task] and not b.complete[v.task] and not gone:
            return v
    return None


def execute_schedule(schedule: Schedule, snap: Snapshot, retire: str
                     ) -> tuple[np.ndarray, tuple[str, ...]]:
    """One decision of the rigid execution: every free robot in play claims its next visit
    when that task is claimable (two robots wanting one task: the earlier planned departure,
    ties to the lower index) and waits otherwise; under ``retire="when_useless"`` a robot
    whose schedule is done retires once no more tasks will arrive. Returns the assignment
    ((m,) task or -1) and the agents that retire."""
    b = snap.board
    wants: dict[int, tuple[float, int]] = {}  # task -> (planned depart, robot)
    retiring = []
    for r in np.flatnonzero(b.status == Status.FREE).tolist():
        if not snap.reported[r]:
            continue
        v = next_visit(schedule, snap, r)
        if v is None:
            if not b.more_arrivals and retire == "when_useless":
                retiring.append(snap.agents[r])
        elif snap.eligible[r, v.task] and (v.task not in wants
                                           or (v.depart, r) < wants[v.task]):
            wants[v.task] = (v.depart, r)
    assignment = np.full(len(snap.agents), -1, dtype=np.int64)
    for task, (_, r) in wants.items():
        assignment[r] = task
    return assignment, tuple(retiring)
