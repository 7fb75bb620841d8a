"""The two coordination modes, as components that a world holds: what each robot knows of the
task board, how claims are made, and the robots' own radio software.

:class:`IdealCoordination` (``coordination="ideal"``): every robot knows the truth of the
board. Claims are exclusive (the board records who holds what); simultaneous claims on one
task go to the nearest robot; a failed robot's task is released at once; the allocators'
messages are only counted.

:class:`DistributedCoordination` (``coordination="distributed"``): each robot acts on its own
:class:`~mrta_env.sim.beliefs.Beliefs`, built only from what it sensed and the messages it
received. Start-up (thesis 4.2.2): at t = 0 the master robot (robot 0) broadcasts the task
list it read from disk, one ``TASK`` message per task (with discovery there is no list: the
robot that discovers a task broadcasts its ``TASK``), and every robot announces itself with
``HELLO``; allocation starts when the initialisation phase ends
(``distributed.init_time`` s). Every ``distributed.announce_period`` s the announcer
re-broadcasts a ``TASK`` for every task it believes incomplete; a task arriving later is
announced the moment it arrives. The announcer is the master while it works; when it has
failed, the lowest-index robot in play takes over (the task source, a subsystem outside the
team, hands its tasks to the next robot: the only place where this layer uses who is really
in play). What every robot's software sends by itself, whatever its allocator: ``ACCEPT``
(task) when it claims, ``PERFORMED`` (task, inspections left) when it has inspected one.
Allocators send messages of their own declared kinds (:class:`~mrta_env.sim.messages.
MessageKind`) through :meth:`Coordination.send`. Every received message updates the
receiver's beliefs and is kept for its allocator until the step ends (:meth:`collect`); an
allocator may ask to be woken at a time (:meth:`Coordination.set_timer`). A claim by belief
is not exclusive: a second claim on one task is a conflict, sorted out at the task (a complete
task refuses the robot; a teammate inspecting there is seen).

A coordination object owns its state (beliefs, mail, timers) and reads the world's public
state (``board``, ``status``, ``task``, ``gps``, ``alive``, the radio's tables); the world
applies every change to its own state. Times in s, distances in m.
"""

from __future__ import annotations

import math
from abc import ABC, abstractmethod
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any, ClassVar, Protocol

import numpy as np

from ..config import EnvConfig
from .beliefs import Beliefs
from .messages import ACCEPT, HELLO, PERFORMED, SYSTEM_KINDS, TASK, Message, MessageKind
from .radio import Radio
from .records import ASSIGNED, INSPECTING, Event
from .tasks import AllocationRuleError
from .views import BoardView

__all__ = ["Coordination", "DistributedCoordination", "IdealCoordination", "KnownTasks",
           "WorldState", "make_coordination"]


class WorldState(Protocol):
    """What a coordination component reads of the world it belongs to (a
    :class:`~mrta_env.sim.core.World`; read only, never assigned): the clock ``time`` (s),
    the task ``board``, every robot's ``status`` code, ``task`` held, ``gps`` pose, which are
    ``alive`` (in play) and ``free``, and their ``positions()`` (m, 2) m for the radio."""

    time: float
    board: Any
    status: np.ndarray
    task: np.ndarray
    gps: np.ndarray

    @property
    def alive(self) -> np.ndarray: ...

    @property
    def free(self) -> np.ndarray: ...

    def positions(self) -> np.ndarray: ...


@dataclass(frozen=True)
class KnownTasks:
    """What the robots know of the task slots, as observations read it: ``on_board`` and
    ``remaining`` ((n,) rows shared by every robot in the ideal mode, (m, n) per believer in
    the distributed mode), ``holder`` (robot index or -1, same shapes) and ``mine`` (m, n)
    bool: held by the robot itself."""

    on_board: np.ndarray
    remaining: np.ndarray
    holder: np.ndarray
    mine: np.ndarray


