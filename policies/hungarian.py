"""Offline Hungarian schedules (thesis 4.2.1), executed rigidly in the simulation.

Planning, before the run, with straight-line kinematics (every robot at ``speed`` m/s, an
inspection taking ``dwell_time`` s): a first Hungarian call (``linear_sum_assignment`` on the
robot-task distances) assigns robots to tasks; then each iteration is the closure of the
minimum robot-task pair, whose travel time is subtracted from every other active pair (we keep
absolute finish times, which is the same); idle robots at their last task are assigned again
by a Hungarian call over the tasks still needing unscheduled inspections, not held by a robot
(one robot per task at a time) and not already visited by that robot (distinct robots per
task). A robot with no such task waits idle until the next closure. The loop runs until every
inspection is scheduled and closed. The result is one schedule per robot, with its idle waits.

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
inspections already done count). While more arrivals are expected, a robot whose schedule is
done waits instead of retiring, so a re-plan can use it.

Messages: one ACCEPT per claim (occupancy), one PERFORMED per inspection; no bids.

Distributed mode (``coordination="distributed"``, :class:`policies.distributed.ScheduleRobot`):
the master (robot 0, or the lowest-index robot it believes in play) plans from its belief when
the start-up ends and broadcasts one ``PLAN (robot, (task, ...))`` per robot; each robot
executes the newest plan it holds (the next task of its schedule it believes open). A robot
without a plan asks every ``bid_window`` with a pass ``BID (n, 0)`` and the master re-sends its
plan; when the master believes a teammate with visits left has failed (heartbeat timeout) or
hears of tasks its plan lacks, it re-plans the remainder and broadcasts the new plans.
Message by message: :mod:`policies.distributed.plans`.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from mrta_env import Status

from .interface import Decision, Message, TeamSpec
from .matching import distances, hungarian_assign
from .snapshot import Snapshot, SnapshotAllocator

if TYPE_CHECKING:
    from .distributed.protocol import RobotProtocol

__all__ = ["HungarianAllocator", "Schedule", "Visit", "plan_schedule"]


@dataclass(frozen=True)
class Visit:
    """One planned inspection: leave for ``task`` at ``depart`` s, inspected at ``arrive`` s."""

    task: int
    depart: float
    arrive: float


@dataclass(frozen=True)
class Schedule:
    """Per-robot visit lists; ``unscheduled`` (n,) inspections no robot could take."""

    visits: tuple[tuple[Visit, ...], ...]
    start_time: float
    unscheduled: np.ndarray

    @property
    def makespan(self) -> float:
        """Planned time (s) of the last inspection (``start_time`` if none)."""
        ends = [v[-1].arrive for v in self.visits if v]
        return max(ends, default=self.start_time)

    def tasks(self, robot: int) -> list[int]:
        """Task ids of ``robot``'s visits, in order."""
        return [v.task for v in self.visits[robot]]

    def idle_time(self, robot: int) -> float:
        """Planned waiting (s) of ``robot`` before its last visit."""
        t, idle = self.start_time, 0.0
        for v in self.visits[robot]:
            idle += max(0.0, v.depart - t)
            t = v.arrive
        return idle


def _plan_inputs(robot_xy: np.ndarray, task_xy: np.ndarray, remaining: np.ndarray,
                 inspected: np.ndarray | None, holding: np.ndarray | None,
                 alive: np.ndarray | None) -> tuple[np.ndarray, ...]:
    """:func:`plan_schedule`'s inputs as fresh arrays it may change: robot positions (m, 2)
    m, task positions (n, 2) m, inspected (m, n), held task (m,; -1 for a robot out of play),
    alive (m,) and inspections still needed (n,)."""
    pos = np.array(robot_xy, dtype=float).reshape(-1, 2)
    txy = np.asarray(task_xy, dtype=float).reshape(-1, 2)
    m, n = len(pos), len(txy)
    done = np.zeros((m, n), bool) if inspected is None else np.array(inspected, dtype=bool)
    busy = np.full(m, -1, np.int64) if holding is None else np.array(holding, dtype=np.int64)
    alive = np.ones(m, bool) if alive is None else np.asarray(alive, dtype=bool)
    busy[~alive] = -1
    return pos, txy, done, busy, alive, np.array(remaining, dtype=np.int64)


