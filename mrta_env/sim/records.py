"""Plain records of the simulation: robot status codes and events."""

from __future__ import annotations

from dataclasses import dataclass
from enum import IntEnum


class Status(IntEnum):
    """Robot status codes: in play (free, assigned, inspecting), out of play (retired: its
    controller terminated; failed: it broke down)."""

    FREE = 0
    ASSIGNED = 1
    INSPECTING = 2
    RETIRED = 3
    FAILED = 4


FREE, ASSIGNED, INSPECTING, RETIRED, FAILED = (int(s) for s in Status)  # plain ints
IN_PLAY = INSPECTING  # status codes up to this one are in play


@dataclass(frozen=True)
class Event:
    """Something that happened at ``time`` (s): ``kind`` is one of ``arrival``, ``claim``,
    ``inspection``, ``completion``, ``retire``, ``failure``, ``refused`` (a robot reached a
    task that was complete or being inspected by another: distributed mode), ``abandon`` (a
    robot gave up a task it learned was complete, distributed mode, or that expired while
    it held it), ``release`` (a failed robot's task was freed), ``give_up`` (the progress
    watchdog), ``expiry`` (a task reached its deadline unfinished and left the board);
    ``robot`` / ``task`` are -1 when not involved."""

    time: float
    kind: str
    robot: int
    task: int


DECISION_EVENTS = frozenset({"arrival", "inspection", "completion", "failure", "refused",
                             "abandon", "release", "give_up", "expiry"})
