"""Infrared range sensors, front bumpers and GPS, vectorised over robots.

IR beams are pymunk segment queries; robots with nothing within beam reach are skipped by a
numpy distance test first (their beams would read the full range anyway), which keeps the
number of queries small in open floor. Bumpers come from pymunk's contact list, read in one
batch call.
"""

from __future__ import annotations

import numpy as np
import pymunk
from pymunk import batch

from ..config import RobotConfig, SensorConfig
from . import fmath
from .arena import Arena

_ARB = (batch.ArbiterFields.BODY_A_ID | batch.ArbiterFields.BODY_B_ID
        | batch.ArbiterFields.CONTACT_COUNT | batch.ArbiterFields.POINT_A_1
        | batch.ArbiterFields.POINT_B_1 | batch.ArbiterFields.POINT_A_2
        | batch.ArbiterFields.POINT_B_2)


def edge_offsets(angles: np.ndarray, half_length: float, half_width: float) -> np.ndarray:
    """Where each beam leaves the footprint (k x 2, body frame, m): along the beam direction
    from the centre to the rectangle's edge."""
    c, s = fmath.cos(angles), fmath.sin(angles)
    with np.errstate(divide="ignore"):
        tx = np.where(np.abs(c) > 1e-12, half_length / np.abs(c), np.inf)
        ty = np.where(np.abs(s) > 1e-12, half_width / np.abs(s), np.inf)
    t = np.minimum(tx, ty) + 1e-3
    return np.stack([c * t, s * t], axis=1)


