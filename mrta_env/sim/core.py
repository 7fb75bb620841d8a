"""What every motion model of the simulation shares: the task board and its rules, task
arrivals, the radio, the robots' status, per-robot accounting, the clock and the event log.

:class:`WorldCore` holds them and the commands (claim, resolve simultaneous claims, retire);
a motion model subclasses it and moves the robots: :class:`~mrta_env.sim.world.World`
(pymunk physics, the subsumption controller, sensors) or
:class:`~mrta_env.sim.kinematic.KinematicWorld` (straight lines at constant speed).

Robot life cycle: ``FREE`` (no task; stands still) -> ``ASSIGNED`` (driving to its task) ->
``INSPECTING`` (at the task, for the dwell time) -> ``FREE`` ... -> ``RETIRED`` (its
controller terminated: it stands still and its clock stops), or ``FAILED`` at any time (it
broke down: it stops and sends nothing; :meth:`WorldCore.fail`). In the ideal coordination
mode a free robot retires by itself when no more tasks will arrive and it cannot inspect any
task left on the board (unless ``auto_retire`` is False); an allocator may also retire a free
robot whose schedule is done (:meth:`WorldCore.retire`).

The physical rules hold in both coordination modes, whatever the robots believe: at most
one robot inspects a task at a time, no robot inspects a task twice, a complete task takes no
more inspections. In the ideal mode claims are exclusive (the board knows who holds what); in
``coordination="distributed"`` a robot claims by its own belief
(:mod:`mrta_env.sim.coordination`).
"""

from __future__ import annotations

import math
from typing import ClassVar

import numpy as np

from ..config import EnvConfig
from .accounts import RobotAccounts
from .arrivals import make_arrivals
from .coordination import CoordinationMixin
from .distributed import DistributedLayer
from .faults import FaultClock
from .radio import Radio
from .records import ASSIGNED, FAILED, FREE, IN_PLAY, RETIRED, Event, Status
from .scenario import build_scenario
from .tasks import UNASSIGNED, AllocationRuleError, TaskBoard
from .views import BoardView, RenderState, board_view, render_state

__all__ = ["WorldCore"]


