"""Read-only snapshots copied out of a :class:`~mrta_env.sim.world.World`: what the robots
know of the shared task list (:class:`BoardView`, for allocators) and what a renderer may
draw (:class:`RenderState`, the board view plus the true poses and the sensor beams).

Both are built here and only here, from the world's public state.
"""

from __future__ import annotations

from dataclasses import dataclass, fields
from typing import TYPE_CHECKING

import numpy as np

from .records import Event

if TYPE_CHECKING:  # the world builds the views; no import cycle at run time
    from .core import WorldCore as World

__all__ = ["BoardView", "RenderState", "board_view", "render_state"]


@dataclass(frozen=True, eq=False)
class BoardView:
    """What every robot knows of the shared task list at a decision (read-only copies).

    ``task_xy`` (n, 2) m (zeros for tasks not yet arrived), ``required`` / ``remaining``
    inspections, ``on_board`` (arrived, not complete), ``complete``, ``assigned`` (robot index
    or -1), ``inspected`` (m, n) bool, ``poses`` (m, 3) every robot's own GPS pose (x, y,
    heading), ``status`` (m,) :class:`mrta_env.sim.records.Status` codes, ``task`` (m,) task
    held or -1, ``events`` since the previous step, ``time`` (s), ``more_arrivals`` (bool).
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


@dataclass(frozen=True)
class RenderState:
    """A snapshot of what a renderer may draw: the ``board`` view and, in metres and radians,
    the arena's ``half_extent``, the ``obstacles`` (vertex lists), the robots' footprint, their
    true ``pos`` (m, 2) and ``angle`` (m,), the controller layer that drove each
    (``layer`` indexes ``layer_names``), and the IR beams (``ir_start``/``ir_end`` (m, k, 2),
    ``ir_hit`` (m, k) bool)."""

    board: BoardView
    half_extent: tuple[float, float]
    obstacles: tuple[tuple[tuple[float, float], ...], ...]
    robot_length: float
    robot_width: float
    pos: np.ndarray
    angle: np.ndarray
    layer: np.ndarray
    layer_names: tuple[str, ...]
    ir_start: np.ndarray
    ir_end: np.ndarray
    ir_hit: np.ndarray
    inspection_radius: float

    @property
    def time(self) -> float:
        """Simulation time (s)."""
        return self.board.time


def board_view(world: World, events: tuple[Event, ...] = ()) -> BoardView:
    """Copy the shared task list and every robot's own GPS pose out of ``world``; ``events``
    are the events since the previous decision."""
    b = world.board
    return BoardView(
        time=world.time, task_xy=np.where(b.arrived[:, None], b.xy, 0.0),
        required=np.where(b.arrived, b.required, 0), remaining=b.remaining.copy(),
        on_board=b.active.copy(), complete=b.complete.copy(), assigned=b.assigned.copy(),
        inspected=b.inspected.copy(), poses=world.gps.copy(), status=world.status.copy(),
        task=world.task.copy(), events=tuple(events),
        more_arrivals=bool(np.isfinite(world.arrivals.next_time)),
    )


def render_state(world: World) -> RenderState:
    """What the renderer needs, copied out of ``world`` (any motion model)."""
    pos, angle = world.true_pose()
    ir_start, ir_end, ir_hit = world.ir_beams()
    return RenderState(
        board=board_view(world), half_extent=(world.cfg.arena.width / 2,
                                              world.cfg.arena.height / 2),
        obstacles=world.obstacle_outlines(), robot_length=world.cfg.robot.length,
        robot_width=world.cfg.robot.width, pos=pos.copy(), angle=angle.copy(),
        layer=world.layer.copy(), layer_names=world.layer_names, ir_start=ir_start,
        ir_end=ir_end, ir_hit=ir_hit, inspection_radius=world.cfg.inspection.radius,
    )


def belief_views(world: World, events: tuple[Event, ...] = ()) -> list[BoardView]:
    """Every robot's :func:`belief_view` at once (distributed mode): the arrays are built for
    the whole team in a few vectorised operations and sliced per robot."""
    board, beliefs, m = world.board, world.net.beliefs, world.m
    eye = np.eye(m, dtype=bool)
    known = beliefs.known
    left = np.where(known, beliefs.left, 0)
    complete = known & (left <= 0)
    holder = beliefs.live_holders(world.time)
    poses = world.radio.known_pose[:, :, :3].copy()
    poses[eye] = world.gps
    status = beliefs.mate_statuses(world.time, world.status)
    task = beliefs.mate_task.copy()
    task[eye] = world.task
    task_xy = np.where(known[:, :, None], board.xy[None], 0.0)
    required = np.where(known, board.required[None], 0)
    on_board = known & ~complete
    inspected = beliefs.done_by.transpose(0, 2, 1).copy()  # (believer, robot, task)
    inspected[eye] |= board.inspected
    more = bool(np.isfinite(world.arrivals.next_time))
    views = []
    for r in range(m):
        mine = tuple(e for e in events if e.robot == r
                     or (e.kind == "arrival" and known[r, e.task]))
        views.append(BoardView(
            time=world.time, task_xy=task_xy[r], required=required[r], remaining=left[r],
            on_board=on_board[r], complete=complete[r], assigned=holder[r],
            inspected=inspected[r], poses=poses[r], status=status[r], task=task[r],
            events=mine, more_arrivals=more))
    return views


def belief_view(world: World, robot: int, events: tuple[Event, ...] = ()) -> BoardView:
    """What ``robot`` believes of the task list and its teammates (distributed mode), in the
    shape of :func:`board_view`: tasks it knows (others are zeros), inspections it thinks are
    left, holders it believes (not those it believes lost), who it thinks inspected what,
    its own GPS pose and its teammates' last broadcast positions, its own status and what it
    believes of theirs (assigned when it believes them holding a task, retired when it
    believes them lost, else free), the events it saw itself (``events`` filtered to those
    involving it, plus arrivals it knows of). One robot's entry of :func:`belief_views`."""
    return belief_views(world, events)[robot]
