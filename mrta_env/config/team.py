"""The team section: per-robot overrides of the Corobot (issue 34, heterogeneous teams), and
the registry of sensor types with their inspection confidence."""

from __future__ import annotations

import math
import re
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from types import MappingProxyType

from .checks import check

# The sensor types a robot may carry and the confidence (in (0, 1]) that one inspection with
# each adds to a task's total (a model, not a measurement: the thesis gives no numbers). The
# Corobot carries DEFAULT_SENSOR, whose inspection counts 1: a task of ``inspections = k``
# (and no ``confidence``) is complete after k such inspections, the thesis's rule. ``thermal``
# counts half (two thermal inspections make one camera inspection), ``sonar`` a quarter.
# ``team.sensor_types`` changes these values or adds types.
SENSOR_TYPES: Mapping[str, float] = MappingProxyType({"camera": 1.0, "thermal": 0.5,
                                                     "sonar": 0.25})
DEFAULT_SENSOR = "camera"
_NAME = re.compile(r"[a-z][a-z0-9_]*", re.ASCII)


def check_sensor_name(field: str, name: object) -> None:
    """A sensor type's name: lower-case letters, digits and underscores, starting with a
    letter (so that it reads back from a task file's ``sensor`` column)."""
    check(isinstance(name, str) and bool(_NAME.fullmatch(name)),
          f"{field} must be a sensor type name such as 'camera' (lower-case letters, digits, "
          f"underscores), got {name!r}")


def sensor_type_table(field: str, raw: object, values: str, valid: Callable[[float], bool],
                      must: str) -> tuple[tuple[str, float], ...]:
    """A mapping of sensor type names to numbers (or its ``(name, value)`` pairs) checked
    and kept as sorted ``(name, float)`` pairs (hashable, like the rest of the config):
    ``field`` names it in the errors, ``values`` says what it maps to, each value must be a
    finite number for which ``valid`` holds (``must`` says what that is)."""
    check(isinstance(raw, Mapping) or (isinstance(raw, tuple) and all(
        isinstance(p, tuple) and len(p) == 2 for p in raw)),
          f"{field} must map sensor type names to {values}, got {raw!r}")
    pairs = raw.items() if isinstance(raw, Mapping) else raw
    for name, value in pairs:
        check_sensor_name(f"{field} key", name)
        check(isinstance(value, (int, float)) and not isinstance(value, bool)
              and math.isfinite(value) and valid(value),
              f"{field}[{name!r}] must be {must}, got {value!r}")
    return tuple(sorted((k, float(v)) for k, v in dict(pairs).items()))


@dataclass(frozen=True)
class TeamConfig:
    """Per-robot overrides; None (the default) keeps every robot a Corobot.

    ``speeds``: each robot's top speed (m/s), one per robot, in ``(0, robot.max_wheel_speed]``
    (the Corobot's motors cannot go faster): in the kinematic model the speed of its legs, in
    the physics model a cap on the wheel speeds of its commands (each command scaled into it,
    keeping the curvature; the controller's own gains stay the Corobot's). A world with
    ``speeds`` uses the scenario feature ``"speeds"``, which an allocator must declare it
    handles (:attr:`policies.spec.AllocatorSpec.handles`).

    ``sensors``: each robot's sensor types, one non-empty list per robot (None: every robot
    carries the Corobot's ``"camera"``, :data:`DEFAULT_SENSOR`). ``sensor_types``: the
    confidence (in (0, 1]) of one inspection per sensor type, changing or adding to
    :data:`SENSOR_TYPES` (None: those; a mapping, kept as sorted ``(name, confidence)``
    pairs). An inspection of a task that requires a sensor type
    (``TaskSpec.sensor``) is made with it and adds its confidence; a robot without it never
    inspects that task, unless the type is required for only part of the task's confidence
    (``TaskSpec.sensor_confidence``): then it adds its best sensor's confidence while the
    rest is still missing. An inspection of a task that requires none adds the confidence of
    the robot's best sensor. A world with ``sensors``, or with a task that sets ``sensor``
    or ``confidence``, uses the scenario feature ``"sensors"``."""

    speeds: tuple[float, ...] | None = None
    sensors: tuple[tuple[str, ...], ...] | None = None
    sensor_types: Mapping[str, float] | tuple[tuple[str, float], ...] | None = None

    def __post_init__(self) -> None:
        if self.speeds is not None:
            check(len(self.speeds) >= 1, "team.speeds must list one speed per robot")
            for i, v in enumerate(self.speeds):
                check(isinstance(v, (int, float)) and not isinstance(v, bool)
                      and math.isfinite(v) and v > 0,
                      f"team.speeds[{i}] must be a finite speed > 0 m/s, got {v!r}")
        if self.sensor_types is not None:
            object.__setattr__(self, "sensor_types", sensor_type_table(
                "team.sensor_types", self.sensor_types, "confidences",
                lambda c: 0 < c <= 1, "a confidence in (0, 1]"))
        if self.sensors is not None:
            check(len(self.sensors) >= 1, "team.sensors must list one set of sensor types "
                  "per robot")
            known = self.confidence_table()
            for i, kit in enumerate(self.sensors):
                check(len(kit) >= 1, f"team.sensors[{i}] is empty: every robot carries at "
                      "least one sensor type")
                for name in kit:
                    check_sensor_name(f"team.sensors[{i}]", name)
                    check(name in known, f"team.sensors[{i}] names an unknown sensor type "
                          f"{name!r}; known: {', '.join(sorted(known))} (team.sensor_types "
                          "adds types)")

    def confidence_table(self) -> dict[str, float]:
        """Every known sensor type's confidence per inspection: :data:`SENSOR_TYPES` with
        ``sensor_types`` over them."""
        out = dict(SENSOR_TYPES)
        out.update(dict(self.sensor_types or ()))
        return out

    def robot_sensors(self, num_robots: int) -> tuple[tuple[str, ...], ...]:
        """Each robot's sensor types (the default Corobot's ``("camera",)`` without
        ``sensors``)."""
        if self.sensors is None:
            return ((DEFAULT_SENSOR,),) * num_robots
        return tuple(tuple(kit) for kit in self.sensors)