class WorldCore(CoordinationMixin):
    """A whole MRTA simulation but for how robots move (see the subclasses).

    After :meth:`reset`, the public state is: ``time`` (s), ``status`` (m,) status codes,
    ``task`` (m,) task held or -1, ``gps`` (m, 3) own GPS pose (x, y m, heading rad),
    ``speed`` (m,) forward speed (m/s), ``omega`` (m,) yaw rate (rad/s), ``ir_readings``
    (m, k) IR ranges (m), ``bumpers`` (m, 2) bool, ``board`` (the task board), ``arrivals``,
    ``radio``, ``accounts`` (per-robot accounting), ``events`` and ``inspections`` (logs).
    """

    motion: ClassVar[str] = ""
    wheel_override: np.ndarray | None = None  # wheel speeds driving the robots directly
    net: DistributedLayer | None = None  # the distributed mode's layer (set by reset)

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
        rng_arrivals, rng_sensors, rng_radio, rng_faults = (np.random.default_rng(s)
                                                            for s in seq.spawn(4))
        self.rng_sensors = rng_sensors
        self._build()
        self.radio = Radio(cfg.radio, m, task_beacon=cfg.coordination == "distributed")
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
        self.faults = FaultClock(cfg.faults, m, cfg.robot.battery_capacity)
        self.faults.reset(rng_faults)
        self.failures: list[tuple[float, int, str]] = []  # (time s, robot, reason)
        self.releases: list[tuple[float, int, int]] = []  # (time s, task, failed holder)
        self.conflicts = np.zeros(m, dtype=np.int64)
        self.refusals = np.zeros(m, dtype=np.int64)
        self.wasted = np.zeros(m)  # m driven toward tasks taken or complete before arrival
        self._claimed_at = np.zeros(m)  # odometer (m) when each robot made its claim
        self.rebids = np.zeros(m, dtype=np.int64)
        self.given_up = np.zeros(m, dtype=np.int64)  # tasks dropped by the progress watchdog
        self.net = (DistributedLayer(cfg, m, self.capacity, self.radio)
                    if cfg.coordination == "distributed" else None)
        self._tick_inspected: dict[int, int] = {}  # task -> robot, inspected this instant
        self.timer_fired = np.zeros(m, dtype=bool)  # allocator timers due, not yet reported
        self._last_bid_seq = np.full(m, -1, dtype=np.int64)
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
        """(m,) bool: robots still in play (not retired, not failed)."""
        return self.status <= IN_PLAY

    @property
    def free(self) -> np.ndarray:
        """(m,) bool: robots without a task, still in play."""
        return self.status == FREE

    @property
    def distributed(self) -> bool:
        """Whether the robots coordinate by their own beliefs."""
        return self.net is not None

    def claimable(self) -> np.ndarray:
        """(m, capacity) bool: which robot may claim which task now: by the truth of the
        board (ideal mode), or by each robot's belief (distributed mode; nothing before the
        initialisation phase ends)."""
        if self.net is None:
            return self.board.claimable(self.free)
        if self.time < self.net.started - 1e-9:
            return np.zeros((self.m, self.capacity), dtype=bool)
        return self.net.beliefs.claimable(self.free, self.board.inspected)

    def may_claim(self, robot: int, task: int) -> bool:
        """Whether ``robot`` may claim ``task`` (an index in ``[0, capacity)``) now: the
        entry ``claimable()[robot, task]``, without building the whole matrix."""
        if self.status[robot] != FREE:
            return False
        if self.net is None:
            return self.board.may_claim(robot, task)
        if self.time < self.net.started - 1e-9:
            return False
        return self.net.beliefs.may_claim(robot, task, bool(self.board.inspected[robot, task]))

    def any_claimable(self) -> bool:
        """Whether some robot may claim some task now (``claimable().any()``; in the ideal
        mode without the whole matrix on a large board)."""
        if self.net is None:
            return self.board.any_claimable(self.free)
        return bool(np.count_nonzero(self.free)) and bool(np.count_nonzero(self.claimable()))

    @property
    def stranded(self) -> np.ndarray:
        """(n,) bool: tasks on the board that can never complete: they need more inspections
        than there are robots in play that have not inspected them (after failures)."""
        board = self.board
        able = (self.alive[:, None] & ~board.inspected).sum(axis=0)
        return board.active & (board.remaining > able)

    @property
    def finished(self) -> bool:
        """Every task is complete (or stranded by failures) and no more will arrive, or
        every robot is out of play."""
        if math.isinf(self.arrivals.next_time):  # no more tasks will arrive
            if not self.board.n_active:
                return True
            if self.failures and not np.count_nonzero(self.board.active & ~self.stranded):
                return True
        return not np.count_nonzero(self.alive)

    @property
    def wasted_travel(self) -> np.ndarray:
        """(m,) m driven for nothing: toward tasks that refused the robot or that it gave up
        (distributed mode), plus, for a robot still driving to a task that is complete (the
        episode ended before it found out), the distance since its claim."""
        out = self.wasted.copy()
        driving = (self.status == ASSIGNED) & (self.task >= 0)
        late = driving & self.board.complete[np.maximum(self.task, 0)]
        out[late] += self.accounts.distance[late] - self._claimed_at[late]
        return out

    @property
    def truncated(self) -> bool:
        """The clock reached ``max_time``."""
        return self.time >= self.cfg.max_time - 1e-9

    # ----------------------------------------------------------------- commands
    def claim(self, robot: int, task: int) -> None:
        """Assign ``task`` to free ``robot``; raises AllocationRuleError if the rules forbid it
        (distributed mode: the robot must know the task and not have inspected it; others
        may be heading there too, which counts as a conflict)."""
        if self.status[robot] != FREE:
            raise AllocationRuleError(f"robot {robot} is not free (status "
                                      f"{Status(self.status[robot]).name})")
        if self.net is None:
            self.board.assign(robot, task)
        else:
            self._claim_by_belief(robot, task)
        self._on_claim(robot)
        self.retire_pending[robot] = False
        self.status[robot] = ASSIGNED
        self.task[robot] = task
        self._claimed_at[robot] = self.accounts.distance[robot]
        self._log("claim", robot, task)
        if self.net is not None:
            self._send("ACCEPT", robot, (task,))

    def fail(self, robot: int, reason: str = "commanded") -> None:
        """``robot`` breaks down now: it stops, sends nothing, leaves play and its clock
        stops. In the ideal mode the task it held is released at once; in the distributed
        mode its teammates release it in their beliefs when they miss its heartbeat."""
        if self.status[robot] > IN_PLAY:
            raise AllocationRuleError(f"robot {robot} is already out of play (status "
                                      f"{Status(self.status[robot]).name})")
        task = int(self.task[robot])
        self.faults.clear(robot)
        self.status[robot] = FAILED
        self.task[robot] = UNASSIGNED
        self.retire_pending[robot] = False
        self._on_fail(robot)
        self.accounts.stop_clock(robot, self.time)
        self.failures.append((self.time, robot, reason))
        self._log("failure", robot, task)
        if task >= 0 and self.net is None:
            self.board.release(task)
            self.releases.append((self.time, task, robot))
            self._log("release", robot, task)

    def resolve_claims(self, claims: dict[int, int]) -> list[int]:
        """Apply simultaneous claims ``{robot: task}``; returns the robots that lost a conflict.

        When several robots claim one task in the same step, the robot nearest to it (by its
        GPS position) wins, ties going to the lower robot index; the others stay free. In the
        distributed mode nobody arbitrates: every robot acts on its own belief, and every
        claim the rules allow stands (a second claim on one task is a conflict).
        """
        if self.net is not None:
            for robot, task in sorted(claims.items()):
                self.claim(robot, task)
            if claims:
                self._after_claims()
            return []
        by_task: dict[int, list[int]] = {}
        for robot, task in sorted(claims.items()):
            by_task.setdefault(task, []).append(robot)
        losers: list[int] = []
        for task, robots in sorted(by_task.items()):
            if len(robots) == 1:  # no conflict: nothing to measure
                self.claim(robots[0], task)
                continue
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

    def give_up(self, robot: int) -> None:
        """``robot`` drops the task it is driving to (the progress watchdog): free again, the
        task open to others (in the distributed mode its heartbeat tells the teammates)."""
        task = int(self.task[robot])
        if self.status[robot] != ASSIGNED or task < 0:
            raise AllocationRuleError(f"robot {robot} is not driving to a task")
        self.status[robot] = FREE
        self.task[robot] = UNASSIGNED
        if self.net is None:
            self.board.release(task)
        self.given_up[robot] += 1
        self._after_give_up(robot, task)
        self._log("give_up", robot, task)

    def _after_give_up(self, robot: int, task: int) -> None:
        """``robot`` gave ``task`` up (physics: it drives away from it)."""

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

    def _on_fail(self, robot: int) -> None:
        """``robot`` broke down: stop it."""

    def _positions(self) -> np.ndarray:
        """(m, 2) m: where the robots are (for the radio's range)."""
        return self.gps[:, :2]

    # ----------------------------------------------------------------- shared internals
    def _log(self, kind: str, robot: int, task: int) -> None:
        ev = Event(self.time, kind, robot, task)
        self.events.append(ev)
        self._pending_events.append(ev)

    def _arrive(self) -> None:
        active_xy = self.board.xy[self.board.active]
        new = []
        for task_id, spec in self.arrivals.pop_due(self.time + 1e-9, active_xy):
            self.board.add(task_id, spec, self.time)
            self._log("arrival", -1, task_id)
            new.append(task_id)
        if new and self.net is not None and self.time > 0:
            self.net.announce(self.net.announcer(self.alive), np.array(new), self.time,
                              self.alive, self._positions(), self.board.xy,
                              self.board.required)

    def _check_faults(self) -> None:
        """Fail the robots whose failure time (or empty battery) has come."""
        if not self.faults.may_be_due(self.time):
            return  # the common case: no alive mask to build
        for robot, reason in self.faults.due(self.time, self.alive, self.accounts.energy):
            if self.status[robot] <= IN_PLAY:
                self.fail(robot, reason)

    def _finish_inspection(self, robot: int) -> None:
        task = int(self.task[robot])
        completed = self.board.record_inspection(robot, task, self.time,
                                                 held=self.net is None)
        self._tick_inspected[task] = robot
        self.inspections.append((self.time, robot, task))
        self.accounts.inspected(robot)
        self.status[robot] = FREE
        self.task[robot] = UNASSIGNED
        self._after_inspection(robot, task)
        self._log("inspection", robot, task)
        if completed:
            self._log("completion", -1, task)
        if self.net is not None:
            left = int(self.board.required[task] - self.board.done[task])
            self.net.beliefs.learn_own_inspection(robot, task, left)
            self._send("PERFORMED", robot, (task, left))

    def _retire_finished(self) -> None:
        # distributed mode: a robot cannot know that the task list is really done (it may
        # have missed announcements), so it keeps going until the team is done
        if (self.net is not None or not self.cfg.auto_retire
                or not math.isinf(self.arrivals.next_time)):
            return
        free = self.free.nonzero()[0]
        if not len(free):
            return
        useless = free[~self.board.can_contribute(free)]
        for robot in useless.tolist():
            self.retire(robot)
