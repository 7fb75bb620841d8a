"""Where each robot drives, and the subsumption controller that drives it there.

A robot holding a task drives to the task. After an inspection a robot left without a new
task backs off to ``inspection.clearance`` (m) from the centroid, so that the next inspector
can reach it; a free robot that a moving teammate pushes gives way, driving
``controller.yield_distance`` (m) away from it; either manoeuvre is abandoned after
``PARK_TIMEOUT`` seconds if the robot cannot get there. Otherwise a free robot stands still.
Goals are set from the robot's own GPS pose.
"""

from __future__ import annotations

import numpy as np

from .config import EnvConfig
from .controller import (
    BraitenbergAvoidance,
    BumperReflex,
    CollisionPrediction,
    GoalSeeking,
    Proposal,
    Subsumption,
)
from .dynamics import SkidSteer
from .state import ASSIGNED, FREE

PARKED_WITHIN = 0.1  # m: a backing-off robot stops this close to its parking goal
PARK_TIMEOUT = 10.0  # s: a robot that cannot reach its parking goal gives up after this


class Pilot:
    """Goals and the four controller layers for a team of ``m`` robots."""

    def __init__(self, cfg: EnvConfig, drive: SkidSteer) -> None:
        self.cfg = cfg
        angles = np.asarray(cfg.sensors.ir_angles)
        self.goal_layer = GoalSeeking(cfg.controller, drive)
        self.avoid_layer = BraitenbergAvoidance(cfg.controller, drive, angles)
        self.predict_layer = CollisionPrediction(cfg.controller, drive)
        self.bump_layer = BumperReflex(cfg.controller, drive, angles)
        self.arbiter = Subsumption()
        self.predict_every = int(round(cfg.controller.predict_period / cfg.control_period))
        margin = cfg.robot.radius + 0.05
        hw, hh = cfg.arena.width / 2 - margin, cfg.arena.height / 2 - margin
        self._low, self._high = np.array([-hw, -hh]), np.array([hw, hh])
        self.reset(cfg.num_robots)

    def reset(self, m: int) -> None:
        self.parking = np.zeros(m, dtype=bool)
        self.park_goal = np.zeros((m, 2))
        self.park_until = np.zeros(m)
        self.time = 0.0
        self.layer = np.zeros(m, dtype=np.int64)
        self.ticks = 0
        self._prediction: Proposal | None = None
        self.bump_layer.reset(m)
        self.predict_layer.reset()

    def _park(self, robot: int, goal: np.ndarray) -> None:
        self.park_goal[robot] = np.clip(goal, self._low, self._high)
        self.parking[robot] = True
        self.park_until[robot] = self.time + PARK_TIMEOUT

    def back_off(self, robot: int, pose: np.ndarray, task_xy: np.ndarray) -> None:
        """After inspecting the task at ``task_xy`` (m), back off to the clearance distance,
        away from the centroid (straight back when exactly on it)."""
        clearance = self.cfg.inspection.clearance
        if clearance <= 0:
            return
        away = pose[:2] - task_xy
        norm = float(np.hypot(*away))
        if norm < 1e-6:
            away, norm = -np.array([np.cos(pose[2]), np.sin(pose[2])]), 1.0
        self._park(robot, task_xy + away / norm * clearance)

    def give_way(self, touching: list[tuple[int, int]], status: np.ndarray,
                 poses: np.ndarray) -> None:
        """Free robots in ``touching`` pairs with a moving teammate drive away from it."""
        moving = (status == ASSIGNED) | self.parking
        step = self.cfg.controller.yield_distance
        for a, b in touching:
            for me, other in ((a, b), (b, a)):
                if status[me] == FREE and not self.parking[me] and moving[other]:
                    away = poses[me, :2] - poses[other, :2]
                    norm = max(float(np.hypot(*away)), 1e-6)
                    self._park(me, poses[me, :2] + away / norm * step)

    def stop(self, robot: int) -> None:
        """Forget a robot's parking goal (it got a task, or retired)."""
        self.parking[robot] = False

    def steer(self, pose: np.ndarray, status: np.ndarray, goal: np.ndarray, ir: np.ndarray,
              bumpers: np.ndarray, speed: np.ndarray, known: np.ndarray,
              known_time: np.ndarray, version: int, time: float
              ) -> tuple[np.ndarray, np.ndarray]:
        """Wheel speeds (m/s, left and right) for every robot. ``goal`` (m, 2) holds each
        robot's task position (ignored for robots without one); ``self.layer`` records which
        layer drove each robot."""
        self.time = time
        driving = status == ASSIGNED
        if self.parking.any():
            parked = np.hypot(*(self.park_goal - pose[:, :2]).T) < PARKED_WITHIN
            self.parking &= (status == FREE) & ~parked & (self.park_until > time)
            goal = goal.copy()
            goal[self.parking] = self.park_goal[self.parking]
            driving = driving | self.parking
        goal_dist = np.hypot(goal[:, 0] - pose[:, 0], goal[:, 1] - pose[:, 1])
        goal_dist[~driving] = np.inf
        if self._prediction is None or self.ticks % self.predict_every == 0:
            self._prediction = self.predict_layer.propose(pose, speed, known, known_time, time,
                                                          goal, goal_dist, driving, version)
        self.ticks += 1
        held = self._prediction
        prediction = Proposal(held.left, held.right, held.active & driving)
        proposals = [
            self.goal_layer.propose(pose, goal, driving),
            self.avoid_layer.propose(ir, goal_dist, driving),
            prediction,
            self.bump_layer.propose(bumpers, ir, driving, self.cfg.control_period),
        ]
        left, right, self.layer = self.arbiter.combine(proposals)
        return left, right
