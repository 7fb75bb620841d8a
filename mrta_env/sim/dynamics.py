"""Skid-steer kinematics, command ramps and the friction-limited drive, vectorised over robots.

Kinematics (a four-wheeled skid-steer robot, both wheels of a side at the same speed):
forward speed ``v = (left + right) / 2`` (m/s), yaw rate ``w = (right - left) / B_eff``
(rad/s) with the effective track ``B_eff = icr_factor * track_width`` (m), which models the
wheel scrubbing that makes skid steering turn slower than an ideal differential drive.

Drive: the commanded twist is ramped at the control rate (``max_acceleration``,
``max_angular_acceleration``), then realised in pymunk by a kinematic "ground" body per
robot, placed at the instantaneous centre of rotation (ICR) of the commanded twist and
spinning at the commanded yaw rate. A pivot joint (velocity only, no position correction)
ties a point of the ground body to the robot's centre and a gear joint ties their yaw rates;
their forces are capped by the floor friction ``lateral_friction * m * g``. So between control
updates the robot follows the commanded arc exactly, in C, with no sideways slide, while a
collision can still shove it once the friction limit is exceeded. Straight motion
(``|w| < STRAIGHT_YAW_RATE``, 0.02 rad/s) moves the ground body in a straight line instead
while it still turns at ``w``: over one 0.1 s control period the path then differs from the
arc by at most ``v * w * dt^2 / 2`` (0.05 mm at full speed), and the pivot anchor need not move.
"""

from __future__ import annotations

import numpy as np

from ..config import RobotConfig
from . import fmath

G = 9.81
STRAIGHT_YAW_RATE = 0.02  # rad/s; below this a command is a straight line (see above)


class SkidSteer:
    """Wheel speeds <-> body twist, speed limits and command ramps."""

    def __init__(self, cfg: RobotConfig) -> None:
        self.cfg = cfg
        self.effective_track = cfg.icr_factor * cfg.track_width

    def wheels_to_twist(self, left: np.ndarray, right: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Wheel rim speeds (m/s) -> forward speed (m/s) and yaw rate (rad/s)."""
        return (left + right) * 0.5, (right - left) / self.effective_track

    def twist_to_wheels(self, v: np.ndarray, w: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Forward speed (m/s) and yaw rate (rad/s) -> wheel rim speeds (m/s), unlimited."""
        half = w * self.effective_track * 0.5
        return v - half, v + half

    def limit_wheels(self, left: np.ndarray, right: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Scale each robot's wheel pair into the speed limit, keeping the turning curvature."""
        top = self.cfg.max_wheel_speed
        scale = top / np.maximum(np.maximum(np.abs(left), np.abs(right)), top)
        return left * scale, right * scale

    def feasible(self, v: np.ndarray, w: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The twist ``(v, w)`` (m/s, rad/s) scaled into the wheel speed limit, keeping its
        curvature: the command a controller layer proposes."""
        return self.wheels_to_twist(*self.limit_wheels(*self.twist_to_wheels(v, w)))

    def ramp(self, v_now: np.ndarray, w_now: np.ndarray, v_goal: np.ndarray,
             w_goal: np.ndarray, period: float) -> tuple[np.ndarray, np.ndarray]:
        """Move the commanded twist toward the goal twist by at most one period's worth of
        acceleration (``max_acceleration`` m/s^2, ``max_angular_acceleration`` rad/s^2)."""
        dv = self.cfg.max_acceleration * period
        dw = self.cfg.max_angular_acceleration * period
        v = v_now + np.maximum(np.minimum(v_goal - v_now, dv), -dv)
        w = w_now + np.maximum(np.minimum(w_goal - w_now, dw), -dw)
        return v, w

    @property
    def max_force(self) -> float:
        """Friction limit of the drive (N): ``lateral_friction * m * g``."""
        return self.cfg.lateral_friction * self.cfg.mass * G

    @property
    def max_torque(self) -> float:
        """Yaw torque limit of the drive (N m): the friction force at a quarter length."""
        return self.max_force * self.cfg.length / 4


def icr_setpoints(pos: np.ndarray, angle: np.ndarray, v: np.ndarray, w: np.ndarray
                  ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Where to put each robot's ground body for the twist ``(v, w)``.

    Returns the ground body's position (m, 2) m, its linear velocity (m, 2) m/s and the
    pivot anchor in the ground body's frame (m, 2) m (its angle equals the robot's heading).
    Turning robots: the ground body sits at the ICR ``pos + (v / w) * left_normal`` and does
    not translate; the anchor is the robot's centre. Straight robots: the ground body sits on
    the robot and translates at ``v`` along the heading.
    """
    c, s = fmath.cos(angle), fmath.sin(angle)
    turning = np.abs(w) >= STRAIGHT_YAW_RATE
    straight = ~turning
    radius = v / (w + straight) * turning
    ground = np.empty((len(v), 2))
    ground[:, 0] = pos[:, 0] - radius * s
    ground[:, 1] = pos[:, 1] + radius * c
    vel = np.empty((len(v), 2))
    vs = v * straight
    vel[:, 0] = vs * c
    vel[:, 1] = vs * s
    # robot centre relative to the ICR is (radius * s, -radius * c) in the world, which is
    # (0, -radius) in a frame rotated by the heading
    anchor = np.zeros((len(v), 2))
    anchor[:, 1] = -radius
    return ground, vel, anchor


def arc_length(chord: np.ndarray, dtheta: np.ndarray) -> np.ndarray:
    """Length (m) of a circular arc with the given chord (m) and heading change (rad)."""
    half = np.maximum(np.abs(dtheta) * 0.5, 1e-6)
    return chord * (half / fmath.sin(half))


def electrical_power(cfg: RobotConfig, v: np.ndarray, w: np.ndarray,
                     accel: np.ndarray) -> np.ndarray:
    """Battery power draw (W) at forward speed ``v`` (m/s), yaw rate ``w`` (rad/s) and forward
    acceleration ``accel`` (m/s^2); see :class:`mrta_env.config.RobotConfig`."""
    weight = cfg.mass * G
    mech = (cfg.rolling_resistance * weight * np.abs(v)
            + cfg.turn_resistance * weight * np.abs(w) * cfg.track_width * 0.5
            + np.maximum(0.0, cfg.mass * accel * v))
    return cfg.base_power + mech / cfg.drive_efficiency
