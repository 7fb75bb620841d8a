"""Offline Hungarian schedules (thesis 4.2.1): the planning.

Planning, before the run, with straight-line kinematics (every robot at ``speed`` m/s, an
inspection taking ``dwell_time`` s): a first Hungarian call (``linear_sum_assignment`` on the
robot-task distances) assigns robots to tasks; then each iteration is the closure of the
minimum robot-task pair, whose travel time is subtracted from every other active pair (we keep
absolute finish times, which is the same); idle robots at their last task are assigned again
by a Hungarian call over the tasks still needing unscheduled inspections, not held by a robot
(one robot per task at a time) and not already visited by that robot (distinct robots per
task). A robot with no such task waits idle until the next closure. The loop runs until every
inspection is scheduled and closed. The result is one schedule per robot, with its idle waits.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from mrta_env.sim.tasks import CONFIDENCE_TOLERANCE

from ..common.matching import distances, hungarian_assign

__all__ = ["Schedule", "Visit", "plan_schedule"]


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
                  start_time: float = 0.0, max_iterations: int | None = None,
                  weight: np.ndarray | None = None,
                  speeds: np.ndarray | None = None,
                  gain: np.ndarray | None = None,
                  confidence_left: np.ndarray | None = None,
                  sensor_left: np.ndarray | None = None,
                  carries: np.ndarray | None = None) -> Schedule:
    """Plan every remaining inspection offline (thesis 4.2.1).

    ``robot_xy`` (m, 2) m, ``task_xy`` (n, 2) m, ``remaining`` (n,) inspections still needed,
    ``inspected`` (m, n) bool done already, ``holding`` (m,) task a robot is already driving
    to (-1 none; it finishes that first, counted in ``remaining``), ``alive`` (m,) robots that
    may work, ``speed`` m/s, ``dwell`` s per inspection. ``max_iterations`` stops after that
    many closures (for benchmarks). ``weight`` (n,): the tasks' weights under a weighted
    objective: each Hungarian call's cost is the distance divided by the weight (None:
    the distance, the thesis's). ``speeds`` (m,): each robot's speed (m/s) in a team of
    mixed speeds (instead of ``speed``): legs take distance / its speed, and each
    Hungarian call's cost is a travel time. With sensor types, ``gain`` (m, n) the
    confidence robot i's inspection of task j adds (0: it may not inspect it) and
    ``confidence_left`` (n,) what each task still needs: a visit counts its gain, and a task
    is planned until its confidence is reached (``unscheduled`` is then the confidence no
    robot could give); ``sensor_left`` (n,) and ``carries`` (m, n) (:class:`~mrta_env.
    BoardView`): a task that needs part of its confidence from its sensor type is planned
    until that part is reached too, by the robots carrying the type, and a robot without
    the type is planned for it only while the rest is still missing.
    """
    if not speed > 0:
        raise ValueError(f"speed must be > 0 m/s, got {speed}")
    pos, txy, done, busy, alive, need = _plan_inputs(robot_xy, task_xy, remaining, inspected,
                                                     holding, alive)
    owed = None  # (n,) what a partial task still needs from its sensor type's carriers
    if gain is not None:  # sensor types: plan confidences, not inspection counts
        need = np.array(confidence_left, dtype=float)
        gain = np.asarray(gain, dtype=float)
        if sensor_left is not None and carries is not None and np.any(sensor_left > 0):
            owed = np.array(sensor_left, dtype=float)
            carries = np.asarray(carries, dtype=bool)
    m, n = done.shape
    held = np.zeros(n, dtype=bool)
    finish = np.full(m, np.inf)
    visits: list[list[Visit]] = [[] for _ in range(m)]
    departs = np.full(m, start_time)
    t = float(start_time)

    rate = None if speeds is None else np.asarray(speeds, dtype=float)

    def start(robots: np.ndarray, tasks: np.ndarray) -> None:
        v = speed if rate is None else rate[robots]
        leg = np.hypot(*(txy[tasks] - pos[robots]).T) / v + dwell
        busy[robots], finish[robots], departs[robots] = tasks, t + leg, t
        held[tasks] = True
        done[robots, tasks] = True
        np.subtract.at(need, tasks, 1 if gain is None else gain[robots, tasks])
        if owed is not None:
            by_type = carries[robots, tasks]
            np.subtract.at(owed, tasks[by_type], gain[robots[by_type], tasks[by_type]])

    first = busy.copy()
    busy[:] = -1
    holders = np.flatnonzero(first >= 0)
    start(holders, first[holders])
    iterations = 0
    while max_iterations is None or iterations < max_iterations:
        idle = np.flatnonzero(alive & (busy < 0))
        open_tasks = (need > (0 if gain is None else CONFIDENCE_TOLERANCE)) & ~held
        if owed is not None:
            open_tasks |= (owed > CONFIDENCE_TOLERANCE) & ~held
        if len(idle) and open_tasks.any():
            elig = open_tasks[None, :] & ~done[idle]
            if gain is not None:
                elig &= gain[idle] > 0
            if owed is not None:  # without the type: only while the rest is missing
                rest = need - np.maximum(owed, 0.0) > CONFIDENCE_TOLERANCE
                elig &= carries[idle] | rest[None, :]
            cost = distances(pos[idle], txy)
            if weight is not None:
                cost = cost / np.asarray(weight, dtype=float)[None, :]
            if rate is not None:
                cost = cost / rate[idle][:, None]
            a = hungarian_assign(cost, elig)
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
                    unscheduled=np.maximum(need, 0) if gain is None
                    else np.where(need > CONFIDENCE_TOLERANCE, need, 0.0))
