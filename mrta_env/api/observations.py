"""Flat per-robot observation vectors, built for all robots at once.

The layout is an own block, one block per task slot, one block per teammate; each block's
elements, with their meaning and unit, are declared once here (:data:`OWN_ELEMENTS`,
:data:`TASK_ELEMENTS`, :data:`MATE_ELEMENTS`), and the tables of the env's docstring and of
the documentation are printed from them (:mod:`mrta_env.api.tables`). Values are SI
(metres, seconds, radians); every value is clipped into the declared bounds of the Box (GPS
noise or a hard collision can push a position or a speed past them).

Times (the clock, the age of a teammate's last broadcast) are bounded by ``max_time`` plus one
``control_period``: the clock advances in whole control ticks and stops at the first tick at
or past ``max_time``, so it can overshoot ``max_time`` by less than one tick (``max_time=10.05``
ends at 10.1 s).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..sim import fmath
from ..sim.core import World
from ..sim.radio import POSE_FIELDS
from ..sim.records import Status

# (name, meaning, unit) of each element, in vector order. ``ir_{i}`` stands for one element
# per IR sensor, i = 0 .. k - 1.
OWN_ELEMENTS: tuple[tuple[str, str, str], ...] = (
    ("x", "own GPS position x", "m"),
    ("y", "own GPS position y", "m"),
    ("cos_heading", "cos of own GPS heading", "-"),
    ("sin_heading", "sin of own GPS heading", "-"),
    ("speed", "forward speed", "m/s"),
    ("yaw_rate", "yaw rate", "rad/s"),
    ("ir_{i}", "IR reading of sensor i (``sensors.ir_angles`` order; ``ir_range`` when clear)",
     "m"),
    ("bumper_left", "left front bumper pressed", "0/1"),
    ("bumper_right", "right front bumper pressed", "0/1"),
    ("free", "status free (one-hot)", "0/1"),
    ("assigned", "status assigned (one-hot)", "0/1"),
    ("inspecting", "status inspecting (one-hot)", "0/1"),
    ("task_dx", "vector to the task held, x (0 when none)", "m"),
    ("task_dy", "vector to the task held, y (0 when none)", "m"),
    ("time", "simulation time", "s"),
)
TASK_ELEMENTS: tuple[tuple[str, str, str], ...] = (
    ("dx", "x from me to the task (0 off the board)", "m"),
    ("dy", "y from me to the task (0 off the board)", "m"),
    ("distance", "distance to the task (0 off the board)", "m"),
    ("remaining", "inspections the task still needs", "count"),
    ("on_board", "the task has arrived and is not complete", "0/1"),
    ("claimable", "I may claim it now (my action mask)", "0/1"),
    ("mine", "held by me", "0/1"),
    ("occupied", "held by another robot", "0/1"),
    ("inspected_by_me", "I inspected it already", "0/1"),
)
MATE_ELEMENTS: tuple[tuple[str, str, str], ...] = (
    ("dx", "x from me to its last broadcast position", "m"),
    ("dy", "y from me to its last broadcast position", "m"),
    ("age", "age of that broadcast", "s"),
    ("known", "a broadcast of it was received", "0/1"),
)
TASK_FEATURES = tuple(name for name, _, _ in TASK_ELEMENTS)
MATE_FEATURES = tuple(name for name, _, _ in MATE_ELEMENTS)
_IN_PLAY_CODES = np.array([Status.FREE, Status.ASSIGNED, Status.INSPECTING])  # one-hot order
SPEED_BOUND = 5.0  # m/s
YAW_BOUND = 20.0  # rad/s


@dataclass(frozen=True)
class ObservationLayout:
    """Where each block of the flat observation vector starts: the own block (``own_names``),
    ``n_tasks`` task slots and ``n_mates`` teammate slots."""

    own_names: tuple[str, ...]
    n_tasks: int
    n_mates: int

    @property
    def own_size(self) -> int:
        return len(self.own_names)

    @property
    def task_offset(self) -> int:
        return self.own_size

    @property
    def mate_offset(self) -> int:
        return self.own_size + self.n_tasks * len(TASK_FEATURES)

    @property
    def size(self) -> int:
        return self.mate_offset + self.n_mates * len(MATE_FEATURES)


def own_feature_names(n_ir: int) -> tuple[str, ...]:
    """The own block's element names with ``n_ir`` IR sensors (:data:`OWN_ELEMENTS`)."""
    names: list[str] = []
    for name, _, _ in OWN_ELEMENTS:
        names += [name.format(i=i) for i in range(n_ir)] if "{i}" in name else [name]
    return tuple(names)


