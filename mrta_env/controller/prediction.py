"""Collision prediction from teammates' broadcast poses (thesis 4.1.1)."""

from __future__ import annotations

import numpy as np

from ..config import ControllerConfig
from ..dynamics import SkidSteer
from .base import Proposal

MIN_SPEED = 0.02  # m/s; slower robots are treated as standing still


def _cross(ax: np.ndarray, ay: np.ndarray, bx: np.ndarray, by: np.ndarray) -> np.ndarray:
    return ax * by - ay * bx


class CollisionPrediction:
    """The highest layer. Each robot looks at its closest teammate (from the last pose that
    teammate broadcast, dead-reckoned to now) within ``predict_radius`` (m):

    * crossing paths: the intersection of the two straight-line trajectories, and each robot's
      time to reach it at its current speed; a collision is likely when both times lie ahead,
      under ``predict_horizon`` (s), and within ``predict_window`` (s) of each other. The
      robot that would arrive later (on a tie, the higher index) gives way;
    * blocked path: the teammate sits within ``safety_distance`` (m) of the path ahead,
      nearer than the goal (parked robots, head-on and parallel paths, which have no
      crossing). The robot steers away from the teammate's side (right on a tie), so two
      robots meeting head on both keep right.

    Evasive action: slow to 30 % of top speed and turn away at half the top spin rate.
    """

    def __init__(self, cfg: ControllerConfig, drive: SkidSteer) -> None:
        self.cfg = cfg
        self.drive = drive

    def closest(self, pose: np.ndarray, known: np.ndarray, known_time: np.ndarray,
                time: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Closest known teammate of each robot: (index (m,), dead-reckoned pose (m, 5),
        distance (m,) m, inf when none is known)."""
        m = len(pose)
        age = np.where(np.isfinite(known_time), time - known_time, 0.0)
        heading = known[:, :, 2]
        adv = known[:, :, 3] * age
        px = known[:, :, 0] + np.cos(heading) * adv
        py = known[:, :, 1] + np.sin(heading) * adv
        d2 = (px - pose[:, 0:1]) ** 2 + (py - pose[:, 1:2]) ** 2
        d2 = np.where(np.isfinite(known_time), d2, np.inf)
        d2[np.arange(m), np.arange(m)] = np.inf
        j = np.argmin(d2, axis=1) if m > 1 else np.zeros(m, dtype=np.intp)
        rows = np.arange(m)
        other = known[rows, j].copy()
        other[:, 0] = px[rows, j]
        other[:, 1] = py[rows, j]
        return j, other, np.sqrt(d2[rows, j])

    def propose(self, pose: np.ndarray, speed: np.ndarray, known: np.ndarray,
                known_time: np.ndarray, time: float, goal: np.ndarray, goal_dist: np.ndarray,
                moving: np.ndarray) -> Proposal:
        """``pose`` (m, 3) own GPS pose, ``speed`` (m,) own forward speed (m/s), ``known``
        (m, m, 5) and ``known_time`` (m, m) from the radio, ``goal`` (m, 2) m and
        ``goal_dist`` (m,) m. Teammates within ``safety_distance`` of a robot's goal are
        left to the bumpers: the robot must get there anyway."""
        cfg = self.cfg
        m = len(pose)
        if m < 2:
            return Proposal.idle(m)
        j, other, dist = self.closest(pose, known, known_time, time)
        ux, uy = np.cos(pose[:, 2]), np.sin(pose[:, 2])
        ox, oy = np.cos(other[:, 2]), np.sin(other[:, 2])
        rx, ry = other[:, 0] - pose[:, 0], other[:, 1] - pose[:, 1]
        v_me, v_it = speed, other[:, 3]
        sgn_me = np.where(v_me < 0, -1.0, 1.0)
        sgn_it = np.where(v_it < 0, -1.0, 1.0)
        at_goal = np.hypot(other[:, 0] - goal[:, 0], other[:, 1] - goal[:, 1])
        near = moving & (dist < cfg.predict_radius) & (at_goal > cfg.safety_distance)

        denom = _cross(ux, uy, ox, oy)
        crossing = np.abs(denom) > 1e-3
        safe = np.where(crossing, denom, 1.0)
        s_me = _cross(rx, ry, ox, oy) / safe * sgn_me
        s_it = _cross(rx, ry, ux, uy) / safe * sgn_it
        t_me = np.where(np.abs(v_me) > MIN_SPEED, s_me / np.maximum(np.abs(v_me), MIN_SPEED),
                        np.inf)
        t_it = np.where(np.abs(v_it) > MIN_SPEED, s_it / np.maximum(np.abs(v_it), MIN_SPEED),
                        np.inf)
        arrive_later = (t_me > t_it) | ((t_me == t_it) & (np.arange(m) > j))
        both_finite = np.isfinite(t_me) & np.isfinite(t_it)
        gap = np.abs(np.where(both_finite, np.where(both_finite, t_me, 0.0)
                              - np.where(both_finite, t_it, 0.0), np.inf))
        cross_risk = (near & crossing & both_finite & (s_me > 0) & (s_it > 0)
                      & (t_me < cfg.predict_horizon) & (gap < cfg.predict_window)
                      & (s_me < goal_dist) & arrive_later)

        ahead = rx * ux + ry * uy
        lateral = _cross(ux, uy, rx, ry)
        reach = np.maximum(np.abs(v_me) * cfg.predict_horizon, cfg.safety_distance)
        path_risk = (near & (ahead > 0) & (ahead < reach) & (ahead < goal_dist)
                     & (np.abs(lateral) < cfg.safety_distance))

        active = cross_risk | path_risk
        top = self.drive.cfg.max_wheel_speed
        spin = self.drive.cfg.max_angular_speed
        away = np.where(lateral > 0, -1.0, np.where(lateral < 0, 1.0, -1.0))
        turn = np.where(path_risk, away, -1.0)
        v = np.full(m, 0.3 * top)
        w = turn * 0.5 * spin
        left, right = self.drive.limit_wheels(*self.drive.twist_to_wheels(v, w))
        return Proposal(left, right, active)
