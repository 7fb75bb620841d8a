"""A cheap, proven lower bound on the optimal makespan (s)."""

from __future__ import annotations

import numpy as np
from scipy.optimize import linear_sum_assignment

from .instance import Instance


def _mst_weight(points: np.ndarray) -> float:
    """Weight (m) of a Euclidean minimum spanning tree (Prim); coincident points cost 0."""
    count = points.shape[0]
    if count <= 1:
        return 0.0
    best = np.sqrt(((points - points[0]) ** 2).sum(-1))
    inside = np.zeros(count, dtype=bool)
    inside[0] = True
    total = 0.0
    for _ in range(count - 1):
        candidates = np.where(inside, np.inf, best)
        k = int(np.argmin(candidates))
        total += float(candidates[k])
        inside[k] = True
        best = np.minimum(best, np.sqrt(((points - points[k]) ** 2).sum(-1)))
    return total


def task_bound(instance: Instance) -> float:
    """Bound (a): each task's nearest distinct robots, inspecting one after the other (s)."""
    if instance.n_tasks == 0:
        return 0.0
    arrive = np.sort(instance.start_time, axis=0)  # (m, n), column j ascending
    best = 0.0
    for j, k in enumerate(instance.inspections):
        tail = (k - np.arange(k)) * instance.dwell  # inspections still to do from l on
        best = max(best, float(np.max(arrive[:k, j] + tail)))
    return best


def arc_legs(instance: Instance) -> float:
    """The arcs of bound (b) (s): per task, the ``k_j`` smallest entering legs, each from a
    distinct robot's start or from the task's nearest other task, summed over the tasks."""
    n = instance.n_tasks
    if n == 0:
        return 0.0
    ct = instance.task_time
    nearest = np.where(np.eye(n, dtype=bool), np.inf, ct).min(axis=0) if n > 1 else [np.inf]
    entry = np.sort(np.minimum(instance.start_time, np.asarray(nearest)[None, :]), axis=0)
    return sum(float(entry[:k, j].sum()) for j, k in enumerate(instance.inspections))


def work_bound(instance: Instance) -> float:
    """Bound (b): total travel and dwell shared over all robots (s)."""
    n, m = instance.n_tasks, instance.n_robots
    if n == 0:
        return 0.0
    by_arcs = arc_legs(instance)
    by_tree = (_mst_weight(np.vstack([instance.task_xy, instance.start_xy]))
               - _mst_weight(instance.start_xy)) / instance.speed
    work = max(by_arcs, by_tree) + instance.dwell * float(instance.inspections.sum())
    return work / m


def forced_bound(instance: Instance) -> float:
    """Bound (c): tasks that need every robot, toured by each robot (s)."""
    forced = instance.task_xy[instance.inspections == instance.n_robots]
    if forced.shape[0] == 0:
        return 0.0
    tours = [_mst_weight(np.vstack([forced, s[None, :]])) for s in instance.start_xy]
    return max(tours) / instance.speed + instance.dwell * forced.shape[0]


def entry_legs(instance: Instance) -> float:
    """The least total travel time (s) of the legs that enter the inspections: the optimum of
    a transportation problem, solved exactly as an assignment (see bound (e) of
    :func:`lower_bound`).

    Rows are the predecessors a visit can come from: each robot's start (once) and ``k_Y``
    copies of each task Y (each visit of Y has at most one successor); columns are the
    ``k_j`` visits of each task j, a task never preceding its own visits, and ``max_j k_j``
    columns at no cost that only task copies fill (the last visits of the robots that
    inspect anything, at least ``max_j k_j`` of them, precede nothing). Any schedule's own
    legs are such an assignment, so it is feasible whenever every ``k_j <= m``."""
    n, m = instance.n_tasks, instance.n_robots
    if n == 0:
        return 0.0
    k = np.asarray(instance.inspections, dtype=np.int64)
    visits = np.repeat(np.arange(n), k)  # the task of each visit column
    last = int(k.max())  # robots that inspect something: their last visits lead nowhere
    cost = np.empty((m + visits.size, visits.size + last))
    cost[:m, :visits.size] = instance.start_time[:, visits]
    cost[m:, :visits.size] = instance.task_time[visits][:, visits]
    cost[m:, :visits.size][visits[:, None] == visits[None, :]] = np.inf  # inspected once
    cost[:m, visits.size:] = np.inf  # a start is no robot's last visit
    cost[m:, visits.size:] = 0.0
    rows, cols = linear_sum_assignment(cost)
    return float(cost[rows, cols].sum())


