"""Where each robot drives, and the subsumption controller that drives it there.

A robot holding a task drives to the task. After an inspection a robot left without a new
task backs off to ``inspection.clearance`` (m) from the centroid, so that the next inspector
can reach it; a free robot that a moving teammate pushes gives way, driving
``controller.yield_distance`` (m) away from it; either manoeuvre ends within
``controller.parked_within`` (m) of the parking goal or is abandoned after
``controller.park_timeout`` seconds if the robot cannot get there. Otherwise a free robot
stands still. Goals are set from the robot's own GPS pose.

The layers, from the lowest priority to the highest: goal seeking, Braitenberg avoidance,
collision prediction (computed every ``controller.predict_period`` and held in between), the
bumper reflex. Each proposes a twist from one shared :class:`Perception`; the
:class:`Subsumption` arbiter picks by priority.
"""

from __future__ import annotations

import numpy as np

from ...config import EnvConfig
from .. import fmath
from ..dynamics import SkidSteer
from ..records import ASSIGNED, FREE, RETIRED
from .arbiter import Subsumption
from .avoidance import BraitenbergAvoidance
from .bumper import BumperReflex
from .goal import GoalSeeking
from .perception import Perception, Proposal, Senses
from .prediction import CollisionPrediction


class Pilot:
    """Goals and the four controller layers for a team of ``m`` robots."""

    def __init__(self, cfg: EnvConfig, drive: SkidSteer) -> None:
        self.cfg = cfg
        ctrl = cfg.controller
        angles = np.asarray(cfg.sensors.ir_angles)
        self.predict_layer = CollisionPrediction(ctrl, drive, cfg.radio)
        self.bump_layer = BumperReflex(ctrl, drive, angles)
        self.arbiter = Subsumption([GoalSeeking(ctrl, drive),
                                    BraitenbergAvoidance(ctrl, drive, angles),
                                    self.predict_layer, self.bump_layer])
        self.predict_every = int(round(ctrl.predict_period / cfg.control_period))
        margin = cfg.robot.radius + ctrl.park_wall_margin
        hw, hh = cfg.arena.width / 2 - margin, cfg.arena.height / 2 - margin
        self._low, self._high = np.array([-hw, -hh]), np.array([hw, hh])
        self.reset(cfg.num_robots)

    @property
    def layer_names(self) -> tuple[str, ...]:
        """Names indexed by :attr:`layer` (``"stop"`` first)."""
        return self.arbiter.names

    def reset(self, m: int) -> None:
        """Forget every goal and manoeuvre (a new episode of ``m`` robots)."""
        self.parking = np.zeros(m, dtype=bool)
        self.park_goal = np.zeros((m, 2))
        self.park_until = np.zeros(m)
        self.time = 0.0
        self.layer = np.zeros(m, dtype=np.int64)
        self.ticks = 0
        self._prediction: Proposal | None = None
        self.bump_layer.reset(m)
        self.predict_layer.reset()

    def park(self, robot: int, goal: np.ndarray) -> None:
        """Drive free ``robot`` to ``goal`` (m, kept off the walls) and stop there (or give
        up after ``controller.park_timeout`` s)."""
        self.park_goal[robot] = np.clip(goal, self._low, self._high)
        self.parking[robot] = True
        self.park_until[robot] = self.time + self.cfg.controller.park_timeout

    def give_way_from(self, robot: int, pose: np.ndarray, xy: np.ndarray) -> None:
        """Drive ``controller.yield_distance`` (m) straight away from the point ``xy``."""
        away = pose[:2] - xy
        norm = float(np.hypot(*away))
        if norm < 1e-6:
            away, norm = -np.array([fmath.cos(pose[2]), fmath.sin(pose[2])]), 1.0
        self.park(robot, pose[:2] + away / norm * self.cfg.controller.yield_distance)

    def back_off(self, robot: int, pose: np.ndarray, task_xy: np.ndarray) -> None:
        """After inspecting the task at ``task_xy`` (m), back off to the clearance distance,
        away from the centroid (straight back when exactly on it)."""
        clearance = self.cfg.inspection.clearance
        if clearance <= 0:
            return
        away = pose[:2] - task_xy
        norm = float(np.hypot(*away))
        if norm < 1e-6:
            away, norm = -np.array([fmath.cos(pose[2]), fmath.sin(pose[2])]), 1.0
        self.park(robot, task_xy + away / norm * clearance)

    def give_way(self, touching: list[tuple[int, int]], status: np.ndarray,
                 poses: np.ndarray) -> None:
        """Free robots in ``touching`` pairs with a moving teammate drive away from it (and
        retired ones that stay on the floor: parked robots make way too)."""
        moving = (status == ASSIGNED) | self.parking
        step = self.cfg.controller.yield_distance
        yielding = self.yielding(status)
        for a, b in touching:
            for me, other in ((a, b), (b, a)):
                if yielding[me] and not self.parking[me] and moving[other]:
                    away = poses[me, :2] - poses[other, :2]
                    norm = max(float(np.hypot(*away)), 1e-6)
                    self.park(me, poses[me, :2] + away / norm * step)

    def yielding(self, status: np.ndarray) -> np.ndarray:
        """(m,) bool: robots that give way and may park: the free ones, and the retired ones
        when ``retired_robots="stay"``."""
        if self.cfg.retired_robots == "stay":
            return (status == FREE) | (status == RETIRED)
        return status == FREE

    def stop(self, robot: int) -> None:
        """Forget a robot's parking goal (it got a task, or retired)."""
        self.parking[robot] = False

    def steer(self, senses: Senses, status: np.ndarray, task_goal: np.ndarray,
              explore: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
        """The commanded twist ``(v, w)`` (m/s, rad/s) of every robot. ``task_goal`` (m, 2)
        holds each robot's task position (ignored for robots without one), or for the
        ``explore`` robots ((m,) bool; discovery) their coverage target, which the goal layer
        drives them to as to a task; :attr:`layer` records which layer drove each robot (an
        index into :attr:`layer_names`)."""
        time = senses.time
        pose = senses.pose
        self.time = time
        driving = status == ASSIGNED
        if explore is not None:
            driving = driving | explore
        goal = task_goal
        if self.parking.any():
            parked = (np.hypot(*(self.park_goal - pose[:, :2]).T)
                      < self.cfg.controller.parked_within)
            self.parking &= self.yielding(status) & ~parked & (self.park_until > time)
            goal = goal.copy()
            goal[self.parking] = self.park_goal[self.parking]
            driving = driving | self.parking
        goal_dist = np.hypot(goal[:, 0] - pose[:, 0], goal[:, 1] - pose[:, 1])
        goal_dist[~driving] = np.inf
        perception = Perception.of(senses, goal, goal_dist, driving)
        goal_layer, avoid_layer, predict_layer, bump_layer = self.arbiter.layers
        if self._prediction is None or self.ticks % self.predict_every == 0:
            self._prediction = predict_layer.propose(perception)
        self.ticks += 1
        held = self._prediction
        proposals = [goal_layer.propose(perception), avoid_layer.propose(perception),
                     Proposal(held.v, held.w, held.active & driving),
                     bump_layer.propose(perception)]
        v, w, self.layer = self.arbiter.combine(proposals)
        return v, w
