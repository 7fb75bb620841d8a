"""CBBA's radio message: a robot's winning bids, winners and timestamps.

One kind, ``CBBA``, declared with its schema (:data:`CBBA`):

| field | wire | what |
|-------|------|------|
| ``first`` | uint16 | the first task id this message covers |
| ``last`` | uint16 | the last task id it covers |
| ``data`` | float32 tail | ``s_k`` (m values), then ``(item, winner, bid)`` triples |

``data``: the sender's timestamps ``s_k`` (m values, s; -1: never), then one triple
``(item, winner, bid)`` per item of the covered tasks that the sender believes someone wins.

The paper's message is the sender's full vectors ``y_k``, ``z_k`` (one entry per item) and
``s_k``. Items here are the inspection slots (task x team size of them), most with no winner;
so a message lists only the items with a winner, and every item of the covered tasks that it
does not list is one the sender believes nobody wins (the rows of Table 1 about "none" need
that). A robot's whole belief goes out as consecutive parts, each covering a range of tasks
(the last part ends at the last task id), each complete for its range, so each part is
applied on its own whatever the others' fate on the air.

Size: 4 (header) + 2 + 2 + 1 (tail count) + 4 (m + 3 e) bytes for e listed items; the tail
holds at most 255 values, so a part lists at most ``(255 - m) // 3`` items (a team of up to
:data:`MAX_TEAM` robots). With 10 robots and 20 items won: 289 bytes.
Item ids (``task * slots + slot``) and robot ids are whole numbers below 2**24, exact in a
float32. Bids are float32 on the air and in every belief (:func:`policies.cbba.bundle.float32`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from mrta_env import Field, MessageKind

from .bundle import NOBODY

__all__ = ["CBBA", "MAX_TEAM", "TAIL_LIMIT", "Part", "capacity", "decode", "encode",
           "part_size", "ranges"]

CBBA = MessageKind("CBBA", (Field("first", "uint16"), Field("last", "uint16")),
                   tail=Field("data", "float32"),
                   doc="CBBA: the sender's timestamps, then (item, winner, bid) for each item "
                       "of tasks first..last it believes won")
TAIL_LIMIT = 255  # values a tail holds (its count is one byte)
MAX_TEAM = 63  # robots: a part then lists at least 64 items, every slot of one task


@dataclass(frozen=True)
class Part:
    """One received part: tasks ``first``..``last``, the sender's timestamps ``s`` (m,) s
    (-inf: never), and the listed ``items``, ``winners``, ``bids`` (e,)."""

    first: int
    last: int
    s: np.ndarray
    items: np.ndarray
    winners: np.ndarray
    bids: np.ndarray


def capacity(m: int) -> int:
    """Items one part lists at most, for a team of ``m`` robots."""
    return (TAIL_LIMIT - m) // 3


def part_size(m: int, listed: int) -> int:
    """Bytes on air of a part with ``listed`` items, for a team of ``m``."""
    return CBBA.size((0, 0, (0.0,) * (m + 3 * listed)))


def encode(s: np.ndarray, y: np.ndarray, z: np.ndarray, slots: int, tasks: int
           ) -> list[tuple]:
    """The payloads of one robot's belief: timestamps ``s`` (m,) s, bids ``y`` and winners
    ``z`` (tasks * slots,); parts by consecutive task ranges, at most :func:`capacity`
    items each, covering tasks 0..``tasks`` - 1."""
    stamps = tuple(float(v) if np.isfinite(v) else -1.0 for v in s)
    won = z.reshape(tasks, slots) != NOBODY
    return [_payload(first, last, stamps, y, z, won, slots)
            for first, last in ranges(won.sum(axis=1), capacity(len(s)))]


def ranges(per_task: np.ndarray, cap: int) -> list[tuple[int, int]]:
    """The task ranges ``(first, last)`` of the parts, for ``per_task`` (n,) listed items of
    each task and at most ``cap`` items a part (a task is never split)."""
    out, first, count = [], 0, 0
    tasks = len(per_task)
    for t in range(tasks + 1):
        if t == tasks or (count + int(per_task[t]) > cap and t > first):
            out.append((first, t - 1))
            first, count = t, 0
        if t < tasks:
            count += int(per_task[t])
    return out


def _payload(first: int, last: int, stamps: tuple, y: np.ndarray, z: np.ndarray,
             won: np.ndarray, slots: int) -> tuple:
    data: list[float] = list(stamps)
    for t in range(first, last + 1):
        for q in np.flatnonzero(won[t]).tolist():
            item = t * slots + q
            data += [float(item), float(z[item]), float(y[item])]
    return (first, last, tuple(data))


def decode(payload: tuple, m: int) -> Part:
    """A received payload as a :class:`Part` (ValueError for one that is not a CBBA part
    of a team of ``m``)."""
    first, last, data = int(payload[0]), int(payload[1]), np.asarray(payload[2], dtype=float)
    if len(data) < m or (len(data) - m) % 3 or last < first:
        raise ValueError(f"a CBBA part for {m} robots has m + 3 e values and first <= last; "
                         f"got {len(data)} values, tasks {first}..{last}")
    s = np.where(data[:m] < 0, -np.inf, data[:m])
    rec = data[m:].reshape(-1, 3)
    return Part(first, last, s, rec[:, 0].astype(np.int64), rec[:, 1].astype(np.int64),
                rec[:, 2].copy())
