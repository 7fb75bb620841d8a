"""Frozen, validated configuration of the simulation (SI units: metres, seconds, radians).

Every section is a frozen dataclass that validates itself in ``__post_init__``; the top level
:class:`EnvConfig` is built from plain keyword arguments or a nested dict by
:meth:`EnvConfig.from_dict`, which rejects unknown keys by name. Nothing here reads files or
touches pymunk.

The thesis (Lenagh 2013) gives no robot dimensions, speeds or sensor angles; the defaults
below are our documented choices for a Coroware Corobot-sized robot and can all be changed.
"""

from __future__ import annotations

import dataclasses
import math
import types
import typing
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any, TypeVar

T = TypeVar("T")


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
    gives way: it drives ``yield_distance`` (m) away from that teammate.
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


DECISION_MODES = ("event", "fixed")
ACTION_MODES = ("allocate", "wheels")
INVALID_ACTIONS = ("raise", "ignore")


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


@dataclass(frozen=True)
class EnvConfig:
    """Everything that defines an episode.

    ``num_robots`` Corobots start at ``start_poses`` (``(x, y, heading)`` tuples, m and rad) or at
    the default deployment (``mrta_env.deployment``). Tasks come from ``task_file`` (CSV) or
    ``tasks`` (a list of :class:`TaskSpec` or dicts) and arrive as ``arrivals`` says. Physics
    steps every ``physics_dt`` (s); sensing, radio, controller and task events run every
    ``control_period`` (s), a whole number of physics steps. ``decision_mode`` ``"event"``
    returns from ``step`` when a decision is due, or after ``redecide_after`` (s) while a free
    robot that was given no task has a claimable one; ``"fixed"`` after ``fixed_period`` (s).
    ``action_mode`` ``"allocate"`` (claim tasks) or ``"wheels"`` (two wheel speeds, controller
    bypassed). ``invalid_action`` ``"raise"`` (ValueError) or ``"ignore"`` (the masked claim is
    dropped, counted in ``infos`` and penalised by ``rewards.invalid``). Truncation at
    ``max_time`` (s). ``retired_robots``: ``"remove"`` (default) lifts a retired robot off the
    floor, so that a finished robot never blocks a task; ``"stay"`` leaves it standing as an
    obstacle, as a robot that stopped its controller in Webots would.
    """

    num_robots: int = 5
    task_file: str | None = None
    tasks: tuple[TaskSpec, ...] | None = None
    arrivals: ArrivalConfig = field(default_factory=ArrivalConfig)
    start_poses: tuple[tuple[float, float, float], ...] | None = None
    max_time: float = 1800.0
    physics_dt: float = 1.0 / 60.0
    control_period: float = 0.1
    decision_mode: str = "event"
    redecide_after: float = 10.0
    fixed_period: float = 1.0
    action_mode: str = "allocate"
    invalid_action: str = "raise"
    retired_robots: str = "remove"
    arena: ArenaConfig = field(default_factory=ArenaConfig)
    robot: RobotConfig = field(default_factory=RobotConfig)
    sensors: SensorConfig = field(default_factory=SensorConfig)
    radio: RadioConfig = field(default_factory=RadioConfig)
    controller: ControllerConfig = field(default_factory=ControllerConfig)
    inspection: InspectionConfig = field(default_factory=InspectionConfig)
    rewards: RewardConfig = field(default_factory=RewardConfig)

    def __post_init__(self) -> None:
        _check(isinstance(self.num_robots, int) and not isinstance(self.num_robots, bool)
               and self.num_robots >= 1,
               f"num_robots must be an integer >= 1, got {self.num_robots!r}")
        _positive("max_time", self.max_time)
        _positive("physics_dt", self.physics_dt)
        _positive("control_period", self.control_period)
        _positive("fixed_period", self.fixed_period)
        _positive("redecide_after", self.redecide_after)
        periods = self.fixed_period / self.control_period
        _check(abs(periods - round(periods)) < 1e-6,
               f"fixed_period ({self.fixed_period}) must be a whole number of control_period "
               f"({self.control_period})")
        substeps = self.control_period / self.physics_dt
        _check(abs(substeps - round(substeps)) < 1e-6,
               f"control_period ({self.control_period}) must be a whole number of physics_dt "
               f"({self.physics_dt})")
        _check(self.decision_mode in DECISION_MODES,
               f"decision_mode must be one of {DECISION_MODES}, got {self.decision_mode!r}")
        _check(self.action_mode in ACTION_MODES,
               f"action_mode must be one of {ACTION_MODES}, got {self.action_mode!r}")
        _check(self.retired_robots in ("remove", "stay"),
               f"retired_robots must be 'remove' or 'stay', got {self.retired_robots!r}")
        _check(self.invalid_action in INVALID_ACTIONS,
               f"invalid_action must be one of {INVALID_ACTIONS}, got {self.invalid_action!r}")
        _check(not (self.task_file is not None and self.tasks is not None),
               "give either task_file or tasks, not both")
        if self.arrivals.mode != "poisson":
            _check(self.task_file is not None or self.tasks is not None,
                   f"arrivals mode {self.arrivals.mode!r} needs task_file or tasks "
                   "(only 'poisson' generates its own tasks)")
        if self.start_poses is not None:
            _check(len(self.start_poses) == self.num_robots,
                   f"start_poses has {len(self.start_poses)} poses for {self.num_robots} robots")
            for pose in self.start_poses:
                _check(len(pose) == 3, f"a start pose is (x, y, heading), got {pose!r}")
                for v in pose:
                    _finite("start_poses entry", v)

    @property
    def substeps(self) -> int:
        """Physics steps per control period."""
        return int(round(self.control_period / self.physics_dt))

    @classmethod
    def from_dict(cls, values: Mapping[str, Any]) -> EnvConfig:
        """Build from a (nested) dict of plain values; an unknown key raises ConfigError."""
        return _build(cls, values, "")


