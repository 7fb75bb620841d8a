"""Collision prediction from teammates' broadcast poses (thesis 4.1.1)."""

from __future__ import annotations

import numpy as np

from ...config import ControllerConfig, RadioConfig
from .. import fmath
from ..dynamics import SkidSteer
from .perception import Perception, Proposal

MIN_SPEED = 0.02  # m/s; slower robots are treated as standing still


class CollisionPrediction:
    """The layer below the bumper reflex. Each robot looks at its closest teammate (from the
    last pose that teammate broadcast, dead-reckoned to now) within ``predict_radius`` (m),
    among those heard within the last :attr:`max_age` (s; ``controller.predict_max_age``,
    by default four pose periods plus the radio's latency): a teammate that stopped
    broadcasting (it retired or failed) is left to the IR sensors and the bumpers, which see
    it if it is still on the floor. (Earlier versions avoided every teammate ever heard at
    its last pose, also one lifted off the floor: in a lookahead run at 20 robots on
    ``t12_w07`` the robot with the last inspection crawled at ``evade_speed`` for 6 s past
    the last poses of teammates that had retired there.) The cases:

    * crossing paths: the intersection of the two straight-line trajectories, and each robot's
      time to reach it at its current speed; a collision is likely when both times lie ahead,
      under ``predict_horizon`` (s), and within ``predict_window`` (s) of each other. The
      robot that would arrive later (on a tie, the higher index) gives way;
    * blocked path: the teammate sits within ``safety_distance`` (m) of the path ahead,
      nearer than the goal (parked robots, head-on and parallel paths, which have no
      crossing). The robot steers away from the teammate's side (right on a tie). For an
      oncoming teammate (moving, travel directions more than 90 degrees apart) the side is
      taken in a frame both robots share, along the difference of their travel directions:
      both then find the other on the same side and turn the same way in their own frames,
      so two robots meeting head on both keep right (or both keep left), also when their
      headings are tilted. (Each robot's own heading as the frame, the rule of earlier
      versions, can make one see the other on its left and the other on its right when the
      headings are tilted: both then turn towards the same side of the arena and drift
      along together, measured here to cost 13-19 s on a 4.6 m exchange of two tasks.)
      ``head_on_frame="own"`` in :class:`~mrta_env.config.ControllerConfig` restores it;
    * side by side: a moving teammate beside me, within ``safety_distance`` (m), heading
      within 60 degrees of my heading. Two such robots whose goals lie across each other's
      paths would keep steering into each other while their obstacle avoidance keeps
      steering them apart, and drift along together; the robot with the higher index stops
      until the other has moved on.

    Evasive action: slow to ``evade_speed`` of the top speed and turn away at
    ``evade_turn_rate`` of the top spin rate; giving way to a teammate that is too close: stand
    still. Side by side means heading within ``arccos(parallel_cos)`` of each other.
    """

    name = "predict"

    def __init__(self, cfg: ControllerConfig, drive: SkidSteer,
                 radio: RadioConfig | None = None) -> None:
        self.cfg = cfg
        self.drive = drive
        radio = RadioConfig() if radio is None else radio
        self.max_age = cfg.prediction_age_limit(radio.pose_period, radio.latency)  # s
        top = drive.cfg.max_wheel_speed
        spin = cfg.evade_turn_rate * drive.cfg.max_angular_speed
        # the two evasive twists: veer right or veer left at evade_speed
        self.veer_right = drive.feasible(np.array([cfg.evade_speed * top]), np.array([-spin]))
        self.veer_left = drive.feasible(np.array([cfg.evade_speed * top]), np.array([spin]))
        self.reset()

    def reset(self) -> None:
        """Forget the cached choice of closest teammates."""
        self._chosen: tuple[int, np.ndarray] | None = None

    def closest(self, pose: np.ndarray, known: np.ndarray, known_time: np.ndarray,
                time: float, version: int | None = None
                ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Closest known teammate of each robot by its last broadcast position: (index (m,),
        its pose dead-reckoned to ``time`` (m, 5), distance (m,) m, inf when none known).

        The choice is made again whenever new broadcasts have arrived (``version`` changed);
        in between, the same teammate is tracked, dead-reckoned from its last broadcast."""
        m = len(pose)
        rows = np.arange(m)
        cached = self._chosen
        if version is not None and cached is not None and cached[0] == version:
            j = cached[1]
        else:
            d2 = (known[:, :, 0] - pose[:, 0:1]) ** 2 + (known[:, :, 1] - pose[:, 1:2]) ** 2
            d2[~np.isfinite(known_time) | (time - known_time > self.max_age)] = np.inf
            d2.flat[:: m + 1] = np.inf
            j = np.argmin(d2, axis=1)
            if version is not None:
                self._chosen = (version, j)
        other = known[rows, j]
        sent = known_time[rows, j]
        age = np.where(np.isfinite(sent), time - np.where(np.isfinite(sent), sent, time), 0.0)
        adv = other[:, 3] * age
        other[:, 0] += fmath.cos(other[:, 2]) * adv
        other[:, 1] += fmath.sin(other[:, 2]) * adv
        dist = np.hypot(other[:, 0] - pose[:, 0], other[:, 1] - pose[:, 1])
        dist[~np.isfinite(sent) | (age > self.max_age) | (j == rows)] = np.inf
        return j, other, dist

    def propose(self, p: Perception) -> Proposal:
        """Evasive action for driving robots from the teammates' broadcast poses.
        Teammates within ``safety_distance`` of a robot's goal are left to the bumpers: the
        robot must get there anyway."""
        cfg = self.cfg
        pose, speed, goal, goal_dist, moving = p.pose, p.speed, p.goal, p.goal_dist, p.driving
        m = len(pose)
        if m < 2 or not moving.any():
            return Proposal.idle(m)
        j, other, dist = self.closest(pose, p.known_pose, p.known_time, p.time, p.deliveries)
        at_goal = np.hypot(other[:, 0] - goal[:, 0], other[:, 1] - goal[:, 1])
        near = moving & (dist < cfg.predict_radius) & (at_goal > cfg.safety_distance)
        if not near.any():
            return Proposal.idle(m)
        ux, uy = fmath.cos(pose[:, 2]), fmath.sin(pose[:, 2])
        rx, ry = other[:, 0] - pose[:, 0], other[:, 1] - pose[:, 1]
        ahead = rx * ux + ry * uy
        lateral = ux * ry - uy * rx
        reach = np.maximum(np.abs(speed) * cfg.predict_horizon, cfg.safety_distance)
        path_risk = (near & (ahead > 0) & (ahead < reach) & (ahead < goal_dist)
                     & (np.abs(lateral) < cfg.safety_distance))
        cross_risk = near & self._crossing_risk(pose, speed, other, j, rx, ry, ux, uy,
                                                goal_dist)
        # side by side: the teammate is beside me (not ahead), heading my way
        beside = np.abs(lateral) > np.abs(ahead)
        parallel = (ux * fmath.cos(other[:, 2]) + uy * fmath.sin(other[:, 2])) > cfg.parallel_cos
        wait = (near & (dist < cfg.safety_distance) & (np.abs(other[:, 3]) > MIN_SPEED)
                & beside & parallel & (j < np.arange(m)))
        active = cross_risk | path_risk | wait
        veer_left = path_risk & (self._side(speed, other, rx, ry, ux, uy, lateral) < 0)
        go = ~wait
        v = np.where(veer_left, self.veer_left[0][0], self.veer_right[0][0]) * go
        w = np.where(veer_left, self.veer_left[1][0], self.veer_right[1][0]) * go
        return Proposal(v, w, active)

    def _side(self, speed: np.ndarray, other: np.ndarray, rx: np.ndarray, ry: np.ndarray,
              ux: np.ndarray, uy: np.ndarray, lateral: np.ndarray) -> np.ndarray:
        """Which side the teammate is on (> 0 left, < 0 right, 0 dead ahead): in my own
        frame (``lateral``; ``ux, uy`` my heading), or for an oncoming teammate with
        ``head_on_frame="shared"`` along the difference of the two travel directions, which
        both robots see with the same sign."""
        if self.cfg.head_on_frame == "own":
            return lateral
        me = np.where(speed < 0, -1.0, 1.0)
        it = np.where(other[:, 3] < 0, -1.0, 1.0)
        mx, my = me * ux, me * uy
        ix, iy = it * fmath.cos(other[:, 2]), it * fmath.sin(other[:, 2])
        oncoming = (np.abs(other[:, 3]) > MIN_SPEED) & (mx * ix + my * iy < 0)
        dx, dy = mx - ix, my - iy
        return np.where(oncoming, dx * ry - dy * rx, lateral)

    def _crossing_risk(self, pose: np.ndarray, speed: np.ndarray, other: np.ndarray,
                       j: np.ndarray, rx: np.ndarray, ry: np.ndarray, ux: np.ndarray,
                       uy: np.ndarray, goal_dist: np.ndarray) -> np.ndarray:
        """Both robots reach the crossing of their straight paths soon and close together
        in time, and this robot gets there later (on a tie: has the higher index)."""
        cfg = self.cfg
        ox, oy = fmath.cos(other[:, 2]), fmath.sin(other[:, 2])
        denom = ux * oy - uy * ox
        crossing = np.abs(denom) > 1e-3
        safe = np.where(crossing, denom, 1.0)
        v_me, v_it = np.abs(speed), np.abs(other[:, 3])
        moving = (v_me > MIN_SPEED) & (v_it > MIN_SPEED) & crossing
        s_me = (rx * oy - ry * ox) / safe * np.where(speed < 0, -1.0, 1.0)
        s_it = (rx * uy - ry * ux) / safe * np.where(other[:, 3] < 0, -1.0, 1.0)
        t_me = s_me / np.maximum(v_me, MIN_SPEED)
        t_it = s_it / np.maximum(v_it, MIN_SPEED)
        later = (t_me > t_it) | ((t_me == t_it) & (np.arange(len(pose)) > j))
        return (moving & (s_me > 0) & (s_it > 0) & (t_me < cfg.predict_horizon)
                & (np.abs(t_me - t_it) < cfg.predict_window) & (s_me < goal_dist) & later)
