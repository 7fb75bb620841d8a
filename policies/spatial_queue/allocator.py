"""Spatial queuing with a transition matrix (thesis chapter 3, Algorithm 1).

A transition matrix ``M_t`` (Figure 3.1) over a set of tasks holds ``pi_ij = (1 / d_ij) /
sum_{k != i} (1 / d_ik)``, zero diagonal: row i is the probability of visiting task j after
task i. A task leaving the matrix has its probabilities set to zero and spread over the rest
(the matrix is rebuilt without it). A robot's state vector ``V`` holds the raw (not
normalised) inverse distances from the robot to the tasks of its matrix (equation 3.1), and the
task scores are ``V M + V`` (equation 3.2): one step of look-ahead plus the present. The queue
is the scores of the tasks it may take now (eligible: on the board, not held by another
robot, not inspected by it) sorted descending. Each free robot bids its queue head; the
highest bid is awarded first, then the chain reaction: a robot whose task went to a higher
bid moves down its queue and rebids; a robot whose queue empties waits for a task-performed
signal. Matrices are rebuilt at every decision point from the board, which covers every
change (an inspection, a completion, an arrival).

Which tasks are in the matrix: the thesis can be read two ways, both offered (``matrix=``).

``"incomplete"`` (default): one matrix over every incomplete task on the board, shared by all
robots (tasks a robot inspected and tasks held by others stay in it and in its state vector);
eligibility filters only the queue. The thesis's text for it:

- chapter 3: "Figure 3.2 graphically displays the initial transition matrix, as all robots see
  it, for the first of our six task environments."
- chapter 3: "The results of the computation are then filtered, to remove occupied or
  completed tasks, and sorted producing the final preference queue."
- Algorithm 1, line 8: "Remove tasks completed by me or occupied by other robots" (from the
  queue; redundant if the matrix had already left out the tasks this robot inspected).
- Algorithm 1, lines 12-13 and 34-35: "if a performed task is now complete then / Rebuild
  transition matrix M_t" (the matrix changes when a task completes).

``"own"``: each robot's matrix ``M_{t, r}`` and state vector over the tasks on the board that
it has not inspected (a task it performed, or one completed by others, leaves its matrix;
tasks held by others stay): all robots share the first matrix and diverge as they inspect.
The thesis's text for it:

- chapter 3: "each robot recalculates the matrix whenever they complete a task, or when the
  required number of inspections for a task have been fulfilled by other robots. At this
  point the completed task can be removed from consideration, hence transitional
  probabilities referencing this task are set to zero and redistributed among all remaining
  tasks."
- Algorithm 1, lines 24-25: "Execute task / Rebuild transition matrix M_t" (after every task
  the robot executes, not only when a task completes).

``"incomplete"`` is the default because it is the reading that leaves no line of Algorithm 1
redundant.

Priorities (a weighted objective, ``objective="weighted_completion"`` or
``"missed_weighted"``, with ``priority_aware``, the default): the matrix weights distance by
priority as the thesis's section 5.2 proposes:

- "the priorities mentioned above could be integrated into the matrix by weighting the
  combination of distance and priority and recalculating affected regions of the matrix
  with this new information."

Here ``pi_ij = (w_j / d_ij) / sum_{k != i} (w_k / d_ik)`` and ``V_j = w_j / d_rj`` for the
task weights ``w`` (the snapshot's, ``priority ** 0.5``: see
:data:`policies.common.snapshot.PRIORITY_EXPONENT`; :func:`weighted_task_scores`); with
every priority 1 these are the thesis's
matrix and state vector. The matrix is rebuilt at every decision, so a change of the tasks
(an arrival, a completion, an expiry) recalculates it.

When robots stop (``retire=``, see :class:`~policies.common.snapshot.SnapshotAllocator`): by default
``"when_useless"``: Algorithm 1 loops "while an eligible task remains" (line 4), and "Once all
tasks have been completed, either from the perspective of an individual, or as a whole, they
terminate their controller" (chapter 3).

Edge cases (distances are floored at ``min_distance``, 0.1 m by default, so every value is
finite): a single task has no successor, ``M = [[0]]`` and its score is just ``V``; a robot
standing on a task values it at ``1 / min_distance``, so the look-ahead of the others follows
that task's row of ``M``; coincident tasks are ``min_distance`` apart and point at each other
with the highest probability. With exactly two tasks in a matrix, ``M = [[0, 1], [1, 0]]``
and both score ``V1 + V2``: such ties (and any other) go to the nearer task (bids are the
scores plus ``1e-9 V``).

Messages per decision: one BID per bid (first bid and every rebid) of each free robot with a
non-empty queue, one ACCEPT per robot awarded a task, one PERFORMED per inspection (the
task-performed signal).

Distributed mode (``coordination="distributed"``,
:class:`policies.spatial_queue.robot.SpatialQueueRobot`): each robot builds the matrix of its
``matrix`` reading over the tasks of its own belief (its queue: the tasks it believes open
and has not inspected), bids ``BID (task, score)`` for the head of its queue and waits up to
``bid_window`` s (or until it has heard every teammate it believes free and in play); bids
resolve highest score first; a winner claims (its robot broadcasts ``ACCEPT``), a loser
re-bids the next entry of its queue (Algorithm 1, lines 18-24). Message by message, with
timeouts: :mod:`policies.common.rounds`.
"""

