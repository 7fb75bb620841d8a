"""The bumper reflex: back off after a contact on the front bumpers."""

from __future__ import annotations

import numpy as np

from ..config import ControllerConfig
from ..dynamics import SkidSteer
from .base import Proposal


class BumperReflex:
    """The top layer: a closed front bumper means contact now, which no prediction can
    undo. The robot reverses at half speed for ``bump_backoff`` (s) while turning its front
    away from the bumped side (left bumper or both: clockwise; right bumper: counter-
    clockwise); it does not reverse while a rear IR beam sees something nearer than half the
    avoidance distance, and only turns."""

    def __init__(self, cfg: ControllerConfig, drive: SkidSteer, ir_angles: np.ndarray) -> None:
        self.cfg = cfg
        self.drive = drive
        self._rear = np.flatnonzero(np.cos(np.asarray(ir_angles, dtype=float)) < -1e-9)
        self.reset(0)

    def reset(self, m: int) -> None:
        self.left_s = np.zeros(m)  # back-off time left (s)
        self.sign = np.zeros(m)

    def propose(self, bumpers: np.ndarray, ir: np.ndarray, moving: np.ndarray,
                dt: float) -> Proposal:
        """``bumpers`` (m, 2) bool (left, right), ``ir`` (m, k) m, ``moving`` (m,) bool robots
        that have somewhere to go, ``dt`` (s) since the last call."""
        self.left_s -= dt
        bumped = (bumpers[:, 0] | bumpers[:, 1]) & moving
        if bumped.any():
            self.left_s = np.where(bumped, self.cfg.bump_backoff, self.left_s)
            sign = np.where(bumpers[:, 1] & ~bumpers[:, 0], 1.0, -1.0)
            self.sign = np.where(bumped, sign, self.sign)
        backing = moving & (self.left_s > 1e-9)
        if not backing.any():
            return Proposal.idle(len(bumpers))
        top = self.drive.cfg.max_wheel_speed
        spin = self.drive.cfg.max_angular_speed
        rear_close = (ir[:, self._rear] < 0.5 * self.cfg.avoid_distance).any(axis=1) \
            if len(self._rear) else np.zeros(len(ir), dtype=bool)
        v = np.where(rear_close, 0.0, -0.5 * top)
        left, right = self.drive.limit_wheels(*self.drive.twist_to_wheels(v, self.sign * 0.5
                                                                            * spin))
        return Proposal(left, right, backing)
