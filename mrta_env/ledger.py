"""Per-robot clocks and odometry (thesis 4.4): simulation time, idle time, distance travelled,
energy drawn, inspections performed and collisions."""

from __future__ import annotations

import numpy as np

from .arena import COLLISION_NAMES
from .config import RobotConfig
from .controller.base import wrap_angle
from .dynamics import arc_length, electrical_power


class Ledger:
    """What each of ``m`` robots has spent and done so far; ``period`` (s) is the control
    period over which :meth:`account` integrates."""

    def __init__(self, m: int, robot: RobotConfig, period: float) -> None:
        self.robot = robot
        self.period = period
        self.sim_time = np.zeros(m)  # s, frozen when the robot retires
        self.idle_ticks = np.zeros(m, dtype=np.int64)
        self.distance = np.zeros(m)  # m, arc length of the path
        self.energy = np.zeros(m)  # J, see mrta_env.dynamics.electrical_power
        self.inspections = np.zeros(m, dtype=np.int64)
        self.collisions = {name: np.zeros(m, dtype=np.int64) for name in COLLISION_NAMES.values()}
        self._speed = np.zeros(m)

    @property
    def idle_time(self) -> np.ndarray:
        """(m,) seconds each robot spent free while in play."""
        return self.idle_ticks * self.period

    def account(self, time: float, alive: np.ndarray, idle: np.ndarray,
                pos_before: np.ndarray, angle_before: np.ndarray, pos: np.ndarray,
                angle: np.ndarray, speed: np.ndarray) -> None:
        """Add one control period that ended at ``time`` (s): robots ``alive`` (in play) moved
        from ``pos_before`` / ``angle_before`` to ``pos`` / ``angle`` and now drive at forward
        ``speed`` (m/s); ``idle`` robots were free during it."""
        period = self.period
        dtheta = wrap_angle(angle - angle_before)
        travelled = arc_length(np.hypot(*(pos - pos_before).T), dtheta)
        power = electrical_power(self.robot, travelled / period, np.abs(dtheta) / period,
                                 (speed - self._speed) / period)
        self._speed = speed
        self.distance += travelled * alive
        self.energy += power * (period * alive)
        self.idle_ticks += alive & idle
        self.sim_time[alive] = time

    def collision(self, robot: int, kind: str) -> None:
        """Count a contact of ``robot`` with a ``kind`` (wall, obstacle, robot) that began."""
        self.collisions[kind][robot] += 1