from __future__ import annotations

import numpy as np

from ..common.matching import MIN_DISTANCE, RoundResult, greedy_matching, inverse_distances
from ..common.snapshot import Snapshot, SnapshotAllocator, round_messages
from ..interface import Decision

__all__ = ["MATRICES", "SpatialQueueAllocator", "spatial_queue_assign", "state_vector",
           "task_inverse_distances", "task_scores", "transition_matrix"]

MATRICES = ("incomplete", "own")  # which tasks a robot's transition matrix holds
TIE_BREAK = 1e-9  # bids are scores + TIE_BREAK * V: equal scores go to the nearer task
FIXED_ORDER_MAX = 1_000_000  # multiply-adds up to which products keep a fixed summation order


def task_inverse_distances(task_xy: np.ndarray, min_distance: float = MIN_DISTANCE
                           ) -> np.ndarray:
    """(n, n) inverse task-task distances (1/m), zero diagonal."""
    xy = np.asarray(task_xy, dtype=float).reshape(-1, 2)
    inv = inverse_distances(xy, xy, min_distance)
    np.fill_diagonal(inv, 0.0)
    return inv


def transition_matrix(task_xy: np.ndarray, min_distance: float = MIN_DISTANCE) -> np.ndarray:
    """(n, n) transition matrix of Figure 3.1 for tasks at ``task_xy`` (n, 2) m.

    Row i is ``1 / d_ij`` normalised over ``j != i``; the diagonal is zero. A single task
    gives ``[[0.]]``, no tasks a (0, 0) matrix.
    """
    inv = task_inverse_distances(task_xy, min_distance)
    if len(inv) <= 1:
        return np.zeros_like(inv)
    return inv / inv.sum(axis=1, keepdims=True)


def state_vector(robot_xy: np.ndarray, task_xy: np.ndarray,
                 min_distance: float = MIN_DISTANCE) -> np.ndarray:
    """Equation 3.1: raw inverse distances (1/m) from each robot (m, 2) to each task (n, 2),
    shape (m, n)."""
    return inverse_distances(robot_xy, task_xy, min_distance)


