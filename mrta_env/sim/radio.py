"""The broadcast radio: message and byte counts per robot, optional loss and latency.

Every message is a broadcast to all other robots still in play. Each receiver's copy is lost
independently with probability ``loss`` (seeded) and arrives ``latency`` seconds later.

Message encoding (bytes on air; used for the byte counts of thesis 4.4). Every message has
a 4-byte header: kind (uint8), sender id (uint16), sequence number (uint8). Payloads:

| kind        | payload                                              | bytes |
|-------------|------------------------------------------------------|-------|
| ``POSE``    | x, y, heading, speed, yaw rate (5 x float32)         | 24    |
| ``BID``     | task id (uint16), bid value (float32)                | 10    |
| ``ACCEPT``  | task id (uint16)                                     | 6     |
| ``PERFORMED``| task id (uint16), inspections left (uint8)          | 7     |
| ``TASK``    | task id (uint16), x, y (2 x float32), inspections (uint8) | 15 |
| ``PRICE``   | task id (uint16), price (float32)                    | 10    |
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..config import RadioConfig

HEADER_BYTES = 4
PAYLOAD_BYTES = {"POSE": 20, "BID": 6, "ACCEPT": 2, "PERFORMED": 3, "TASK": 11, "PRICE": 6}
MESSAGE_BYTES = {kind: HEADER_BYTES + n for kind, n in PAYLOAD_BYTES.items()}
POSE_FIELDS = 5  # x, y, heading, speed, yaw rate


@dataclass
class RadioCounts:
    """Per-robot counters (arrays of length m)."""

    sent_messages: np.ndarray
    sent_bytes: np.ndarray
    received_messages: np.ndarray
    received_bytes: np.ndarray
    sent_by_kind: dict[str, np.ndarray]


class Radio:
    """Broadcast channel for ``m`` robots.

    Pose broadcasts update ``known_pose[receiver, sender]`` (x, y, heading, speed, yaw rate)
    and ``known_time[receiver, sender]`` (the send time, -inf before the first); protocol
    messages (BID, ACCEPT, ...) are only counted, the allocators that send them keep their own
    state.
    """

    def __init__(self, cfg: RadioConfig, m: int) -> None:
        self.cfg = cfg
        self.m = m
        self.reset(np.random.default_rng(0))

    def reset(self, rng: np.random.Generator) -> None:
        m = self.m
        self.rng = rng
        self.counts = RadioCounts(
            sent_messages=np.zeros(m, dtype=np.int64), sent_bytes=np.zeros(m, dtype=np.int64),
            received_messages=np.zeros(m, dtype=np.int64),
            received_bytes=np.zeros(m, dtype=np.int64),
            sent_by_kind={k: np.zeros(m, dtype=np.int64) for k in MESSAGE_BYTES},
        )
        self.known_pose = np.zeros((m, m, POSE_FIELDS))
        self.known_time = np.full((m, m), -np.inf)
        self.deliveries = 0  # bumped whenever pose broadcasts are delivered
        self._pending: list[tuple[float, np.ndarray, np.ndarray, np.ndarray]] = []
        self.next_pose_time = 0.0

    def _receivers(self, senders: np.ndarray, alive: np.ndarray) -> np.ndarray:
        """(len(senders), m) bool: which robots receive each sender's copy."""
        recv = np.empty((len(senders), self.m), dtype=bool)
        recv[:] = alive
        recv[np.arange(len(senders)), senders] = False
        if self.cfg.loss > 0:
            recv &= self.rng.random(recv.shape) >= self.cfg.loss
        return recv

    def _count(self, kind: str, senders: np.ndarray, recv: np.ndarray, copies: int = 1) -> None:
        size = MESSAGE_BYTES[kind]
        c = self.counts
        # senders are distinct (one sender, or each robot once): plain fancy-index adds
        c.sent_messages[senders] += copies
        c.sent_bytes[senders] += copies * size
        c.sent_by_kind[kind][senders] += copies
        got = recv.sum(axis=0) * copies
        c.received_messages += got
        c.received_bytes += got * size

    def broadcast(self, kind: str, sender: int, alive: np.ndarray, copies: int = 1) -> None:
        """Count ``copies`` broadcasts of a protocol message ``kind`` from robot ``sender`` to
        the ``alive`` robots (bool mask, m)."""
        if kind not in MESSAGE_BYTES:
            raise ValueError(f"unknown message kind {kind!r}; known: {sorted(MESSAGE_BYTES)}")
        if not 0 <= sender < self.m:
            raise ValueError(f"sender {sender} is not a robot index in [0, {self.m})")
        if copies < 0:
            raise ValueError(f"copies must be >= 0, got {copies}")
        if copies == 0:
            return
        senders = np.array([sender])
        self._count(kind, senders, self._receivers(senders, alive), copies)

    @property
    def ideal(self) -> bool:
        """No loss and no latency: every copy arrives at once."""
        return self.cfg.loss == 0 and self.cfg.latency == 0

    def broadcast_poses(self, time: float, senders: np.ndarray, poses: np.ndarray,
                        alive: np.ndarray, repeats: int = 1) -> None:
        """Every robot in ``senders`` (indices) broadcasts its pose row of ``poses`` (m, 5).
        ``repeats`` > 1 (only on an :attr:`ideal` radio) stands for that many broadcasts by
        the same senders, of which this is the last: all are counted, the last is what the
        receivers know."""
        if len(senders) == 0:
            return
        if repeats != 1 and not self.ideal:
            raise ValueError("repeated pose broadcasts need a radio without loss or latency")
        recv = self._receivers(senders, alive)
        self._count("POSE", senders, recv, repeats)
        self.deliveries += repeats - 1
        payload = poses[senders].copy()
        if self.cfg.latency > 0:
            self._pending.append((time + self.cfg.latency, senders, recv, payload))
        else:
            self._deliver(time, senders, recv, payload)

    def _deliver(self, sent: float, senders: np.ndarray, recv: np.ndarray,
                 payload: np.ndarray) -> None:
        r_idx, s_pos = np.nonzero(recv.T)  # receiver index, position in senders
        s_idx = senders[s_pos]
        self.known_pose[r_idx, s_idx] = payload[s_pos]
        self.known_time[r_idx, s_idx] = sent
        self.deliveries += 1

    @property
    def next_delivery(self) -> float:
        """Arrival time (s) of the next delayed delivery, ``inf`` when none is pending."""
        return min((arrival for arrival, *_ in self._pending), default=float("inf"))

    def deliver_due(self, time: float) -> None:
        """Deliver every delayed pose broadcast whose arrival time has come."""
        if not self._pending:
            return
        keep = []
        for arrival, senders, recv, payload in self._pending:
            if arrival <= time + 1e-9:
                self._deliver(arrival - self.cfg.latency, senders, recv, payload)
            else:
                keep.append((arrival, senders, recv, payload))
        self._pending = keep
