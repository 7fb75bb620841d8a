"""What the controller layers share: one perception record in, one twist proposal out."""

from __future__ import annotations

from dataclasses import dataclass, fields

import numpy as np


@dataclass(frozen=True)
class Senses:
    """What the sensors and the radio give at one control tick (arrays over m robots).

    ``time`` (s) and ``dt`` (s, the control period); ``pose`` (m, 3) own GPS pose x, y (m),
    heading (rad); ``speed`` (m,) forward speed (m/s); ``ir`` (m, k) IR ranges (m); ``bumpers``
    (m, 2) bool (left, right); ``known_pose`` (m, m, 6) the last pose broadcast each robot
    received from each teammate (x, y, heading, speed, yaw rate), sent at ``known_time``
    (m, m) s (-inf: none yet); ``deliveries`` counts pose deliveries so far.
    """

    time: float
    dt: float
    pose: np.ndarray
    speed: np.ndarray
    ir: np.ndarray
    bumpers: np.ndarray
    known_pose: np.ndarray
    known_time: np.ndarray
    deliveries: int


@dataclass(frozen=True)
class Perception(Senses):
    """The :class:`Senses` of every robot and where it drives: ``goal`` (m, 2) m (ignored
    where ``driving`` is False), ``goal_dist`` (m,) m (inf where not driving), ``driving``
    (m,) bool robots that have somewhere to go. Every controller layer reads this one
    record."""

    goal: np.ndarray
    goal_dist: np.ndarray
    driving: np.ndarray

    @classmethod
    def of(cls, senses: Senses, goal: np.ndarray, goal_dist: np.ndarray,
           driving: np.ndarray) -> Perception:
        """The senses with where each robot drives."""
        return cls(**{f.name: getattr(senses, f.name) for f in fields(Senses)}, goal=goal,
                   goal_dist=goal_dist, driving=driving)


@dataclass
class Proposal:
    """A layer's command for every robot, as a twist: forward speed ``v`` (m/s) and yaw rate
    ``w`` (rad/s), already within the wheel speed limit; ``active`` marks the robots the layer
    wants to drive."""

    v: np.ndarray
    w: np.ndarray
    active: np.ndarray

    @classmethod
    def idle(cls, m: int) -> Proposal:
        """A proposal that drives no robot."""
        return cls(np.zeros(m), np.zeros(m), np.zeros(m, dtype=bool))
