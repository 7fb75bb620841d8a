"""The sections of the configuration: frozen dataclasses that validate themselves.

SI units: metres, seconds, radians, kilograms. The thesis (Lenagh 2013) gives no robot
dimensions, speeds or sensor angles; the defaults are our documented choices for a Coroware
Corobot-sized robot and can all be changed. Nothing here reads files or touches pymunk.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass


class ConfigError(ValueError):
    """A configuration value or key is invalid; the message names it."""


def _check(cond: bool, msg: str) -> None:
    if not cond:
        raise ConfigError(msg)


def _finite(name: str, value: float) -> None:
    _check(
        isinstance(value, (int, float)) and not isinstance(value, bool) and math.isfinite(value),
        f"{name} must be a finite number, got {value!r}",
    )


def _positive(name: str, value: float) -> None:
    _finite(name, value)
    _check(value > 0, f"{name} must be > 0, got {value!r}")


def _non_negative(name: str, value: float) -> None:
    _finite(name, value)
    _check(value >= 0, f"{name} must be >= 0, got {value!r}")


def _probability(name: str, value: float) -> None:
    _finite(name, value)
    _check(0.0 <= value < 1.0, f"{name} must lie in [0, 1), got {value!r}")


@dataclass(frozen=True)
class Obstacle:
    """A static rectangular obstacle: centre ``(x, y)`` (m), size ``width`` x ``height`` (m),
    rotated by ``angle`` (rad)."""

    x: float
    y: float
    width: float
    height: float
    angle: float = 0.0

    def __post_init__(self) -> None:
        for name in ("x", "y", "angle"):
            _finite(f"obstacle.{name}", getattr(self, name))
        _positive("obstacle.width", self.width)
        _positive("obstacle.height", self.height)


@dataclass(frozen=True)
class ArenaConfig:
    """The walled arena, centred on the origin (x east, y north).

    ``width`` x ``height`` is the free floor inside the walls (thesis: 20 x 20 m).
    """

    width: float = 20.0
    height: float = 20.0
    wall_thickness: float = 0.1
    obstacles: tuple[Obstacle, ...] = ()

    def __post_init__(self) -> None:
        _positive("arena.width", self.width)
        _positive("arena.height", self.height)
        _positive("arena.wall_thickness", self.wall_thickness)
        for ob in self.obstacles:
            _check(isinstance(ob, Obstacle),
                   f"arena.obstacles entries must be Obstacle, got {ob!r}")
            reach = math.hypot(ob.width, ob.height) / 2
            _check(
                abs(ob.x) + reach <= self.width / 2 and abs(ob.y) + reach <= self.height / 2,
                f"obstacle at ({ob.x}, {ob.y}) does not fit inside the arena",
            )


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
            _positive(f"robot.{name}", getattr(self, name))
        for name in ("lateral_friction", "surface_friction", "elasticity", "base_power",
                     "rolling_resistance", "turn_resistance"):
            _non_negative(f"robot.{name}", getattr(self, name))
        _finite("robot.icr_factor", self.icr_factor)
        _check(self.icr_factor >= 1.0, f"robot.icr_factor must be >= 1, got {self.icr_factor}")
        _check(self.drive_efficiency <= 1.0, "robot.drive_efficiency must be <= 1")
        _check(self.elasticity <= 1.0, "robot.elasticity must be <= 1")
        _check(self.track_width <= self.width, "robot.track_width must not exceed robot.width")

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
        _check(len(self.ir_angles) >= 1, "sensors.ir_angles needs at least one sensor")
        for a in self.ir_angles:
            _finite("sensors.ir_angles entry", a)
        _positive("sensors.ir_range", self.ir_range)
        _non_negative("sensors.ir_noise", self.ir_noise)
        _non_negative("sensors.gps_noise", self.gps_noise)
        _non_negative("sensors.gps_heading_noise", self.gps_heading_noise)


@dataclass(frozen=True)
class RadioConfig:
    """The broadcast channel. Every robot broadcasts its pose every ``pose_period`` (s); each
    copy of any message is lost independently with probability ``loss`` and delivered after
    ``latency`` (s)."""

    pose_period: float = 0.5
    loss: float = 0.0
    latency: float = 0.0

    def __post_init__(self) -> None:
        _positive("radio.pose_period", self.pose_period)
        _probability("radio.loss", self.loss)
        _non_negative("radio.latency", self.latency)


@dataclass(frozen=True)
class ControllerConfig:
    """Gains and thresholds of the subsumption controller (thesis 4.1).

    Goal seeking: turn rate ``heading_gain * heading_error`` (1/s), forward speed reduced by
    ``cos(heading_error)`` and within ``slow_radius`` (m) of the goal in proportion to the
    distance. Obstacle avoidance (Braitenberg): reacts to IR readings below ``avoid_distance``
    (m) and to the bumpers, backing off for ``bump_backoff`` (s) after a bump. Collision
    prediction: watches the closest teammate within ``predict_radius`` (m); a collision is
    likely when both reach the crossing of their straight-line paths within ``predict_horizon``
    (s) and within ``predict_window`` (s) of each other, or when a teammate sits within
    ``safety_distance`` (m) of the path ahead. A free robot that a moving teammate pushes
    gives way: it drives ``yield_distance`` (m) away from that teammate. Collision
    prediction runs every ``predict_period`` (s, a whole number of control periods; teammates'
    poses arrive every ``radio.pose_period`` anyway) and its decision holds in between.
    """

    heading_gain: float = 2.5
    slow_radius: float = 0.6
    avoid_distance: float = 0.6
    avoid_gain: float = 1.0
    bump_backoff: float = 0.6
    predict_radius: float = 3.0
    predict_horizon: float = 4.0
    predict_window: float = 1.5
    safety_distance: float = 0.7
    yield_distance: float = 0.8
    predict_period: float = 0.2

    def __post_init__(self) -> None:
        for f in dataclasses.fields(self):
            _positive(f"controller.{f.name}", getattr(self, f.name))


@dataclass(frozen=True)
class InspectionConfig:
    """An inspection happens when the assigned robot's centre comes within ``radius`` (m) of the
    task's centroid (the thesis: "arrive at the centroid"; 0.5 m is about a robot length) and
    stays there for ``dwell_time`` (s). Afterwards a robot that gets no new task backs off to
    ``clearance`` (m) from the centroid so that the next inspector can reach it (0: stay)."""

    radius: float = 0.5
    dwell_time: float = 0.0
    clearance: float = 1.0

    def __post_init__(self) -> None:
        _positive("inspection.radius", self.radius)
        _non_negative("inspection.dwell_time", self.dwell_time)
        _non_negative("inspection.clearance", self.clearance)


ARRIVAL_MODES = ("static", "scheduled", "poisson")


@dataclass(frozen=True)
class ArrivalConfig:
    """How tasks arrive.

    ``static``: every task of the task list at t = 0 (the thesis's setup). ``scheduled``: each
    task at its ``arrival_time``. ``poisson``: ``max_tasks`` tasks arrive as a Poisson process of
    ``rate`` tasks per second, placed by the thesis's rules: at least ``wall_margin`` (m) from
    the walls, at least ``min_separation`` (m) from every other task, ``inspections`` drawn
    uniformly from ``inspections_range`` (inclusive), coordinates rounded to the hundredths.
    ``initial`` tasks are placed at t = 0 before the process starts.
    """

    mode: str = "static"
    rate: float = 0.05
    max_tasks: int = 24
    initial: int = 0
    inspections_range: tuple[int, int] = (3, 5)
    wall_margin: float = 1.0
    min_separation: float = 2.0

    def __post_init__(self) -> None:
        _check(self.mode in ARRIVAL_MODES, f"arrivals.mode must be one of {ARRIVAL_MODES}, got "
               f"{self.mode!r}")
        _positive("arrivals.rate", self.rate)
        _check(isinstance(self.max_tasks, int) and self.max_tasks >= 1,
               f"arrivals.max_tasks must be an integer >= 1, got {self.max_tasks!r}")
        _check(isinstance(self.initial, int) and 0 <= self.initial <= self.max_tasks,
               f"arrivals.initial must be an integer in [0, max_tasks], got {self.initial!r}")
        lo, hi = self.inspections_range
        _check(isinstance(lo, int) and isinstance(hi, int) and 1 <= lo <= hi,
               f"arrivals.inspections_range must be integers 1 <= lo <= hi, got "
               f"{self.inspections_range!r}")
        _non_negative("arrivals.wall_margin", self.wall_margin)
        _non_negative("arrivals.min_separation", self.min_separation)


@dataclass(frozen=True)
class RewardConfig:
    """Weights of the named team-reward terms (see ``mrta_env.rewards``).

    ``time``: per simulated second while work remains (negative: a penalty). ``inspection``: per
    inspection performed. ``completion``: per task completed. ``invalid``: per ignored masked
    action (only with ``invalid_action="ignore"``).
    """

    time: float = -1.0
    inspection: float = 1.0
    completion: float = 5.0
    invalid: float = -1.0

    def __post_init__(self) -> None:
        for f in dataclasses.fields(self):
            _finite(f"rewards.{f.name}", getattr(self, f.name))

    def as_dict(self) -> dict[str, float]:
        return {f.name: getattr(self, f.name) for f in dataclasses.fields(self)}


@dataclass(frozen=True)
class TaskSpec:
    """One task of a task list: centroid ``(x, y)`` (m), required ``inspections`` (distinct
    robots), ``arrival_time`` (s), optional ``deadline`` (s, informational) and ``priority``."""

    x: float
    y: float
    inspections: int
    arrival_time: float = 0.0
    deadline: float | None = None
    priority: float = 1.0

    def __post_init__(self) -> None:
        _finite("task.x", self.x)
        _finite("task.y", self.y)
        _check(isinstance(self.inspections, int) and not isinstance(self.inspections, bool)
               and self.inspections >= 1,
               f"task.inspections must be an integer >= 1, got {self.inspections!r}")
        _non_negative("task.arrival_time", self.arrival_time)
        if self.deadline is not None:
            _finite("task.deadline", self.deadline)
            _check(self.deadline >= self.arrival_time, "task.deadline must be >= arrival_time")
        _finite("task.priority", self.priority)