class ObservationBuilder:
    """Builds the (m, size) observation matrix of a world and its bounds."""

    def __init__(self, world: World) -> None:
        cfg = world.cfg
        self.world = world
        self.m = world.m
        self.n = world.capacity
        self.n_ir = len(cfg.sensors.ir_angles)
        full = cfg.observation == "full"
        self.layout = ObservationLayout(own_feature_names(self.n_ir), self.n if full else 0,
                             self.m - 1 if full else 0)
        self.noisy = cfg.sensors.gps_noise > 0
        hw, hh = cfg.arena.width / 2, cfg.arena.height / 2
        bounds = cfg.observation_bounds
        margin = bounds.margin + bounds.gps_sigmas * cfg.sensors.gps_noise
        last_tick = cfg.max_time + cfg.control_period  # the clock's overshoot, see above
        self.low, self.high = self._bounds(last_tick, cfg.sensors.ir_range, hw, hh, margin)
        self._own_low = self.low[:self.layout.own_size]
        self._own_high = self.high[:self.layout.own_size]
        # mate slot k of robot i is robot mates[i, k]
        idx = np.arange(self.m)
        self.mates = np.array([np.delete(idx, i) for i in idx]).reshape(self.m, self.m - 1)
        self._mate_cells = idx[:, None] * self.m + self.mates  # flat (receiver, sender) cells
        # flat indices of the x and y of each (receiver, mate slot) in the radio's
        # (m, m, POSE_FIELDS) table of last broadcast poses
        self._mate_x = self._mate_cells * POSE_FIELDS
        self._mate_y = self._mate_x + 1

    def _bounds(self, max_time: float, ir_range: float, hw: float, hh: float,
                margin: float) -> tuple[np.ndarray, np.ndarray]:
        lay = self.layout
        span_x, span_y = 2 * (hw + margin), 2 * (hh + margin)
        own_low = [-(hw + margin), -(hh + margin), -1, -1, -SPEED_BOUND, -YAW_BOUND]
        own_high = [hw + margin, hh + margin, 1, 1, SPEED_BOUND, YAW_BOUND]
        own_low += [0.0] * self.n_ir + [0, 0, 0, 0, 0, -span_x, -span_y, 0]
        own_high += [ir_range] * self.n_ir + [1, 1, 1, 1, 1, span_x, span_y, max_time]
        max_insp = float(self.m)
        diag = float(np.hypot(span_x, span_y))
        task_low = [-span_x, -span_y, 0, 0, 0, 0, 0, 0, 0]
        task_high = [span_x, span_y, diag, max_insp, 1, 1, 1, 1, 1]
        mate_low = [-span_x, -span_y, 0, 0]
        mate_high = [span_x, span_y, max_time, 1]
        low = np.array(own_low + task_low * lay.n_tasks + mate_low * lay.n_mates, np.float32)
        high = np.array(own_high + task_high * lay.n_tasks + mate_high * lay.n_mates,
                        np.float32)
        return low, high

    def build(self, claimable: np.ndarray) -> np.ndarray:
        """(m, size) float32 observations of every robot (retired ones included). The values
        are computed in float64 straight into the slots of one (m, size) buffer, whole blocks
        at a time, clipped into the bounds and rounded to float32 once at the end (rounding
        is monotonic and the bounds are float32 numbers, so clipping before the rounding
        gives the same floats as clipping after it)."""
        m, lay = self.m, self.layout
        out = np.empty((m, lay.size))
        self._own(out[:, :lay.own_size])
        if lay.n_tasks:
            self._tasks(claimable, out[:, lay.task_offset:lay.mate_offset]
                        .reshape(m, lay.n_tasks, len(TASK_FEATURES)))
        if lay.n_mates:
            self._mates(out[:, lay.mate_offset:].reshape(m, lay.n_mates, len(MATE_FEATURES)))
        # clipped into the bounds (two ufuncs: np.clip's wrapper costs more on this size);
        # GPS noise can push the relative positions past theirs too
        block = out if self.noisy else out[:, :lay.own_size]
        low, high = (self.low, self.high) if self.noisy else (self._own_low, self._own_high)
        np.maximum(block, low, out=block)
        np.minimum(block, high, out=block)
        return out.astype(np.float32)

    def _own(self, own: np.ndarray) -> None:
        """Write the own block, ``own`` (m, own features) float64."""
        w = self.world
        gps = w.gps
        k = 6 + self.n_ir
        own[:, 0:2] = gps[:, :2]
        own[:, 2] = fmath.cos(gps[:, 2])
        own[:, 3] = fmath.sin(gps[:, 2])
        own[:, 4] = w.speed
        own[:, 5] = w.omega
        own[:, 6:k] = w.ir_readings
        own[:, k:k + 2] = w.bumpers
        own[:, k + 2:k + 5] = w.status[:, None] == _IN_PLAY_CODES
        holding = w.task >= 0
        target = w.board.xy[w.task * holding]
        np.subtract(target, gps[:, :2], out=own[:, k + 5:k + 7])
        own[:, k + 5:k + 7] *= holding[:, None]
        own[:, k + 7] = w.time

    def _tasks(self, claimable: np.ndarray, tasks: np.ndarray) -> None:
        """Write the task slots, ``tasks`` (m, n, task features) float64."""
        w = self.world
        board, gps = w.board, w.gps
        # what each robot knows of the tasks: the truth of the board in the ideal mode ((n,)
        # rows that broadcast over the robots below), its own belief in the distributed mode
        known = w.coordination.known_tasks(w)
        on_board, remaining, holder = known.on_board, known.remaining, known.holder
        # (m, n) contiguous temporaries, each written into its strided slot feature once (an
        # operation on the (m, n, 2) slot view itself runs in inner loops of 2 numbers)
        dx = board.xy[:, 0] - gps[:, 0:1]
        dx *= on_board
        dy = board.xy[:, 1] - gps[:, 1:2]
        dy *= on_board
        tasks[..., 0] = dx
        tasks[..., 1] = dy
        tasks[..., 2] = np.hypot(dx, dy)
        tasks[..., 3] = remaining
        tasks[..., 4] = on_board
        tasks[..., 5] = claimable
        mine = known.mine  # held by me, (m, n)
        tasks[..., 6] = mine
        tasks[..., 7] = (holder >= 0) & ~mine
        tasks[..., 8] = board.inspected

    def _mates(self, mates: np.ndarray) -> None:
        """Write the teammate slots, ``mates`` (m, m - 1, mate features) float64."""
        w = self.world
        known_t = w.radio.known_time.reshape(-1)[self._mate_cells]
        known = np.isfinite(known_t)
        pose = w.radio.known_pose.reshape(-1)  # (receiver, sender, field) flattened
        dx = pose[self._mate_x] - w.gps[:, 0:1]
        dx *= known
        dy = pose[self._mate_y] - w.gps[:, 1:2]
        dy *= known
        mates[..., 0] = dx
        mates[..., 1] = dy
        mates[..., 2] = w.time - np.where(known, known_t, w.time)
        mates[..., 3] = known

