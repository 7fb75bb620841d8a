"""The task board: tasks, their inspections and the rules of chapter 3 (MR-ST-TA).

A task is a point that needs ``required`` inspections by distinct robots, one robot at a time.
At most one robot is assigned to a task at any time; a robot never inspects a task twice; a
task with all its inspections is complete and leaves the board. The board is a set of numpy
arrays indexed by task id (0 .. capacity - 1, in arrival order; for a task list, its order).
"""

from __future__ import annotations

import numpy as np

from ..config import TaskSpec

UNASSIGNED = -1
SMALL_BOARD = 4096  # robots x tasks up to which whole-matrix queries beat index gathering


class AllocationRuleError(ValueError):
    """An operation would break a task-allocation rule; the message names the robot and task."""


class TaskBoard:
    """Arrays describing every task slot (``capacity`` of them) for ``num_robots`` robots.

    ``xy`` (n, 2) m, ``required`` and ``done`` inspections, ``arrival_time`` and
    ``completion_time`` (s; inf / NaN until then), ``arrived``, ``complete``, ``assigned``
    (robot index or -1), ``inspected`` (m, n) bool; kept with every change (the simulators
    ask at every event): :attr:`active` and :attr:`open_tasks` (read-only views), ``n_active``
    tasks on the board and ``todo`` (m,), the tasks on the board each robot has not
    inspected; ``priority`` (1 by default), ``deadline`` (s, absolute; inf: none) and
    ``expired`` (it left the board at its deadline, unfinished: :meth:`expire`).

    Sensor types (:meth:`use_sensors`; off in the thesis's world): ``gain`` (m, n) the
    confidence robot i's inspection of task j would add (0: it lacks the sensor the task
    requires, so it may never claim or inspect it), ``need`` and ``got`` (n,) the total
    confidence that completes a task and the sum of its inspections so far, ``sensor`` (n,)
    the index in ``sensor_names`` of the type it requires (-1: any). ``required`` is then
    the inspection count at the best confidence in the team for the task (its
    ``cap``), revised after each inspection to ``done`` plus what is still missing at that
    confidence: a weak inspection raises it (a supplemental inspection).

    A task that requires its sensor type for only part of its confidence
    (``TaskSpec.sensor_confidence``, :attr:`partial`): ``need_s`` and ``got_s`` (n,) that part
    and what inspections with the type gave so far; ``carries`` (m, n) the robots with the
    type, who inspect it with that type; the others inspect it with their best sensor, and
    only while the rest of the confidence is still missing (:attr:`able` follows: a robot
    without the type becomes unable once the rest is covered). It is complete when both its
    total and its part are reached.
    """

    def __init__(self, capacity: int, num_robots: int) -> None:
        self.capacity = capacity
        self.num_robots = num_robots
        self.xy = np.zeros((capacity, 2))
        self.required = np.zeros(capacity, dtype=np.int64)
        self.done = np.zeros(capacity, dtype=np.int64)
        self.arrival_time = np.full(capacity, np.inf)
        self.arrived = np.zeros(capacity, dtype=bool)
        self.complete = np.zeros(capacity, dtype=bool)
        self.completion_time = np.full(capacity, np.nan)
        self.priority = np.ones(capacity)
        self.deadline = np.full(capacity, np.inf)
        self.expired = np.zeros(capacity, dtype=bool)
        self.expiry_time = np.full(capacity, np.nan)
        self.assigned = np.full(capacity, UNASSIGNED, dtype=np.int64)
        self.inspected = np.zeros((num_robots, capacity), dtype=bool)
        # kept with every change (the simulators ask at every event): which tasks are on the
        # board and which of those nobody holds, how many are on it, and per robot how many
        # of them it has not inspected
        self._active = np.zeros(capacity, dtype=bool)
        self._open = np.zeros(capacity, dtype=bool)
        self._views()
        self.n_active = 0
        self.todo = np.zeros(num_robots, dtype=np.int64)
        self.gain: np.ndarray | None = None  # sensor types: see use_sensors
        self.able: np.ndarray | None = None

    def use_sensors(self, confidence: np.ndarray, names: tuple[str, ...]) -> None:
        """Turn the sensor rules on: ``confidence`` (m, S) the confidence of one inspection
        by robot i with sensor type ``names[k]`` (0: it lacks it). Call before any task
        arrives."""
        self._conf, self.sensor_names = np.asarray(confidence, dtype=float), names
        self._best = self._conf.max(axis=1)
        self.gain = np.zeros((self.num_robots, self.capacity))
        self.able = np.zeros((self.num_robots, self.capacity), dtype=bool)
        self.need = np.zeros(self.capacity)
        self.got = np.zeros(self.capacity)
        self.cap = np.ones(self.capacity)
        self.sensor = np.full(self.capacity, -1, dtype=np.int64)
        self.partial = np.zeros(self.capacity, dtype=bool)
        self.need_s = np.zeros(self.capacity)
        self.got_s = np.zeros(self.capacity)
        self.cap_s = np.ones(self.capacity)
        self.carries = np.zeros((self.num_robots, self.capacity), dtype=bool)

    def _add_sensor_task(self, task_id: int, spec: TaskSpec) -> None:
        """The sensor rules' columns of a task arriving: who may inspect it, with what
        confidence, and the inspections it needs at the team's best."""
        k = -1 if spec.sensor is None else self.sensor_names.index(spec.sensor)
        col = self._best if k < 0 else self._conf[:, k]
        self.sensor[task_id] = k
        self.need[task_id] = spec.required_confidence
        if spec.sensor_for_some:  # the type for a part: the others with their best sensor
            carries = col > 0
            self.partial[task_id] = True
            self.carries[:, task_id] = carries
            self.need_s[task_id] = spec.sensor_part
            self.cap_s[task_id] = col.max()
            col = np.where(carries, col, self._best)
        self.gain[:, task_id] = col
        self.able[:, task_id] = col > 0
        self.cap[task_id] = col.max()
        self.required[task_id] = self._still_needed(task_id)

    def _views(self) -> None:
        """The read-only views of the kept masks that :attr:`active` and :attr:`open_tasks`
        return (made again after a copy or unpickling, which would cut a view loose)."""
        self._active_view, self._open_view = self._active.view(), self._open.view()
        self._active_view.flags.writeable = False
        self._open_view.flags.writeable = False

    def __getstate__(self) -> dict:
        state = self.__dict__.copy()
        del state["_active_view"], state["_open_view"]
        return state

    def __setstate__(self, state: dict) -> None:
        self.__dict__.update(state)
        self._views()

    # ------------------------------------------------------------------ queries
    @property
    def remaining(self) -> np.ndarray:
        """Inspections still needed per slot (0 for complete, expired or not yet arrived)."""
        return np.where(self._active, self.required - self.done, 0)

    @property
    def active(self) -> np.ndarray:
        """Tasks on the board: arrived and not complete (a read-only view that follows the
        board: copy it to keep it)."""
        return self._active_view

    def claimable(self, free: np.ndarray) -> np.ndarray:
        """(num_robots, capacity) bool: robot i may claim task j now.

        A task is claimable by a robot when it has arrived, is not complete, is not assigned to
        another robot, was not inspected by this robot before, and the robot is ``free``.
        """
        return self._claimable(free, self.open_tasks)

    def _claimable(self, free: np.ndarray, open_tasks: np.ndarray) -> np.ndarray:
        """:meth:`claimable` with the open tasks already computed."""
        out = ~self.inspected  # in place from here: one (m, n) array, no temporaries
        if self.able is not None:
            out &= self.able
        out &= open_tasks[None, :]
        out &= free[:, None]
        return out

    @property
    def open_tasks(self) -> np.ndarray:
        """(capacity,) bool: on the board and held by nobody (a read-only view that follows
        the board: copy it to keep it)."""
        return self._open_view

    def may_claim(self, robot: int, task: int) -> bool:
        """The entry ``claimable(free)[robot, task]`` for a free ``robot``, alone."""
        return bool(self._active[task] and self.assigned[task] == UNASSIGNED
                    and not self.inspected[robot, task]
                    and (self.able is None or self.able[robot, task]))

    def any_claimable(self, free: np.ndarray) -> bool:
        """``claimable(free).any()``, reading only the free rows and the open columns on a
        large board."""
        open_tasks = self.open_tasks
        if not np.count_nonzero(free) or not np.count_nonzero(open_tasks):
            return False
        if free.size * open_tasks.size <= SMALL_BOARD:
            return bool(np.count_nonzero(self._claimable(free, open_tasks)))
        at = np.ix_(free.nonzero()[0], open_tasks.nonzero()[0])
        if self.able is not None:
            return bool((~self.inspected[at] & self.able[at]).any())
        return not self.inspected[at].all()

    def unable_why(self, robot: int, task: int) -> str:
        """Why ``robot`` may not inspect ``task`` under the sensor rules (``able`` False)."""
        if self.partial[task] and not self.carries[robot, task]:
            name = self.sensor_names[self.sensor[task]]
            return (f"the task's confidence beyond its {name!r} part is covered: only robots "
                    f"carrying {name!r} may add to it")
        return "it lacks the sensor type the task requires"

    def can_contribute(self, robots: np.ndarray | None = None) -> np.ndarray:
        """(num_robots,) bool: the robot could still inspect some task now on the board
        (``robots``: only those rows, in that order)."""
        todo = self.todo if robots is None else self.todo[robots]
        return todo > 0

    # ------------------------------------------------------------------ updates
    def add(self, task_id: int, spec: TaskSpec, time: float,
            deadline: float = np.inf) -> None:
        """Put task ``task_id`` on the board at ``time`` (s), expiring at the absolute
        ``deadline`` (s; inf: never)."""
        if self.arrived[task_id]:
            raise AllocationRuleError(f"task {task_id} arrived twice")
        self.xy[task_id] = (spec.x, spec.y)
        self.required[task_id] = spec.inspections
        self.priority[task_id] = spec.priority
        self.deadline[task_id] = deadline
        self.arrival_time[task_id] = time
        self.arrived[task_id] = True
        self._active[task_id] = True
        self._open[task_id] = self.assigned[task_id] == UNASSIGNED
        self.n_active += 1
        if self.able is None:
            self.todo += 1  # nobody has inspected a new task
        else:
            self._add_sensor_task(task_id, spec)
            self.todo += self.able[:, task_id]  # those with the sensor it needs

    def assign(self, robot: int, task: int) -> None:
        """Assign ``task`` to ``robot``, enforcing the chapter 3 rules."""
        if not self._active[task]:
            raise AllocationRuleError(
                f"robot {robot} cannot claim task {task}: it is not on the board")
        if self.assigned[task] != UNASSIGNED:
            raise AllocationRuleError(
                f"robot {robot} cannot claim task {task}: robot {self.assigned[task]} holds it")
        if self.inspected[robot, task]:
            raise AllocationRuleError(f"robot {robot} already inspected task {task}")
        if self.able is not None and not self.able[robot, task]:
            raise AllocationRuleError(f"robot {robot} cannot claim task {task}: "
                                      f"{self.unable_why(robot, task)}")
        self.assigned[task] = robot
        self._open[task] = False

    def release(self, task: int) -> None:
        """Nobody holds ``task`` any more (its holder failed)."""
        self.assigned[task] = UNASSIGNED
        self._open[task] = self._active[task]

    def expire(self, task: int, time: float) -> None:
        """``task`` reached its deadline unfinished at ``time`` (s): it leaves the board (its
        holder, if any, must already have been freed)."""
        if not self._active[task]:
            raise AllocationRuleError(f"task {task} cannot expire: it is not on the board")
        self.expired[task] = True
        self.expiry_time[task] = time
        self.assigned[task] = UNASSIGNED
        self._active[task] = self._open[task] = False
        self.n_active -= 1
        self._off_todo(task)

    def _off_todo(self, task: int) -> None:
        """``task`` left the board: off the to-do counts of those who could still have
        inspected it."""
        if self.able is None:
            self.todo -= ~self.inspected[:, task]
        else:
            self.todo -= ~self.inspected[:, task] & self.able[:, task]

    def record_inspection(self, robot: int, task: int, time: float, held: bool = True) -> bool:
        """Count an inspection of ``task`` by ``robot`` at ``time`` (s); True when it completes
        the task. With ``held`` (the ideal mode's exclusive claims) the robot must hold the
        task, which is released either way."""
        if held and self.assigned[task] != robot:
            raise AllocationRuleError(f"robot {robot} inspected task {task} without holding it")
        if self.complete[task] or self.expired[task]:
            raise AllocationRuleError(f"robot {robot} inspected task {task}, which is "
                                      f"{'complete' if self.complete[task] else 'expired'}")
        if self.inspected[robot, task]:
            raise AllocationRuleError(f"robot {robot} inspected task {task} twice")
        self.inspected[robot, task] = True
        self.done[task] += 1
        self.todo[robot] -= 1
        if held:
            self.assigned[task] = UNASSIGNED
            self._open[task] = True
        if self._counts_complete(robot, task):
            self.complete[task] = True
            self.completion_time[task] = time
            self._active[task] = self._open[task] = False
            self.n_active -= 1
            self._off_todo(task)  # off the list of those who had not
            return True
        return False

    def _counts_complete(self, robot: int, task: int) -> bool:
        """Whether the inspection just counted completes ``task``: its ``required``
        inspections (the thesis's rule) or, with sensor types, its total confidence (then
        ``required`` is revised to what is still missing at the team's best), and for a
        :attr:`partial` task the part owed by its sensor type too."""
        if self.gain is None:
            return bool(self.done[task] >= self.required[task])
        self.got[task] += self.gain[robot, task]
        if self.partial[task]:
            if self.carries[robot, task]:
                self.got_s[task] += self.gain[robot, task]
            self._others_still_able(task)
        missing = self.need[task] - self.got[task]
        if missing <= CONFIDENCE_TOLERANCE and self.sensor_missing(task) <= 0:
            return True
        self.required[task] = self.done[task] + self._still_needed(task)
        return False

    def sensor_missing(self, task: int) -> float:
        """The confidence a :attr:`partial` task still needs from its sensor type (0 when
        reached, or for any other task)."""
        if self.gain is None or not self.partial[task]:
            return 0.0
        missing = self.need_s[task] - self.got_s[task]
        return float(missing) if missing > CONFIDENCE_TOLERANCE else 0.0

    def _still_needed(self, task: int) -> int:
        """The fewest inspections that could still complete ``task`` (at least 1): what is
        missing at the team's best confidence, and for a :attr:`partial` task what its
        sensor type still owes at that type's best."""
        missing = self.need[task] - self.got[task]
        n = _inspections_for(missing, self.cap[task]) if missing > CONFIDENCE_TOLERANCE else 0
        owed = self.sensor_missing(task)
        if owed > 0:
            n = max(n, _inspections_for(owed, self.cap_s[task]))
        return max(n, 1)

    def _others_still_able(self, task: int) -> None:
        """A :attr:`partial` task's robots without its sensor type stay able to inspect it
        only while the confidence beyond the type's part is still missing."""
        room = self.need[task] - self.got[task] - self.sensor_missing(task)
        if room > CONFIDENCE_TOLERANCE:
            return
        lost = self.able[:, task] & ~self.carries[:, task]
        if not lost.any():
            return
        self.able[lost, task] = False
        self.todo -= lost & ~self.inspected[:, task]

    def short_of(self, alive: np.ndarray) -> np.ndarray:
        """(n,) bool: tasks on the board that the robots in play (``alive`` (m,)) that have
        not inspected them can no longer complete: too few of them (the thesis's rule) or,
        with sensor types, too little confidence among those with the sensor needed."""
        if self.gain is None:
            able = (alive[:, None] & ~self.inspected).sum(axis=0)
            return self._active & (self.remaining > able)
        fresh = (alive[:, None] & ~self.inspected & self.able) * self.gain
        could = fresh.sum(axis=0)
        short = could < self.need - self.got - CONFIDENCE_TOLERANCE
        if self.partial.any():  # the type's part from its carriers; the rest up to its room
            for j in np.flatnonzero(self.partial & self._active).tolist():
                owed = self.sensor_missing(j)
                by_type = float(fresh[self.carries[:, j], j].sum())
                others = float(fresh[~self.carries[:, j], j].sum())
                room = max(self.need[j] - self.got[j] - owed, 0.0)
                short[j] = (by_type < owed - CONFIDENCE_TOLERANCE or by_type + min(others, room)
                            < self.need[j] - self.got[j] - CONFIDENCE_TOLERANCE)
        return self._active & short


# a total confidence within this of the required one completes a task (sums of floats)
CONFIDENCE_TOLERANCE = 1e-9


def _inspections_for(missing: float, cap: float) -> int:
    """The fewest inspections of confidence ``cap`` that add up to ``missing`` (at least 1)."""
    return max(1, int(np.ceil(missing / cap - CONFIDENCE_TOLERANCE)))
