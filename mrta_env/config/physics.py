"""Physical sanity checks of a whole config: the ranges in which the simulation means what it
says. Each rule comes from the drive model (:mod:`mrta_env.sim.dynamics`) and the stepping of
:class:`~mrta_env.config.EnvConfig`; a broken rule is a :class:`ConfigError` (the episode
would be meaningless) or a :class:`PhysicsWarning` (it runs, but the robot does not do what
its parameters say). With ``v = robot.max_wheel_speed`` (m/s), ``w = robot.max_angular_speed``
(rad/s), ``a = robot.max_acceleration`` (m/s^2) and ``g = 9.81 m/s^2``:

Errors:

- ``robot.lateral_friction > 0``: the drive's force is ``lateral_friction * m * g``; at 0
  the robots never move.
- ``v * physics_dt <= min(arena.wall_thickness, robot.width) / 2``: otherwise a robot moves
  more than half the thinnest body in one physics step and can pass through walls or robots.
- ``physics_dt <= min(v / a, 1 / w) / 10``: the robot's time constants (reaching top speed;
  turning one radian at the top spin rate) must span at least ten physics steps.
- ``v * control_period <= 2 * inspection.radius``: otherwise a robot can cross the whole
  inspection disk between two control ticks and never be seen inside it.

Warnings:

- ``lateral_friction * g >= a``: otherwise the floor cannot deliver the commanded
  acceleration and the robots lag their commands.
- ``v * control_period <= controller.avoid_distance / 2``: otherwise obstacle avoidance sees
  an obstacle too late to turn.

The defaults pass every rule with room: 0.008 m per physics step (limit 0.05), a time
constant of 0.39 s for 1/60 s steps (limit 0.039 s), 0.05 m per control tick (limits 1.0 and
0.3 m), friction deceleration 6.9 m/s^2 for a 1 m/s^2 ramp.
"""

from __future__ import annotations

import warnings
from typing import Any

from .checks import ConfigError

G = 9.81  # m/s^2, as in mrta_env.sim.dynamics

__all__ = ["PhysicsWarning", "check_physics"]


class PhysicsWarning(UserWarning):
    """A config runs, but its robots cannot do what their parameters say."""


def check_physics(cfg: Any) -> None:
    """Apply the rules of this module's table to an :class:`EnvConfig` (duck-typed, so that
    this module needs nothing of ``episode``)."""
    robot = cfg.robot
    v, dt, period = robot.max_wheel_speed, cfg.physics_dt, cfg.control_period
    if robot.lateral_friction <= 0:
        raise ConfigError("robot.lateral_friction must be > 0: the drive's force is "
                          "lateral_friction * mass * g, so at 0 the robots never move")
    thinnest = min(cfg.arena.wall_thickness, robot.width)
    if v * dt > thinnest / 2 + 1e-12:
        raise ConfigError(
            f"robot.max_wheel_speed ({v} m/s) x physics_dt ({dt:.4g} s) = {v * dt:.3g} m per "
            f"physics step is more than half the thinnest body ({thinnest / 2:.3g} m: "
            f"arena.wall_thickness {cfg.arena.wall_thickness} m, robot.width {robot.width} "
            "m): robots could pass through walls; lower the speed or physics_dt")
    spin = 1.0 / robot.max_angular_speed
    ramp = v / robot.max_acceleration
    tau, what = (spin, "1 / max_angular_speed, the time to turn one radian") if spin < ramp \
        else (ramp, "max_wheel_speed / max_acceleration, the time to reach top speed")
    if dt > tau / 10 + 1e-12:
        raise ConfigError(
            f"physics_dt ({dt:.4g} s) must be at most a tenth of the robot's fastest time "
            f"constant ({tau:.3g} s: {what}); lower physics_dt (and control_period with it) "
            "or robot.max_wheel_speed")
    radius = cfg.inspection.radius
    if v * period > 2 * radius + 1e-12:
        raise ConfigError(
            f"robot.max_wheel_speed ({v} m/s) x control_period ({period} s) = "
            f"{v * period:.3g} m per control tick exceeds the inspection disk's diameter "
            f"(2 x inspection.radius = {2 * radius} m): a robot could cross a task unseen")
    _warnings(cfg)


def _warnings(cfg: Any) -> None:
    robot = cfg.robot
    if robot.lateral_friction * G < robot.max_acceleration:
        warnings.warn(
            f"robot.lateral_friction ({robot.lateral_friction}) x g = "
            f"{robot.lateral_friction * G:.3g} m/s^2 is below robot.max_acceleration "
            f"({robot.max_acceleration} m/s^2): robots will lag their commands",
            PhysicsWarning, stacklevel=4)
    step = robot.max_wheel_speed * cfg.control_period
    if step > cfg.controller.avoid_distance / 2:
        warnings.warn(
            f"robot.max_wheel_speed x control_period = {step:.3g} m per control tick is more "
            f"than half of controller.avoid_distance ({cfg.controller.avoid_distance} m): "
            "obstacle avoidance reacts late", PhysicsWarning, stacklevel=4)
