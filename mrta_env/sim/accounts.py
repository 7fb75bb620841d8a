"""Per-robot accounting (thesis 4.4): simulation time, idle time, distance travelled, energy
drawn, inspections performed and collisions. The world reports what happened through the
methods below; the arrays are for reading."""

from __future__ import annotations

import numpy as np

from ..config import RobotConfig
from .arena import COLLISION_NAMES
from .dynamics import arc_length, electrical_power
from .geometry import wrap_angle


class RobotAccounts:
    """What each of ``m`` robots has spent and done so far; ``period`` (s) is the control
    period over which :meth:`account` integrates.

    ``sim_time`` (m,) s (frozen when the robot's clock stops), ``idle_time`` (m,) s,
    ``distance`` (m,) m (arc length of the path), ``energy`` (m,) J (see
    :func:`mrta_env.sim.dynamics.electrical_power`), ``inspections`` (m,) counts,
    ``collisions`` by kind (wall, obstacle, robot) -> (m,) counts.
    """

    def __init__(self, m: int, robot: RobotConfig, period: float) -> None:
        self.robot = robot
        self.period = period
        self.sim_time = np.zeros(m)
        self.idle_ticks = np.zeros(m, dtype=np.int64)
        self.idle_seconds = np.zeros(m)  # idle time accounted in spans (kinematic model)
        self.distance = np.zeros(m)
        self.energy = np.zeros(m)
        self.inspections = np.zeros(m, dtype=np.int64)
        self.collisions = {name: np.zeros(m, dtype=np.int64) for name in COLLISION_NAMES.values()}
        self._speed = np.zeros(m)

    @property
    def idle_time(self) -> np.ndarray:
        """(m,) seconds each robot spent free while in play."""
        return self.idle_ticks * self.period + self.idle_seconds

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

    def account_span(self, time: float, span: float, alive: np.ndarray, idle: np.ndarray,
                     travelled: np.ndarray, turned: np.ndarray, power: np.ndarray) -> None:
        """Add an interval of ``span`` seconds that ended at ``time`` (s), for a motion model
        without a fixed period: robots ``alive`` travelled ``travelled`` (m,) metres and
        turned ``turned`` (m,) radians, drawing a mean ``power`` (m,) W; ``idle`` robots were
        free during it."""
        self.distance += travelled * alive
        self.energy += power * (span * alive)
        self.idle_seconds += span * (alive & idle)
        self.sim_time[alive] = time

    def stop_clock(self, robot: int, time: float) -> None:
        """``robot``'s controller terminated at ``time`` (s): its simulation time ends there."""
        self.sim_time[robot] = time

    def inspected(self, robot: int) -> None:
        """Count one inspection performed by ``robot``."""
        self.inspections[robot] += 1

    def collision(self, robot: int, kind: str) -> None:
        """Count a contact of ``robot`` with a ``kind`` (wall, obstacle, robot) that began."""
        self.collisions[kind][robot] += 1
