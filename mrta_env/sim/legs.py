"""The kinematic model's legs: a robot's straight drive from where it stands to its task's
centroid, after an optional turn in place (see :mod:`mrta_env.sim.kinematic`).

:class:`LegsMixin` starts, stops and ends legs and says where the legs put every robot at a
time; it is a base of :class:`~mrta_env.sim.kinematic.KinematicWorld` and works on its leg
state (``leg_from``, ``leg_to``, ``leg_delta`` m; ``leg_t0``, ``turn_end``, ``leg_t1``,
``leg_end`` s; ``leg_rate`` 1/s; ``heading_to`` rad), not on its own.
"""

from __future__ import annotations

import numpy as np

from . import fmath
from .geometry import wrap_angle

__all__ = ["EPS", "LegsMixin"]

EPS = 1e-9  # s: times this close count as equal


class LegsMixin:
    """Straight legs at constant speed ``v_top`` (m/s), turning at ``spin`` (rad/s)."""

    def _start_legs(self, starting: np.ndarray) -> None:
        """Start the legs of the ``starting`` robots (indices) toward their tasks now."""
        goal = self.board.xy[self.task[starting]]
        delta = goal - self.pos[starting]
        dist = np.hypot(delta[:, 0], delta[:, 1])
        heading = np.where(dist > 0, fmath.arctan2(delta[:, 1], delta[:, 0]), self.angle[starting])
        # the time turning in place (s): none unless kinematic.turn_in_place
        turn = (np.abs(wrap_angle(heading - self.angle[starting])) / self.spin if self.turns
                else 0.0)
        # fraction of the leg per second (1/s); 0 marks a leg of length 0 (already there)
        rate = np.where(dist > 0, self.v_top / np.maximum(dist, 1e-300), 0.0)
        self._store_leg(starting, goal, delta, dist, rate, heading, turn)

    def _start_leg(self, robot: int) -> None:
        """:meth:`_start_legs` for one robot, on numpy scalars (the same ufuncs, so the same
        bits; a few times cheaper than indexing with an array of one)."""
        goal = self.board.xy[self.task[robot]]
        delta = goal - self.pos[robot]
        dist = np.hypot(delta[0], delta[1])
        heading = fmath.arctan2(delta[1], delta[0]) if dist > 0 else self.angle[robot]
        turn = (np.abs(wrap_angle(heading - self.angle[robot])) / self.spin if self.turns
                else 0.0)
        rate = self.v_top / np.maximum(dist, 1e-300) if dist > 0 else 0.0
        self._store_leg(robot, goal, delta, dist, rate, heading, turn)

    def _store_leg(self, which: np.ndarray | int, goal: np.ndarray, delta: np.ndarray,
                   dist: np.ndarray | float, rate: np.ndarray | float,
                   heading: np.ndarray | float, turn: np.ndarray | float) -> None:
        """Write the leg state of ``which`` (indices or one robot): from here to ``goal`` (m;
        ``delta`` = goal - here, ``dist`` its length), ``rate`` (1/s), ``heading`` (rad),
        after ``turn`` s turning in place, starting now."""
        self.leg_from[which] = self.pos[which]
        self.leg_to[which] = goal
        self.leg_delta[which] = delta
        self.leg_rate[which] = rate
        self.leg_t0[which] = self.time
        self.turn_end[which] = self.time + turn
        arrival = self.time + turn + dist / self.v_top
        self.leg_t1[which] = arrival
        self.leg_end[which] = arrival - EPS
        self.heading_to[which] = heading

    def _stop_leg(self, robot: int) -> None:
        """``robot`` stops where it is now."""
        self.leg_from[robot] = self.pos[robot]
        self.leg_to[robot] = self.pos[robot]
        self.leg_delta[robot] = 0.0
        self.leg_t1[robot] = np.inf
        self.leg_end[robot] = np.inf
        self.dwell_end[robot] = np.inf

    def _at(self, t: float | np.ndarray, driving: np.ndarray
            ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Where the ``driving`` robots' legs put every robot at time ``t`` (s): positions
        (m, 2) m, headings (m,) rad, forward speeds (m,) m/s and which robots roll (past
        their turn). Robots off a leg have ``leg_from == leg_to`` at their position and a
        zero ``leg_delta``, as has a leg of length 0: whatever fraction of the leg the clock
        gives them, they stay where they are. ``t`` may be a (k, 1) column of times: then
        the results have a leading axis of k (but for the headings without turning in
        place, which are the same at every time: (m,))."""
        turn_end = self.turn_end
        rolling = driving & (t > turn_end)
        # the fraction of the leg driven: 0 while turning, 1 from the arrival on (without
        # turning in place every leg starts at its claim, at or before t: no clip at 0)
        frac = (t - turn_end) * self.leg_rate
        if self.turns:
            frac = np.maximum(frac, 0.0)
        frac = np.minimum(frac, 1.0)
        pos = self.leg_from + self.leg_delta * frac[..., None]
        angle = np.where(rolling if self.turns else driving, self.heading_to, self.angle)
        speed = self.v_top * (rolling & (t < self.leg_end))
        return pos, angle, speed, rolling

    def _end_legs(self, robots: int | np.ndarray) -> None:
        """The ``robots`` (an index or indices) reached the ends of their legs: they stand
        there, off any leg."""
        self.pos[robots] = self.leg_to[robots]
        self.leg_from[robots] = self.leg_to[robots]
        self.leg_delta[robots] = 0.0
        self.leg_t1[robots] = np.inf
        self.leg_end[robots] = np.inf