def fixed_order_matmul(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """``a @ b`` for 2-D ``a`` (m, k) and ``b`` (k, n), summed in a fixed order (numpy's
    reduction of the products over k) up to :data:`FIXED_ORDER_MAX` multiply-adds, so that the
    scores have the same bits on every host; BLAS (``@``) above it, for speed. BLAS sums in
    the order of the CPU's kernel: with two OpenBLAS kernels of one CPU (``Prescott`` and
    ``Zen``), 2 of the 320 kinematic runs of the thesis grid with ``spatial_queue`` and
    ``spatial_queue[matrix=own]`` made other claims."""
    m, k = a.shape
    n = b.shape[1]
    if m * k * n > FIXED_ORDER_MAX:
        return a @ b
    return (a[:, :, None] * b[None, :, :]).sum(axis=1)


def task_scores(robot_xy: np.ndarray, task_xy: np.ndarray, in_matrix: np.ndarray | None = None,
                min_distance: float = MIN_DISTANCE) -> np.ndarray:
    """Equation 3.2, ``V M + V`` (1/m), each robot with its own transition matrix.

    ``robot_xy`` (2,) gives (n,) scores, (m, 2) gives (m, n). ``in_matrix`` ((n,) or (m, n)
    bool, default all) holds the tasks of each robot's matrix ``M_{t, r}``: the matrix of
    those tasks alone (Figure 3.1 over them), its state vector restricted to them; other
    tasks score 0. Robots sharing one task set share one matrix (one matrix product);
    otherwise ``(V / D) W`` with ``W`` the inverse task distances and ``D = K W`` each robot's
    row sums gives every robot's ``V M_r`` in two products.
    """
    single = np.ndim(robot_xy) == 1
    R = np.asarray(robot_xy, dtype=float).reshape(-1, 2)
    T = np.asarray(task_xy, dtype=float).reshape(-1, 2)
    m, n = len(R), len(T)
    K = np.ones((m, n), bool) if in_matrix is None else np.broadcast_to(
        np.asarray(in_matrix, dtype=bool), (m, n))
    V = np.where(K, state_vector(R, T, min_distance), 0.0)
    if m == 0 or (K[0] == K).all():
        keep = np.flatnonzero(K[0]) if m else np.zeros(0, np.int64)
        scores = np.zeros((m, n))
        scores[:, keep] = (fixed_order_matmul(V[:, keep], transition_matrix(T[keep], min_distance))
                           + V[:, keep])
    else:
        W = task_inverse_distances(T, min_distance)
        D = fixed_order_matmul(K.astype(float), W)  # D[r, i] = sum_{j in K_r} W_ij (W symmetric)
        X = np.divide(V, D, out=np.zeros_like(V), where=D > 0)
        scores = np.where(K, fixed_order_matmul(X, W) + V, 0.0)
    return scores[0] if single else scores


def spatial_queue_assign(robot_xy: np.ndarray, task_xy: np.ndarray, eligible: np.ndarray,
                         in_matrix: np.ndarray | None = None,
                         min_distance: float = MIN_DISTANCE,
                         weight: np.ndarray | None = None,
                         speed: np.ndarray | None = None) -> RoundResult:
    """One allocation round of Algorithm 1 for robots (m, 2) and tasks (n, 2) in metres: the
    highest-score bids are awarded first, losers rebid down their queues. ``eligible`` (m, n)
    bool filters each robot's queue; ``in_matrix`` (m, n) bool (default all) the tasks of each
    robot's transition matrix (see :func:`task_scores`). Equal scores go to the nearer task
    (with two tasks in a matrix they always tie: both score ``V1 + V2``). Returns the
    assignment and BID counts. ``weight`` (n,): the tasks' weights, for the weighted
    matrix of :func:`weighted_task_scores` (None: the thesis's). ``speed`` (m,): each
    robot's top speed (m/s) in a team of mixed speeds: its state vector, and so its scores,
    times its speed (inverse travel times: a faster robot bids higher)."""
    if weight is not None or speed is not None:
        w = np.ones(len(np.asarray(task_xy).reshape(-1, 2))) if weight is None else weight
        scores, V = weighted_task_scores(robot_xy, task_xy, w, in_matrix, min_distance)
        if speed is not None:
            scores = scores * np.asarray(speed, dtype=float)[:, None]
            V = V * np.asarray(speed, dtype=float)[:, None]
        return greedy_matching(scores + TIE_BREAK * V, eligible, maximize=True)
    scores = task_scores(robot_xy, task_xy, in_matrix, min_distance)
    V = state_vector(robot_xy, task_xy, min_distance)
    return greedy_matching(scores + TIE_BREAK * V, eligible, maximize=True)


def weighted_task_scores(robot_xy: np.ndarray, task_xy: np.ndarray, weight: np.ndarray,
                         in_matrix: np.ndarray | None = None,
                         min_distance: float = MIN_DISTANCE) -> tuple[np.ndarray, np.ndarray]:
    """Equation 3.2 with priorities (thesis 5.2): ``V M + V`` where ``V_rj = w_j / d_rj``
    and row i of each robot's matrix is ``w_j / d_ij`` normalised over the tasks of its
    matrix (``in_matrix`` (m, n) bool, default all) but i. ``robot_xy`` (m, 2), ``task_xy``
    (n, 2) m, ``weight`` (n,) positive task weights. Returns the (m, n) scores and the
    weighted state vector (for the tie-break); tasks outside a robot's matrix score 0."""
    R = np.asarray(robot_xy, dtype=float).reshape(-1, 2)
    T = np.asarray(task_xy, dtype=float).reshape(-1, 2)
    w = np.asarray(weight, dtype=float).reshape(-1)
    m, n = len(R), len(T)
    K = np.ones((m, n), bool) if in_matrix is None else np.broadcast_to(
        np.asarray(in_matrix, dtype=bool), (m, n))
    V = np.where(K, state_vector(R, T, min_distance) * w[None, :], 0.0)
    Ww = task_inverse_distances(T, min_distance) * w[None, :]  # Ww[i, j] = w_j / d_ij
    D = fixed_order_matmul(K.astype(float), Ww.T)  # D[r, i] = sum_{k in K_r} w_k / d_ik
    X = np.divide(V, D, out=np.zeros_like(V), where=D > 0)
    return np.where(K, fixed_order_matmul(X, Ww) + V, 0.0), V


class SpatialQueueAllocator(SnapshotAllocator):
    """Algorithm 1 over the environment. ``min_distance`` (m) floors the distances;
    ``matrix`` is ``"incomplete"`` (one matrix over every incomplete task, shared) or
    ``"own"`` (each robot's matrix over the tasks it has not inspected), see the module
    docstring; ``retire`` as in :class:`~policies.common.snapshot.SnapshotAllocator`."""

    name = "spatial_queue"
    default_retire = "when_useless"

    def __init__(self, min_distance: float = MIN_DISTANCE, matrix: str = "incomplete",
                 retire: str | None = None, priority_aware: bool = True) -> None:
        super().__init__(retire=retire, priority_aware=priority_aware)
        if not min_distance > 0:
            raise ValueError(f"min_distance must be > 0 m, got {min_distance}")
        if matrix not in MATRICES:
            raise ValueError(f"unknown matrix {matrix!r} for spatial_queue; expected one of "
                             f"{', '.join(MATRICES)}")
        self.min_distance = float(min_distance)
        self.matrix = matrix

    def _decide(self, snap: Snapshot) -> Decision:
        b = snap.board
        m = len(snap.agents)
        assignment = np.full(m, -1, dtype=np.int64)
        bids = np.zeros(m, dtype=np.int64)
        robots = np.flatnonzero(snap.eligible.any(axis=1))
        if len(robots):
            play = np.flatnonzero(b.on_board)  # arrived, not complete
            # "own": each robot's matrix leaves out the tasks it inspected; "incomplete": one
            # matrix over every incomplete task (None: the same tasks for every robot)
            in_matrix = (~b.inspected[robots][:, play] if self.matrix == "own"
                         else None)
            if b.able is not None:  # sensor types: a task it cannot inspect is no neighbour
                able = b.able[robots][:, play]
                in_matrix = able if in_matrix is None else in_matrix & able
            res = spatial_queue_assign(snap.robot_xy[robots], snap.task_xy[play],
                                       snap.eligible[robots][:, play], in_matrix,
                                       self.min_distance,
                                       None if snap.weights is None else snap.weights[play],
                                       None if snap.speeds is None else snap.speeds[robots])
            assignment[robots] = np.where(res.assignment >= 0, play[res.assignment], -1)
            bids[robots] = res.bids
        msgs = snap.performed() + round_messages(snap.agents, bids, assignment)
        return Decision(actions=snap.actions(assignment), messages=msgs)

    def __repr__(self) -> str:
        blind = "" if self.priority_aware else ", priority_aware=False"
        return (f"SpatialQueueAllocator(matrix={self.matrix!r}, retire={self.retire!r}"
                f"{blind})")
