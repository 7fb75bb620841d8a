"""The robots' own radio software in ``coordination="distributed"``: start-up, task
announcements, acceptances and task-performed signals as real messages, beliefs, timers.

Start-up (thesis 4.2.2): at t = 0 the master robot (robot 0) broadcasts the task list it read
from disk, one ``TASK`` message per task, and every robot announces itself with ``HELLO``.
Allocation starts when the initialisation phase ends, at ``distributed.init_time`` s (until
then no robot may claim). Every ``distributed.announce_period`` s the announcer re-broadcasts
a ``TASK`` for every task it believes incomplete, so that a robot that missed one learns it
later; a task arriving later is announced the moment it arrives. The announcer is the master
while it works; when it has failed, the lowest-index robot in play takes over (the task
source, a subsystem outside the team, hands its tasks to the next robot: the only place
where this layer uses who is really in play).

What every robot's software sends by itself, whatever its allocator: ``ACCEPT`` (task) when
it claims a task, ``PERFORMED`` (task, inspections left) when it has inspected one. Its
allocator sends the rest (``BID``, ``PRICE``, ``PLAN``) through
:meth:`DistributedLayer.send`. Every received message updates the receiver's
:class:`~mrta_env.sim.beliefs.Beliefs` and is also kept for its allocator
(:meth:`DistributedLayer.take_mail`); an allocator may ask to be woken at a time
(:meth:`DistributedLayer.set_timer`).
"""

from __future__ import annotations

import math

import numpy as np

from ..config import EnvConfig
from .beliefs import Beliefs
from .radio import Message, Radio

__all__ = ["ALLOCATOR_KINDS", "DistributedLayer"]

ALLOCATOR_KINDS = ("BID", "PRICE", "PLAN")  # what an allocator may send itself


class DistributedLayer:
    """Messages, beliefs and timers of ``m`` robots about ``n`` task slots."""

    def __init__(self, cfg: EnvConfig, m: int, n: int, radio: Radio) -> None:
        self.cfg = cfg.distributed
        self.m, self.n = m, n
        self.radio = radio
        self.beliefs = Beliefs(m, n, self.cfg.heartbeat_timeout)
        self.mail: list[list[Message]] = [[] for _ in range(m)]
        self.timers = np.full(m, np.inf)
        self.next_announce = self.cfg.announce_period
        self.seq = np.zeros(m, dtype=np.int64)

    @property
    def started(self) -> float:
        """Time (s) at which allocation starts (the end of the initialisation phase)."""
        return self.cfg.init_time

    # ----------------------------------------------------------------- sending
    def send(self, kind: str, sender: int, payload: tuple, time: float, alive: np.ndarray,
             positions: np.ndarray, seq: int | None = None) -> Message:
        """Broadcast a real message from ``sender`` now (``time`` s)."""
        if seq is None:
            seq = int(self.seq[sender]) % 256
            self.seq[sender] += 1
        msg = Message(kind, int(sender), float(time), tuple(payload), int(seq))
        self.radio.send(msg, alive, positions)
        return msg

    def start(self, time: float, alive: np.ndarray, positions: np.ndarray, board_xy: np.ndarray,
              required: np.ndarray, arrived: np.ndarray) -> None:
        """The start-up: HELLO from everyone, the master's task list."""
        for robot in np.flatnonzero(alive).tolist():
            self.send("HELLO", robot, (), time, alive, positions)
        self.announce(0, np.flatnonzero(arrived), time, alive, positions, board_xy, required)
        self.timers[:] = self.started  # every allocator starts when the start-up ends

    def announcer(self, alive: np.ndarray) -> int:
        """The robot that announces tasks: the master, or the lowest-index one in play."""
        live = np.flatnonzero(alive)
        return int(live[0]) if len(live) else -1

    def announce(self, robot: int, tasks: np.ndarray, time: float, alive: np.ndarray,
                 positions: np.ndarray, board_xy: np.ndarray, required: np.ndarray) -> None:
        """``robot`` broadcasts one TASK per task id in ``tasks`` (and knows them itself)."""
        if robot < 0:
            return
        for task in np.asarray(tasks, dtype=np.int64).tolist():
            self.beliefs.learn_task(robot, task, int(required[task]))
            x, y = board_xy[task]
            self.send("TASK", robot, (task, float(x), float(y), int(required[task])), time,
                      alive, positions)

    def reannounce_due(self, time: float, alive: np.ndarray, positions: np.ndarray,
                       board_xy: np.ndarray, required: np.ndarray) -> None:
        """Every announce period the announcer re-broadcasts the tasks it believes open."""
        while time + 1e-9 >= self.next_announce:
            robot = self.announcer(alive)
            if robot >= 0:
                b = self.beliefs
                open_tasks = np.flatnonzero(b.known[robot] & (b.left[robot] > 0))
                self.announce(robot, open_tasks, time, alive, positions, board_xy, required)
            self.next_announce += self.cfg.announce_period

    # ----------------------------------------------------------------- receiving
    def deliver(self, time: float, alive: np.ndarray) -> None:
        """Move the radio's inboxes into the beliefs and the allocators' mail; release the
        tasks of teammates silent past the heartbeat timeout."""
        beliefs = self.beliefs
        for robot in range(self.m):
            for msg in self.radio.take(robot):
                if not alive[robot]:
                    continue
                beliefs.receive(robot, msg)
                self.mail[robot].append(msg)
        beliefs.heard[np.arange(self.m), np.arange(self.m)] = time
        beliefs.expire(time, alive)

    def take_mail(self, robot: int) -> tuple[Message, ...]:
        """The messages ``robot``'s allocator has not seen yet (oldest first)."""
        box = self.mail[robot]
        self.mail[robot] = []
        return tuple(box)

    def has_mail(self) -> np.ndarray:
        """(m,) bool: robots whose allocator has unread messages."""
        return np.array([bool(box) for box in self.mail])

    # ----------------------------------------------------------------- timers
    def set_timer(self, robot: int, at: float) -> None:
        """Wake ``robot``'s allocator at ``at`` (s; ``inf`` cancels)."""
        if math.isnan(at):
            raise ValueError(f"timer for robot {robot} must be a time in s, got {at!r}")
        self.timers[robot] = at

    def due_timers(self, time: float) -> np.ndarray:
        """(m,) bool: timers that have come due at ``time`` (s); they are cleared."""
        due = self.timers <= time + 1e-9
        self.timers[due] = np.inf
        return due

    def next_event(self) -> float:
        """The earliest time (s) something is due: a timer or the next re-announcement."""
        return min(float(self.timers.min()), self.next_announce)
