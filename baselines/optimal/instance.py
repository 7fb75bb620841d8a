"""The planning model of :mod:`baselines.optimal`: a validated instance, schedules, and the
independent check of a schedule.

Model: robot ``i`` starts at ``start_xy[i]`` (m) at time 0 and moves in straight lines at
``speed`` (m/s), and may wait anywhere. Task ``j`` at ``task_xy[j]`` (m) needs
``inspections[j]`` inspections, each by a distinct robot; an inspection takes ``dwell`` (s) at
the task. A robot's finish time is the end of its last inspection (0 for a robot with nothing
to do); the makespan is the largest finish. Who may be at a task when is set by ``hold``:

``hold="inspection"`` (the default): at most one robot *inspects* a task at a time, i.e. the
intervals ``[start, start + dwell]`` (s) of different robots at one task do not overlap
(touching allowed); with dwell 0 the rule is vacuous and robots travel freely.

``hold="claim"`` (the simulator's rule): a task has one *holder* at a time, from the claim to
the end of the inspection, and a free robot waits where it stands until it claims. Robot i's
visit of task j starting its inspection at ``start`` (s) holds j over the exclusive interval
``[start - travel, start + dwell]``, ``travel`` (s) being the straight-line time from where i
stood before (its start position, or its previous task): i waits at its previous place, leaves
at ``start - travel`` (its claim time, which must be >= the end of its previous inspection, or
>= 0) and inspects on arrival. Exclusive intervals of different robots at one task must not
overlap (touching allowed; "overlap" means an intersection of positive length, so an interval
of length 0 conflicts with nothing). Every schedule the simulator's kinematic model can
produce is feasible here (a real robot's hold lasts at least this long: it travels no faster
than the straight line at top speed, and it does not move before it claims), so the optimum
under ``"claim"`` is a lower bound on the simulator's completion time. ``"claim"`` only
restricts ``"inspection"`` (its intervals contain the inspections), so its optimum is never
below that of ``"inspection"``.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from functools import cached_property

import numpy as np

Visit = tuple[int, float]
"""One inspection of a robot: ``(task index, start time of the inspection in s)``."""
Schedule = tuple[tuple[Visit, ...], ...]
"""Per robot (in robot order), its visits in the order it makes them."""


HOLDS = ("inspection", "claim")
"""The exclusivity rules of a task (see the module docstring)."""


class ScheduleError(ValueError):
    """A schedule breaks a rule of the model; the message says which and where."""


def _points(name: str, value: object, allow_empty: bool) -> np.ndarray:
    arr = np.asarray(value, dtype=float)
    if arr.size == 0 and allow_empty:
        return arr.reshape(0, 2)
    if arr.ndim != 2 or arr.shape[1] != 2:
        raise ValueError(f"{name} must have shape (count, 2) of x, y in metres, "
                         f"got shape {arr.shape}")
    if not np.all(np.isfinite(arr)):
        bad = int(np.argwhere(~np.isfinite(arr))[0][0])
        raise ValueError(f"{name}[{bad}] is not finite (NaN or inf): {arr[bad].tolist()}")
    return arr


def _inspections(value: object, n: int, m: int) -> np.ndarray:
    raw = np.asarray(value)
    if raw.size == 0:
        raw = raw.reshape(0)
    if raw.ndim != 1 or raw.shape[0] != n:
        raise ValueError(f"inspections must have one entry per task ({n}), got shape "
                         f"{raw.shape}")
    if raw.dtype == bool or not (np.issubdtype(raw.dtype, np.integer)
                                 or np.issubdtype(raw.dtype, np.floating)):
        raise ValueError(f"inspections must be integers, got dtype {raw.dtype}")
    as_float = raw.astype(float)
    for j, k in enumerate(as_float):
        if not math.isfinite(k) or k != math.floor(k):
            raise ValueError(f"inspections[{j}] must be an integer, got {raw[j]!r}")
        if k < 1:
            raise ValueError(f"inspections[{j}] must be >= 1, got {int(k)}")
        if k > m:
            raise ValueError(f"inspections[{j}] = {int(k)} needs more distinct robots than "
                             f"the {m} there are")
    return as_float.astype(int)


def _non_negative(name: str, value: object) -> float:
    try:
        number = float(value)  # type: ignore[arg-type]
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be a number, got {value!r}") from None
    if not math.isfinite(number) or number < 0:
        raise ValueError(f"{name} must be finite and >= 0, got {value!r}")
    return number


def _speeds(value: object, m: int) -> np.ndarray:
    arr = np.asarray(value, dtype=float).reshape(-1)
    if arr.shape != (m,):
        raise ValueError(f"speeds must have one speed per robot ({m}), got shape {arr.shape}")
    for i, v in enumerate(arr):
        if not (math.isfinite(v) and v > 0):
            raise ValueError(f"speeds[{i}] must be a finite speed > 0 m/s, got {v!r}")
    return arr


def _sensor_terms(gain: object, need: object, k: np.ndarray, m: int
                  ) -> tuple[np.ndarray, np.ndarray]:
    """``gain`` (m, n) in [0, 1] and ``need`` (n,) > 0 (default: the inspections), checked:
    every task's need reachable by its distinct robots."""
    n = k.shape[0]
    g = np.asarray(gain, dtype=float)
    if g.shape != (m, n) or not np.all(np.isfinite(g)) or (g < 0).any() or (g > 1).any():
        raise ValueError(f"gain must be an (robots, tasks) = ({m}, {n}) array of confidences "
                         f"in [0, 1], got shape {g.shape}")
    c = k.astype(float) if need is None else np.asarray(need, dtype=float).reshape(-1)
    if c.shape != (n,) or not np.all(np.isfinite(c)) or (c <= 0).any():
        raise ValueError(f"need must have one total confidence > 0 per task ({n})")
    reach = g.sum(axis=0)
    j = _first_short(reach, c)
    if j is not None:
        raise ValueError(f"need[{j}] = {c[j]:g} is a required confidence that no team can "
                         f"reach: its distinct robots add up to {reach[j]:g} (gain)")
    return g, c