class Coordination(ABC):
    """What a world needs of a coordination mode (see the module docstring)."""

    name: ClassVar[str] = ""
    distributed: ClassVar[bool] = False
    exclusive: ClassVar[bool] = True  # claims are exclusive: the board records holders

    def __init__(self, cfg: EnvConfig, m: int, n: int, radio: Radio) -> None:
        self.cfg = cfg
        self.m, self.n = m, n
        self.radio = radio
        self._robot_column = np.arange(m)[:, None]
        self._task_row = np.arange(n)[None, :]

    # ----------------------------------------------------------------- claims
    @abstractmethod
    def claimable(self, world: WorldState) -> np.ndarray:
        """(m, n) bool: which robot may claim which task now."""

    @abstractmethod
    def may_claim(self, world: WorldState, robot: int, task: int) -> bool:
        """The entry ``claimable(world)[robot, task]`` for a free robot, alone."""

    @abstractmethod
    def any_claimable(self, world: WorldState) -> bool:
        """Whether some robot may claim some task now."""

    @abstractmethod
    def claim(self, world: WorldState, robot: int, task: int) -> bool:
        """Take free ``robot``'s claim of ``task`` (AllocationRuleError if the mode's rules
        forbid it); returns whether it is a conflict (another robot holds the task too)."""

    def after_claim(self, world: WorldState, robot: int, task: int) -> None:  # noqa: B027 - an optional hook
        """``robot`` now holds ``task`` (its software may announce it)."""

    def order_claims(self, world: WorldState, claims: dict[int, int]
                     ) -> tuple[list[tuple[int, int]], list[int]]:
        """Simultaneous claims ``{robot: task}`` as the ``(robot, task)`` claims to apply in
        order and the robots that lost a conflict (see :meth:`IdealCoordination.order_claims`)."""
        return sorted(claims.items()), []

    # ----------------------------------------------------------------- events
    def on_arrivals(self, world: WorldState, tasks: np.ndarray) -> None:  # noqa: B027 - an optional hook
        """Tasks ``tasks`` (ids) arrived after t = 0."""

    def on_inspection(self, world: WorldState, robot: int, task: int, left: int) -> None:  # noqa: B027 - an optional hook
        """``robot`` inspected ``task``; ``left`` inspections remain."""

    def on_discovery(self, world: WorldState, robot: int, task: int) -> None:  # noqa: B027 - an optional hook
        """``robot`` discovered ``task`` (discovery.enabled), now on the board."""

    def on_refusal(self, world: Any, robot: int, task: int, why: str) -> None:  # noqa: B027 - an optional hook
        """``robot`` learned ``why`` it may not inspect ``task`` (see :meth:`refusal`)."""

    def refusal(self, world: WorldState, robot: int, task: int,
                inspected_now: dict[int, int]) -> str:
        """Why ``robot`` may not inspect ``task`` on arriving there ('' when it may);
        ``inspected_now``: task -> robot, inspections begun at this instant."""
        return ""

    def retires_useless(self) -> bool:
        """Whether free robots that can inspect nothing more retire by themselves."""
        return False

    # ----------------------------------------------------------------- stepping
    def begin(self, world: WorldState) -> None:  # noqa: B027 - an optional hook
        """At t = 0, after the first tasks arrived."""

    def coordinate(self, world: WorldState) -> list[tuple[float, int, int, int]]:
        """After the radio delivered: update what the robots know; returns the task releases
        by believers ``(time, believer, task, holder)`` made now."""
        return []

    def abandoned(self, world: WorldState) -> list[tuple[int, int]]:
        """``(robot, task)``: robots driving to a task they now know to be complete."""
        return []

    def due(self, world: WorldState) -> bool:
        """Some robot in play has unread messages or a timer that came due (the step then
        returns before the clock moves)."""
        return False

    def next_event(self) -> float:
        """The earliest time (s) the mode has something due that an event-driven motion model
        must stop at (``inf``: none)."""
        return math.inf

    # ----------------------------------------------------------------- the allocators' side
    @abstractmethod
    def known_tasks(self, world: WorldState) -> KnownTasks:
        """What the robots know of the task slots now (for observations)."""

    @abstractmethod
    def views(self, world: WorldState, truth: BoardView) -> list[BoardView] | None:
        """Each robot's own view of the board at a decision (None: every robot's view is
        ``truth``, the shared board view)."""

    def collect(self, world: WorldState) -> list[dict[str, Any]] | None:
        """At the end of a step: the per-robot extras of the infos (messages received,
        whether the timer fired), taken out of the mode's state (None: there are none)."""
        return None

    def broadcast(self, world: WorldState, robot: int, kind: MessageKind, copies: int,
                  payload: tuple | None, seq: int | None) -> int:
        """An allocator's message from ``robot``; returns the re-bids it counts."""
        raise NotImplementedError

    def count_all(self, world: WorldState, messages: Sequence[tuple[int, MessageKind, int]]
                  ) -> list[int]:
        """The ideal mode's counted messages, each ``(robot, kind, copies)`` as
        :meth:`broadcast` counts it, in one pass; returns the re-bids of each."""
        raise ValueError("counted messages are for coordination='ideal': in the distributed "
                         "mode each message is a real one, sent with broadcast()")

    def set_timer(self, robot: int, at: float) -> None:
        """Wake ``robot``'s allocator at ``at`` (s; ``inf`` cancels)."""
        raise ValueError("set_timer is for coordination='distributed'")


