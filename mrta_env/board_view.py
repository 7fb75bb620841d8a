"""What every robot knows of the shared task list at a decision: a read-only snapshot for
scripted allocators (PettingZoo ``infos[agent]["board"]``)."""

from __future__ import annotations

from dataclasses import dataclass, fields

import numpy as np

from .state import Event
from .world import World

__all__ = ["BoardView", "board_view"]


@dataclass(frozen=True, eq=False)
class BoardView:
    """What every robot knows of the shared task list at a decision (read-only copies).

    ``task_xy`` (n, 2) m (zeros for tasks not yet arrived), ``required`` / ``remaining``
    inspections, ``on_board`` (arrived, not complete), ``complete``, ``assigned`` (robot index
    or -1), ``inspected`` (m, n) bool, ``poses`` (m, 3) every robot's own GPS pose (x, y,
    heading), ``status`` (m,) :class:`mrta_env.world.Status` codes, ``task`` (m,) task held or
    -1, ``events`` since the previous step, ``time`` (s), ``more_arrivals`` (bool).
    """

    time: float
    task_xy: np.ndarray
    required: np.ndarray
    remaining: np.ndarray
    on_board: np.ndarray
    complete: np.ndarray
    assigned: np.ndarray
    inspected: np.ndarray
    poses: np.ndarray
    status: np.ndarray
    task: np.ndarray
    events: tuple[Event, ...]
    more_arrivals: bool

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, BoardView):
            return NotImplemented
        return all(np.array_equal(getattr(self, f.name), getattr(other, f.name))
                   if isinstance(getattr(self, f.name), np.ndarray)
                   else getattr(self, f.name) == getattr(other, f.name)
                   for f in fields(self))

    __hash__ = None  # type: ignore[assignment]


def board_view(world: World, events: tuple[Event, ...]) -> BoardView:
    """Copy the shared task list and every robot's own GPS pose out of ``world``."""
    b = world.board
    return BoardView(
        time=world.time, task_xy=np.where(b.arrived[:, None], b.xy, 0.0),
        required=np.where(b.arrived, b.required, 0), remaining=b.remaining.copy(),
        on_board=b.active.copy(), complete=b.complete.copy(), assigned=b.assigned.copy(),
        inspected=b.inspected.copy(), poses=world.gps.copy(), status=world.status.copy(),
        task=world.task.copy(), events=events,
        more_arrivals=bool(np.isfinite(world.arrivals.next_time)),
    )
