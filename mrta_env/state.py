"""Plain records shared by the world, the env and the renderer: robot status codes, events
and the render snapshot."""

from __future__ import annotations

from dataclasses import dataclass
from enum import IntEnum

import numpy as np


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


@dataclass(frozen=True)
class RenderState:
    """A snapshot of what a renderer may draw (true poses, metres and radians)."""

    time: float
    half_extent: tuple[float, float]
    obstacles: tuple[tuple[tuple[float, float], ...], ...]
    robot_length: float
    robot_width: float
    pos: np.ndarray
    angle: np.ndarray
    status: np.ndarray
    task: np.ndarray
    layer: np.ndarray
    ir_start: np.ndarray
    ir_end: np.ndarray
    ir_hit: np.ndarray
    task_xy: np.ndarray
    required: np.ndarray
    remaining: np.ndarray
    on_board: np.ndarray
    complete: np.ndarray
    assigned: np.ndarray
    inspection_radius: float
