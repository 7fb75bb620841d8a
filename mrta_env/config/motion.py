"""The motion models by name, and the kinematic section (``motion="kinematic"``).

:data:`MOTION_MODELS` is the one registry of motion models: the config's ``motion`` key, the
evaluation's ``motion`` axis, the command line and the benchmarks all read it. An entry names
its implementation by import path (a subclass of :class:`mrta_env.sim.core.World`, loaded by
:func:`mrta_env.sim.motion.make_world`), so that this layer holds only data;
:func:`register_motion_model` adds one (``docs/adding-a-motion-model.md``).
"""

from __future__ import annotations

from dataclasses import dataclass

from .checks import check, positive

__all__ = ["MOTION_MODELS", "KinematicConfig", "MotionModel", "motion_names",
           "register_motion_model", "unregister_motion_model"]


@dataclass(frozen=True)
class MotionModel:
    """A registered motion model: its ``name`` (the config's ``motion`` value), ``target``
    (``"package.module:Class"``, the world class that implements it) and a one-line
    ``summary`` (for help texts)."""

    name: str
    target: str
    summary: str


MOTION_MODELS: dict[str, MotionModel] = {model.name: model for model in (
    MotionModel("physics", "mrta_env.sim.physics:PhysicsWorld",
                "pymunk rigid bodies, IR sensors, bumpers and the subsumption controller"),
    MotionModel("kinematic", "mrta_env.sim.kinematic:KinematicWorld",
                "straight lines at constant speed from event to event, no collisions"),
)}


_BUILT_IN = frozenset(MOTION_MODELS)


def motion_names() -> tuple[str, ...]:
    """The registered motion models' names, in registration order."""
    return tuple(MOTION_MODELS)


def register_motion_model(name: str, target: str, summary: str) -> MotionModel:
    """Add a motion model (ValueError for a name taken by another entry, or a malformed
    target); returns its entry."""
    if not name or not name.isidentifier():
        raise ValueError(f"a motion model's name must be an identifier, got {name!r}")
    module, sep, attr = target.partition(":")
    if not sep or not module or not attr:
        raise ValueError(f"motion model {name}: target must read 'package.module:Class', got "
                         f"{target!r}")
    entry = MotionModel(name, target, summary)
    old = MOTION_MODELS.get(name)
    if old is not None and old != entry:
        raise ValueError(f"a motion model named {name!r} is registered already")
    MOTION_MODELS[name] = entry
    return entry


@dataclass(frozen=True)
class KinematicConfig:
    """The kinematic motion model (see :mod:`mrta_env.sim.kinematic`): robots drive in
    straight lines to their goals at ``speed`` (m/s; None: ``robot.max_wheel_speed``, the
    physics model's top speed), without collisions or sensing. With ``turn_in_place`` a
    robot first turns toward its goal at the top spin rate ``robot.max_angular_speed``
    (rad/s); without it (the default) robots move as in the planning model of the
    allocators and of :mod:`baselines.optimal` (straight lines at constant speed; that
    module's schedules may send several robots to one task at once, which the env's claim
    rule does not allow)."""

    speed: float | None = None
    turn_in_place: bool = False

    def __post_init__(self) -> None:
        if self.speed is not None:
            positive("kinematic.speed", self.speed)
        check(isinstance(self.turn_in_place, bool),
              f"kinematic.turn_in_place must be True or False, got {self.turn_in_place!r}")


def unregister_motion_model(name: str) -> None:
    """Remove a motion model that :func:`register_motion_model` added (ValueError for a
    built-in one or an unknown name)."""
    if name not in MOTION_MODELS:
        raise ValueError(f"no motion model named {name!r} is registered")
    if name in _BUILT_IN:
        raise ValueError(f"{name} is a built-in motion model")
    del MOTION_MODELS[name]
