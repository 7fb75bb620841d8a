"""What every motion model of the simulation shares: the task board and its rules, task
arrivals, the radio, the robots' status, per-robot accounting, the clock and the event log.

:class:`WorldCore` holds them and the commands (claim, resolve simultaneous claims, retire);
a motion model subclasses it and moves the robots: :class:`~mrta_env.sim.world.World`
(pymunk physics, the subsumption controller, sensors) or
:class:`~mrta_env.sim.kinematic.KinematicWorld` (straight lines at constant speed).

Robot life cycle: ``FREE`` (no task; stands still) -> ``ASSIGNED`` (driving to its task) ->
``INSPECTING`` (at the task, for the dwell time) -> ``FREE`` ... -> ``RETIRED`` (its
controller terminated: it stands still and its clock stops). A free robot retires by itself
when no more tasks will arrive and it cannot inspect any task left on the board (it inspected
all of them); an allocator may also retire a free robot whose schedule is done
(:meth:`WorldCore.retire`).
"""

from __future__ import annotations

import math
from typing import ClassVar

import numpy as np

from ..config import EnvConfig
from .accounts import RobotAccounts
from .arrivals import make_arrivals
from .radio import Radio
from .records import ASSIGNED, FREE, RETIRED, Event, Status
from .scenario import build_scenario
from .tasks import UNASSIGNED, AllocationRuleError, TaskBoard
from .views import BoardView, RenderState, board_view, render_state

__all__ = ["WorldCore"]


