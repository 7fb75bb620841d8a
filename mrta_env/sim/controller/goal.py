"""Goal seeking: drive toward the goal point chosen by the task allocator."""

from __future__ import annotations

import numpy as np

from ...config import ControllerConfig
from .. import fmath
from ..dynamics import SkidSteer
from ..geometry import wrap_angle
from .perception import Perception, Proposal


def goal_speed(cfg: ControllerConfig, top: float, p: Perception
               ) -> tuple[np.ndarray, np.ndarray]:
    """Goal seeking's forward speed (m/s; ``top`` beyond ``slow_radius`` of the goal,
    proportional inside it, times ``cos(error)``, 0 when the goal lies behind) and heading
    error (rad), per robot."""
    pose, goal = p.pose, p.goal
    dx, dy = goal[:, 0] - pose[:, 0], goal[:, 1] - pose[:, 1]
    dist = np.hypot(dx, dy)
    err = wrap_angle(fmath.arctan2(dy, dx) - pose[:, 2])
    v = (top / cfg.slow_radius) * np.minimum(dist, cfg.slow_radius)
    v *= np.maximum(fmath.cos(err), 0.0)
    return v, err


class GoalSeeking:
    """The lowest layer. The wheel differential grows with the heading error (turn rate
    ``heading_gain * error``, rad/s) and the forward speed with the distance (full speed beyond
    ``slow_radius``, proportional inside it) and with ``cos(error)`` (zero when the goal lies
    behind, so the robot turns in place first): a smooth approach onto a direct bearing.
    """

    name = "goal"

    def __init__(self, cfg: ControllerConfig, drive: SkidSteer) -> None:
        self.cfg = cfg
        self.drive = drive

    def propose(self, p: Perception) -> Proposal:
        """Drive every robot that has a goal (``p.driving``) toward ``p.goal``."""
        has_goal = p.driving
        v, err = goal_speed(self.cfg, self.drive.cfg.max_wheel_speed, p)
        v, w = self.drive.feasible(v, self.cfg.heading_gain * err)
        return Proposal(v * has_goal, w * has_goal, has_goal.copy())
