"""What the controller tests share: the default controller, drive and IR, a Perception builder."""

import numpy as np

from mrta_env.config import ControllerConfig, RobotConfig, SensorConfig
from mrta_env.sim.controller import Perception, Proposal
from mrta_env.sim.dynamics import SkidSteer

CTRL = ControllerConfig()
DRIVE = SkidSteer(RobotConfig())
ANGLES = np.asarray(SensorConfig().ir_angles)
RANGE = SensorConfig().ir_range


def perceive(pose, *, goal=None, driving=None, goal_dist=None, ir=None, bumpers=None,
             speed=None, known=None, known_time=None, time=0.0, dt=0.1):
    """A Perception of robots at ``pose`` (m, 3); unset fields are neutral (clear IR, no
    contact, standing still, no teammate heard, goal 5 m ahead)."""
    pose = np.asarray(pose, float).reshape(-1, 3)
    m = len(pose)
    goal = pose[:, :2] + [5.0, 0.0] if goal is None else np.asarray(goal, float).reshape(m, 2)
    driving = np.ones(m, bool) if driving is None else np.asarray(driving, bool)
    if goal_dist is None:
        goal_dist = np.where(driving, np.hypot(*(goal - pose[:, :2]).T), np.inf)
    ir = np.full((m, len(ANGLES)), RANGE) if ir is None else np.asarray(ir, float)
    bumpers = np.zeros((m, 2), bool) if bumpers is None else np.asarray(bumpers, bool)
    return Perception(
        time=time, dt=dt, pose=pose, speed=np.zeros(m) if speed is None else np.asarray(
            speed, float), ir=ir.reshape(m, -1), bumpers=bumpers.reshape(m, 2), goal=goal,
        goal_dist=np.asarray(goal_dist, float).reshape(m), driving=driving,
        known_pose=np.zeros((m, m, 5)) if known is None else known,
        known_time=np.full((m, m), -np.inf) if known_time is None else known_time,
        deliveries=0)


def twist(p: Proposal):
    """A proposal's (v, w)."""
    return p.v, p.w