class IdealCoordination(Coordination):
    """Every robot knows the truth; claims are exclusive; messages are only counted."""

    name = "ideal"

    def claimable(self, world: WorldState) -> np.ndarray:
        return world.board.claimable(world.free)

    def may_claim(self, world: WorldState, robot: int, task: int) -> bool:
        return world.board.may_claim(robot, task)

    def any_claimable(self, world: WorldState) -> bool:
        return world.board.any_claimable(world.free)

    def claim(self, world: WorldState, robot: int, task: int) -> bool:
        world.board.assign(robot, task)
        return False

    def order_claims(self, world: WorldState, claims: dict[int, int]
                     ) -> tuple[list[tuple[int, int]], list[int]]:
        """When several robots claim one task in the same step, the robot nearest to it (by
        its GPS position) wins, ties going to the lower robot index; the others stay free."""
        by_task: dict[int, list[int]] = {}
        for robot, task in sorted(claims.items()):
            by_task.setdefault(task, []).append(robot)
        apply: list[tuple[int, int]] = []
        losers: list[int] = []
        for task, robots in sorted(by_task.items()):
            if len(robots) == 1:  # no conflict: nothing to measure
                apply.append((robots[0], task))
                continue
            d = [float(np.hypot(*(world.gps[r, :2] - world.board.xy[task]))) for r in robots]
            order = sorted(range(len(robots)), key=lambda k: (d[k], robots[k]))
            apply.append((robots[order[0]], task))
            losers.extend(robots[k] for k in order[1:])
        return apply, sorted(losers)

    def retires_useless(self) -> bool:
        return True

    def known_tasks(self, world: WorldState) -> KnownTasks:
        board = world.board
        holder = board.assigned
        return KnownTasks(board.active, board.remaining, holder, holder == self._robot_column)

    def views(self, world: WorldState, truth: BoardView) -> None:
        return None

    def broadcast(self, world: WorldState, robot: int, kind: MessageKind, copies: int,
                  payload: tuple | None, seq: int | None) -> int:
        """Count ``copies`` messages (a re-bid for each copy beyond the first of a kind that
        counts re-bids)."""
        self.radio.broadcast(kind, robot, world.alive, copies)
        return int(copies) - 1 if kind.counts_rebids and copies > 1 else 0

    def count_all(self, world: WorldState, messages: Sequence[tuple[int, MessageKind, int]]
                  ) -> list[int]:
        self.radio.broadcast_all([(kind, robot, copies) for robot, kind, copies in messages],
                                 world.alive)
        return [int(copies) - 1 if kind.counts_rebids and copies > 1 else 0
                for _, kind, copies in messages]


