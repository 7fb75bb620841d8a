"""The configuration of a whole episode, :class:`EnvConfig`, and its strict builder.

:class:`EnvConfig` is built from plain keyword arguments or a nested dict by
:meth:`EnvConfig.from_dict` / :func:`make_config`, which reject unknown keys by name; its
sections (arena, robot, sensors, ...) are the dataclasses of the sibling modules.
"""

from __future__ import annotations

import dataclasses
import functools
import types
import typing
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any, TypeVar

from .arena import ArenaConfig
from .checks import ConfigError, as_float, as_int, as_sequence, as_str, check, finite, positive
from .controller import ControllerConfig
from .coordination import COORDINATION_MODES, DistributedConfig, FaultConfig
from .limits import MIN_PERIOD, at_least
from .motion import MOTION_MODELS, KinematicConfig, motion_names
from .observation import FeatureConfig, ObservationBounds
from .physics import check_physics
from .radio import RadioConfig
from .rewards import RewardConfig
from .robot import RobotConfig, SensorConfig
from .tasks import (
    OBJECTIVES,
    ArrivalConfig,
    DeadlineConfig,
    DiscoveryConfig,
    InspectionConfig,
    TaskSpec,
)
from .team import TeamConfig

__all__ = ["ACTION_MODES", "AGENT_SETS", "DECISION_MODES", "INFOS", "INVALID_ACTIONS",
           "OBSERVATIONS", "EnvConfig", "make_config"]

T = TypeVar("T")

DECISION_MODES = ("event", "fixed")
ACTION_MODES = ("allocate", "wheels")
INVALID_ACTIONS = ("raise", "ignore")
OBSERVATIONS = ("full", "own", "features", "none")
INFOS = ("full", "numeric")
AGENT_SETS = ("shrinking", "constant")


