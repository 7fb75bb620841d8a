"""Spatial queuing with a transition matrix (thesis chapter 3, Algorithm 1).

Every robot holds the transition matrix ``M`` of the tasks still in play (Figure 3.1):
``pi_ij = (1 / d_ij) / sum_{k != i} (1 / d_ik)``, zero diagonal, so row i is the probability
of visiting task j after task i. Its state vector ``V`` holds the raw (not normalised) inverse
distances from its position to every task (equation 3.1), and its task scores are
``V M + V`` (equation 3.2): one step of look-ahead plus the present. The queue is the scores
of the tasks it may take (not complete, not held by another robot, not inspected by it) sorted
descending. Each free robot bids its queue head; the highest bid is awarded first, then the
chain reaction: a robot whose task went to a higher bid moves down its queue and rebids; a
robot whose queue empties waits for a task-performed signal.

Edge cases (distances are floored at ``min_distance``, 0.1 m by default, so every value is
finite): a single task has no successor, ``M = [[0]]`` and its score is just ``V``; a robot
standing on a task (as it does right after inspecting it) values it at ``1 / min_distance``,
so its look-ahead follows that task's row of ``M``; coincident tasks are ``min_distance``
apart and point at each other with the highest probability. With exactly two tasks in play,
``M = [[0, 1], [1, 0]]`` and both tasks score ``V1 + V2`` for every robot: such ties (and any
other) go to the nearer task (bids are the scores plus ``1e-9 V``).

Messages per decision: one BID per bid (first bid and every rebid) of each free robot with a
non-empty queue, one ACCEPT per robot awarded a task, one PERFORMED per inspection (the
task-performed signal). ``M`` is rebuilt when the set of tasks in play changes (a task
completes, or arrives); a completed task's probabilities are spread over the rest.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np

from .base import Allocator, Decision, round_messages
from .matching import RoundResult, distances, greedy_matching

__all__ = ["MIN_DISTANCE", "SpatialQueueAllocator", "spatial_queue_assign", "state_vector",
           "task_scores",
           "transition_matrix"]

MIN_DISTANCE = 0.1  # m: distances below this count as this (finite inverse distances)
TIE_BREAK = 1e-9  # bids are scores + TIE_BREAK * V: equal scores go to the nearer task


def transition_matrix(task_xy: np.ndarray, min_distance: float = MIN_DISTANCE) -> np.ndarray:
    """(n, n) transition matrix of Figure 3.1 for tasks at ``task_xy`` (n, 2) m.

    Row i is ``1 / d_ij`` normalised over ``j != i``; the diagonal is zero. A single task
    gives ``[[0.]]``, no tasks a (0, 0) matrix.
    """
    xy = np.asarray(task_xy, dtype=float).reshape(-1, 2)
    n = len(xy)
    if n <= 1:
        return np.zeros((n, n))
    inv = 1.0 / np.maximum(distances(xy, xy), min_distance)
    np.fill_diagonal(inv, 0.0)
    inv /= inv.sum(axis=1, keepdims=True)
    return inv


def state_vector(robot_xy: np.ndarray, task_xy: np.ndarray,
                 min_distance: float = MIN_DISTANCE) -> np.ndarray:
    """Equation 3.1: raw inverse distances (1/m) from each robot (m, 2) to each task (n, 2),
    shape (m, n)."""
    return 1.0 / np.maximum(distances(robot_xy, task_xy), min_distance)


def task_scores(robot_xy: np.ndarray, task_xy: np.ndarray,
                transition: np.ndarray | None = None,
                min_distance: float = MIN_DISTANCE) -> np.ndarray:
    """Equation 3.2: ``V M + V`` (1/m). ``robot_xy`` (2,) gives (n,) scores, (m, 2) gives
    (m, n). ``transition`` defaults to :func:`transition_matrix` of ``task_xy``."""
    single = np.ndim(robot_xy) == 1
    if transition is None:
        transition = transition_matrix(task_xy, min_distance)
    V = state_vector(robot_xy, task_xy, min_distance)
    scores = V @ transition + V
    return scores[0] if single else scores


def spatial_queue_assign(robot_xy: np.ndarray, task_xy: np.ndarray, eligible: np.ndarray,
                         transition: np.ndarray | None = None,
                         min_distance: float = MIN_DISTANCE) -> RoundResult:
    """One allocation round of Algorithm 1 for robots (m, 2) and tasks in play (n, 2):
    the highest-score bids are awarded first, losers rebid down their queues. ``eligible``
    (m, n) bool filters each robot's queue. Equal scores go to the nearer task (with two
    tasks in play they always tie: both score ``V1 + V2``). Returns the assignment and BID
    counts."""
    if transition is None:
        transition = transition_matrix(task_xy, min_distance)
    V = state_vector(robot_xy, task_xy, min_distance)
    bids = V @ transition + V * (1.0 + TIE_BREAK)
    return greedy_matching(bids, eligible, maximize=True)


class SpatialQueueAllocator(Allocator):
    """Algorithm 1 over the environment; ``min_distance`` (m) floors the distances."""

    name = "spatial_queue"

    def __init__(self, min_distance: float = MIN_DISTANCE) -> None:
        super().__init__()
        if not min_distance > 0:
            raise ValueError(f"min_distance must be > 0 m, got {min_distance}")
        self.min_distance = float(min_distance)
        self._play: tuple[int, ...] = ()
        self._matrix = np.zeros((0, 0))
        self.rebuilds = 0

    def reset(self, team: Any, seed: int | None = None) -> None:
        super().reset(team, seed)
        self._play, self._matrix, self.rebuilds = (), np.zeros((0, 0)), 0

    def transition(self, play: np.ndarray, task_xy: np.ndarray) -> np.ndarray:
        """The transition matrix of the tasks ``play`` (ids), rebuilt when that set changes."""
        key = tuple(int(t) for t in play)
        if key != self._play:
            self._play = key
            self._matrix = transition_matrix(task_xy[play], self.min_distance)
            self.rebuilds += 1
        return self._matrix

    def decide(self, observations: Mapping[str, Any], infos: Mapping[str, Any]) -> Decision:
        snap = self._snapshot(observations, infos)
        if snap is None:
            return Decision()
        play = np.flatnonzero(snap.board.on_board)
        M = self.transition(play, snap.task_xy)
        m = len(snap.agents)
        assignment = np.full(m, -1, dtype=np.int64)
        bids = np.zeros(m, dtype=np.int64)
        robots = np.flatnonzero(snap.eligible.any(axis=1))
        if len(robots):
            res = spatial_queue_assign(snap.robot_xy[robots], snap.task_xy[play],
                                       snap.eligible[np.ix_(robots, play)], M,
                                       self.min_distance)
            assignment[robots] = np.where(res.assignment >= 0, play[res.assignment], -1)
            bids[robots] = res.bids
        msgs = snap.performed() + round_messages(snap.agents, bids, assignment)
        return Decision(actions=snap.actions(assignment), messages=msgs)