def transport_bound(instance: Instance) -> float:
    """Bound (e): the least total travel of the entering legs plus every dwell, shared over
    all robots (s); see :func:`lower_bound`."""
    work = entry_legs(instance) + instance.dwell * float(instance.inspections.sum())
    return work / instance.n_robots


def hold_bound(instance: Instance) -> float:
    """Bound (d), valid under ``hold="claim"`` only: the hold chain of each task (s).

    Let task X need ``k`` inspections, by distinct robots ``r_1 .. r_k`` in the order of
    their exclusive intervals (which are disjoint, so the last ends no sooner than the first
    starts plus the sum of their lengths). The interval of ``r_l`` lasts at least its travel
    ``d(P_l, X) / speed`` plus the dwell ``D``, ``P_l`` being where ``r_l`` stood when it
    claimed X. First inspector: it claims at ``c_1 >= 0``; if it stood at its start,
    ``c_1 + travel >= d(s_r1, X) / speed``; if it stood at a task Y it had inspected, it got
    to Y from its start by time ``c_1``, so ``c_1 + travel >= (d(s_r1, Y) + d(Y, X)) / speed
    >= d(s_r1, X) / speed`` (triangle inequality). Later inspectors ``l >= 2`` stand at their
    own start (each robot's start serves at most the one robot, and never ``r_1``, which is
    not among them) or at a task ``Y != X`` they inspected (at most ``k_Y`` distinct robots
    ever stand at Y). So their travels are distinct members of the multiset ``M_r1 = {d(s_i,
    X): robots i != r_1} + {d(Y, X) repeated k_Y times: Y != X}``, and their sum is at least
    the sum ``S(M_r1)`` of its ``k - 1`` smallest. Hence the last inspection of X ends no
    sooner than ``min_r (d(s_r, X) + S(M_r)) / speed + k D``, the minimum over the unknown
    first inspector r. (Excluding r's own start from the multiset is needed for this form;
    the version of ``mrta bench lookahead-targets``, ``d(nearest start, X) + k - 1 smallest of
    the multiset with every start``, is also valid, as dropping a member of a multiset never
    lowers the sum of its smallest members, but it is weaker.) The bound is the largest over
    the tasks. With ``k = 1`` it is bound (a) for that task.
    """
    n, m = instance.n_tasks, instance.n_robots
    if n == 0:
        return 0.0
    cs, ct, k = instance.start_time, instance.task_time, instance.inspections
    best = 0.0
    for x in range(n):
        need = int(k[x]) - 1
        from_tasks = np.repeat(np.delete(ct[:, x], x), np.delete(k, x))
        chain = np.inf
        for r in range(m):
            slots = np.sort(np.concatenate([np.delete(cs[:, x], r), from_tasks]))
            chain = min(chain, float(cs[r, x]) + float(slots[:need].sum()))
        best = max(best, chain + int(k[x]) * instance.dwell)
    return best


def reach_bound(instance: Instance) -> float:
    """The bound of a heterogeneous team (per-robot speeds or sensor terms; the others
    assume one speed and counted inspections) (s): every task is inspected by some robot
    that may inspect it, no sooner than that robot's straight-line travel time from its
    start, so ``T >= max_j min_{i: gain_ij > 0} a_ij + D``."""
    if instance.n_tasks == 0:
        return 0.0
    arrive = np.array(instance.start_time, dtype=float)
    if instance.gain is not None:
        arrive[instance.gain <= 0] = np.inf
    return float(arrive.min(axis=0).max()) + instance.dwell


