"""The broadcast radio: messages, their loss, latency and range, and the counts per robot.

Every message is a broadcast to all other robots in play. Each receiver's copy is lost
independently with probability ``loss`` (seeded), is not heard beyond ``range`` metres from
the sender (its position when it sends; ``None``: unlimited) and arrives ``latency`` seconds
later. The radio carries bytes: it knows sizes, loss, latency and range, never what a message
means (that is :mod:`mrta_env.sim.beliefs` and the allocators' protocols).

Pose broadcasts (every ``pose_period`` s from every robot in play) update
``known_pose[receiver, sender]`` and ``known_time[receiver, sender]``; they are also the
heartbeat by which teammates know a robot is alive. Protocol messages are either only counted
(:meth:`Radio.broadcast`, the ideal coordination mode, where allocators share the truth) or
sent as real messages (:meth:`Radio.send`, the distributed mode) that land in each
receiver's :attr:`Radio.inbox`.

Message sizes (the byte counts of thesis 4.4) come from each message's declared kind
(:mod:`mrta_env.sim.messages`): a 4-byte header and the payload's fields; the radio knows
nothing else of a kind.
"""

from __future__ import annotations

import numbers
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from ..config import RadioConfig
from .messages import POSE, SYSTEM_KINDS, TASK_BEACON_BYTES, Message, MessageKind

POSE_FIELDS = 6  # x, y, heading, speed, yaw rate, the task held (-1: none)


@dataclass
class RadioCounts:
    """Per-robot counters (arrays of length m)."""

    sent_messages: np.ndarray
    sent_bytes: np.ndarray
    received_messages: np.ndarray
    received_bytes: np.ndarray
    sent_by_kind: dict[str, np.ndarray]  # the system kinds, and every other kind once sent
    lost: np.ndarray  # copies addressed to each robot that it did not get (loss or range)

    def kind(self, name: str) -> np.ndarray:
        """(m,) messages of kind ``name`` sent per robot (zeros for a kind never sent)."""
        sent = self.sent_by_kind.get(name)
        return np.zeros_like(self.sent_messages) if sent is None else sent