def plan_schedule(robot_xy: np.ndarray, task_xy: np.ndarray, remaining: np.ndarray,
                  inspected: np.ndarray | None = None, holding: np.ndarray | None = None,
                  alive: np.ndarray | None = None, speed: float = 0.5, dwell: float = 0.0,
                  start_time: float = 0.0, max_iterations: int | None = None) -> Schedule:
    """Plan every remaining inspection offline (thesis 4.2.1).

    ``robot_xy`` (m, 2) m, ``task_xy`` (n, 2) m, ``remaining`` (n,) inspections still needed,
    ``inspected`` (m, n) bool done already, ``holding`` (m,) task a robot is already driving
    to (-1 none; it finishes that first, counted in ``remaining``), ``alive`` (m,) robots that
    may work, ``speed`` m/s, ``dwell`` s per inspection. ``max_iterations`` stops after that
    many closures (for benchmarks).
    """
    if not speed > 0:
        raise ValueError(f"speed must be > 0 m/s, got {speed}")
    pos, txy, done, busy, alive, need = _plan_inputs(robot_xy, task_xy, remaining, inspected,
                                                     holding, alive)
    m, n = done.shape
    held = np.zeros(n, dtype=bool)
    finish = np.full(m, np.inf)
    visits: list[list[Visit]] = [[] for _ in range(m)]
    departs = np.full(m, start_time)
    t = float(start_time)

    def start(robots: np.ndarray, tasks: np.ndarray) -> None:
        leg = np.hypot(*(txy[tasks] - pos[robots]).T) / speed + dwell
        busy[robots], finish[robots], departs[robots] = tasks, t + leg, t
        held[tasks] = True
        done[robots, tasks] = True
        np.subtract.at(need, tasks, 1)

    first = busy.copy()
    busy[:] = -1
    holders = np.flatnonzero(first >= 0)
    start(holders, first[holders])
    iterations = 0
    while max_iterations is None or iterations < max_iterations:
        idle = np.flatnonzero(alive & (busy < 0))
        open_tasks = (need > 0) & ~held
        if len(idle) and open_tasks.any():
            elig = open_tasks[None, :] & ~done[idle]
            a = hungarian_assign(distances(pos[idle], txy), elig)
            got = a >= 0
            start(idle[got], a[got])
        working = np.flatnonzero(busy >= 0)
        if len(working) == 0:
            break
        t = float(finish[working].min())
        for r in working[finish[working] == t].tolist():
            task = int(busy[r])
            visits[r].append(Visit(task, float(departs[r]), t))
            pos[r] = txy[task]
            held[task] = False
            busy[r], finish[r] = -1, np.inf
        iterations += 1
    return Schedule(visits=tuple(tuple(v) for v in visits), start_time=float(start_time),
                    unscheduled=np.maximum(need, 0))


class HungarianAllocator(SnapshotAllocator):
    """Executes offline Hungarian schedules; re-plans the remainder when tasks arrive;
    ``retire`` as in :class:`~policies.snapshot.SnapshotAllocator` (default
    ``"when_useless"``: a robot whose schedule is done retires)."""

    name = "hungarian"

    def __init__(self, retire: str | None = None) -> None:
        super().__init__(retire=retire)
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
                                      start_time=b.time)
        self._known = frozenset(np.flatnonzero(b.on_board).tolist())
        self.plans += 1

    def robot_protocol(self, index: int, team: TeamSpec, rng: np.random.Generator
                       ) -> RobotProtocol:
        """Distributed mode: the master's broadcast schedules
        (:class:`policies.distributed.ScheduleRobot`)."""
        from .distributed import ScheduleRobot

        return ScheduleRobot(index, len(team.agents), rng, team.speed, team.dwell_time)

    def load_schedule(self, schedule: Schedule, known: set[int] | None = None) -> None:
        """Execute ``schedule`` (as the thesis read schedules from files); ``known`` task ids
        (default: those it visits) do not trigger a re-plan when on the board."""
        self.schedule = schedule
        visited = {v.task for vs in schedule.visits for v in vs}
        self._known = frozenset(visited if known is None else known)

    def _lost_teammate(self, snap: Snapshot) -> bool:
        """A robot out of play (failed) still had visits to make: the remainder must be
        re-planned around it."""
        out = np.flatnonzero(snap.board.status > Status.INSPECTING)
        return any(self.next_visit(snap, int(r)) is not None for r in out)

    def next_visit(self, snap: Snapshot, robot: int) -> Visit | None:
        """The first visit of ``robot``'s schedule it has not performed yet."""
        assert self.schedule is not None
        b = snap.board
        for v in self.schedule.visits[robot]:
            if not b.inspected[robot, v.task] and not b.complete[v.task]:
                return v
        return None

    def _decide(self, snap: Snapshot) -> Decision:
        b = snap.board
        if (self.schedule is None or not set(np.flatnonzero(b.on_board).tolist()) <= self._known
                or self._lost_teammate(snap)):
            self._plan(snap)
        wants: dict[int, tuple[float, int]] = {}  # task -> (planned depart, robot)
        retire = []
        for r in np.flatnonzero(b.status == Status.FREE).tolist():
            if not snap.reported[r]:
                continue
            v = self.next_visit(snap, r)
            if v is None:
                if not b.more_arrivals and self.retire == "when_useless":
                    retire.append(snap.agents[r])
            elif snap.eligible[r, v.task] and (v.task not in wants
                                               or (v.depart, r) < wants[v.task]):
                wants[v.task] = (v.depart, r)
        assignment = np.full(len(snap.agents), -1, dtype=np.int64)
        for task, (_, r) in wants.items():
            assignment[r] = task
        accepts = tuple(Message(snap.agents[r], "ACCEPT") for r in np.flatnonzero(assignment >= 0))
        return Decision(actions=snap.actions(assignment), messages=snap.performed() + accepts,
                        retire=tuple(retire))