@dataclass(frozen=True)
class EnvConfig:
    """Everything that defines an episode.

    ``coordination``: ``"ideal"`` (default: every robot knows the truth of the task board; the
    allocators' messages are only counted) or ``"distributed"`` (each robot acts on its own
    belief, built from the messages it received; see :mod:`mrta_env.sim.coordination` and the
    ``distributed`` section). ``faults``: robot failures (:class:`FaultConfig`).

    ``motion``: ``"physics"`` (default: pymunk bodies, sensors and the subsumption controller)
    or ``"kinematic"`` (straight lines at constant speed, exact event times; see
    :mod:`mrta_env.sim.kinematic` and the ``kinematic`` section).

    ``num_robots`` Corobots start at ``start_poses`` (``(x, y, heading)`` tuples, m and rad) or at
    the default deployment (``mrta_env.deployment``). Tasks come from ``task_file`` (CSV) or
    ``tasks`` (a list of :class:`TaskSpec` or dicts) and arrive as ``arrivals`` says. Physics
    steps every ``physics_dt`` (s); sensing, radio, controller and task events run every
    ``control_period`` (s), a whole number of physics steps. ``decision_mode`` ``"event"``
    returns from ``step`` when a decision is due, or after ``redecide_after`` (s) while a free
    robot that was given no task has a claimable one; ``"fixed"`` after ``fixed_period`` (s).
    ``action_mode`` ``"allocate"`` (claim tasks) or ``"wheels"`` (two wheel speeds, controller
    bypassed). ``invalid_action`` ``"ignore"`` (default: a masked claim is dropped, as if the
    agent had taken action 0, counted in ``infos`` and penalised by ``rewards.invalid``; what
    PettingZoo's tests, which sample some actions without the mask, need) or ``"raise"``
    (ValueError naming the agent and the action: for debugging an allocator;
    :func:`policies.make_env` sets it for the allocators of :mod:`policies`). Truncation at
    ``max_time`` (s of simulated time) or, when ``max_cycles`` is set, after that many
    decision steps (calls of ``step``; PettingZoo's name), whichever comes first.
    ``retired_robots``: ``"remove"`` (default) lifts a retired robot off the floor, so that
    a finished robot never blocks a task; ``"stay"`` leaves it standing as an obstacle, as a
    robot that stopped its controller in Webots would. ``auto_retire``: True (default)
    retires a free robot as soon as it can inspect nothing more (no task on the board it has
    not inspected, and no more arrivals); False leaves that to the allocator
    (``env.retire``), so robots may stay in play, idle, until the episode ends (the thesis's
    Algorithms 2 and 3 run "while an incomplete task exists"). ``observation``:
    ``"full"`` (own block, task slots, teammates) or ``"own"`` (the own block only, for large
    teams whose allocators read ``infos[agent]["board"]``: the full vector grows with
    robots x tasks) or ``"features"`` (the count-independent vector of ``features``, with slot
    actions) or ``"none"`` (no observation vector, only the action mask: what the scripted
    allocators of :mod:`policies` read, with the board view, at a fraction of the cost);
    ``observation_bounds`` how far past the walls the flat Box reaches. ``infos``
    ``"full"`` (with the board view and strings) or ``"numeric"`` (numbers and fixed-shape
    arrays only). ``agent_set`` ``"shrinking"`` (a retired robot leaves ``agents``) or
    ``"constant"`` (it stays, observing zeros, until the episode ends). The API layer's
    manual (:class:`mrta_env.MRTAParallelEnv`) details the last four.

    ``objective``: what the rewards and the headline metric measure (:data:`OBJECTIVES`):
    ``"makespan"`` (default, the thesis's: the completion time), ``"weighted_completion"``
    (the priority-weighted sum of the tasks' completion times) or ``"missed_weighted"``
    (the priority-weighted count of tasks that missed their deadline); ``deadlines`` what
    a task's deadline means (:class:`DeadlineConfig`). Non-default objectives and deadlines
    need ``coordination="ideal"`` for now. ``team``: per-robot overrides (:class:`TeamConfig`:
    top speeds, not with ``kinematic.speed``; sensor types), ideal coordination only too.
    ``discovery``: tasks hidden until a robot comes within range (:class:`DiscoveryConfig`;
    off by default), in both coordination modes.

    Values are type-checked by :meth:`from_dict` (numpy scalars become Python numbers) and
    physically checked by :func:`mrta_env.config.physics.check_physics` (time steps against
    the robot's speed and time constants, floor friction). Every period has a lower bound
    (:mod:`mrta_env.config.limits`): ``physics_dt`` at least 1 ms; ``control_period`` at least
    ``physics_dt``; ``fixed_period``, ``redecide_after``, ``max_time``,
    ``controller.predict_period``, ``radio.pose_period``, ``distributed.announce_period`` and
    ``distributed.bid_window`` at least ``control_period``; in the distributed mode
    ``distributed.heartbeat_timeout`` more than ``radio.pose_period + radio.latency``.
    """

    num_robots: int = 5
    task_file: str | None = None
    tasks: tuple[TaskSpec, ...] | None = None
    arrivals: ArrivalConfig = field(default_factory=ArrivalConfig)
    start_poses: tuple[tuple[float, float, float], ...] | None = None
    max_time: float = 1800.0
    max_cycles: int | None = None
    physics_dt: float = 1.0 / 60.0
    control_period: float = 0.1
    decision_mode: str = "event"
    redecide_after: float = 10.0
    fixed_period: float = 1.0
    action_mode: str = "allocate"
    invalid_action: str = "ignore"
    retired_robots: str = "remove"
    auto_retire: bool = True
    observation: str = "full"
    observation_bounds: ObservationBounds = field(default_factory=ObservationBounds)
    features: FeatureConfig = field(default_factory=FeatureConfig)
    infos: str = "full"
    agent_set: str = "shrinking"
    motion: str = "physics"
    coordination: str = "ideal"
    arena: ArenaConfig = field(default_factory=ArenaConfig)
    robot: RobotConfig = field(default_factory=RobotConfig)
    sensors: SensorConfig = field(default_factory=SensorConfig)
    radio: RadioConfig = field(default_factory=RadioConfig)
    controller: ControllerConfig = field(default_factory=ControllerConfig)
    inspection: InspectionConfig = field(default_factory=InspectionConfig)
    rewards: RewardConfig = field(default_factory=RewardConfig)
    kinematic: KinematicConfig = field(default_factory=KinematicConfig)
    distributed: DistributedConfig = field(default_factory=DistributedConfig)
    faults: FaultConfig = field(default_factory=FaultConfig)
    objective: str = "makespan"
    deadlines: DeadlineConfig = field(default_factory=DeadlineConfig)
    team: TeamConfig = field(default_factory=TeamConfig)
    discovery: DiscoveryConfig = field(default_factory=DiscoveryConfig)

    def __post_init__(self) -> None:
        self._check_timing()
        self._check_modes()
        self._check_inputs()
        check_physics(self)
        self._check_periods()

    def _check_timing(self) -> None:
        """The robot count and the periods (s): positive, and whole multiples of each other."""
        check(isinstance(self.num_robots, int) and not isinstance(self.num_robots, bool)
               and self.num_robots >= 1,
               f"num_robots must be an integer >= 1, got {self.num_robots!r}")
        positive("max_time", self.max_time)
        check(self.max_cycles is None or (isinstance(self.max_cycles, int)
                                          and not isinstance(self.max_cycles, bool)
                                          and self.max_cycles >= 1),
              f"max_cycles (decision steps) must be an integer >= 1 or None, got "
              f"{self.max_cycles!r}")
        at_least("physics_dt", self.physics_dt, MIN_PERIOD)
        at_least("control_period", self.control_period, self.physics_dt,
                 "physics_dt: a control tick is one or more physics steps")
        positive("fixed_period", self.fixed_period)
        positive("redecide_after", self.redecide_after)
        every = self.controller.predict_period / self.control_period
        check(abs(every - round(every)) < 1e-6 and round(every) >= 1,
               f"controller.predict_period ({self.controller.predict_period}) must be a whole "
               f"number of control_period ({self.control_period})")
        periods = self.fixed_period / self.control_period
        check(abs(periods - round(periods)) < 1e-6,
               f"fixed_period ({self.fixed_period}) must be a whole number of control_period "
               f"({self.control_period})")
        substeps = self.control_period / self.physics_dt
        check(abs(substeps - round(substeps)) < 1e-6,
               f"control_period ({self.control_period}) must be a whole number of physics_dt "
               f"({self.physics_dt})")

    def _check_periods(self) -> None:
        """The lower bounds of the periods (s) tied to the control tick and the radio
        (:mod:`mrta_env.config.limits`), after the physical checks: each period at least the
        clock it runs on, so that every step advances the simulated time. The same bounds
        hold in both motion models (the kinematic one has no ticks), so that a config means
        the same under either (the grid's motion axis runs one config in both)."""
        tick = f"control_period: the world acts on control ticks of {self.control_period:g} s"
        for name, value in (("fixed_period", self.fixed_period),
                            ("redecide_after", self.redecide_after),
                            ("max_time", self.max_time),
                            ("controller.predict_period", self.controller.predict_period),
                            ("radio.pose_period", self.radio.pose_period),
                            ("distributed.announce_period", self.distributed.announce_period),
                            ("distributed.bid_window", self.distributed.bid_window)):
            at_least(name, value, self.control_period, tick)
        if self.coordination == "distributed":
            radio, timeout = self.radio, self.distributed.heartbeat_timeout
            check(timeout > radio.pose_period + radio.latency,
                  f"distributed.heartbeat_timeout ({timeout:g} s) must exceed "
                  f"radio.pose_period + radio.latency ({radio.pose_period + radio.latency:g} "
                  "s): a live teammate is heard once per pose period, latency late, so every "
                  "one would be believed failed between two broadcasts")

    def _check_modes(self) -> None:
        """The named modes: known values, and only the combinations that work together."""
        check(self.decision_mode in DECISION_MODES,
               f"decision_mode must be one of {DECISION_MODES}, got {self.decision_mode!r}")
        check(self.motion in MOTION_MODELS,
              f"motion must be one of {motion_names()}, got {self.motion!r}")
        check(self.coordination in COORDINATION_MODES,
              f"coordination must be one of {COORDINATION_MODES}, got {self.coordination!r}")
        check(not (self.coordination == "distributed" and self.action_mode == "wheels"),
              "action_mode='wheels' has no allocator to coordinate: use coordination='ideal'")
        check(not (self.coordination == "distributed" and self.infos == "numeric"),
              "coordination='distributed' delivers radio messages in infos[agent]['inbox'], "
              "which infos='numeric' cannot carry: use infos='full'")
        age, radio = self.controller.predict_max_age, self.radio
        check(age is None or age > radio.pose_period + radio.latency,
              f"controller.predict_max_age ({age} s) must exceed radio.pose_period + "
              f"radio.latency ({radio.pose_period + radio.latency:g} s): live teammates "
              "would drop out of collision prediction between two broadcasts")
        for _, robot in self.faults.schedule:
            check(robot < self.num_robots,
                  f"faults.schedule names robot {robot}, but robots are 0 .. "
                  f"{self.num_robots - 1}")
        check(not (self.motion == "kinematic" and self.action_mode == "wheels"),
              "action_mode='wheels' drives the physics model's wheels: it needs "
              "motion='physics'")
        check(self.action_mode in ACTION_MODES,
               f"action_mode must be one of {ACTION_MODES}, got {self.action_mode!r}")
        for name, allowed in (("observation", OBSERVATIONS), ("infos", INFOS),
                              ("agent_set", AGENT_SETS)):
            check(getattr(self, name) in allowed,
                  f"{name} must be one of {allowed}, got {getattr(self, name)!r}")
        check(not (self.observation == "features" and self.action_mode == "wheels"),
              "observation='features' has slot actions; it needs action_mode='allocate'")
        check(self.retired_robots in ("remove", "stay"),
               f"retired_robots must be 'remove' or 'stay', got {self.retired_robots!r}")
        check(isinstance(self.auto_retire, bool),
               f"auto_retire must be True or False, got {self.auto_retire!r}")
        check(self.objective in OBJECTIVES,
              f"objective must be one of {OBJECTIVES}, got {self.objective!r}")
        check(not (self.coordination == "distributed" and self.objective != "makespan"),
              f"objective={self.objective!r} needs coordination='ideal' (the distributed "
              "protocols plan for the makespan only)")
        speeds = self.team.speeds
        if speeds is not None:
            check(len(speeds) == self.num_robots,
                  f"team.speeds has {len(speeds)} speeds for {self.num_robots} robots "
                  "(num_robots)")
            top = self.robot.max_wheel_speed
            for i, v in enumerate(speeds):
                check(v <= top + 1e-12, f"team.speeds[{i}] ({v} m/s) exceeds "
                      f"robot.max_wheel_speed ({top} m/s), the motors' limit")
            check(self.coordination == "ideal", "team.speeds needs coordination='ideal' "
                  "(the distributed protocols assume one speed)")
            check(self.kinematic.speed is None, "give kinematic.speed (every robot) or "
                  "team.speeds (each robot), not both")
        self._check_sensors()
        self._check_discovery()
        check(self.invalid_action in INVALID_ACTIONS,
               f"invalid_action must be one of {INVALID_ACTIONS}, got {self.invalid_action!r}")

    def _check_sensors(self) -> None:
        """``team.sensors``: one kit per robot, ideal coordination only (the task side,
        known sensor types and reachable confidences, is checked where the world is built:
        :func:`mrta_env.sim.scenario.check_tasks`)."""
        kits = self.team.sensors
        if kits is None:
            return
        check(len(kits) == self.num_robots,
              f"team.sensors has {len(kits)} sensor sets for {self.num_robots} robots "
              "(num_robots)")
        check(self.coordination == "ideal", "team.sensors needs coordination='ideal' "
              "(the distributed protocols assume that every robot may inspect every task)")

    def _check_discovery(self) -> None:
        """Deadlines counted from the discovery need discovery; the detection ranges name
        known sensor types, and a given cell is seen whole by the team's shortest radius."""
        check(self.deadlines.reference != "discovery" or self.discovery.enabled,
              "deadlines.reference='discovery' needs discovery.enabled=True (no task is "
              "discovered otherwise)")
        known = self.team.confidence_table()
        for name, _ in self.discovery.ranges or ():
            check(name in known, f"discovery.ranges names an unknown sensor type {name!r}; "
                  f"known: {', '.join(sorted(known))} (team.sensor_types adds types)")
        if self.discovery.cell is not None:
            near = min(self.detection_radii)
            check(self.discovery.cell < near * 2 ** 0.5,
                  f"discovery.cell ({self.discovery.cell} m) must be below the team's shortest "
                  f"detection radius * sqrt(2) ({near * 2 ** 0.5:.4g} m): a robot at a cell's "
                  "centroid must see the whole cell")

    @property
    def detection_radii(self) -> tuple[float, ...]:
        """Each robot's detection radius (m): the longest ``discovery.ranges`` entry among
        its sensor types (``team.sensors``), else ``discovery.radius``."""
        return self.discovery.robot_radii(self.team.robot_sensors(self.num_robots))

    def _check_inputs(self) -> None:
        """The task source and the start poses (m, m, rad)."""
        check(not (self.task_file is not None and self.tasks is not None),
               "give either task_file or tasks, not both")
        if self.arrivals.mode != "poisson":
            check(self.task_file is not None or self.tasks is not None,
                   f"arrivals mode {self.arrivals.mode!r} needs task_file or tasks "
                   "(only 'poisson' generates its own tasks)")
        if self.start_poses is not None:
            check(len(self.start_poses) == self.num_robots,
                   f"start_poses has {len(self.start_poses)} poses for {self.num_robots} robots")
            for pose in self.start_poses:
                check(len(pose) == 3, f"a start pose is (x, y, heading), got {pose!r}")
                for v in pose:
                    finite("start_poses entry", v)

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
    hints, fields_by_name = _schema(cls)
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


