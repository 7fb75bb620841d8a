"""The bumper reflex: back off after a contact on the front bumpers."""

from __future__ import annotations

import numpy as np

from ...config import ControllerConfig
from ..dynamics import SkidSteer
from .perception import Perception, Proposal


class BumperReflex:
    """The top layer: a closed front bumper means contact now, which no prediction can
    undo. The robot reverses at ``bump_reverse_speed`` (fraction of the top speed) for
    ``bump_backoff`` (s) while turning its front away from the bumped side at
    ``bump_turn_rate`` (fraction of the top spin rate; left bumper or both: clockwise; right
    bumper: counter-clockwise); it does not reverse while a rear IR beam sees something nearer
    than ``bump_rear_clearance * avoid_distance`` (m), and only turns."""

    name = "bump"

    def __init__(self, cfg: ControllerConfig, drive: SkidSteer, ir_angles: np.ndarray) -> None:
        self.cfg = cfg
        self.drive = drive
        self._rear = np.flatnonzero(np.cos(np.asarray(ir_angles, dtype=float)) < -1e-9)
        self.reset(0)

    def reset(self, m: int) -> None:
        """Forget every back-off in progress (a new episode of ``m`` robots)."""
        self.left_s = np.zeros(m)  # back-off time left (s)
        self.sign = np.zeros(m)

    def propose(self, p: Perception) -> Proposal:
        """Start a back-off where a driving robot's bumper closed; continue those under way
        (``p.dt`` seconds passed since the last call)."""
        cfg = self.cfg
        bumpers, ir, moving = p.bumpers, p.ir, p.driving
        self.left_s -= p.dt
        bumped = (bumpers[:, 0] | bumpers[:, 1]) & moving
        if bumped.any():
            self.left_s = np.where(bumped, cfg.bump_backoff, self.left_s)
            sign = np.where(bumpers[:, 1] & ~bumpers[:, 0], 1.0, -1.0)
            self.sign = np.where(bumped, sign, self.sign)
        backing = moving & (self.left_s > 1e-9)
        if not backing.any():
            return Proposal.idle(len(bumpers))
        top = self.drive.cfg.max_wheel_speed
        spin = self.drive.cfg.max_angular_speed
        rear_close = (ir[:, self._rear] < cfg.bump_rear_clearance * cfg.avoid_distance).any(
            axis=1) if len(self._rear) else np.zeros(len(ir), dtype=bool)
        v = np.where(rear_close, 0.0, -cfg.bump_reverse_speed * top)
        v, w = self.drive.feasible(v, self.sign * cfg.bump_turn_rate * spin)
        return Proposal(v, w, backing)