class InfraredArray:
    """``k`` IR range sensors per robot (angles and range from :class:`SensorConfig`)."""

    def __init__(self, cfg: SensorConfig, robot: RobotConfig, arena: Arena) -> None:
        self.cfg = cfg
        self.angles = np.asarray(cfg.ir_angles, dtype=float)
        self.k = len(self.angles)
        self.offsets = edge_offsets(self.angles, robot.length / 2, robot.width / 2)
        self.range = cfg.ir_range
        self.arena = arena
        self.space = arena.space
        self.filter = pymunk.ShapeFilter()
        self.reach = cfg.ir_range + float(np.hypot(*self.offsets.T).max())
        self.robot_radius = robot.radius
        self.obstacle_xy = np.array([[o.x, o.y] for o in arena.cfg.obstacles]).reshape(-1, 2)
        self.obstacle_r = np.array([np.hypot(o.width, o.height) / 2
                                    for o in arena.cfg.obstacles])
        self.queries = 0

    def beams(self, pos: np.ndarray, angle: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """World start and end points of every beam: two (m, k, 2) arrays (m)."""
        sx, sy, ex, ey = self._beam_xy(pos, angle)
        return np.stack([sx, sy], -1), np.stack([ex, ey], -1)

    def _beam_xy(self, pos: np.ndarray, angle: np.ndarray
                 ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        c, s = fmath.cos(angle)[:, None], fmath.sin(angle)[:, None]
        ox, oy = self.offsets[:, 0], self.offsets[:, 1]
        sx = pos[:, 0:1] + c * ox - s * oy
        sy = pos[:, 1:2] + s * ox + c * oy
        a = angle[:, None] + self.angles
        return sx, sy, sx + self.range * fmath.cos(a), sy + self.range * fmath.sin(a)

    def candidates(self, pos: np.ndarray, angle: np.ndarray, solid: np.ndarray | None = None
                   ) -> tuple[np.ndarray, tuple[np.ndarray, ...]]:
        """Which beams can hit something: (m, k) bool, with the beams' start and end
        coordinates (sx, sy, ex, ey), each (m, k).

        A beam can hit a wall only when its end lies outside the floor, a robot or an obstacle
        only when the beam passes within its bounding circle. Beams that can hit nothing read
        the full range without a query: the test is exact, not an approximation.
        """
        sx, sy, ex, ey = xy = self._beam_xy(pos, angle)
        hw, hh = self.arena.half_width - 1e-9, self.arena.half_height - 1e-9
        cand = (np.abs(ex) >= hw) | (np.abs(ey) >= hh)
        m = len(pos)
        if m > 1:
            px, py = pos[:, 0], pos[:, 1]
            d2 = (px[:, None] - px) ** 2 + (py[:, None] - py) ** 2
            d2.flat[:: m + 1] = np.inf
            if solid is not None:
                d2[:, ~solid] = np.inf
            i, j = np.nonzero(d2 < (self.reach + self.robot_radius) ** 2)
            if len(i):
                hit = _passes_within(sx[i], sy[i], ex[i], ey[i], px[j, None], py[j, None],
                                     self.robot_radius)
                first = np.flatnonzero(np.concatenate(([True], i[1:] != i[:-1])))
                cand[i[first]] |= np.logical_or.reduceat(hit, first, axis=0)
        for (cx, cy), radius in zip(self.obstacle_xy.tolist(), self.obstacle_r.tolist()):
            cand |= _passes_within(sx, sy, ex, ey, cx, cy, radius)
        return cand, xy

    def read(self, pos: np.ndarray, angle: np.ndarray, rng: np.random.Generator | None,
             solid: np.ndarray | None = None) -> np.ndarray:
        """Range readings (m, k) in metres, ``ir_range`` when the beam hits nothing.
        ``solid`` (m,) marks the robots still on the floor (default: all)."""
        out = np.full((len(pos), self.k), self.range)
        cand, (sx, sy, ex, ey) = self.candidates(pos, angle, solid)
        rows, beams = np.nonzero(cand)
        if len(rows):
            query = self.space.segment_query_first
            filt = self.filter
            for n, (ax, ay, bx, by) in enumerate(zip(
                    sx[rows, beams].tolist(), sy[rows, beams].tolist(),
                    ex[rows, beams].tolist(), ey[rows, beams].tolist())):
                hit = query((ax, ay), (bx, by), 0.0, filt)
                if hit is not None:
                    out[rows[n], beams[n]] = hit.alpha * self.range
            self.queries += len(rows)
        if self.cfg.ir_noise > 0 and rng is not None:
            out = np.clip(out + rng.normal(0.0, self.cfg.ir_noise, out.shape), 0.0, self.range)
        return out


def _passes_within(sx: np.ndarray, sy: np.ndarray, ex: np.ndarray, ey: np.ndarray,
                   cx: np.ndarray | float, cy: np.ndarray | float, radius: float
                   ) -> np.ndarray:
    """Bool array: the beam segments (s -> e) pass within ``radius`` of ``(cx, cy)``."""
    dx, dy = ex - sx, ey - sy
    rx, ry = cx - sx, cy - sy
    t = np.minimum(np.maximum((rx * dx + ry * dy) / np.maximum(dx * dx + dy * dy, 1e-12),
                              0.0), 1.0)
    gx, gy = rx - t * dx, ry - t * dy
    return gx * gx + gy * gy <= radius * radius + 1e-9


class Bumpers:
    """Two front bumper switches per robot (left and right halves of the front face).

    :meth:`read` also records ``touching``, the pairs of robots in contact anywhere on their
    bodies (a parked robot's drive feels the push), used to make idle robots give way.
    """

    def __init__(self, robot: RobotConfig, space: pymunk.Space, bodies: list[pymunk.Body]
                 ) -> None:
        self.space = space
        self.half_length = robot.length / 2
        self.tolerance = 0.02
        self.robot_of_body = {b.id: i for i, b in enumerate(bodies)}
        self._buf = batch.Buffer()
        self._layout = batch.get_arbiter_layout(_ARB)
        self.touching: list[tuple[int, int]] = []

    def read(self, pos: np.ndarray, angle: np.ndarray) -> np.ndarray:
        """(m, 2) bool: (left, right) bumper pressed."""
        m = len(pos)
        out = np.zeros((m, 2), dtype=bool)
        self.touching = []
        buf = self._buf
        buf.clear()
        batch.get_space_arbiters(self.space, _ARB, buf)
        ints = np.frombuffer(buf.int_buf(), dtype=np.uintp)
        lay = self._layout
        if len(ints) == 0:
            return out
        ints = ints.reshape(-1, lay.int_stride)
        floats = np.frombuffer(buf.float_buf()).reshape(-1, lay.float_stride)
        F = batch.ArbiterFields
        ia, ib, ic = lay[F.BODY_A_ID][0], lay[F.BODY_B_ID][0], lay[F.CONTACT_COUNT][0]
        points = ((lay[F.POINT_A_1][0], lay[F.POINT_B_1][0]),
                  (lay[F.POINT_A_2][0], lay[F.POINT_B_2][0]))
        lookup = self.robot_of_body
        for row in np.flatnonzero(ints[:, ic] > 0).tolist():
            count = min(int(ints[row, ic]), 2)
            ra, rb = lookup.get(int(ints[row, ia])), lookup.get(int(ints[row, ib]))
            if ra is not None and rb is not None:
                self.touching.append((ra, rb))
            for side, id_col in ((0, ia), (1, ib)):
                robot = lookup.get(int(ints[row, id_col]))
                if robot is None:
                    continue
                c, s = fmath.cos(angle[robot]), fmath.sin(angle[robot])
                for k in range(count):
                    col = points[k][side]
                    dx, dy = floats[row, col:col + 2] - pos[robot]
                    lx, ly = c * dx + s * dy, -s * dx + c * dy
                    if lx >= self.half_length - self.tolerance:
                        out[robot, 0 if ly >= 0 else 1] = True
        return out


class Gps:
    """Pose with optional Gaussian noise (m on x, y; rad on heading)."""

    def __init__(self, cfg: SensorConfig) -> None:
        self.cfg = cfg

    def read(self, pos: np.ndarray, angle: np.ndarray, rng: np.random.Generator
             ) -> np.ndarray:
        """(m, 3) poses ``(x, y, heading)``."""
        out = np.column_stack([pos, angle])
        if self.cfg.gps_noise > 0:
            out[:, :2] += rng.normal(0.0, self.cfg.gps_noise, (len(pos), 2))
        if self.cfg.gps_heading_noise > 0:
            out[:, 2] += rng.normal(0.0, self.cfg.gps_heading_noise, len(pos))
        return out