class WorldCore:
    """A whole MRTA simulation but for how robots move (see the subclasses).

    After :meth:`reset`, the public state is: ``time`` (s), ``status`` (m,) status codes,
    ``task`` (m,) task held or -1, ``gps`` (m, 3) own GPS pose (x, y m, heading rad),
    ``speed`` (m,) forward speed (m/s), ``omega`` (m,) yaw rate (rad/s), ``ir_readings``
    (m, k) IR ranges (m), ``bumpers`` (m, 2) bool, ``board`` (the task board), ``arrivals``,
    ``radio``, ``accounts`` (per-robot accounting), ``events`` and ``inspections`` (logs).
    """

    motion: ClassVar[str] = ""
    wheel_override: np.ndarray | None = None  # wheel speeds driving the robots directly

    def __init__(self, cfg: EnvConfig) -> None:
        self.cfg = cfg
        self.scenario = build_scenario(cfg)
        self.m = cfg.num_robots
        self.capacity = self.scenario.capacity
        self._ready = False

    # ----------------------------------------------------------------- set-up
    def reset(self, seed: int | None = None) -> None:
        """Put every robot at its start pose and empty the board; tasks due at t = 0 arrive.
        The same seed gives the same episode, bit for bit."""
        cfg, m = self.cfg, self.m
        seq = np.random.SeedSequence(seed)
        rng_arrivals, rng_sensors, rng_radio = (np.random.default_rng(s) for s in seq.spawn(3))
        self.rng_sensors = rng_sensors
        self._build()
        self.radio = Radio(cfg.radio, m)
        self.radio.reset(rng_radio)
        self.board = TaskBoard(self.capacity, m)
        half = (cfg.arena.width / 2, cfg.arena.height / 2)
        self.arrivals = make_arrivals(cfg.arrivals, self.scenario.tasks, half)
        self.arrivals.reset(rng_arrivals)
        self.status = np.full(m, FREE, dtype=np.int64)
        self.task = np.full(m, UNASSIGNED, dtype=np.int64)
        self.dwell_left = np.zeros(m)
        self.retire_pending = np.zeros(m, dtype=bool)
        self.accounts = RobotAccounts(m, cfg.robot, cfg.control_period)
        self.events: list[Event] = []
        self.inspections: list[tuple[float, int, int]] = []
        self._pending_events: list[Event] = []
        self._ready = True
        self.time = 0.0
        self._start()

    def _build(self) -> None:
        """Build the motion model's own state (before the shared state)."""
        raise NotImplementedError

    def _start(self) -> None:
        """Sense, broadcast, let the first tasks arrive and get the robots going at t = 0."""
        raise NotImplementedError

    @property
    def ready(self) -> bool:
        """True once :meth:`reset` has been called."""
        return self._ready

    def render_state(self) -> RenderState:
        """What the renderer needs, copied out of the world."""
        return render_state(self)

    def board_view(self, events: tuple[Event, ...] = ()) -> BoardView:
        """What every robot knows of the shared task list now (``events``: those since the
        previous decision)."""
        return board_view(self, events)

    # ----------------------------------------------------------------- queries
    @property
    def alive(self) -> np.ndarray:
        """(m,) bool: robots still in play (not retired)."""
        return self.status != RETIRED

    @property
    def free(self) -> np.ndarray:
        """(m,) bool: robots without a task, still in play."""
        return self.status == FREE

    def claimable(self) -> np.ndarray:
        """(m, capacity) bool: which robot may claim which task now."""
        return self.board.claimable(self.free)

    @property
    def finished(self) -> bool:
        """Every task is complete and no more will arrive, or every robot retired."""
        no_work = math.isinf(self.arrivals.next_time) and not self.board.active.any()
        return no_work or not self.alive.any()

    @property
    def truncated(self) -> bool:
        """The clock reached ``max_time``."""
        return self.time >= self.cfg.max_time - 1e-9

    # ----------------------------------------------------------------- commands
    def claim(self, robot: int, task: int) -> None:
        """Assign ``task`` to free ``robot``; raises AllocationRuleError if the rules forbid it."""
        if self.status[robot] != FREE:
            raise AllocationRuleError(f"robot {robot} is not free (status "
                                      f"{Status(self.status[robot]).name})")
        self.board.assign(robot, task)
        self._on_claim(robot)
        self.retire_pending[robot] = False
        self.status[robot] = ASSIGNED
        self.task[robot] = task
        self._log("claim", robot, task)

    def resolve_claims(self, claims: dict[int, int]) -> list[int]:
        """Apply simultaneous claims ``{robot: task}``; returns the robots that lost a conflict.

        When several robots claim one task in the same step, the robot nearest to it (by its
        GPS position) wins, ties going to the lower robot index; the others stay free.
        """
        by_task: dict[int, list[int]] = {}
        for robot, task in sorted(claims.items()):
            by_task.setdefault(task, []).append(robot)
        losers: list[int] = []
        for task, robots in sorted(by_task.items()):
            d = [float(np.hypot(*(self.gps[r, :2] - self.board.xy[task]))) for r in robots]
            order = sorted(range(len(robots)), key=lambda k: (d[k], robots[k]))
            self.claim(robots[order[0]], task)
            losers.extend(robots[k] for k in order[1:])
        if claims:
            self._after_claims()
        return sorted(losers)

    def retire(self, robot: int) -> None:
        """Terminate a free robot's controller: it leaves play and its clock stops. A motion
        model may defer it (a physical robot still backing off from the task it just
        inspected first finishes backing off)."""
        if self.status[robot] == RETIRED:
            return
        if self.status[robot] != FREE:
            raise AllocationRuleError(f"robot {robot} cannot retire while it holds task "
                                      f"{self.task[robot]}")
        if self._defer_retire(robot):
            self.retire_pending[robot] = True
            return
        self.retire_pending[robot] = False
        self.status[robot] = RETIRED
        self._on_retire(robot)
        self.accounts.stop_clock(robot, self.time)
        self._log("retire", robot, -1)

    # ----------------------------------------------------------------- motion hooks
    def _on_claim(self, robot: int) -> None:
        """``robot`` just got a task (before its status changes)."""

    def _after_claims(self) -> None:
        """Claims were applied in one step."""

    def _defer_retire(self, robot: int) -> bool:
        """Whether ``robot`` must finish a manoeuvre before it retires."""
        return False

    def _on_retire(self, robot: int) -> None:
        """``robot`` left play."""

    def _after_inspection(self, robot: int, task: int) -> None:
        """``robot`` just inspected ``task``."""

    # ----------------------------------------------------------------- shared internals
    def _log(self, kind: str, robot: int, task: int) -> None:
        ev = Event(self.time, kind, robot, task)
        self.events.append(ev)
        self._pending_events.append(ev)

    def _broadcast_poses(self, time: float, repeats: int = 1) -> None:
        """Every robot in play broadcasts its GPS pose, speed and yaw rate (sent at ``time``,
        s; ``repeats``: see :meth:`Radio.broadcast_poses`)."""
        senders = np.flatnonzero(self.alive)
        poses = np.column_stack([self.gps, self.speed, self.omega])
        self.radio.broadcast_poses(time, senders, poses, self.alive, repeats)

    def _arrive(self) -> None:
        active_xy = self.board.xy[self.board.active]
        for task_id, spec in self.arrivals.pop_due(self.time + 1e-9, active_xy):
            self.board.add(task_id, spec, self.time)
            self._log("arrival", -1, task_id)

    def _finish_inspection(self, robot: int) -> None:
        task = int(self.task[robot])
        completed = self.board.record_inspection(robot, task, self.time)
        self.inspections.append((self.time, robot, task))
        self.accounts.inspected(robot)
        self.status[robot] = FREE
        self.task[robot] = UNASSIGNED
        self._after_inspection(robot, task)
        self._log("inspection", robot, task)
        if completed:
            self._log("completion", -1, task)

    def _retire_finished(self) -> None:
        if not math.isinf(self.arrivals.next_time):
            return
        useless = self.free & ~self.board.can_contribute()
        for robot in np.flatnonzero(useless).tolist():
            self.retire(robot)
