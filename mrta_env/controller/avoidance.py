"""Braitenberg obstacle avoidance on the IR readings, with a bumper back-off reflex."""

from __future__ import annotations

import numpy as np

from ..config import ControllerConfig
from ..dynamics import SkidSteer
from .base import Proposal


class BraitenbergAvoidance:
    """Overrides goal seeking when an IR beam sees something nearer than ``avoid_distance``
    (m) and nearer than the goal, or a bumper closes.

    Each beam's activation is ``1 - reading / avoid_distance`` (0 when clear). Crossed
    connections turn the robot away from the stronger side (turn rate ``avoid_gain`` times the
    activation difference times the top spin rate) and slow it with the strongest front
    activation. When both front sides fire about equally (a wall straight ahead) the robot
    turns right, so that the reaction is deterministic. A closed bumper starts a back-off:
    reverse at half speed for ``bump_backoff`` (s) while turning the front away from the
    bumped side, unless a rear beam sees something close.
    """

    def __init__(self, cfg: ControllerConfig, drive: SkidSteer, ir_angles: np.ndarray) -> None:
        self.cfg = cfg
        self.drive = drive
        angles = np.asarray(ir_angles, dtype=float)
        self.front = np.cos(angles) > 1e-9
        self.rear = np.cos(angles) < -1e-9
        self.left = np.sin(angles) > 1e-9
        self.right = np.sin(angles) < -1e-9
        self.backoff = np.zeros(0)
        self.backoff_sign = np.zeros(0)

    def reset(self, m: int) -> None:
        self.backoff = np.zeros(m)
        self.backoff_sign = np.zeros(m)

    def _side(self, act: np.ndarray, mask: np.ndarray) -> np.ndarray:
        if not mask.any():
            return np.zeros(len(act))
        return act[:, mask].max(axis=1)

    def propose(self, ir: np.ndarray, bumpers: np.ndarray, goal_dist: np.ndarray,
                moving: np.ndarray, dt: float) -> Proposal:
        """``ir`` (m, k) readings (m), ``bumpers`` (m, 2) bool, ``goal_dist`` (m,) m (inf for
        none), ``moving`` (m,) bool robots that have somewhere to go; ``dt`` (s) since the last
        call, for the back-off timers."""
        cfg = self.cfg
        top = self.drive.cfg.max_wheel_speed
        spin = self.drive.cfg.max_angular_speed
        relevant = ir < goal_dist[:, None]
        act = np.where(relevant, np.clip(1.0 - ir / cfg.avoid_distance, 0.0, 1.0), 0.0)
        fl = self._side(act, self.front & self.left)
        fr = self._side(act, self.front & self.right)
        rear = self._side(act, self.rear)
        strongest = np.maximum(fl, fr)
        w = -cfg.avoid_gain * (fl - fr) * spin
        tie = (np.abs(fl - fr) < 0.1) & (strongest > 0)
        w = np.where(tie, -cfg.avoid_gain * strongest * spin * 0.5, w)
        v = top * (1.0 - strongest)
        ir_active = moving & (strongest > 0)

        self.backoff = np.maximum(self.backoff - dt, 0.0)
        bumped = moving & bumpers.any(axis=1)
        self.backoff = np.where(bumped, cfg.bump_backoff, self.backoff)
        # left bumper -> turn clockwise (front swings right), right bumper -> counter-clockwise
        sign = np.where(bumpers[:, 0] & ~bumpers[:, 1], -1.0,
                        np.where(bumpers[:, 1] & ~bumpers[:, 0], 1.0, -1.0))
        self.backoff_sign = np.where(bumped, sign, self.backoff_sign)
        backing = moving & (self.backoff > 1e-9)
        v = np.where(backing, np.where(rear > 0.5, 0.0, -0.5 * top), v)
        w = np.where(backing, self.backoff_sign * 0.5 * spin, w)

        left, right = self.drive.limit_wheels(*self.drive.twist_to_wheels(v, w))
        return Proposal(left, right, ir_active | backing)
