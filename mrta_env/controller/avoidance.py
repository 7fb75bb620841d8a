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
        front, rear = np.cos(angles) > 1e-9, np.cos(angles) < -1e-9
        left, right = np.sin(angles) > 1e-9, np.sin(angles) < -1e-9
        self._front_left = np.flatnonzero(front & left)
        self._front_right = np.flatnonzero(front & right)
        self._rear = np.flatnonzero(rear)
        self.backoff = np.zeros(0)
        self.backoff_sign = np.zeros(0)

    def reset(self, m: int) -> None:
        self.backoff = np.zeros(m)
        self.backoff_sign = np.zeros(m)

    def _side(self, act: np.ndarray, columns: np.ndarray) -> np.ndarray:
        if len(columns) == 0:
            return np.zeros(len(act))
        if len(columns) == 1:
            return act[:, columns[0]]
        return act[:, columns].max(axis=1)

    def propose(self, ir: np.ndarray, bumpers: np.ndarray, goal_dist: np.ndarray,
                moving: np.ndarray, dt: float) -> Proposal:
        """``ir`` (m, k) readings (m), ``bumpers`` (m, 2) bool, ``goal_dist`` (m,) m (inf for
        none), ``moving`` (m,) bool robots that have somewhere to go; ``dt`` (s) since the last
        call, for the back-off timers."""
        cfg = self.cfg
        self.backoff -= dt
        bumped = bumpers[:, 0] | bumpers[:, 1]
        bumped &= moving
        close = ir < np.minimum(goal_dist, cfg.avoid_distance)[:, None]
        if not (bumped.any() or (self.backoff > 1e-9).any() or close.any()):
            return Proposal.idle(len(ir))
        top = self.drive.cfg.max_wheel_speed
        spin = self.drive.cfg.max_angular_speed
        act = (1.0 - ir * (1.0 / cfg.avoid_distance)) * close
        fl = self._side(act, self._front_left)
        fr = self._side(act, self._front_right)
        strongest = np.maximum(fl, fr)
        diff = fl - fr
        # a near-tie (wall straight ahead) turns right, deterministically
        tie = np.abs(diff) < 0.1
        w = (-cfg.avoid_gain * spin) * (diff + tie * (0.5 * strongest - diff))
        v = top * (1.0 - strongest)
        active = moving & (strongest > 0)
        if bumped.any() or (self.backoff > 1e-9).any():
            v, w, backing = self._backoff(v, w, bumpers, bumped, moving, act)
            active |= backing
        left, right = self.drive.limit_wheels(*self.drive.twist_to_wheels(v, w))
        return Proposal(left, right, active)

    def _backoff(self, v: np.ndarray, w: np.ndarray, bumpers: np.ndarray, bumped: np.ndarray,
                 moving: np.ndarray, act: np.ndarray
                 ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Reverse, turning the front away from the bumped side (left bumper: clockwise)."""
        cfg = self.cfg
        top = self.drive.cfg.max_wheel_speed
        spin = self.drive.cfg.max_angular_speed
        self.backoff = np.where(bumped, cfg.bump_backoff, self.backoff)
        sign = np.where(bumpers[:, 1] & ~bumpers[:, 0], 1.0, -1.0)
        self.backoff_sign = np.where(bumped, sign, self.backoff_sign)
        backing = moving & (self.backoff > 1e-9)
        rear_blocked = self._side(act, self._rear) > 0.5
        v = np.where(backing, np.where(rear_blocked, 0.0, -0.5 * top), v)
        w = np.where(backing, self.backoff_sign * 0.5 * spin, w)
        return v, w, backing