def _first_short(reach: np.ndarray, want: np.ndarray) -> int | None:
    """The first task whose ``reach`` (n,) falls short of ``want`` (n,), else None."""
    short = np.flatnonzero(reach < want - CONFIDENCE_SLACK)
    return int(short[0]) if len(short) else None


def _part_terms(part: object, carries: object, gain: np.ndarray | None,
                need: np.ndarray | None, m: int) -> tuple[np.ndarray, np.ndarray]:
    """``part`` (n,) in [0, need] and ``carries`` (m, n) bool, checked: the carriers of a
    task's type can reach its part."""
    if gain is None or need is None or part is None or carries is None:
        raise ValueError("part and carries (a sensor type for part of a task) go together, "
                         "with gain and need")
    n = need.shape[0]
    p = np.asarray(part, dtype=float).reshape(-1)
    w = np.asarray(carries, dtype=bool)
    if p.shape != (n,) or not np.all(np.isfinite(p)) or (p < 0).any() \
            or (p > need + CONFIDENCE_SLACK).any():
        raise ValueError(f"part must have one confidence in [0, need] per task ({n})")
    if w.shape != (m, n):
        raise ValueError(f"carries must be an (robots, tasks) = ({m}, {n}) bool array, got "
                         f"shape {w.shape}")
    reach = (gain * w).sum(axis=0)
    j = _first_short(reach, p)
    if j is not None:
        raise ValueError(f"part[{j}] = {p[j]:g} cannot be reached by the robots carrying the "
                         f"task's sensor type: they add up to {reach[j]:g}")
    return p, w


# a task's confidence total within this of its need counts as reached (sums of floats)
CONFIDENCE_SLACK = 1e-9


