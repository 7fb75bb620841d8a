"""Flat per-robot observation vectors, built for all robots at once.

The layout (documented in the :class:`mrta_env.api.env.MRTAParallelEnv` docstring) is: an own
block, one block per task slot, one block per teammate. Values are SI (metres, seconds,
radians); every value is clipped into the declared bounds of the Box (GPS noise or a hard
collision can push a position or a speed past them).

Times (the clock, the age of a teammate's last broadcast) are bounded by ``max_time`` plus one
``control_period``: the clock advances in whole control ticks and stops at the first tick at
or past ``max_time``, so it can overshoot ``max_time`` by less than one tick (``max_time=10.05``
ends at 10.1 s).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..sim.core import WorldCore as World
from ..sim.records import Status

TASK_FEATURES = ("dx", "dy", "distance", "remaining", "on_board", "claimable", "mine",
                 "occupied", "inspected_by_me")
MATE_FEATURES = ("dx", "dy", "age", "known")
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
    return (("x", "y", "cos_heading", "sin_heading", "speed", "yaw_rate")
            + tuple(f"ir_{i}" for i in range(n_ir))
            + ("bumper_left", "bumper_right", "free", "assigned", "inspecting",
               "task_dx", "task_dy", "time"))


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
        """(m, size) float32 observations of every robot (retired ones included). Each block
        is built feature by feature in a contiguous (features, ...) buffer and written into
        its slots in one transposed copy."""
        m, lay = self.m, self.layout
        out = np.empty((m, lay.size), dtype=np.float32)
        own = out[:, :lay.own_size]
        own[:] = self._own().T
        # clipped into the bounds (two ufuncs: np.clip's wrapper costs more on this size)
        np.maximum(own, self._own_low, out=own)
        np.minimum(own, self._own_high, out=own)
        if lay.n_tasks:
            out[:, lay.task_offset:lay.mate_offset].reshape(m, lay.n_tasks, -1)[:] = \
                self._tasks(claimable).transpose(1, 2, 0)
        if lay.n_mates:
            out[:, lay.mate_offset:].reshape(m, lay.n_mates, -1)[:] = \
                self._mates().transpose(1, 2, 0)
        if self.noisy:  # GPS noise can push relative positions past the bounds
            np.maximum(out, self.low, out=out)
            np.minimum(out, self.high, out=out)
        return out

    def _own(self) -> np.ndarray:
        """(own features, m) float32."""
        w = self.world
        gps, status = w.gps, w.status
        own = np.empty((self.layout.own_size, self.m), dtype=np.float32)
        own[0] = gps[:, 0]
        own[1] = gps[:, 1]
        own[2] = np.cos(gps[:, 2])
        own[3] = np.sin(gps[:, 2])
        own[4] = w.speed
        own[5] = w.omega
        k = 6 + self.n_ir
        own[6:k] = w.ir_readings.T
        own[k:k + 2] = w.bumpers.T
        own[k + 2] = status == Status.FREE
        own[k + 3] = status == Status.ASSIGNED
        own[k + 4] = status == Status.INSPECTING
        holding = w.task >= 0
        target = w.board.xy[w.task * holding]
        own[k + 5] = (target[:, 0] - gps[:, 0]) * holding
        own[k + 6] = (target[:, 1] - gps[:, 1]) * holding
        own[k + 7] = w.time
        return own

    def _tasks(self, claimable: np.ndarray) -> np.ndarray:
        """(task features, m, n) float32."""
        w = self.world
        board, gps = w.board, w.gps
        if w.net is None:  # ideal: every robot sees the truth of the board, (n,) rows that
            on_board = board.active  # broadcast over the robots below
            remaining = board.remaining
            holder = board.assigned
        else:  # distributed: each robot's own belief (see mrta_env.sim.beliefs)
            b = w.net.beliefs
            holder = b.live_holders(w.time)
            on_board = b.known & (b.left > 0)
            remaining = np.where(b.known, b.left, 0)
        tasks = np.empty((len(TASK_FEATURES), self.m, self.n), dtype=np.float32)
        dx = (board.xy[None, :, 0] - gps[:, None, 0]) * on_board
        dy = (board.xy[None, :, 1] - gps[:, None, 1]) * on_board
        tasks[0] = dx
        tasks[1] = dy
        tasks[2] = np.hypot(dx, dy)
        tasks[3] = remaining
        tasks[4] = on_board
        tasks[5] = claimable
        if w.net is None:
            mine = holder == np.arange(self.m)[:, None]
        else:
            mine = w.task[:, None] == np.arange(self.n)[None, :]
        tasks[6] = mine
        tasks[7] = (holder >= 0) & ~mine
        tasks[8] = board.inspected
        return tasks

    def _mates(self) -> np.ndarray:
        """(mate features, m, m - 1) float32."""
        w = self.world
        m = self.m
        flat = self._mate_cells
        known_t = w.radio.known_time.reshape(-1)[flat]
        known = np.isfinite(known_t)
        pose = w.radio.known_pose.reshape(m * m, -1)[flat]
        mates = np.empty((len(MATE_FEATURES), m, m - 1), dtype=np.float32)
        mates[0] = (pose[..., 0] - w.gps[:, None, 0]) * known
        mates[1] = (pose[..., 1] - w.gps[:, None, 1]) * known
        mates[2] = (w.time - np.where(known, known_t, w.time))
        mates[3] = known
        return mates
