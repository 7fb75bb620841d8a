"""What every motion model of the simulation shares: the task board and its rules, task
arrivals, the radio, the coordination mode, the robots' status, per-robot accounting, the
clock and the event log.

:class:`World` holds them and the commands (claim, resolve simultaneous claims, retire, fail); a
**motion model** subclasses it and moves the robots: :class:`~mrta_env.sim.physics.PhysicsWorld`
(pymunk physics, the subsumption controller, sensors) or
:class:`~mrta_env.sim.kinematic.KinematicWorld` (straight lines at constant speed);
:data:`mrta_env.config.MOTION_MODELS` names them. What a motion model must provide is
declared here, typed, in the section "the motion model interface": the abstract methods
(:meth:`World._build`, :meth:`World._start`, :meth:`World.advance`, :meth:`World.true_pose`,
:meth:`World.ir_beams`, :meth:`World.obstacle_outlines`, :attr:`World.layer_names`;
:meth:`World.set_wheels` for a model with wheels), the sensed state it keeps up to date
(``gps``, ``speed``, ``omega``, ``ir_readings``, ``bumpers``, ``layer``) and the hooks it may
override (``_on_claim``, ``_after_claims``, ``_defer_retire``, ``_on_retire``,
``_after_inspection``, ``_on_fail``, ``_after_refusal``, ``_after_give_up``; no-ops here). A
model's stepping calls ``_moved`` whenever the clock moves (for watchers) and the shared rules
below in order (``_check_faults``, the radio,
``_coordinate``, ``_arrive``, its own inspection detection with ``_refusal`` / ``_refuse``,
``_begin_inspection`` and ``_finish_inspection``, ``_retire_finished``),
and runs at most :data:`~mrta_env.sim.guards.STEP_WORK_LIMIT` events or ticks per
:meth:`World.advance`.

Robot life cycle: ``FREE`` (no task; stands still) -> ``ASSIGNED`` (driving to its task) ->
``INSPECTING`` (at the task, for the dwell time) -> ``FREE`` ... -> ``RETIRED`` (its
controller terminated: it stands still and its clock stops), or ``FAILED`` at any time (it
broke down: it stops and sends nothing; :meth:`World.fail`). In the ideal coordination
mode a free robot retires by itself when no more tasks will arrive and it cannot inspect any
task left on the board (unless ``auto_retire`` is False, in the config or as the allocator's
rule given to :meth:`World.reset`); an allocator may also retire a free robot whose schedule
is done (:meth:`World.retire`).

The physical rules hold in both coordination modes, whatever the robots believe: at most
one robot inspects a task at a time (and, with a dwell time of 0, at most one inspection of a
task per instant), no robot inspects a task twice, a complete task takes no more
inspections. They are checked where every inspection begins (:meth:`World._begin_inspection`,
which raises :class:`~mrta_env.sim.guards.InvariantError` rather than mend a breach).

A failure scheduled for a robot that is already out of play means nothing: retiring a robot
clears its pending failure (:meth:`World.retire`), as failing it does.

Deadlines (``TaskSpec.deadline``, :class:`~mrta_env.config.DeadlineConfig`): with
``deadlines.expired="remove"`` a task still on the board at its deadline expires
(:meth:`World._expire`, called by each motion model after the arrivals and before the
inspections of an instant): the robots holding it are freed (``abandon``), it leaves the
board unfinished (``expiry``), and no inspection of it begins from then on (checked in
:meth:`World._begin_inspection`).

How an episode ends (:meth:`World.end_reason`): ``"complete"`` (every task arrived and is
complete), ``"expired"`` (every task arrived and is complete or expired, some expired),
``"stranded"`` (over with tasks left: no more will arrive and every task left needs
more inspections than the robots still in play that have not inspected it can give, or every
robot is out of play; :meth:`World.stranded_by` says whether failures, retirements or both took
those robots out), ``"truncated"`` (``max_time`` with work left) or ``"running"``.

How robots know the board and claim is the coordination component's
(:mod:`mrta_env.sim.coordination`): in the ideal mode claims are exclusive (the board knows
who holds what); in ``coordination="distributed"`` a robot claims by its own belief.
"""

from __future__ import annotations

import math
from abc import ABC, abstractmethod
from collections.abc import Callable, Sequence
from typing import ClassVar