@dataclass(frozen=True, eq=False)
class Instance:
    """A validated instance: ``task_xy`` (n, 2) m, ``inspections`` (n,), ``start_xy`` (m, 2) m,
    ``speed`` (m/s, > 0), ``dwell`` (s, >= 0), ``hold`` (one of :data:`HOLDS`). Build it with
    :meth:`create`.

    A heterogeneous team (issue 34): ``speeds`` (m,) each robot's speed (m/s; ``speed`` is
    then not used for travel), ``gain`` (m, n) the confidence robot i's inspection of task j
    adds (0: it may not inspect j) and ``need`` (n,) the total that completes task j (the
    inspections by default): a task is done when its visitors' gains reach its need (the
    simulator's rule; ``inspections`` is then not used). None: the thesis's team.
    ``part`` (n,) and ``carries`` (m, n) bool: a task that needs ``part`` of its confidence
    from one sensor type (``TaskSpec.sensor_confidence``) is done only when its visitors
    that carry the type (their gain is then that type's) reach ``part`` too (0: no part).
    The simulator also bars a robot without the type once the rest is covered; a visit it
    would bar adds nothing a schedule needs, so the optimum is the same."""

    task_xy: np.ndarray
    inspections: np.ndarray
    start_xy: np.ndarray
    speed: float
    dwell: float
    hold: str = "inspection"
    speeds: np.ndarray | None = None
    gain: np.ndarray | None = None
    need: np.ndarray | None = None
    part: np.ndarray | None = None
    carries: np.ndarray | None = None

    @classmethod
    def create(cls, task_xy: object, inspections: object, start_xy: object, speed: float,
               dwell: float = 0.0, hold: str = "inspection", speeds: object = None,
               gain: object = None, need: object = None, part: object = None,
               carries: object = None) -> Instance:
        """Check the inputs; raises ``ValueError`` naming the first problem found."""
        if not isinstance(hold, str) or hold not in HOLDS:
            raise ValueError(f"hold must be one of {HOLDS}, got {hold!r}")
        speed = _non_negative("speed", speed)
        if speed <= 0:
            raise ValueError(f"speed must be > 0 m/s, got {speed}")
        dwell = _non_negative("dwell", dwell)
        starts = _points("start_xy", start_xy, allow_empty=False)
        if starts.shape[0] == 0:
            raise ValueError("start_xy holds no robots; give at least one start position")
        tasks = _points("task_xy", task_xy, allow_empty=True)
        m = starts.shape[0]
        if need is not None and gain is None:
            raise ValueError("need (total confidences) needs gain (each robot's confidence)")
        # with sensor terms the inspection count is not a rule: only its form is checked
        k = _inspections(inspections, tasks.shape[0], m if gain is None else 10 ** 9)
        v = None if speeds is None else _speeds(speeds, m)
        g, c = (None, None) if gain is None else _sensor_terms(gain, need, k, m)
        p, w = (None, None) if part is None and carries is None else \
            _part_terms(part, carries, g, c, m)
        for arr in (tasks, starts, k, v, g, c, p, w):
            if arr is not None:
                arr.setflags(write=False)
        return cls(tasks, k, starts, speed, dwell, hold, v, g, c, p, w)

    @property
    def heterogeneous(self) -> bool:
        """Robots of their own speeds or sensor terms (``speeds`` or ``gain`` set)."""
        return self.speeds is not None or self.gain is not None

    def robot_speeds(self) -> np.ndarray:
        """(m,) each robot's speed (m/s)."""
        return np.full(self.n_robots, self.speed) if self.speeds is None else self.speeds

    def complete(self, visitors: Sequence[int], j: int) -> bool:
        """Whether the robots ``visitors`` (distinct) complete task j."""
        if self.gain is None:
            return len(visitors) == int(self.inspections[j])
        assert self.need is not None
        got = float(sum(self.gain[i, j] for i in visitors))
        if self.part is not None and self.carries is not None and self.part[j] > 0:
            by_type = float(sum(self.gain[i, j] for i in visitors if self.carries[i, j]))
            if by_type < self.part[j] - CONFIDENCE_SLACK:
                return False
        return got >= self.need[j] - CONFIDENCE_SLACK

    @property
    def n_tasks(self) -> int:
        """Number of tasks."""
        return int(self.task_xy.shape[0])

    @property
    def n_robots(self) -> int:
        """Number of robots."""
        return int(self.start_xy.shape[0])

    @cached_property
    def start_time(self) -> np.ndarray:
        """(m, n) travel times in s from each robot's start to each task, at its speed
        (read-only)."""
        d = self.start_xy[:, None, :] - self.task_xy[None, :, :]
        out = np.sqrt((d ** 2).sum(-1)) / self.robot_speeds()[:, None]
        out.setflags(write=False)
        return out

    @cached_property
    def legs(self) -> np.ndarray:
        """(m, n, n) travel times in s between tasks for each robot at its speed
        (read-only; every robot's is :attr:`task_time` in the thesis's team)."""
        if self.speeds is None:
            out = np.broadcast_to(self.task_time, (self.n_robots,) + self.task_time.shape)
        else:
            out = self.task_time[None, :, :] * (self.speed / self.speeds)[:, None, None]
            out.setflags(write=False)
        return out

    @cached_property
    def task_time(self) -> np.ndarray:
        """(n, n) travel times in s between tasks, 0 on the diagonal (read-only)."""
        d = self.task_xy[:, None, :] - self.task_xy[None, :, :]
        out = np.sqrt((d ** 2).sum(-1)) / self.speed
        out.setflags(write=False)
        return out


