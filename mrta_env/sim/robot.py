"""The Corobot team: pymunk bodies, their drive joints and batched state access.

Each robot is one dynamic box body (``RobotConfig.length`` x ``width``) driven through a
kinematic ground body, a pivot joint and a gear joint (see ``mrta_env.dynamics``). State is
read with ``pymunk.batch`` (positions, headings, velocities and yaw rates of all bodies in
one call) and the ground bodies are written back the same way.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import pymunk
from pymunk import batch

from ..config import RobotConfig
from .arena import ROBOT, Arena
from .dynamics import SkidSteer, icr_setpoints

GHOST = pymunk.ShapeFilter(categories=0, mask=0)
_FIELDS = (batch.BodyFields.POSITION | batch.BodyFields.ANGLE | batch.BodyFields.VELOCITY
           | batch.BodyFields.ANGULAR_VELOCITY)


class Team:
    """``m`` Corobots in an arena.

    After :meth:`read`, ``pos`` (m, 2) m, ``angle`` (m,) rad, ``vel`` (m, 2) m/s and ``omega``
    (m,) rad/s hold the current state, in robot index order. :meth:`command` sets the twist
    every robot follows until the next command.
    """

    def __init__(self, arena: Arena, cfg: RobotConfig,
                 poses: Sequence[tuple[float, float, float]]) -> None:
        self.cfg = cfg
        self.space = arena.space
        self.m = len(poses)
        drive = SkidSteer(cfg)
        self.bodies: list[pymunk.Body] = []
        self.grounds: list[pymunk.Body] = []
        self.pivots: list[pymunk.PivotJoint] = []
        self.shapes: list[pymunk.Shape] = []
        self.index_of_shape: dict[pymunk.Shape, int] = {}
        hl, hw = cfg.length / 2, cfg.width / 2
        moment = pymunk.moment_for_box(cfg.mass, (cfg.length, cfg.width))
        for i, (x, y, heading) in enumerate(poses):
            body = pymunk.Body(cfg.mass, moment)
            body.position = (float(x), float(y))
            body.angle = float(heading)
            shape = pymunk.Poly(body, [(-hl, -hw), (hl, -hw), (hl, hw), (-hl, hw)])
            shape.friction = cfg.surface_friction
            shape.elasticity = cfg.elasticity
            shape.collision_type = ROBOT
            self.space.add(body, shape)
            self.bodies.append(body)
            self.shapes.append(shape)
            self.index_of_shape[shape] = i
        for body in self.bodies:
            ground = pymunk.Body(body_type=pymunk.Body.KINEMATIC)
            ground.position = body.position
            ground.angle = body.angle
            pivot = pymunk.PivotJoint(ground, body, (0.0, 0.0), (0.0, 0.0))
            pivot.max_bias = 0.0
            pivot.max_force = drive.max_force
            gear = pymunk.GearJoint(ground, body, 0.0, 1.0)
            gear.max_bias = 0.0
            gear.max_force = drive.max_torque
            self.space.add(ground, pivot, gear)
            self.grounds.append(ground)
            self.pivots.append(pivot)
        self._anchor = np.zeros((self.m, 2))
        self.solid = np.ones(self.m, dtype=bool)
        self._buf = batch.Buffer()
        layout = batch.get_body_layout(_FIELDS)
        self._stride = layout.float_stride
        self._a = layout[batch.BodyFields.ANGLE][0]
        self._p = layout[batch.BodyFields.POSITION][0]
        self._v = layout[batch.BodyFields.VELOCITY][0]
        self._w = layout[batch.BodyFields.ANGULAR_VELOCITY][0]
        self._map_rows()
        self.pos = np.zeros((self.m, 2))
        self.angle = np.zeros(self.m)
        self.vel = np.zeros((self.m, 2))
        self.omega = np.zeros(self.m)
        self.read()

    def lift(self, i: int) -> None:
        """Take robot ``i`` off the floor: it no longer collides or blocks IR beams."""
        self.shapes[i].filter = GHOST
        self.solid[i] = False

    def _map_rows(self) -> None:
        """Find each robot's and ground body's row in pymunk's native body order."""
        ids = batch.Buffer()
        batch.get_space_bodies(self.space, batch.BodyFields.BODY_ID, ids)
        native = np.frombuffer(ids.int_buf(), dtype=np.uintp).copy()
        self.n_rows = len(native)
        row_of = {int(bid): r for r, bid in enumerate(native)}
        self.rows = np.array([row_of[b.id] for b in self.bodies], dtype=np.intp)
        self.ground_rows = np.array([row_of[b.id] for b in self.grounds], dtype=np.intp)
        self._robot_index = _as_slice(self.rows)
        self._ground_index = _as_slice(self.ground_rows)
        self._write = np.zeros((self.n_rows, self._stride))
        self._write_buf = batch.Buffer()
        self._write_buf.set_float_buf(self._write)

    def _fetch(self) -> np.ndarray:
        buf = self._buf
        buf.clear()
        batch.get_space_bodies(self.space, _FIELDS, buf)
        return np.frombuffer(buf.float_buf()).reshape(self.n_rows, self._stride)

    def read(self) -> None:
        """Refresh ``pos``, ``angle``, ``vel``, ``omega`` from pymunk in one batch call."""
        rows = self._fetch()[self._robot_index]
        a, p, v, w = self._a, self._p, self._v, self._w
        self.angle[:] = rows[:, a]
        self.pos[:] = rows[:, p:p + 2]
        self.vel[:] = rows[:, v:v + 2]
        self.omega[:] = rows[:, w]

    def command(self, v: np.ndarray, w: np.ndarray) -> None:
        """Make every robot follow forward speed ``v`` (m/s) and yaw rate ``w`` (rad/s) from
        its current pose (call :meth:`read` first)."""
        out = self._write
        out[:] = self._fetch()
        ground, gvel, anchor = icr_setpoints(self.pos, self.angle, v, w)
        g = self._ground_index
        a, p, vv, ww = self._a, self._p, self._v, self._w
        out[g, p:p + 2] = ground
        out[g, a] = self.angle
        out[g, vv:vv + 2] = gvel
        out[g, ww] = w
        batch.set_space_bodies(self.space, _FIELDS, self._write_buf)
        offset = anchor[:, 1]  # the anchor is (0, -radius): only its y part changes
        changed = np.flatnonzero(offset != self._anchor[:, 1])
        if len(changed):
            pivots = self.pivots
            for i, ay in zip(changed.tolist(), offset[changed].tolist()):
                pivots[i].anchor_a = (0.0, ay)
            self._anchor[changed, 1] = offset[changed]


def _as_slice(rows: np.ndarray) -> slice | np.ndarray:
    """A slice when ``rows`` are consecutive (cheaper to index with), else the array."""
    if len(rows) and np.array_equal(rows, np.arange(rows[0], rows[0] + len(rows))):
        return slice(int(rows[0]), int(rows[0]) + len(rows))
    return rows