class Radio:
    """Broadcast channel for ``m`` robots.

    Pose broadcasts update ``known_pose[receiver, sender]`` (x, y, heading, speed, yaw rate,
    held task) and ``known_time[receiver, sender]`` (the send time, -inf before the first);
    protocol messages (of any declared :class:`MessageKind`) are only counted or sent as real
    messages; the radio reads their sizes, nothing else. ``task_beacon``: the pose
    broadcasts also carry the task the sender holds (the distributed mode's heartbeat;
    :data:`TASK_BEACON_BYTES` more per broadcast); without it that field is not part of the
    message and stays -1 on the receivers' side.
    """

    def __init__(self, cfg: RadioConfig, m: int, task_beacon: bool = False) -> None:
        self.cfg = cfg
        self.m = m
        self.task_beacon = task_beacon
        self.pose_bytes = POSE.size() + (TASK_BEACON_BYTES if task_beacon else 0)
        # no loss, no latency, no range limit: every copy arrives at once (cfg is frozen)
        self._ideal = cfg.loss == 0 and cfg.latency == 0 and cfg.range is None
        self.reset(np.random.default_rng(0))

    def reset(self, rng: np.random.Generator) -> None:
        m = self.m
        self.rng = rng
        self._counts = RadioCounts(
            sent_messages=np.zeros(m, dtype=np.int64), sent_bytes=np.zeros(m, dtype=np.int64),
            received_messages=np.zeros(m, dtype=np.int64),
            received_bytes=np.zeros(m, dtype=np.int64),
            sent_by_kind={k: np.zeros(m, dtype=np.int64) for k in SYSTEM_KINDS},
            lost=np.zeros(m, dtype=np.int64),
        )
        self.inbox: list[list[Message]] = [[] for _ in range(m)]
        self._mail: list[tuple[float, np.ndarray, Message]] = []
        self._known_pose = np.zeros((m, m, POSE_FIELDS))
        self._known_pose[:, :, 5] = -1
        self._known_time = np.full((m, m), -np.inf)
        # ideal-radio pose broadcasts not yet written into the (m, m) tables: (time, senders,
        # receivers in play, payload); written when the tables are read (see known_pose)
        self._unwritten: list[tuple[float, np.ndarray, np.ndarray, np.ndarray]] = []
        # ideal-radio pose broadcasts not yet counted: [senders, receivers in play, repeats],
        # consecutive ones with the same senders and receivers merged; added to the counts
        # when they are read (integer sums: the same totals in any order)
        self._tally: list[list] = []
        # ideal-radio protocol messages not yet counted: (kind, size, sender, receivers in
        # play as bytes) -> copies, with the receivers' masks by their bytes; added to the
        # counts when they are read (integer sums: the same totals in any order)
        self._said: dict[tuple[str, int, int, bytes], int] = {}
        self._said_alive: dict[bytes, np.ndarray] = {}
        self._unwritten_key: tuple[bytes, bytes] = (b"", b"")
        self._tally_key: tuple[bytes, bytes] = (b"", b"")
        self.deliveries = 0  # bumped whenever pose broadcasts are delivered
        self._pending: list[tuple[float, np.ndarray, np.ndarray, np.ndarray]] = []
        self.next_pose_time = 0.0

    @property
    def counts(self) -> RadioCounts:
        """The per-robot message and byte counts so far."""
        if self._tally:
            self._count_tally()
        if self._said:
            self._count_said()
        return self._counts

    def _count_said(self) -> None:
        """Add the ideal-radio protocol messages held back in :attr:`_said` to the counts:
        every robot in play but the sender hears each copy."""
        c, said, masks = self._counts, self._said, self._said_alive
        self._said, self._said_alive = {}, {}
        for (name, size, sender, key), copies in said.items():
            c.sent_messages[sender] += copies
            c.sent_bytes[sender] += copies * size
            by_kind = c.sent_by_kind.get(name)
            if by_kind is None:
                by_kind = c.sent_by_kind[name] = np.zeros(self.m, dtype=np.int64)
            by_kind[sender] += copies
            got = masks[key].astype(np.int64) * copies
            got[sender] = 0
            c.received_messages += got
            c.received_bytes += got * size

    def _count_tally(self) -> None:
        """Add the ideal-radio pose broadcasts held back in :attr:`_tally` to the counts: each
        robot in play hears every sender but itself."""
        size, c = self.pose_bytes, self._counts
        for senders, receivers, repeats in self._tally:
            c.sent_messages[senders] += repeats
            c.sent_bytes[senders] += repeats * size
            c.sent_by_kind["POSE"][senders] += repeats
            is_sender = np.zeros(self.m, dtype=np.int64)
            is_sender[senders] = 1
            got = (len(senders) - is_sender) * receivers * repeats
            c.received_messages += got
            c.received_bytes += got * size
        self._tally = []

    @property
    def known_pose(self) -> np.ndarray:
        """(m, m, 6) the last pose broadcast each robot received from each teammate (x, y m,
        heading rad, speed m/s, yaw rate rad/s, the task held or -1); read-only."""
        if self._unwritten:
            self._write_unwritten()
        return self._known_pose

    @property
    def known_time(self) -> np.ndarray:
        """(m, m) s: when the pose in :attr:`known_pose` was sent (-inf: none yet)."""
        if self._unwritten:
            self._write_unwritten()
        return self._known_time

    def _write_unwritten(self) -> None:
        """Write the ideal-radio pose broadcasts held back into the tables, in order (a robot
        never hears itself: the diagonal keeps its value)."""
        for sent, senders, receivers, payload in self._unwritten:
            if np.count_nonzero(receivers) == self.m:  # every row: a slice, no index grid
                grid: tuple = (slice(None), senders)
                own = senders
            else:
                rows = np.flatnonzero(receivers)
                grid = np.ix_(rows, senders)
                own = np.intersect1d(rows, senders, assume_unique=True)
            keep_pose = self._known_pose[own, own].copy()
            keep_time = self._known_time[own, own].copy()
            self._known_pose[grid] = payload[None, :, :]
            self._known_time[grid] = sent
            self._known_pose[own, own] = keep_pose
            self._known_time[own, own] = keep_time
        self._unwritten = []

    def _receivers(self, senders: np.ndarray, alive: np.ndarray,
                   positions: np.ndarray | None = None) -> np.ndarray:
        """(len(senders), m) bool: which robots receive each sender's copy (in play, not the
        sender, within range of the sender's ``positions`` row when a range is set, not
        lost); lost copies are counted per receiver."""
        recv = np.empty((len(senders), self.m), dtype=bool)
        recv[:] = alive
        recv[np.arange(len(senders)), senders] = False
        if self.cfg.range is not None and positions is not None:
            d = np.hypot(positions[senders, None, 0] - positions[None, :, 0],
                         positions[senders, None, 1] - positions[None, :, 1])
            addressed = recv.copy()
            recv &= d <= self.cfg.range
            self.counts.lost += (addressed & ~recv).sum(axis=0)
        if self.cfg.loss > 0:
            heard = recv & (self.rng.random(recv.shape) >= self.cfg.loss)
            self.counts.lost += (recv & ~heard).sum(axis=0)
            recv = heard
        return recv

    def _count(self, name: str, size: int, senders: np.ndarray, recv: np.ndarray,
               copies: int = 1) -> None:
        """Count ``copies`` messages of kind ``name`` and ``size`` bytes from each of
        ``senders`` (distinct), heard as ``recv`` says."""
        c = self.counts
        # senders are distinct (one sender, or each robot once): plain fancy-index adds
        c.sent_messages[senders] += copies
        c.sent_bytes[senders] += copies * size
        by_kind = c.sent_by_kind.get(name)
        if by_kind is None:
            by_kind = c.sent_by_kind[name] = np.zeros(self.m, dtype=np.int64)
        by_kind[senders] += copies
        got = recv.sum(axis=0) * copies
        c.received_messages += got
        c.received_bytes += got * size

    def broadcast(self, kind: MessageKind, sender: int, alive: np.ndarray,
                  copies: int = 1) -> None:
        """Count ``copies`` broadcasts of a message of ``kind`` (with an empty tail, if its
        kind has one) from robot ``sender`` to the ``alive`` robots (bool mask, m)."""
        copies = self._checked(kind, sender, copies)
        if copies == 0:
            return
        if self._ideal:  # nothing is lost and nothing drawn: counted when the counts are read
            self._say(kind, sender, copies, *self._receivers_key(alive))
            return
        senders = np.array([sender])
        self._count(kind.name, kind.size(), senders, self._receivers(senders, alive), copies)

    def broadcast_all(self, messages: Sequence[tuple[MessageKind, int, int]],
                      alive: np.ndarray) -> None:
        """:meth:`broadcast` of each ``(kind, sender, copies)`` of ``messages``, in order, to
        the same ``alive`` robots (bool mask, m): the same checks and counts, with the
        receivers' mask read once."""
        if not self._ideal:
            for kind, sender, copies in messages:
                self.broadcast(kind, sender, alive, copies)
            return
        mask, key = self._receivers_key(alive)
        for kind, sender, copies in messages:
            copies = self._checked(kind, sender, copies)
            if copies:
                self._say(kind, sender, copies, mask, key)

    def _checked(self, kind: MessageKind, sender: int, copies: int) -> int:
        """``copies`` as an int, after refusing a kind that is not declared, a sender that is
        not a robot index and a count that is not a whole number >= 0 (ValueError)."""
        if not isinstance(kind, MessageKind):
            raise ValueError(f"a message kind must be a declared MessageKind, got {kind!r}")
        if not 0 <= sender < self.m:
            raise ValueError(f"sender {sender} is not a robot index in [0, {self.m})")
        if isinstance(copies, bool) or not isinstance(copies, numbers.Integral) or copies < 0:
            raise ValueError(f"copies must be a whole number >= 0, got {copies!r}")
        return int(copies)

    @staticmethod
    def _receivers_key(alive: np.ndarray) -> tuple[np.ndarray, bytes]:
        """The ``alive`` mask (bool, m) and its bytes, the key of :attr:`_said`."""
        mask = np.asarray(alive, dtype=bool)
        return mask, mask.tobytes()

    def _say(self, kind: MessageKind, sender: int, copies: int, mask: np.ndarray,
             key: bytes) -> None:
        """Hold back ``copies`` (> 0) messages of ``kind`` from ``sender`` to the robots of
        ``mask`` (an ideal radio: added to the counts when they are read)."""
        if key not in self._said_alive:
            self._said_alive[key] = mask.copy()
        entry = (kind.name, kind.size(), int(sender), key)
        self._said[entry] = self._said.get(entry, 0) + copies

    @property
    def ideal(self) -> bool:
        """No loss, no latency, no range limit: every copy arrives at once."""
        return self._ideal

    def send(self, message: Message, alive: np.ndarray, positions: np.ndarray) -> None:
        """Broadcast a real protocol ``message`` (of a declared kind) to the ``alive`` robots
        (bool mask, m); ``positions`` (m, 2) m are the robots' positions now (for the range).
        Each copy lands in its receiver's :attr:`inbox` after the latency."""
        senders = np.array([message.sender])
        recv = self._receivers(senders, alive, positions)
        self._count(message.kind, message.size, senders, recv)
        receivers = np.flatnonzero(recv[0])
        if self.cfg.latency > 0:
            self._mail.append((message.sent + self.cfg.latency, receivers, message))
        else:
            for r in receivers.tolist():
                self.inbox[r].append(message)

    def take(self, robot: int) -> tuple[Message, ...]:
        """The messages delivered to ``robot`` since the last call (oldest first)."""
        box = self.inbox[robot]
        if not box:
            return ()
        self.inbox[robot] = []
        return tuple(box)

    def broadcast_poses(self, time: float, senders: np.ndarray, poses: np.ndarray,
                        alive: np.ndarray, repeats: int = 1) -> None:
        """Every robot in ``senders`` (indices) broadcasts its pose row of ``poses`` (m, 6).
        ``repeats`` > 1 (only on an :attr:`ideal` radio) stands for that many broadcasts by
        the same senders, of which this is the last: all are counted, the last is what the
        receivers know."""
        if len(senders) == 0:
            return
        if repeats != 1 and not self.ideal:
            raise ValueError("repeated pose broadcasts need a radio without loss or latency")
        if self.ideal:  # every robot in play but the sender hears it: no (m, m) work now
            self._pose_ideal(time, senders, poses, alive, repeats)
            return
        recv = self._receivers(senders, alive, poses[:, :2])
        self._count("POSE", self.pose_bytes, senders, recv, repeats)
        self.deliveries += repeats - 1
        payload = poses[senders].copy()
        if not self.task_beacon:
            payload[:, 5] = -1
        if self.cfg.latency > 0:
            self._pending.append((time + self.cfg.latency, senders, recv, payload))
        else:
            self._deliver(time, senders, recv, payload)

    def _pose_ideal(self, time: float, senders: np.ndarray, poses: np.ndarray,
                    alive: np.ndarray, repeats: int) -> None:
        """:meth:`broadcast_poses` on an :attr:`ideal` radio: the same counts and knowledge,
        with the tables written only when read (a broadcast that a later one with the same
        senders and receivers overwrites is never written) and the counts added when read."""
        self.deliveries += repeats
        payload = poses[senders]  # a fancy index: a copy
        if not self.task_beacon:
            payload[:, 5] = -1
        receivers = np.array(alive, dtype=bool)
        # the senders and receivers as bytes: equal keys, the same pattern (kept with the
        # last entry of each list, which the lists' emptiness guards)
        key = senders.tobytes(), receivers.tobytes()
        if self._unwritten and self._unwritten_key == key:
            self._unwritten.pop()
        self._unwritten.append((time, senders.copy(), receivers, payload))
        self._unwritten_key = key
        if self._tally and self._tally_key == key:
            self._tally[-1][2] += repeats
        else:
            self._tally.append([senders.copy(), receivers, repeats])
            self._tally_key = key

    def _deliver(self, sent: float, senders: np.ndarray, recv: np.ndarray,
                 payload: np.ndarray) -> None:
        r_idx, s_pos = np.nonzero(recv.T)  # receiver index, position in senders
        s_idx = senders[s_pos]
        self._known_pose[r_idx, s_idx] = payload[s_pos]
        self._known_time[r_idx, s_idx] = sent
        self.deliveries += 1

    @property
    def has_pending(self) -> bool:
        """Whether delayed messages or pose broadcasts wait for delivery."""
        return bool(self._mail or self._pending)

    @property
    def next_delivery(self) -> float:
        """Arrival time (s) of the next delayed delivery, ``inf`` when none is pending."""
        return min(min((arrival for arrival, *_ in self._pending), default=float("inf")),
                   min((arrival for arrival, *_ in self._mail), default=float("inf")))

    def deliver_due(self, time: float, alive: np.ndarray | None = None) -> None:
        """Deliver every delayed message whose arrival time has come (protocol messages only
        to receivers still in play, ``alive``)."""
        if self._mail:
            keep = []
            for arrival, receivers, message in self._mail:
                if arrival <= time + 1e-9:
                    for r in receivers.tolist():
                        if alive is None or alive[r]:
                            self.inbox[r].append(message)
                else:
                    keep.append((arrival, receivers, message))
            self._mail = keep
        if not self._pending:
            return
        keep = []
        for arrival, senders, recv, payload in self._pending:
            if arrival <= time + 1e-9:
                self._deliver(arrival - self.cfg.latency, senders, recv, payload)
            else:
                keep.append((arrival, senders, recv, payload))
        self._pending = keep
