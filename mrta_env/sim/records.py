"""Plain records of the simulation: robot status codes and events."""

from __future__ import annotations

from dataclasses import dataclass
from enum import IntEnum


class Status(IntEnum):
    """Robot status codes."""

    FREE = 0
    ASSIGNED = 1
    INSPECTING = 2
    RETIRED = 3


FREE, ASSIGNED, INSPECTING, RETIRED = (int(s) for s in Status)  # plain ints: fast compares


@dataclass(frozen=True)
class Event:
    """Something that happened at ``time`` (s): ``kind`` is one of ``arrival``, ``claim``,
    ``inspection``, ``completion``, ``retire``; ``robot`` / ``task`` are -1 when not involved."""

    time: float
    kind: str
    robot: int
    task: int


DECISION_EVENTS = frozenset({"arrival", "inspection", "completion"})