class DistributedCoordination(Coordination):
    """Beliefs, real messages, timers (see the module docstring)."""

    name = "distributed"
    distributed = True
    exclusive = False

    def __init__(self, cfg: EnvConfig, m: int, n: int, radio: Radio) -> None:
        super().__init__(cfg, m, n, radio)
        self.timing = cfg.distributed
        self.beliefs = Beliefs(m, n, self.timing.heartbeat_timeout)
        self.mail: list[list[Message]] = [[] for _ in range(m)]
        self.timers = np.full(m, np.inf)
        self.fired = np.zeros(m, dtype=bool)  # timers due, not yet handed to the allocators
        self.next_announce = self.timing.announce_period
        self.seq = np.zeros(m, dtype=np.int64)
        self.last_round = np.full(m, -1, dtype=np.int64)  # each robot's last bidding round

    @property
    def started(self) -> float:
        """Time (s) at which allocation starts (the end of the initialisation phase)."""
        return self.timing.init_time

    # ----------------------------------------------------------------- claims
    def claimable(self, world: WorldState) -> np.ndarray:
        if world.time < self.started - 1e-9:
            return np.zeros((self.m, self.n), dtype=bool)
        return self.beliefs.claimable(world.free, world.board.inspected, world.time)

    def may_claim(self, world: WorldState, robot: int, task: int) -> bool:
        if world.time < self.started - 1e-9:
            return False
        return self.beliefs.may_claim(robot, task, bool(world.board.inspected[robot, task]),
                                      world.time)

    def any_claimable(self, world: WorldState) -> bool:
        return bool(np.count_nonzero(world.free)) and bool(np.count_nonzero(
            self.claimable(world)))

    def claim(self, world: WorldState, robot: int, task: int) -> bool:
        if not (0 <= task < self.n and self.beliefs.known[robot, task]):
            raise AllocationRuleError(f"robot {robot} cannot claim task {task}: it does not "
                                      "know that task")
        if world.board.inspected[robot, task]:
            raise AllocationRuleError(f"robot {robot} already inspected task {task}")
        status = world.status
        others = (world.task == task) & ((status == ASSIGNED) | (status == INSPECTING))
        return bool(others.any())

    def after_claim(self, world: WorldState, robot: int, task: int) -> None:
        self._send(world, ACCEPT, robot, (task,))

    # ----------------------------------------------------------------- sending
    def _send(self, world: WorldState, kind: MessageKind, sender: int, payload: tuple,
              seq: int | None = None) -> Message:
        """Broadcast a real message from ``sender`` now."""
        if seq is None:
            seq = int(self.seq[sender]) % 256
            self.seq[sender] += 1
        msg = Message(kind.name, int(sender), float(world.time), tuple(payload), int(seq),
                      schema=kind)
        self.radio.send(msg, world.alive, world.positions())
        return msg

    def broadcast(self, world: WorldState, robot: int, kind: MessageKind, copies: int,
                  payload: tuple | None, seq: int | None) -> int:
        """Send one real message of an allocator's own ``kind`` (never a system kind: the
        robot's software sends those itself); a message of a kind that counts re-bids in the
        same round (``seq``) as the robot's previous one is a re-bid."""
        if not world.alive[robot]:
            raise ValueError(f"robot {robot} is out of play and cannot send")
        rebid = 0
        if kind.counts_rebids and seq is not None:
            rebid = int(seq == self.last_round[robot])
            self.last_round[robot] = seq
        self._send(world, kind, robot, payload if payload is not None else (), seq)
        return rebid

    def _announce(self, world: WorldState, robot: int, tasks: np.ndarray) -> None:
        """``robot`` broadcasts one TASK per task id in ``tasks`` (and knows them itself)."""
        if robot < 0:
            return
        board = world.board
        for task in np.asarray(tasks, dtype=np.int64).tolist():
            self.beliefs.learn_task(robot, task, int(board.required[task]))
            x, y = board.xy[task]
            self._send(world, TASK, robot, (task, float(x), float(y),
                                            int(board.required[task])))

    @staticmethod
    def announcer(alive: np.ndarray) -> int:
        """The robot that announces tasks: the master, or the lowest-index one in play."""
        live = np.flatnonzero(alive)
        return int(live[0]) if len(live) else -1

    # ----------------------------------------------------------------- events
    def begin(self, world: WorldState) -> None:
        """The start-up: HELLO from everyone, the master's task list (with discovery there is
        none: each task is announced by the robot that finds it)."""
        for robot in np.flatnonzero(world.alive).tolist():
            self._send(world, HELLO, robot, ())
        if not self.cfg.discovery.enabled:
            self._announce(world, 0, np.flatnonzero(world.board.arrived))
        self.timers[:] = self.started  # every allocator starts when the start-up ends

    def on_arrivals(self, world: WorldState, tasks: np.ndarray) -> None:
        self._announce(world, self.announcer(world.alive), tasks)

    def on_discovery(self, world: WorldState, robot: int, task: int) -> None:
        """The finder knows the task at once and broadcasts a ``TASK`` for it; teammates
        learn of it when they receive that (or a later re-announcement)."""
        self._announce(world, robot, np.array([task]))

    def on_inspection(self, world: WorldState, robot: int, task: int, left: int) -> None:
        self.beliefs.learn_own_inspection(robot, task, left)
        self._send(world, PERFORMED, robot, (task, left))

    def refusal(self, world: WorldState, robot: int, task: int,
                inspected_now: dict[int, int]) -> str:
        """A complete task refuses a robot; a teammate inspecting it (or one that began
        inspecting it at this instant) is seen."""
        if world.board.complete[task]:
            return "complete"
        if task in inspected_now:  # one inspection per task per instant
            return f"occupied:{inspected_now[task]}"
        inspecting = np.flatnonzero((world.task == task) & (world.status == INSPECTING))
        inspecting = inspecting[inspecting != robot]
        return f"occupied:{int(inspecting[0])}" if len(inspecting) else ""

    def on_refusal(self, world: Any, robot: int, task: int, why: str) -> None:
        if why == "complete":
            self.beliefs.learn_complete(robot, task)
        elif why.startswith("occupied:"):
            self.beliefs.learn_holder(robot, task, int(why.split(":")[1]), world.time)

    # ----------------------------------------------------------------- stepping
    def coordinate(self, world: WorldState) -> list[tuple[float, int, int, int]]:
        """Heard beacons, deliveries into the beliefs and the allocators' mail, releases of
        the tasks of teammates silent past the heartbeat timeout, re-announcements."""
        alive, b = world.alive, self.beliefs
        known_time = self.radio.known_time
        b.hear_beacons(known_time > b.heard, self.radio.known_pose[:, :, 5])
        b.heard = np.maximum(b.heard, known_time)
        before = len(b.released)
        for robot in range(self.m):
            for msg in self.radio.take(robot):
                if not alive[robot]:
                    continue
                b.receive(robot, msg)
                self.mail[robot].append(msg)
        b.heard[np.arange(self.m), np.arange(self.m)] = world.time
        b.expire(world.time, alive)
        released = b.released[before:]
        while world.time + 1e-9 >= self.next_announce:
            robot = self.announcer(alive)
            if robot >= 0:
                open_tasks = np.flatnonzero(b.known[robot] & (b.left[robot] > 0))
                self._announce(world, robot, open_tasks)
            self.next_announce += self.timing.announce_period
        return released

    def abandoned(self, world: WorldState) -> list[tuple[int, int]]:
        going = np.flatnonzero(world.status == ASSIGNED)
        left = self.beliefs.left
        return [(robot, int(world.task[robot])) for robot in going.tolist()
                if left[robot, world.task[robot]] <= 0]

    def due(self, world: WorldState) -> bool:
        alive = world.alive
        due = self.timers <= world.time + 1e-9
        self.timers[due] = np.inf
        self.fired |= due & alive
        has_mail = np.array([bool(box) for box in self.mail])
        return bool((has_mail & alive).any() or self.fired.any())

    def next_event(self) -> float:
        """The earliest time (s) something is due: a timer, the next re-announcement, a
        delayed delivery or a pose broadcast (the heartbeats move the beliefs)."""
        return min(float(self.timers.min()), self.next_announce, self.radio.next_delivery,
                   self.radio.next_pose_time)

    def set_timer(self, robot: int, at: float) -> None:
        if math.isnan(at):
            raise ValueError(f"timer for robot {robot} must be a time in s, got {at!r}")
        self.timers[robot] = at

    def collect(self, world: WorldState) -> list[dict[str, Any]]:
        """Every robot's messages since the last step (oldest first) and whether its timer
        fired; the mailboxes and fired timers are emptied."""
        out = [{"inbox": tuple(box), "timer": bool(fired)}
               for box, fired in zip(self.mail, self.fired.tolist())]
        self.mail = [[] for _ in range(self.m)]
        self.fired[:] = False
        return out

    # ----------------------------------------------------------------- what robots know
    def known_tasks(self, world: WorldState) -> KnownTasks:
        b = self.beliefs
        return KnownTasks(b.known & (b.left > 0), np.where(b.known, b.left, 0),
                          b.live_holders(world.time),
                          world.task[:, None] == self._task_row)

    def views(self, world: WorldState, truth: BoardView) -> list[BoardView]:
        """What each robot believes of the task list and its teammates, in the shape of the
        board view: tasks it knows (others are zeros), inspections it thinks are left,
        holders it believes (not those it believes lost), who it thinks inspected what, its
        own GPS pose and its teammates' last broadcast positions, its own status and what it
        believes of theirs (assigned when it believes them holding a task, retired when it
        believes them lost, else free), the events it saw itself (``truth.events`` filtered
        to those involving it, plus arrivals it knows of). Built for the whole team in a few
        vectorised operations and sliced per robot."""
        board, beliefs, m = world.board, self.beliefs, self.m
        eye = np.eye(m, dtype=bool)
        known = beliefs.known
        left = np.where(known, beliefs.left, 0)
        complete = known & (left <= 0)
        holder = beliefs.live_holders(world.time)
        poses = self.radio.known_pose[:, :, :3].copy()
        poses[eye] = world.gps
        status = beliefs.mate_statuses(world.time, world.status)
        task = beliefs.mate_task.copy()
        task[eye] = world.task
        task_xy = np.where(known[:, :, None], board.xy[None], 0.0)
        required = np.where(known, board.required[None], 0)
        on_board = known & ~complete
        inspected = beliefs.done_by.transpose(0, 2, 1).copy()  # (believer, robot, task)
        inspected[eye] |= board.inspected
        events: tuple[Event, ...] = truth.events
        views = []
        for r in range(m):
            mine = tuple(e for e in events if e.robot == r
                         or (e.kind == "arrival" and known[r, e.task]))
            views.append(BoardView(
                time=world.time, task_xy=task_xy[r], required=required[r], remaining=left[r],
                on_board=on_board[r], complete=complete[r], assigned=holder[r],
                inspected=inspected[r], poses=poses[r], status=status[r], task=task[r],
                events=mine, more_arrivals=truth.more_arrivals))
        return views


MODES: dict[str, type[Coordination]] = {"ideal": IdealCoordination,
                                        "distributed": DistributedCoordination}


def make_coordination(cfg: EnvConfig, m: int, n: int, radio: Radio) -> Coordination:
    """The coordination component of ``cfg.coordination``."""
    return MODES[cfg.coordination](cfg, m, n, radio)


def is_system_kind(kind: MessageKind) -> bool:
    """Whether ``kind`` is one the robots' own software sends (allocators may not)."""
    return kind.name in SYSTEM_KINDS
