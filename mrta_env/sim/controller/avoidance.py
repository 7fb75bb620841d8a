"""Braitenberg obstacle avoidance on the IR readings."""

from __future__ import annotations

import numpy as np

from ...config import ControllerConfig
from .. import fmath
from ..dynamics import SkidSteer
from .goal import goal_speed
from .perception import Perception, Proposal


class BraitenbergAvoidance:
    """Overrides goal seeking when an IR beam sees something nearer than ``avoid_distance``
    (m) and nearer than the goal, or a bumper closes.

    Each beam's activation is ``1 - reading / avoid_distance`` (0 when clear). Crossed
    connections turn the robot away from the stronger side (turn rate ``avoid_gain`` times the
    activation difference times the top spin rate) and slow it with the strongest front
    activation. When both front sides fire about equally (activations within ``avoid_tie``:
    a wall straight ahead) the robot turns right, so that the reaction is deterministic; a
    faint reading on one side alone is no tie (the robot turns away from it), unless
    ``avoid_tie_rule="difference"``, the rule of earlier versions.
    When only one side fires, the forward speed stays at least ``avoid_creep`` times the
    top speed: a robot with a teammate pressed against its side cannot turn in place (the
    contact holds its corners), and creeping forward while it turns away lets it slide
    clear (without it, two robots pressed side to front stood still for good: the bumped
    one may not back into a third robot behind it, and this one would not move). With
    ``avoid_goal_speed`` (the default) that one-sided speed is also at most goal seeking's
    (above the floor): avoidance turns a robot away from what it sees on one side but does
    not drive it faster than its goal asks, so a robot whose goal lies behind it no longer
    runs on at nearly full speed beside a teammate at the edge of its beam. A tie keeps its
    speed: in a crowd of parked robots it is the push that makes them give way. With
    ``avoid_goal_turn`` (the default) a one-sided reaction turns at least at goal seeking's
    rate when goal seeking turns the same way, away from the side that fires: the
    activation, and so the turn, is near 0 at the edge of the beam, where a robot beside a
    wall would otherwise creep along it for good with its goal behind it on the other side.
    """

    name = "avoid"

    def __init__(self, cfg: ControllerConfig, drive: SkidSteer, ir_angles: np.ndarray) -> None:
        self.cfg = cfg
        self.drive = drive
        angles = np.asarray(ir_angles, dtype=float)
        front = fmath.cos(angles) > 1e-9
        left, right = fmath.sin(angles) > 1e-9, fmath.sin(angles) < -1e-9
        self._front_left = np.flatnonzero(front & left)
        self._front_right = np.flatnonzero(front & right)

    def _side(self, act: np.ndarray, columns: np.ndarray) -> np.ndarray:
        if len(columns) == 0:
            return np.zeros(len(act))
        if len(columns) == 1:
            return act[:, columns[0]]
        return act[:, columns].max(axis=1)

    def propose(self, p: Perception) -> Proposal:
        """Turn driving robots away from what their front IR beams see."""
        cfg = self.cfg
        ir, goal_dist, moving = p.ir, p.goal_dist, p.driving
        close = ir < np.minimum(goal_dist, cfg.avoid_distance)[:, None]
        close &= moving[:, None]
        if not close.any():
            return Proposal.idle(len(ir))
        top = self.drive.cfg.max_wheel_speed
        spin = self.drive.cfg.max_angular_speed
        act = (1.0 - ir * (1.0 / cfg.avoid_distance)) * close
        fl = self._side(act, self._front_left)
        fr = self._side(act, self._front_right)
        strongest = np.maximum(fl, fr)
        diff = fl - fr
        # a near-tie (wall straight ahead) turns right, deterministically
        tie = np.abs(diff) < cfg.avoid_tie
        if cfg.avoid_tie_rule == "both_sides":
            tie &= np.minimum(fl, fr) > 0
        w = (-cfg.avoid_gain * spin) * (diff + tie * (0.5 * strongest - diff))
        slow = 1.0 - strongest
        side = slow
        if cfg.avoid_goal_speed or cfg.avoid_goal_turn:
            goal_v, err = goal_speed(cfg, 1.0, p)
            if cfg.avoid_goal_speed:  # one side only: no faster than the goal asks
                side = np.minimum(slow, goal_v)
            if cfg.avoid_goal_turn:  # one side only: away from it at least as fast as the goal
                goal_w = cfg.heading_gain * err
                faster = ~tie & (goal_w * diff < 0) & (np.abs(goal_w) > np.abs(w))
                w = np.where(faster, goal_w, w)
        v = top * np.where(tie, slow, np.maximum(side, cfg.avoid_creep))
        v, w = self.drive.feasible(v, w)
        return Proposal(v, w, strongest > 0)
