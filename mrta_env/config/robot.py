"""The robot sections: the Corobot's body and drive, and its sensors (SI units).

The thesis (Lenagh 2013) gives no robot dimensions, speeds or sensor angles; the defaults
are our documented choices for a Coroware Corobot-sized robot and can all be changed."""

from __future__ import annotations

import math
from dataclasses import dataclass

from .checks import check, finite, non_negative, positive


@dataclass(frozen=True)
class RobotConfig:
    """A Coroware Corobot: a four-wheeled skid-steer robot (our defaults; the thesis gives none).

    Footprint ``length`` x ``width`` (m, length along the heading), ``mass`` (kg). The wheels
    on each side turn together; ``max_wheel_speed`` (m/s at the rim) caps each side, so the top
    forward speed equals it. ``track_width`` (m) is the lateral wheel spacing; skid steering
    turns slower than an ideal differential drive, modelled by the instantaneous-centre-of-
    rotation factor ``icr_factor`` >= 1 (effective track = ``icr_factor * track_width``).
    Traction is friction limited: longitudinal acceleration at most ``max_acceleration`` (m/s^2),
    sideways slip braked at up to ``lateral_friction * g``, yaw acceleration at most
    ``max_angular_acceleration`` (rad/s^2).

    Energy (the thesis's "estimated battery life"): electrical power
    ``base_power + (rolling_resistance*m*g*|v| + turn_resistance*m*g*|w|*track_width/2
    + max(0, m*a*v)) / drive_efficiency`` (W), drawn from ``battery_capacity`` (Wh).

    Checked ranges (per episode, by :mod:`mrta_env.config.physics`): ``lateral_friction > 0``
    (the drive pushes with at most ``lateral_friction * m * g``); ``max_wheel_speed`` times
    ``physics_dt`` at most half of ``min(wall_thickness, width)`` (no passing through walls);
    ``physics_dt`` at most a tenth of ``min(max_wheel_speed / max_acceleration,
    1 / max_angular_speed)``; ``max_wheel_speed * control_period`` at most twice the
    inspection radius. A warning when ``lateral_friction * g < max_acceleration``.
    """

    length: float = 0.40
    width: float = 0.30
    mass: float = 5.0
    track_width: float = 0.26
    max_wheel_speed: float = 0.5
    icr_factor: float = 1.5
    max_acceleration: float = 1.0
    max_angular_acceleration: float = 8.0
    lateral_friction: float = 0.7
    surface_friction: float = 0.5
    elasticity: float = 0.0
    base_power: float = 4.0
    rolling_resistance: float = 0.05
    turn_resistance: float = 0.25
    drive_efficiency: float = 0.6
    battery_capacity: float = 40.0

    def __post_init__(self) -> None:
        for name in (
            "length", "width", "mass", "track_width", "max_wheel_speed", "max_acceleration",
            "max_angular_acceleration", "battery_capacity", "drive_efficiency",
        ):
            positive(f"robot.{name}", getattr(self, name))
        for name in ("lateral_friction", "surface_friction", "elasticity", "base_power",
                     "rolling_resistance", "turn_resistance"):
            non_negative(f"robot.{name}", getattr(self, name))
        finite("robot.icr_factor", self.icr_factor)
        check(self.icr_factor >= 1.0, f"robot.icr_factor must be >= 1, got {self.icr_factor}")
        check(self.drive_efficiency <= 1.0, "robot.drive_efficiency must be <= 1")
        check(self.elasticity <= 1.0, "robot.elasticity must be <= 1")
        check(self.track_width <= self.width, "robot.track_width must not exceed robot.width")

    @property
    def max_angular_speed(self) -> float:
        """Top spin rate in place (rad/s): both sides at full speed in opposite directions."""
        return 2.0 * self.max_wheel_speed / (self.icr_factor * self.track_width)

    @property
    def radius(self) -> float:
        """Radius of the circle around the footprint (m)."""
        return math.hypot(self.length, self.width) / 2


@dataclass(frozen=True)
class SensorConfig:
    """Infrared range sensors, front bumpers and GPS.

    ``ir_angles`` are the beam directions (rad, counter-clockwise from the heading). The thesis
    puts four sensors "one on each side of the sagittal plane, oriented sixty degrees from the
    front"; our default reads that as the four corners of the footprint with beams at +60 deg
    (front left), -60 deg (front right), +120 deg (rear left) and -120 deg (rear right). Each beam
    starts at the footprint's edge and reads up to ``ir_range`` (m) with optional Gaussian noise
    ``ir_noise`` (m, standard deviation, readings clipped to [0, ir_range]). The two front
    bumpers (left and right halves of the front face) close on contact. GPS reports the pose
    with Gaussian noise ``gps_noise`` (m) and ``gps_heading_noise`` (rad).
    """

    ir_angles: tuple[float, ...] = (math.pi / 3, -math.pi / 3, 2 * math.pi / 3, -2 * math.pi / 3)
    ir_range: float = 1.5
    ir_noise: float = 0.0
    gps_noise: float = 0.0
    gps_heading_noise: float = 0.0

    def __post_init__(self) -> None:
        check(len(self.ir_angles) >= 1, "sensors.ir_angles needs at least one sensor")
        for a in self.ir_angles:
            finite("sensors.ir_angles entry", a)
        positive("sensors.ir_range", self.ir_range)
        non_negative("sensors.ir_noise", self.ir_noise)
        non_negative("sensors.gps_noise", self.gps_noise)
        non_negative("sensors.gps_heading_noise", self.gps_heading_noise)