@functools.cache
def _schema(cls: type) -> tuple[dict[str, Any], dict[str, dataclasses.Field]]:
    """A config section's type hints and fields by name (resolving the hints is costly, and
    the sections are module-level classes: cached for the life of the process)."""
    return typing.get_type_hints(cls), {f.name: f for f in dataclasses.fields(cls)}


def _convert(hint: Any, raw: Any, path: str) -> Any:
    """Convert a plain value to the annotated type: nested dataclasses, tuples of them, and
    numbers and strings through :mod:`.checks` (numpy scalars become Python numbers; a wrong
    type is a ConfigError naming ``path``)."""
    origin = typing.get_origin(hint)
    optional = origin in (typing.Union, types.UnionType) and type(None) in typing.get_args(hint)
    if raw is None:
        if optional:
            return None
        raise ConfigError(f"{path} must not be None")
    if origin in (typing.Union, types.UnionType):
        options = [a for a in typing.get_args(hint) if a is not type(None)]
        return _convert(options[0], raw, path) if len(options) == 1 else raw
    if dataclasses.is_dataclass(hint):
        return _build(hint, raw, path)
    if origin is tuple:
        items = as_sequence(path, raw)
        args = typing.get_args(hint)
        if len(args) == 2 and args[1] is Ellipsis:
            return tuple(_convert(args[0], item, f"{path}[{i}]") for i, item in enumerate(items))
        if len(items) != len(args):
            raise ConfigError(f"{path} must have {len(args)} entries, got {len(items)}: "
                              f"{raw!r}")
        return tuple(_convert(a, item, f"{path}[{i}]")
                     for i, (a, item) in enumerate(zip(args, items)))
    leaf = _LEAVES.get(hint)
    return raw if leaf is None else leaf(path, raw)


_LEAVES = {int: as_int, float: as_float, str: as_str}


def make_config(**kwargs: Any) -> EnvConfig:
    """Build an :class:`EnvConfig` from keyword arguments (nested sections as dicts).

    ``arrivals`` may also be given as a mode string, for example ``arrivals="scheduled"``.
    """
    if isinstance(kwargs.get("arrivals"), str):
        kwargs["arrivals"] = {"mode": kwargs["arrivals"]}
    return EnvConfig.from_dict(kwargs)