def _build(cls: type[T], values: Any, path: str) -> T:
    if isinstance(values, cls):
        return values
    if not isinstance(values, Mapping):
        raise ConfigError(f"{path or cls.__name__} must be a mapping, got {type(values).__name__}")
    hints = typing.get_type_hints(cls)
    fields_by_name = {f.name: f for f in dataclasses.fields(cls)}
    unknown = sorted(set(values) - set(fields_by_name))
    if unknown:
        where = f" in {path}" if path else ""
        raise ConfigError(
            f"unknown config key{'s' if len(unknown) > 1 else ''}{where}: "
            f"{', '.join(map(repr, unknown))}; known keys: {', '.join(sorted(fields_by_name))}"
        )
    kwargs = {}
    for name, raw in values.items():
        kwargs[name] = _convert(hints[name], raw, f"{path}.{name}" if path else name)
    try:
        return cls(**kwargs)
    except TypeError as exc:  # pragma: no cover - defensive, dataclass signature mismatch
        raise ConfigError(f"{path or cls.__name__}: {exc}") from exc


def _convert(hint: Any, raw: Any, path: str) -> Any:
    """Convert a plain value to the annotated type: nested dataclasses, tuples of them."""
    if raw is None:
        return None
    origin = typing.get_origin(hint)
    if origin in (typing.Union, types.UnionType):
        options = [a for a in typing.get_args(hint) if a is not type(None)]
        return _convert(options[0], raw, path) if len(options) == 1 else raw
    if dataclasses.is_dataclass(hint):
        return _build(hint, raw, path)
    if origin is tuple and isinstance(raw, Sequence) and not isinstance(raw, str):
        args = typing.get_args(hint)
        if len(args) == 2 and args[1] is Ellipsis:
            return tuple(_convert(args[0], item, f"{path}[{i}]") for i, item in enumerate(raw))
        return tuple(raw)
    return raw


def make_config(**kwargs: Any) -> EnvConfig:
    """Build an :class:`EnvConfig` from keyword arguments (nested sections as dicts).

    ``arrivals`` may also be given as a mode string, for example ``arrivals="scheduled"``.
    """
    if isinstance(kwargs.get("arrivals"), str):
        kwargs["arrivals"] = {"mode": kwargs["arrivals"]}
    return EnvConfig.from_dict(kwargs)
