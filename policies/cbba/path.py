"""CBBA's scoring model: one robot's path of inspections in the kinematic planning model,
and the marginal score of inserting a task into it.

The model (the env's kinematic motion model and its rules, as far as one robot can plan
alone): the robot is free at ``start_xy`` (m) at ``start_time`` (s); it drives straight
lines at ``speed`` (m/s) and stays ``dwell`` s at each task. It may leave for a task only
when the task is free (the env lets a robot claim a task that nobody holds): a task that a
teammate holds now has a ``release`` time (s), the teammate's estimated arrival there plus
the dwell (-inf: nobody holds it). So along a path ``j_1, j_2, ...`` the robot departs for
``j_k`` at ``max(done_{k-1}, release[j_k])`` and is done there ``dist / speed + dwell``
later. The wait ``max(0, release - done_{k-1})`` is the item's *slack*: a delay upstream is
absorbed by it (and a gain upstream is lost in it).

The score of a path is the sum over its inspections of ``horizon - done_k`` (s): a slot
done at time t is worth ``horizon - t``, so the team's total score is ``horizon`` times the
slots it plans minus the sum of their completion times (the "negative completion time"
reading; ``horizon`` is a constant far beyond any episode so that every planned slot is
worth more than none). Completion times are absolute (s of the episode), so that bids built
by different robots at different times compare.

The marginal score of inserting task j at position p is ``horizon - done_j`` minus the delay
it causes to every later item of the path. Each robot's score depends on its own path only
(the slots its teammates hold are not in it: two robots that won slots of one task may both
plan to be there first, and the world then makes one wait); so CBBA's assumptions hold.
Marginal scores of this kind are not always diminishing (a new task near an old one can make
a third cheaper to insert), so the bids are *warped* (:func:`policies.cbba.bundle.build`):
a bid is at most the bid of the item added before it, which gives the diminishing marginal
gain that CBBA's convergence argument needs.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

__all__ = ["HORIZON", "PathModel"]

HORIZON = 1.0e5  # s: a slot done at time t is worth HORIZON - t


@dataclass(frozen=True)
class PathModel:
    """One robot's planning model at one decision (see the module docstring).

    ``start_xy`` (2,) m and ``start_time`` s: where and when the robot is next free;
    ``task_xy`` (n, 2) m; ``release`` (n,) s: when each task is free to leave for (-inf:
    now); ``speed`` m/s; ``dwell`` s; ``horizon`` s."""

    start_xy: np.ndarray
    start_time: float
    task_xy: np.ndarray
    release: np.ndarray
    speed: float
    dwell: float = 0.0
    horizon: float = HORIZON

    def __post_init__(self) -> None:
        if not self.speed > 0:
            raise ValueError(f"the planning model needs a speed > 0 m/s, got {self.speed}")
        if not self.dwell >= 0:
            raise ValueError(f"the dwell time must be >= 0 s, got {self.dwell}")

    def schedule(self, tasks: list[int]) -> tuple[list[float], list[float]]:
        """``(done, slack)`` along the path ``tasks``: when each inspection is done (s) and
        how long the robot waits before leaving for it (s, a held task's release)."""
        t = float(self.start_time)
        x, y = float(self.start_xy[0]), float(self.start_xy[1])
        done, slack = [], []
        for j in tasks:
            tx, ty = float(self.task_xy[j, 0]), float(self.task_xy[j, 1])
            dep = max(t, float(self.release[j]))
            slack.append(dep - t)
            t = dep + math.hypot(tx - x, ty - y) / self.speed + self.dwell
            done.append(t)
            x, y = tx, ty
        return done, slack

    def score(self, tasks: list[int]) -> float:
        """The path's score: the sum of ``horizon - done`` over its inspections."""
        done, _ = self.schedule(tasks)
        return sum(self.horizon - t for t in done)

    def insertion(self, tasks: list[int], candidates: np.ndarray
                  ) -> tuple[np.ndarray, np.ndarray]:
        """For each task of ``candidates`` (k,), the best marginal score of inserting it
        into the path ``tasks`` and the position (0..len(tasks)) that gives it; ties to the
        earlier position. Vectorised over candidates and positions."""
        cand = np.asarray(candidates, dtype=np.int64)
        k, ell = len(cand), len(tasks)
        done, slack = self.schedule(tasks)
        prev_done = np.array([self.start_time, *done])  # (ell + 1,)
        places = np.vstack([np.asarray(self.start_xy, float)[None, :],
                            self.task_xy[np.asarray(tasks, dtype=np.int64)]])  # (ell + 1, 2)
        cxy = self.task_xy[cand]  # (k, 2)
        rel = self.release[cand]
        dep = np.maximum(prev_done[None, :], rel[:, None])
        d_in = np.hypot(places[None, :, 0] - cxy[:, None, 0], places[None, :, 1] - cxy[:, None, 1])
        done_c = dep + d_in / self.speed + self.dwell  # (k, ell + 1)
        gain = self.horizon - done_c
        if ell:
            nxt = np.asarray(tasks, dtype=np.int64)
            nxy = self.task_xy[nxt]  # (ell, 2)
            rel_next = self.release[nxt]
            d_out = np.hypot(cxy[:, None, 0] - nxy[None, :, 0], cxy[:, None, 1] - nxy[None, :, 1])
            new_next = (np.maximum(done_c[:, :ell], rel_next[None, :])
                        + d_out / self.speed + self.dwell)
            # inserted before item p: item p is done ``cur`` s later (earlier if negative:
            # a held task's release can make the new way there cheaper); then each later
            # item q shifts by max(shift - slack_q, min(release_q - done_{q-1}, 0))
            cur = new_next - np.array(done)[None, :]  # (k, ell), column p
            total = cur.copy()
            floor = np.minimum(rel_next[1:] - np.array(done[:-1]), 0.0)
            for q in range(1, ell):
                cur[:, :q] = np.maximum(cur[:, :q] - slack[q], floor[q - 1])
                total[:, :q] += cur[:, :q]
            gain[:, :ell] -= total
        pos = np.argmax(gain, axis=1) if k else np.zeros(0, dtype=np.int64)
        return gain[np.arange(k), pos], pos
