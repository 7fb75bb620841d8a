"""The bumper reflex: back off after a contact on the front bumpers."""

from __future__ import annotations

import numpy as np

from ...config import ControllerConfig
from .. import fmath
from ..dynamics import SkidSteer
from .perception import Perception, Proposal


class BumperReflex:
    """The top layer: a closed front bumper means contact now, which no prediction can
    undo. The robot reverses at ``bump_reverse_speed`` (fraction of the top speed) for
    ``bump_backoff`` (s) while turning its front away from the bumped side at
    ``bump_turn_rate`` (fraction of the top spin rate; left bumper or both: clockwise; right
    bumper: counter-clockwise); it does not reverse while a rear IR beam sees something nearer
    than ``bump_rear_clearance * avoid_distance`` (m), and only turns. With ``bump_flip``
    (the default) a contact that lasts through a whole back-off flips the turn's direction,
    and again after every further ``bump_backoff`` seconds of contact: a robot whose bumped
    corner is against a wall cannot turn away from it (the turn presses the corner into the
    wall), and with a teammate right behind it it may not reverse either; the other way is
    free. Without it (the rule of earlier versions) such a robot stood still for good:
    measured, a holder pinned between the north wall and a parked teammate from 96 s to
    ``max_time`` in a 15-robot auction episode."""

    name = "bump"

    def __init__(self, cfg: ControllerConfig, drive: SkidSteer, ir_angles: np.ndarray) -> None:
        self.cfg = cfg
        self.drive = drive
        self._rear = np.flatnonzero(fmath.cos(np.asarray(ir_angles, dtype=float)) < -1e-9)
        self.reset(0)

    def reset(self, m: int) -> None:
        """Forget every back-off in progress (a new episode of ``m`` robots)."""
        self.left_s = np.zeros(m)  # back-off time left (s)
        self.sign = np.zeros(m)
        self.contact_s = np.zeros(m)  # how long the bumper has been closed without a break (s)

    def propose(self, p: Perception) -> Proposal:
        """Start a back-off where a driving robot's bumper closed; continue those under way
        (``p.dt`` seconds passed since the last call)."""
        cfg = self.cfg
        bumpers, ir, moving = p.bumpers, p.ir, p.driving
        self.left_s -= p.dt
        bumped = (bumpers[:, 0] | bumpers[:, 1]) & moving
        self.contact_s = np.where(bumped, self.contact_s + p.dt, 0.0)
        if bumped.any():
            self.left_s = np.where(bumped, cfg.bump_backoff, self.left_s)
            sign = np.where(bumpers[:, 1] & ~bumpers[:, 0], 1.0, -1.0)
            if cfg.bump_flip:  # odd back-off periods of one contact turn the other way
                odd = np.floor((self.contact_s - p.dt) / cfg.bump_backoff + 1e-9) % 2 == 1
                sign = np.where(odd, -sign, sign)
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
