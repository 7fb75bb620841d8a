"""The kinematic section: the straight-line motion model (``motion="kinematic"``)."""

from __future__ import annotations

from dataclasses import dataclass

from .checks import check, positive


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
