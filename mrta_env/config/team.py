"""The team section: per-robot overrides of the Corobot (issue 34, heterogeneous teams)."""

from __future__ import annotations

import math
from dataclasses import dataclass

from .checks import check


@dataclass(frozen=True)
class TeamConfig:
    """Per-robot overrides; None (the default) keeps every robot a Corobot.

    ``speeds``: each robot's top speed (m/s), one per robot, in ``(0, robot.max_wheel_speed]``
    (the Corobot's motors cannot go faster): in the kinematic model the speed of its legs, in
    the physics model a cap on the wheel speeds of its commands (each command scaled into it,
    keeping the curvature; the controller's own gains stay the Corobot's). A world with
    ``speeds`` uses the scenario feature ``"speeds"``, which an allocator must declare it
    handles (:attr:`policies.spec.AllocatorSpec.handles`)."""

    speeds: tuple[float, ...] | None = None

    def __post_init__(self) -> None:
        if self.speeds is None:
            return
        check(len(self.speeds) >= 1, "team.speeds must list one speed per robot")
        for i, v in enumerate(self.speeds):
            check(isinstance(v, (int, float)) and not isinstance(v, bool)
                  and math.isfinite(v) and v > 0,
                  f"team.speeds[{i}] must be a finite speed > 0 m/s, got {v!r}")
