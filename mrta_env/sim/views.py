"""Read-only snapshots copied out of a :class:`~mrta_env.sim.core.World`: what the robots
know of the shared task list (:class:`BoardView`, for allocators) and what a renderer may
draw (:class:`RenderState`, the board view plus the true poses and the sensor beams).

Both are built here and only here, from the world's public state (``world`` is any motion
model's world, :class:`mrta_env.sim.core.World`); each robot's own view in the distributed
mode is its coordination component's (:meth:`mrta_env.sim.coordination.Coordination.views`).
"""

from __future__ import annotations

from dataclasses import dataclass, fields
from typing import Any

import numpy as np

from .records import Event

__all__ = ["BoardView", "RenderState", "board_view", "render_state"]


@dataclass(frozen=True, eq=False)
class BoardView:
    """What every robot knows of the shared task list at a decision (read-only copies).

    ``task_xy`` (n, 2) m (zeros for tasks not yet arrived), ``required`` / ``remaining``
    inspections, ``on_board`` (arrived, not complete), ``complete``, ``assigned`` (robot index
    or -1), ``inspected`` (m, n) bool, ``poses`` (m, 3) every robot's own GPS pose (x, y,
    heading), ``status`` (m,) :class:`mrta_env.sim.records.Status` codes, ``task`` (m,) task
    held or -1, ``events`` since the previous step, ``time`` (s), ``more_arrivals`` (bool; with
    discovery also True while tasks are hidden and the search goes on),
    ``priority`` (n,) the tasks' weights (1 by default) and ``deadline`` (n,) their absolute
    deadlines (s; inf: none); None in a view that does not carry them. ``able`` (m, n)
    bool: robot i carries the sensor type task j requires (None: no sensor rules, every
    robot may inspect every task); ``gain`` (m, n) the confidence its inspection would add;
    ``confidence_left`` (n,) the confidence each task on the board still needs (0 off it);
    ``sensor_left`` (n,) the part of it that a task requiring its sensor type for some of
    its confidence still needs from that type (0 for every other task; a robot without the
    type adds to such a task only while ``confidence_left - sensor_left`` is above 0) and
    ``carries`` (m, n) bool: robot i carries the type task j requires.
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
    priority: np.ndarray | None = None
    deadline: np.ndarray | None = None
    able: np.ndarray | None = None
    gain: np.ndarray | None = None
    confidence_left: np.ndarray | None = None
    sensor_left: np.ndarray | None = None
    carries: np.ndarray | None = None

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, BoardView):
            return NotImplemented
        return all(np.array_equal(getattr(self, f.name), getattr(other, f.name))
                   if isinstance(getattr(self, f.name), np.ndarray)
                   or isinstance(getattr(other, f.name), np.ndarray)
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


def board_view(world: Any, events: tuple[Event, ...] = ()) -> BoardView:
    """Copy the shared task list and every robot's own GPS pose out of ``world``; ``events``
    are the events since the previous decision."""
    b = world.board
    return BoardView(
        time=world.time, task_xy=np.where(b.arrived[:, None], b.xy, 0.0),
        required=np.where(b.arrived, b.required, 0), remaining=b.remaining.copy(),
        on_board=b.active.copy(), complete=b.complete.copy(), assigned=b.assigned.copy(),
        inspected=b.inspected.copy(), poses=world.gps.copy(), status=world.status.copy(),
        task=world.task.copy(), events=tuple(events),
        # discovery: a task still hidden counts as one to come (the ideal mode's truth; in
        # the distributed mode no robot can know that nothing is hidden)
        more_arrivals=bool(np.isfinite(world.arrivals.next_time)) or world.searching or (
            world.discovery is not None and world.coordination.distributed),
        priority=b.priority.copy(), deadline=b.deadline.copy(),
        able=None if b.able is None else b.able.copy(),
        gain=None if b.gain is None else b.gain.copy(),
        confidence_left=None if b.gain is None else np.where(b.active, b.need - b.got, 0.0),
        sensor_left=None if b.gain is None else np.where(
            b.active & b.partial, np.maximum(b.need_s - b.got_s, 0.0), 0.0),
        carries=None if b.gain is None else b.carries.copy(),
    )


def render_state(world: Any) -> RenderState:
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