def retime(instance: Instance, sequences: Sequence[Sequence[int]],
           keys: Sequence[Sequence[float]] | None = None) -> Schedule:
    """Earliest start times (s) for given visit orders, under the instance's ``hold`` rule.

    ``sequences[i]`` is robot ``i``'s task order. The order of robots at a task follows
    ``keys`` (one number per visit, e.g. a solver's start times), ties broken by the position
    in the robot's own sequence. ``hold="inspection"``: with dwell > 0 each inspection starts
    as soon as its robot has arrived and the previous inspection there has ended (default
    keys: the position in the sequence; with dwell 0 robots do not interact).
    ``hold="claim"``: each visit is claimed as soon as its robot has ended its previous
    inspection and the previous holder of the task has ended its inspection, and starts one
    travel time later; without ``keys`` the visits are taken one at a time, always the one
    that can be claimed earliest among every robot's next visit (ties: lower robot index),
    as the simulator would with these sequences.
    """
    if instance.hold == "claim":
        return _retime_claim(instance, sequences, keys)
    cs, legs = instance.start_time, instance.legs
    order = []
    for i, seq in enumerate(sequences):
        for p, j in enumerate(seq):
            key = float(keys[i][p]) if keys is not None else float(p)
            order.append((key, p, i, int(j)))
    order.sort()
    free = np.zeros(instance.n_tasks)
    ready = [0.0] * instance.n_robots
    where: list[int | None] = [None] * instance.n_robots
    visits: list[list[Visit]] = [[] for _ in range(instance.n_robots)]
    for _, _, i, j in order:
        travel = cs[i, j] if where[i] is None else legs[i, where[i], j]
        start = max(ready[i] + travel, free[j]) if instance.dwell > 0 else ready[i] + travel
        visits[i].append((j, float(start)))
        ready[i] = start + instance.dwell
        free[j] = start + instance.dwell
        where[i] = j
    return tuple(tuple(v) for v in visits)


def _retime_claim(instance: Instance, sequences: Sequence[Sequence[int]],
                  keys: Sequence[Sequence[float]] | None) -> Schedule:
    """:func:`retime` under ``hold="claim"``: claim = max(robot free, task free) (s)."""
    cs, legs, dwell = instance.start_time, instance.legs, instance.dwell
    m = instance.n_robots
    seqs = [[int(j) for j in seq] for seq in sequences]
    free = np.zeros(instance.n_tasks)  # end (s) of the last inspection at each task
    ready = [0.0] * m  # end (s) of each robot's last inspection
    where: list[int | None] = [None] * m
    visits: list[list[Visit]] = [[] for _ in range(m)]

    def take(i: int, j: int) -> None:
        travel = cs[i, j] if where[i] is None else legs[i, where[i], j]
        start = max(ready[i], free[j]) + travel
        visits[i].append((j, float(start)))
        ready[i] = free[j] = start + dwell
        where[i] = j

    if keys is not None:
        order = sorted((float(keys[i][p]), p, i, j) for i, seq in enumerate(seqs)
                       for p, j in enumerate(seq))
        for _, _, i, j in order:
            take(i, j)
        return tuple(tuple(v) for v in visits)
    pos = [0] * m
    for _ in range(sum(len(s) for s in seqs)):
        best = None
        for i in range(m):
            if pos[i] < len(seqs[i]):
                claim = max(ready[i], free[seqs[i][pos[i]]])
                if best is None or claim < best[0]:
                    best = (claim, i)
        assert best is not None
        i = best[1]
        take(i, seqs[i][pos[i]])
        pos[i] += 1
    return tuple(tuple(v) for v in visits)