def lower_bound_of(instance: Instance) -> float:
    """A heterogeneous instance's :func:`reach_bound`; else the largest of bounds (a), (b),
    (c) and (e) for a validated instance (s); under ``hold="claim"`` also (d),
    :func:`hold_bound` (the rule only restricts the schedules, so the others stay
    valid)."""
    if instance.heterogeneous:
        return reach_bound(instance)
    best = max(task_bound(instance), work_bound(instance), forced_bound(instance),
               transport_bound(instance))
    if instance.hold == "claim":
        best = max(best, hold_bound(instance))
    return best


def lower_bound(task_xy: object, inspections: object, start_xy: object, speed: float,
                dwell: float = 0.0, hold: str = "inspection") -> float:
    """A lower bound (s) on the optimal makespan; the largest of four proven bounds (five
    under ``hold="claim"``, see :func:`hold_bound`).

    Write ``a_ij`` for robot i's straight-line travel time from its start to task j, ``D``
    for the dwell, ``k_j`` for task j's inspections, ``T`` for the optimal makespan.

    (a) Per task. Task j is inspected by ``k_j`` distinct robots, none before it arrives; the
    l-th smallest arrival time among the chosen robots is at least ``a_(l)j``, the l-th
    smallest over all robots. The inspections at j do not overlap, so those starting at or
    after ``a_(l)j`` (at least ``k_j - l + 1`` of them) end no sooner than
    ``a_(l)j + (k_j - l + 1) D``; hence ``T >= max_j max_l a_(l)j + (k_j - l + 1) D``
    (for ``D = 0``: the ``k_j``-th nearest robot's travel time).

    (b) Total work. Every robot's finish time is at least its travel plus ``D`` per visit,
    so ``m T >= W + D sum_j k_j`` with W the total travel time. Every inspection (i, j) is
    entered from robot i's start or from another task, so its entering leg costs at least
    ``min(a_ij, e_j)`` with ``e_j`` the travel time from j's nearest other task; as the
    ``k_j`` visitors are distinct, the legs into j cost at least the sum of the ``k_j``
    smallest ``min(a_ij, e_j)`` over i. Independently, the robots' paths together with a
    spanning tree of the starts connect all tasks and starts, so
    ``W >= (MST(tasks + starts) - MST(starts)) / speed``. W is bounded by the larger.

    (c) Forced tasks. A task with ``k_j = m`` is visited by every robot. Robot i's path from
    its start through all such tasks F spans ``F + {start_i}``, so it is no shorter than their
    minimum spanning tree: ``T >= max_i MST(F + start_i) / speed + |F| D``.

    (d) The one-holder rule's chains (``hold="claim"`` only): :func:`hold_bound`.

    (e) Entering legs, jointly. As in (b), ``m T >= W + D sum_j k_j``, and W is at least the
    total time of the legs that enter the visits. Map each visit (i, j) to where its leg
    starts: robot i's start if it is i's first visit, else the task Y of i's previous visit
    (``Y != j``: a robot inspects a task at most once), at travel time ``a_ij`` or
    ``d(Y, j) / speed`` (straight lines; waiting only adds time). Each start begins at most
    one leg (its robot's first) and each task Y at most ``k_Y`` (one per visit of Y), so the
    legs of any schedule are a feasible assignment of the ``sum_j k_j`` visits to those
    predecessors. At least ``max_j k_j`` robots inspect something (task j needs that many
    distinct ones), and the last visit of each begins no leg, so at least that many task
    visits are left unassigned. W is at least the least-cost such assignment, computed
    exactly by :func:`entry_legs`. This dominates the arcs of (b), which bound the legs into
    each task alone. Like (b) it lets the legs form cycles among tasks instead of paths from
    the starts, and it shares the work evenly: strong for a few robots with long tours (5
    robots on 18 or 24 tasks), weak for many.

    Coincident points are allowed (zero-length edges). Raises ``ValueError`` on bad input.
    """
    return lower_bound_of(Instance.create(task_xy, inspections, start_xy, speed, dwell, hold))