import numpy as np

from ..config import EnvConfig, TaskSpec
from .accounts import RobotAccounts
from .arrivals import make_arrivals
from .coordination import Coordination, make_coordination
from .discovery import Discovery
from .faults import FaultClock
from .guards import InvariantError
from .messages import MessageKind
from .radio import POSE_FIELDS, Radio
from .records import ASSIGNED, FAILED, FREE, IN_PLAY, INSPECTING, RETIRED, Event, Status
from .scenario import build_scenario, confidence_matrix
from .tasks import UNASSIGNED, AllocationRuleError, TaskBoard
from .views import BoardView, RenderState, board_view, render_state

__all__ = ["World"]


class World(ABC):
    """A whole MRTA simulation but for how robots move (see the module docstring).

    After :meth:`reset`, the public state is: ``time`` (s), ``status`` (m,) status codes,
    ``task`` (m,) task held or -1, ``gps`` (m, 3) own GPS pose (x, y m, heading rad),
    ``speed`` (m,) forward speed (m/s), ``omega`` (m,) yaw rate (rad/s), ``ir_readings``
    (m, k) IR ranges (m), ``bumpers`` (m, 2) bool, ``layer`` (m,) the controller layer that
    drove each robot (an index into :attr:`layer_names`), ``board`` (the task board),
    ``arrivals``, ``radio``, ``coordination`` (the coordination mode's component),
    ``accounts`` (per-robot accounting), ``events`` and ``inspections`` (logs; ``inspections``
    holds ``(end s, robot, task)``, ``inspection_spans`` ``(begin s, end s, robot, task)``).
    """

    motion: ClassVar[str] = ""  # the name under which mrta_env.sim.motion registers it
    wheel_override: np.ndarray | None = None  # wheel speeds driving the robots directly
    gps: np.ndarray
    speed: np.ndarray
    omega: np.ndarray
    ir_readings: np.ndarray
    bumpers: np.ndarray
    layer: np.ndarray
    coordination: Coordination

    def __init__(self, cfg: EnvConfig) -> None:
        self.cfg = cfg
        self.scenario = build_scenario(cfg)
        self.m = cfg.num_robots
        self.capacity = self.scenario.capacity
        self._ready = False
        self._watchers: list[Callable[[World], None]] = []

    def watch(self, watcher: Callable[[World], None]) -> None:
        """Call ``watcher(world)`` whenever the simulated time moves (after every control
        tick of a ticking model, after every event of an event-driven one): for recorders,
        which must only read the world (a watcher that changes it changes the episode)."""
        self._watchers.append(watcher)

    @property
    def watchers(self) -> tuple[Callable[[World], None], ...]:
        """Who :meth:`watch` es the world now."""
        return tuple(self._watchers)

    def unwatch(self, watcher: Callable[[World], None]) -> None:
        """Stop calling ``watcher`` (a no-op for one not watching)."""
        if watcher in self._watchers:
            self._watchers.remove(watcher)

    def _moved(self) -> None:
        """The simulated time moved: tell the watchers (a motion model calls this)."""
        for watcher in self._watchers:
            watcher(self)

    # ----------------------------------------------------------------- set-up
    def reset(self, seed: int | None = None, auto_retire: bool | None = None) -> None:
        """Put every robot at its start pose and empty the board; tasks due at t = 0 arrive.
        The same seed gives the same episode, bit for bit. ``auto_retire`` (None: the
        config's) says whether free robots that can inspect nothing more retire by
        themselves in the ideal mode (the allocator's retire rule)."""
        cfg, m = self.cfg, self.m
        if auto_retire is not None and not isinstance(auto_retire, bool):
            raise ValueError(f"auto_retire must be True, False or None, got {auto_retire!r}")
        self.auto_retire = cfg.auto_retire if auto_retire is None else auto_retire
        seq = np.random.SeedSequence(seed)
        rng_arrivals, rng_sensors, rng_radio, rng_faults = (np.random.default_rng(s)
                                                            for s in seq.spawn(4))
        self.rng_sensors = rng_sensors
        self._build()
        self.radio = Radio(cfg.radio, m, task_beacon=cfg.coordination == "distributed")
        self.radio.reset(rng_radio)
        self.board = TaskBoard(self.capacity, m)
        if "sensors" in self.scenario.features:
            self.board.use_sensors(*confidence_matrix(cfg))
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
        self.coordination = make_coordination(cfg, m, self.capacity, self.radio)
        self.inspected_now: dict[int, int] = {}  # task -> robot, inspection begun this instant
        self._instant = -math.inf  # the time (s) that inspected_now is about
        self._began = np.full(m, np.nan)  # s: when each robot began the inspection under way
        self.events: list[Event] = []
        self.inspections: list[tuple[float, int, int]] = []
        # (begin s, end s, robot, task) of every inspection, in the order they ended
        self.inspection_spans: list[tuple[float, float, int, int]] = []
        self._pending_events: list[Event] = []
        # s: the earliest deadline of a task on the board (inf: none, or deadlines.expired
        # is "penalty", where tasks do not leave the board)
        self.next_expiry = math.inf
        # discovery.enabled: the hidden tasks and the coverage grid (None: every task is
        # known when it arrives)
        self.discovery = (Discovery(cfg, self.capacity, self.scenario.reach)
                          if cfg.discovery.enabled else None)
        self._ready = True
        self.time = 0.0
        self._start()

    @property
    def ready(self) -> bool:
        """True once :meth:`reset` has been called."""
        return self._ready

    def render_state(self) -> RenderState:
        """What the renderer needs, copied out of the world."""
        return render_state(self)

    def board_view(self, events: tuple[Event, ...] = ()) -> BoardView:
        """The truth of the shared task list now (``events``: those since the previous
        decision)."""
        return board_view(self, events)

    # ----------------------------------------------------------------- the motion model interface
    @abstractmethod
    def _build(self) -> None:
        """Build the motion model's own state (before the shared state) and the sensed
        state (``gps``, ``speed``, ``omega``, ``ir_readings``, ``bumpers``, ``layer``)."""

    @abstractmethod
    def _start(self) -> None:
        """At t = 0, after the shared state: sense, broadcast poses, let the first tasks
        arrive (:meth:`_arrive`), start the coordination (:meth:`_begin_coordination`,
        :meth:`_coordinate`), retire who has nothing to do and get the robots going."""

    @abstractmethod
    def advance(self, until: str = "event", duration: float | None = None) -> None:
        """Move time on. ``until="event"``: until a decision is due (an arrival, inspection
        or completion after which some free robot has a claimable task, or
        ``redecide_after`` seconds while a free robot has a claimable task it was not given);
        ``"duration"``: for ``duration`` seconds. Always stops when the episode finishes or
        is truncated, and, in the distributed mode, when some robot has mail or a timer
        (:meth:`coordination_due`)."""

    @abstractmethod
    def true_pose(self) -> tuple[np.ndarray, np.ndarray]:
        """True positions (m, 2) m and headings (m,) rad (not the GPS readings)."""

    @abstractmethod
    def ir_beams(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Every IR beam as last read: start and end points (m, k, 2) m and whether it hit
        something (m, k) (k may be 0: a model without beams)."""

    @abstractmethod
    def obstacle_outlines(self) -> tuple[tuple[tuple[float, float], ...], ...]:
        """Vertices (m) of every obstacle, for drawing."""

    @property
    @abstractmethod
    def layer_names(self) -> tuple[str, ...]:
        """Names of the controller layers indexed by :attr:`layer`."""

    def set_wheels(self, wheels: np.ndarray) -> None:
        """Drive every robot directly with wheel rim speeds (m, 2) (left, right) in m/s from
        now on (the wheels action mode; validated by the caller). A model without wheels
        keeps this refusal (the config refuses ``action_mode="wheels"`` for it too)."""
        raise ValueError(f"the {self.motion} motion model has no wheels to drive")

    def _on_claim(self, robot: int) -> None:  # noqa: B027 - an optional hook
        """``robot`` just got a task (before its status changes)."""

    def _after_claims(self) -> None:  # noqa: B027 - an optional hook
        """Claims were applied in one step."""

    def _defer_retire(self, robot: int) -> bool:
        """Whether ``robot`` must finish a manoeuvre before it retires."""
        return False

    def _on_retire(self, robot: int) -> None:  # noqa: B027 - an optional hook
        """``robot`` left play."""

    def _after_inspection(self, robot: int, task: int) -> None:  # noqa: B027 - an optional hook
        """``robot`` just inspected ``task``."""

    def _on_fail(self, robot: int) -> None:  # noqa: B027 - an optional hook
        """``robot`` broke down: stop it."""

    def _after_refusal(self, robot: int, task: int) -> None:  # noqa: B027 - an optional hook
        """``robot`` stopped going to ``task`` (distributed mode: a refusal or abandon)."""

    def _after_give_up(self, robot: int, task: int) -> None:  # noqa: B027 - an optional hook
        """``robot`` gave ``task`` up (physics: it drives away from it)."""

    # ----------------------------------------------------------------- queries
    @property
    def alive(self) -> np.ndarray:
        """(m,) bool: robots still in play (not retired, not failed)."""
        return self.status <= IN_PLAY

    @property
    def free(self) -> np.ndarray:
        """(m,) bool: robots without a task, still in play."""
        return self.status == FREE

    def positions(self) -> np.ndarray:
        """(m, 2) m: where the robots' GPS says they are (for the radio's range)."""
        return self.gps[:, :2]

    def claimable(self) -> np.ndarray:
        """(m, capacity) bool: which robot may claim which task now: by the truth of the
        board (ideal mode), or by each robot's belief (distributed mode; nothing before the
        initialisation phase ends)."""
        return self.coordination.claimable(self)

    def may_claim(self, robot: int, task: int) -> bool:
        """Whether ``robot`` may claim ``task`` (an index in ``[0, capacity)``) now: the
        entry ``claimable()[robot, task]``, without building the whole matrix."""
        if self.status[robot] != FREE:
            return False
        return self.coordination.may_claim(self, robot, task)

    def any_claimable(self) -> bool:
        """Whether some robot may claim some task now (``claimable().any()``; in the ideal
        mode without the whole matrix on a large board)."""
        return self.coordination.any_claimable(self)

    @property
    def stranded(self) -> np.ndarray:
        """(n,) bool: tasks on the board that can never complete: they need more inspections
        than there are robots in play that have not inspected them (after failures)."""
        return self.board.short_of(self.alive)

    @property
    def finished(self) -> bool:
        """Every task is complete (or stranded: it needs more inspections than the robots in
        play that have not inspected it, after failures or retirements) and no more will
        arrive, or every robot is out of play."""
        in_play = np.count_nonzero(self.alive)
        if math.isinf(self.arrivals.next_time) and not self.searching:
            # no more tasks will arrive, and none is hidden that exploring may still find
            board = self.board
            if not board.n_active:
                return True
            if in_play == self.m and board.able is None:
                # nobody out of play and no sensor rules: stranded = needing more than m
                if not np.count_nonzero(board.active & (board.required <= self.m)):
                    return True
            elif not np.count_nonzero(board.active & ~self.stranded):
                return True
        return not in_play

    def end_reason(self) -> str:
        """How the episode stands: ``"complete"`` (every task arrived and is complete),
        ``"expired"`` (every task arrived and is complete or expired, some expired),
        ``"stranded"`` (finished with tasks left, see :attr:`finished`), ``"truncated"``
        (the clock reached ``max_time`` with work left), ``"undiscovered"`` (finished with
        tasks that exploring never found, see :mod:`mrta_env.sim.discovery`) or
        ``"running"``."""
        if self.finished:
            if self.discovery is not None and self.discovery.n_hidden:
                return "undiscovered"
            done = not self.board.n_active and math.isinf(self.arrivals.next_time)
            if done and np.count_nonzero(self.board.expired):
                return "expired"
            return "complete" if done else "stranded"
        return "truncated" if self.truncated else "running"

    def stranded_by(self) -> tuple[str, ...]:
        """Why tasks were left (for :meth:`end_reason` ``"stranded"``; empty otherwise):
        ``"failures"`` when a failed robot, ``"retirements"`` when a retired one, had not
        inspected a task that is left (on the board or still to arrive), so that it could
        have given an inspection it lacks."""
        if self.end_reason() != "stranded":
            return ()
        board = self.board
        left = ~board.complete & ~board.expired  # on the board, or still to arrive
        could = (~board.inspected & left[None, :]).any(axis=1)  # (m,) could have helped
        out = []
        if np.count_nonzero(could & (self.status == FAILED)):
            out.append("failures")
        if np.count_nonzero(could & (self.status == RETIRED)):
            out.append("retirements")
        return tuple(out)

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
    def searching(self) -> bool:
        """Discovery: some task is hidden and the search for it is not exhausted (False
        without discovery)."""
        d = self.discovery
        return d is not None and d.n_hidden > 0 and not d.exhausted

    @property
    def exploring(self) -> bool:
        """Discovery: free robots explore (ideal mode: a task is hidden that the search may
        find, or more tasks will arrive; distributed mode: until the search is exhausted or
        the episode ends, since no robot can know that nothing is left to find)."""
        d = self.discovery
        if d is None or d.exhausted:
            return False
        if self.coordination.distributed:  # a robot cannot know that nothing is hidden
            return True
        return d.n_hidden > 0 or not math.isinf(self.arrivals.next_time)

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
        if self.coordination.claim(self, robot, task):
            self.conflicts[robot] += 1
        self._on_claim(robot)
        self.retire_pending[robot] = False
        self.status[robot] = ASSIGNED
        self.task[robot] = task
        self._claimed_at[robot] = self.accounts.distance[robot]
        self._log("claim", robot, task)
        self.coordination.after_claim(self, robot, task)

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
        self._began[robot] = np.nan
        self._on_fail(robot)
        self.accounts.stop_clock(robot, self.time)
        self.failures.append((self.time, robot, reason))
        self._log("failure", robot, task)
        if task >= 0 and self.coordination.exclusive:
            self.board.release(task)
            self.releases.append((self.time, task, robot))
            self._log("release", robot, task)

    def resolve_claims(self, claims: dict[int, int]) -> list[int]:
        """Apply simultaneous claims ``{robot: task}``; returns the robots that lost a conflict.

        Ideal mode: when several robots claim one task in the same step, the robot nearest to
        it (by its GPS position) wins, ties going to the lower robot index; the others stay
        free. Distributed mode: nobody arbitrates: every robot acts on its own belief, and
        every claim the rules allow stands (a second claim on one task is a conflict).
        """
        apply, losers = self.coordination.order_claims(self, claims)
        for robot, task in apply:
            self.claim(robot, task)
        if claims:
            self._after_claims()
        return losers

    def retire(self, robot: int) -> None:
        """Terminate a free robot's controller: it leaves play and its clock stops. A motion
        model may defer it (a physical robot still backing off from the task it just
        inspected first finishes backing off). With discovery, while tasks are hidden and the
        search goes on (:attr:`searching`), the request is declined: the robot keeps
        exploring (an allocator asks again at a later decision)."""
        if self.status[robot] == RETIRED:
            return
        if self.status[robot] != FREE:
            raise AllocationRuleError(f"robot {robot} cannot retire while it holds task "
                                      f"{self.task[robot]}")
        if self.searching:  # discovery: tasks are hidden; it keeps exploring
            return
        if self._defer_retire(robot):
            self.retire_pending[robot] = True
            return
        self.retire_pending[robot] = False
        self.status[robot] = RETIRED
        self.faults.clear(robot)  # a failure of a robot out of play means nothing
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
        if self.coordination.exclusive:
            self.board.release(task)
        self.given_up[robot] += 1
        self._after_give_up(robot, task)
        self._log("give_up", robot, task)

    # ----------------------------------------------------------------- the allocators' radio
    def broadcast(self, robot: int, kind: object, copies: int = 1,
                  payload: tuple | None = None, seq: int | None = None) -> None:
        """An allocator's message of a declared kind from ``robot``: counted (ideal mode) or
        sent (distributed mode) by the coordination component; re-bids are counted."""
        self.rebids[robot] += self.coordination.broadcast(self, robot, kind, copies, payload,
                                                          seq)

    def count_broadcasts(self, messages: Sequence[tuple[int, MessageKind, int]]) -> None:
        """The ideal mode's counted messages, each ``(robot, kind, copies)`` as
        :meth:`broadcast` counts it, in one pass (the same counts and re-bids)."""
        rebids = self.coordination.count_all(self, messages)
        for (robot, _, _), extra in zip(messages, rebids):
            if extra:
                self.rebids[robot] += extra

    def coordination_due(self) -> bool:
        """Distributed mode: some robot in play has unread messages or a timer that came due
        (a step then returns, even before the clock moves)."""
        return self.coordination.due(self)

    # ----------------------------------------------------------------- shared rules
    def _log(self, kind: str, robot: int, task: int) -> None:
        ev = Event(self.time, kind, robot, task)
        self.events.append(ev)
        self._pending_events.append(ev)

    def _broadcast_poses(self, time: float, repeats: int = 1, xy: np.ndarray | None = None,
                         heading: np.ndarray | None = None,
                         speed: np.ndarray | None = None) -> None:
        """Every robot in play broadcasts its GPS pose, speed and yaw rate (and, in the
        distributed mode, the task it holds; sent at ``time``, s; ``repeats``: see
        :meth:`Radio.broadcast_poses`). ``xy`` (m, 2) m, ``heading`` (m,) rad and ``speed``
        (m,) m/s stand for the current GPS readings and speeds when given (a motion model that
        knows the poses at ``time``)."""
        alive = self.alive
        poses = np.empty((self.m, POSE_FIELDS))
        if xy is None:
            poses[:, :3] = self.gps
        else:
            poses[:, :2] = xy
            poses[:, 2] = heading
        poses[:, 3] = self.speed if speed is None else speed
        poses[:, 4] = self.omega
        poses[:, 5] = self.task
        self.radio.broadcast_poses(time, alive.nonzero()[0], poses, alive, repeats)

    def _arrive(self) -> None:
        """Add the tasks due now to the board (the coordination mode announces them)."""
        active_xy = self.board.xy[self.board.active]
        if self.discovery is not None and self.discovery.n_hidden:  # hidden tasks take room
            active_xy = np.vstack([active_xy, self.discovery.hidden_xy()])
        new = []
        for task_id, spec in self.arrivals.pop_due(self.time + 1e-9, active_xy):
            if self.discovery is not None:  # hidden until a robot finds it (_discover)
                self.discovery.hide(task_id, spec, self.time)
                continue
            self.board.add(task_id, spec, self.time, self._deadline_of(spec))
            self._log("arrival", -1, task_id)
            new.append(task_id)
        if new and self.time > 0:
            self.coordination.on_arrivals(self, np.array(new))

    def _survey(self, before: np.ndarray, after: np.ndarray, slack: float = 1e-9) -> None:
        """Discovery: the robots moved in a straight line from ``before`` to ``after`` (m, 2)
        m since the last instant: the coverage grid counts the cells they passed (in the
        distributed mode each robot's own grid also those near the poses it heard), then
        :meth:`_discover`. Called by the motion models after the arrivals of an instant."""
        d = self.discovery
        d.visit(before, after, self.alive, self.time)
        if self.coordination.distributed:
            d.hear(self.radio.known_pose, self.radio.known_time)
        self._discover(slack)

    def explore_targets(self, robots: np.ndarray) -> dict[int, np.ndarray]:
        """Discovery: the coverage target (2,) m of each explorer of ``robots`` (free robot
        indices), chosen from its own GPS position (distributed: from its own grid and the
        teammates' poses it heard); empty when nobody explores."""
        if self.discovery is None or not self.exploring or not len(robots):
            return {}
        mates = self.radio.known_pose if self.coordination.distributed else None
        return self.discovery.targets(robots, self.gps[:, :2], mates)

    def _discover(self, slack: float = 1e-9) -> None:
        """Discovery: the hidden tasks within a robot's radius (+ ``slack`` m) of its true
        position now are discovered, in task order: a ``discovery`` event (the nearest
        robot), then the task arrives on the board (``arrival``) and the coordination mode
        hears of it (distributed: the finder knows it and broadcasts its ``TASK``). Called by
        the motion models after the arrivals of an instant."""
        d = self.discovery
        if d is None or not d.n_hidden:
            return
        for task, robot in d.found(self.true_pose()[0], self.alive, slack):
            spec = d.reveal(task, robot, self.time)
            self._log("discovery", robot, task)
            self.board.add(task, spec, self.time,
                           self._deadline_of(spec, float(d.arrived_at[task])))
            self._log("arrival", -1, task)
            self.coordination.on_discovery(self, robot, task)

    def _deadline_of(self, spec: TaskSpec, arrived: float | None = None) -> float:
        """The absolute deadline (s) of a task put on the board now (inf: none) that arrived
        at ``arrived`` (s; None: now); with ``deadlines.expired="remove"`` it may bring
        :attr:`next_expiry` forward."""
        if spec.deadline is None:
            return math.inf
        rules = self.cfg.deadlines
        base = {"arrival": self.time if arrived is None else arrived,
                "discovery": self.time}.get(rules.reference, 0.0)
        deadline = spec.deadline + base
        if rules.expired == "remove":
            self.next_expiry = min(self.next_expiry, deadline)
        return deadline

    def _expire(self) -> None:
        """The tasks on the board whose deadline has come (``t >= deadline``) expire, in id
        order: every robot holding one (driving to it or inspecting it) is freed, its
        travel wasted (an ``abandon`` event), and the task leaves the board (an ``expiry``
        event). Called by the motion models after the arrivals and before the inspections
        of an instant (a no-op without deadlines)."""
        if self.time + 1e-9 < self.next_expiry:
            return
        board = self.board
        due = np.flatnonzero(board.active & (board.deadline <= self.time + 1e-9))
        for task in due.tolist():
            for robot in np.flatnonzero((self.task == task) & (self.status <= IN_PLAY)).tolist():
                self._began[robot] = np.nan
                self._refuse(robot, task, "expired", kind="abandon")
            board.expire(task, self.time)
            self._log("expiry", -1, task)
        left = board.deadline[board.active]
        self.next_expiry = float(left.min()) if len(left) else math.inf

    def weighted_wait(self, t0: float, t1: float) -> float:
        """The priority-weighted time (s) that tasks spent on the board in ``[t0, t1]`` (s):
        the sum over tasks of ``priority * |[arrival, leave) & [t0, t1]|``, where a task
        leaves at its completion or expiry (still on the board: ``t1``). Summed over an
        episode's steps from t = 0, the weighted completion time less the weighted arrival
        times."""
        b = self.board
        if t1 <= t0 or not np.count_nonzero(b.arrived):
            return 0.0
        leave = np.where(b.complete, b.completion_time,
                         np.where(b.expired, b.expiry_time, np.inf))
        span = np.minimum(leave, t1) - np.maximum(b.arrival_time, t0)
        span = np.where(b.arrived, np.maximum(span, 0.0), 0.0)
        return float(np.dot(b.priority, span))

    def _begin_coordination(self) -> None:
        """At t = 0, after the first tasks arrived: the coordination mode's start-up."""
        self.coordination.begin(self)

    def _coordinate(self) -> None:
        """After the radio delivered: what the robots know moves on (distributed mode:
        beliefs, re-announcements); robots that learned that the task they are driving to is
        complete give it up."""
        released = self.coordination.coordinate(self)
        if released:
            self._log_releases(released)
        for robot, task in self.coordination.abandoned(self):
            self._refuse(robot, task, "complete", kind="abandon")

    def _log_releases(self, released: list[tuple[float, int, int, int]]) -> None:
        """Count the first release, by any believer, of a task whose holder really failed."""
        failed = {r for _, r, _ in self.failures}
        done = {(task, holder) for _, task, holder in self.releases}
        for time, _, task, holder in released:
            if holder in failed and (task, holder) not in done:
                self.releases.append((time, task, holder))
                done.add((task, holder))
                self._log("release", holder, task)

    def _check_faults(self) -> None:
        """Fail the robots whose failure time (or empty battery) has come."""
        if not self.faults.may_be_due(self.time):
            return  # the common case: no alive mask to build
        for robot, reason in self.faults.due(self.time, self.alive, self.accounts.energy):
            if self.status[robot] <= IN_PLAY:
                self.fail(robot, reason)

    def _refusal(self, robot: int, task: int) -> str:
        """Why ``robot`` may not inspect ``task`` on arriving there ('' when it may: always
        in the ideal mode, where claims are exclusive)."""
        self._new_instant()
        return self.coordination.refusal(self, robot, task, self.inspected_now)

    def _refuse(self, robot: int, task: int, why: str, kind: str = "refused") -> None:
        """``robot`` gives up ``task`` (it learned ``why``): free again, its travel wasted."""
        self.status[robot] = FREE
        self.task[robot] = UNASSIGNED
        self.refusals[robot] += kind == "refused"
        self.wasted[robot] += self.accounts.distance[robot] - self._claimed_at[robot]
        self.coordination.on_refusal(self, robot, task, why)
        self._after_refusal(robot, task)
        self._log(kind, robot, task)

    def _new_instant(self) -> None:
        """Forget the inspections begun at an earlier time: ``inspected_now`` holds those
        begun at the current instant, however many events the instant has (called by
        :meth:`_refusal` and :meth:`_begin_inspection`, which read it)."""
        if self._instant != self.time:
            self.inspected_now.clear()
            self._instant = self.time

    def _begin_inspection(self, robot: int) -> None:
        """``robot`` begins inspecting the task it holds, now. Every inspection begins here,
        in every mode, and the one-at-a-time rule is checked here: the robot holds the task
        (assigned to it, not yet inspecting), the task is incomplete and not inspected by it
        before, no other robot is inspecting it, and no other inspection of it began at this
        instant. A breach raises
        :class:`~mrta_env.sim.guards.InvariantError` (a bug of the motion model or the
        coordination component that let the robot begin)."""
        task = int(self.task[robot])
        self._new_instant()
        where = f"robot {robot} cannot begin inspecting task {task} at t = {self.time!r} s"
        if task < 0 or self.status[robot] != ASSIGNED:
            raise InvariantError(f"{where}: it does not hold that task (status "
                                 f"{Status(self.status[robot]).name})")
        if self.board.complete[task] or self.board.inspected[robot, task]:
            raise InvariantError(f"{where}: the task is complete or it inspected it before")
        if self.board.expired[task] or self.board.deadline[task] <= self.time + 1e-9 and \
                self.cfg.deadlines.expired == "remove":
            raise InvariantError(f"{where}: the task expired (deadline "
                                 f"{self.board.deadline[task]!r} s): no inspection after it")
        if self.board.able is not None and not self.board.able[robot, task]:
            raise InvariantError(f"{where}: {self.board.unable_why(robot, task)}")
        other = self.inspected_now.get(task, robot)
        if other != robot:
            raise InvariantError(f"{where}: robot {other} began inspecting it at this instant "
                                 "(one inspection of a task at a time)")
        busy = np.flatnonzero((self.task == task) & (self.status == INSPECTING))
        busy = busy[busy != robot]
        if len(busy):
            raise InvariantError(f"{where}: robot {int(busy[0])} is inspecting it (one "
                                 "inspection of a task at a time)")
        self.inspected_now[task] = robot
        self._began[robot] = self.time

    def _finish_inspection(self, robot: int) -> None:
        """``robot`` ends its inspection of the task it holds: the board counts it. An
        inspection not begun with :meth:`_begin_inspection` (a model without a dwell time)
        begins now."""
        task = int(self.task[robot])
        began = float(self._began[robot])
        if began != began:  # NaN: not begun
            self._begin_inspection(robot)
            began = self.time
        self._began[robot] = np.nan
        completed = self.board.record_inspection(robot, task, self.time,
                                                 held=self.coordination.exclusive)
        self.inspections.append((self.time, robot, task))
        self.inspection_spans.append((began, self.time, robot, task))
        self.accounts.inspected(robot)
        self.status[robot] = FREE
        self.task[robot] = UNASSIGNED
        self._after_inspection(robot, task)
        self._log("inspection", robot, task)
        if completed:
            self._log("completion", -1, task)
        left = int(self.board.required[task] - self.board.done[task])
        self.coordination.on_inspection(self, robot, task, left)

    def _retire_finished(self) -> None:
        """Retire the free robots that can inspect nothing more, once no more tasks will
        arrive (ideal mode with ``auto_retire``; in the distributed mode a robot cannot know
        that the task list is really done, since it may have missed announcements, so it
        keeps going until the team is done)."""
        if (not self.auto_retire or not self.coordination.retires_useless()
                or not math.isinf(self.arrivals.next_time) or self.searching):
            return
        free = self.free.nonzero()[0]
        if not len(free):
            return
        useless = free[~self.board.can_contribute(free)]
        for robot in useless.tolist():
            self.retire(robot)