def evaluate_schedule(instance: Instance, schedule: Sequence[Sequence[Visit]],
                      tol: float = 1e-6) -> float:
    """The makespan (s) of ``schedule`` after checking every rule of the model.

    Checks: one entry per robot; valid task indices; no robot visits a task twice; each
    start is no earlier than the robot can get there (previous end + travel, ``tol`` s slack;
    under ``hold="claim"`` this is the claim time ``start - travel`` >= the previous end);
    every task gets exactly its number of inspections (heterogeneous: only robots with a
    gain visit it, and their gains reach its need); inspections at one task do not overlap
    (``"inspection"``), or the exclusive intervals ``[start - travel, start + dwell]`` of
    different robots at one task do not overlap by more than ``tol`` s (``"claim"``).
    Raises :class:`ScheduleError` on the first broken rule.
    """
    if len(schedule) != instance.n_robots:
        raise ScheduleError(f"schedule has {len(schedule)} robots, the instance "
                            f"{instance.n_robots}")
    cs, legs = instance.start_time, instance.legs
    at_task: list[list[float]] = [[] for _ in range(instance.n_tasks)]
    visitors: list[list[int]] = [[] for _ in range(instance.n_tasks)]
    held: list[list[tuple[float, float, int]]] = [[] for _ in range(instance.n_tasks)]
    makespan = 0.0
    for i, visits in enumerate(schedule):
        ready, where = 0.0, None
        for j, start in visits:
            if not 0 <= j < instance.n_tasks:
                raise ScheduleError(f"robot {i} visits task {j}, which does not exist")
            travel = cs[i, j] if where is None else legs[i, where, j]
            if instance.gain is not None and instance.gain[i, j] <= 0:
                raise ScheduleError(f"robot {i} visits task {j}, which it may not inspect "
                                    "(gain 0: it lacks the sensor type)")
            visitors[j].append(i)
            if not start >= ready + travel - tol:
                raise ScheduleError(f"robot {i} starts task {j} at {start:.6f} s but cannot "
                                    f"be there before {ready + travel:.6f} s")
            at_task[j].append(float(start))
            held[j].append((float(start) - float(travel), float(start) + instance.dwell, i))
            ready, where = float(start) + instance.dwell, j
        if len({j for j, _ in visits}) != len(visits):
            raise ScheduleError(f"robot {i} inspects a task more than once")
        makespan = max(makespan, ready)
    for j, starts in enumerate(at_task):
        if instance.gain is not None:
            if not instance.complete(visitors[j], j):
                part = "" if instance.part is None or not instance.part[j] > 0 else \
                    f" ({instance.part[j]:g} of it from its sensor type's carriers)"
                raise ScheduleError(f"task {j}'s inspections add up to a confidence of "
                                    f"{sum(instance.gain[i, j] for i in visitors[j]):g}, "
                                    f"needs {instance.need[j]:g}{part}")
        elif len(starts) != instance.inspections[j]:
            raise ScheduleError(f"task {j} gets {len(starts)} inspections, needs "
                                f"{instance.inspections[j]}")
        gaps = np.diff(np.sort(starts))
        if instance.dwell > 0 and gaps.size and gaps.min() < instance.dwell - tol:
            raise ScheduleError(f"inspections at task {j} overlap (starts {sorted(starts)}, "
                                f"dwell {instance.dwell} s)")
        if instance.hold == "claim":
            _check_claims(j, held[j], tol)
    return makespan


def _check_claims(task: int, held: list[tuple[float, float, int]], tol: float) -> None:
    """Raise :class:`ScheduleError` when two exclusive intervals ``(claim s, end s, robot)``
    at ``task`` overlap by more than ``tol`` s."""
    for p, (c1, e1, r1) in enumerate(held):
        for c2, e2, r2 in held[p + 1:]:
            if min(e1, e2) - max(c1, c2) > tol:
                raise ScheduleError(
                    f"robots {r1} and {r2} hold task {task} at the same time: robot {r1} "
                    f"from its claim at {c1:.6f} s to {e1:.6f} s, robot {r2} from "
                    f"{c2:.6f} s to {e2:.6f} s (hold='claim')")


@dataclass(frozen=True)
class SolverOutput:
    """What a backend hands back: ``status`` ("optimal", "feasible" or "none" when it found
    no schedule), each robot's task order, keys ordering robots at a task (s, or None), and
    the solver's proven lower bound (s) on the makespan; ``stopped_by``: "time_limit",
    "work_limit" or None (it finished)."""

    status: str
    sequences: tuple[tuple[int, ...], ...] | None
    keys: tuple[tuple[float, ...], ...] | None
    bound: float
    stopped_by: str | None = None
