"""A proven lower bound under ``hold="claim"`` from relaxations restricted to a few tasks.

For a subset ``S`` of the tasks, the relaxation ``R(S)`` keeps only the visits of the tasks
of ``S`` and forgets what happens at the other ("outside") tasks, except for the shortest
ways into ``S`` through them. Its optimum is a lower bound on the claim optimum, and
``R(S)`` is much smaller than the full model when ``S`` has two or three tasks, so CP-SAT
proves in seconds that it admits no makespan below a bound (a feasibility test per bound,
by bisection: :func:`cluster_bound`) where the full model's bound does not move: the
chain of holds at one task (:func:`~baselines.optimal.bounds.hold_bound`) is short only if
robots come from a near task ``Y``, and those robots must first have held ``Y``, whose chain
is then long; ``R({X, Y})`` sees both chains at once.

The model of ``R(S)``, per robot i, over its visits of ``S`` only (times in s; below, ``a``
is the travel time from i's start, ``d`` between tasks, ``D`` the dwell): a path over the
tasks of ``S`` it visits (a circuit through its start node, as in :mod:`.cpsat`); each visit
of j has a start ``s``, a claim ``c`` and the hold interval ``[c, s + D)``, the holds of one
task being disjoint, j getting exactly ``k_j`` visits, and ``T >= s + D``. Each visit enters
j in one of these ways, with these constraints:

* from the start: ``s >= a_ij``, ``c >= 0``, ``s - c >= a_ij``;
* from the start through outside task Y last: ``s >= a_iY + D + d_Yj``, ``c >= a_iY + D``,
  ``s - c >= d_Yj``;
* from its previous task p of S directly: ``s >= s_p + D + d_pj``, ``c >= s_p + D``,
  ``s - c >= d_pj``;
* from p through outside task Y last: ``s >= s_p + 2 D + d_pY + d_Yj``,
  ``c >= s_p + 2 D + d_pY``, ``s - c >= d_Yj``;

and each robot enters ``S`` from a given Y at most once, all robots together at most
``k_Y`` times. Further valid restrictions, all on by default:

* ``ranks``: the entries into j through Y, taken in the order of their holds at Y, claim j
  no sooner than ``A_Y + D + (t - 1) (e_Yj + D)`` for the t-th, with ``A_Y`` the least
  travel time from any start to Y and ``e_Yj = min(A_Y, d_ZY over tasks Z other than Y and
  j)``. Proof: such a robot went to Y from its start or from a task other than Y and j (it
  inspects each once, and j after Y), so its hold at Y lasts at least ``e_Yj + D``; the holds
  at Y are disjoint, so if the entries' holds at Y are the ``p_1 < ... < p_t``-th there, the
  ``p_t``-th ends no sooner than the ``p_1``-th end plus the t - 1 hold lengths of
  ``p_2 .. p_t``, and the ``p_1``-th ends no sooner than ``A_Y + D``; the claim of j comes
  after the end at Y. Modelled as: for each t >= 2, at most t - 1 of these entries claim j
  before that time (if t of them did, the t-th of them in Y's order would). The same holds
  for the entries through Y into any task of S together, with the least ``e_Yj`` over S.
* ``shadows``: each entry through Y gets a shadow of its hold at Y, an interval
  ``[c_Y, e_Y)`` with ``e_Y <= c`` (the claim of j), ``e_Y - c_Y >= D + min(a_iY, d_ZY over
  outside Z != Y)`` and ``e_Y >= a_iY + D`` when it comes from the start, ``c_Y >= s_p + D``,
  ``e_Y >= s_p + 2 D + d_pY`` and ``e_Y - c_Y >= D + min(d_pY, d_ZY over outside Z != Y)``
  when it comes from p, the shadows at one Y disjoint. Proof: the shadow is the robot's
  real hold at Y, entered from its start or an outside task (before any visit of S) or from
  p or an outside task visited after p; the next visit, of j, is claimed after it ends;
  entries through Y are by distinct robots, whose holds at Y are disjoint.
* ``pooled``: every robot gets the least start travel time to each task over all robots,
  and only ``min(m, sum of k_j over S)`` robots are kept, ordered by their first claim.
  Proof: the start travel times enter the model only as lower bounds (a start, claim or
  hold at least some offset), so lowering them keeps every schedule; at most ``sum k_j``
  robots visit S (the others may be dropped, they have no visit of S); the robots are then
  identical, so any order of them, e.g. by first claim, is a relabelling of a solution.
  Pooling loses little where the nearest robots to the tasks of S are near one another (a
  line of starts) and removes the robots' symmetry, which makes ``R(S)`` small enough to
  prove infeasible below a bound in seconds.

Proof that ``R(S)`` cuts no schedule of the full model. Take a feasible schedule; give each
robot its visits of ``S`` in its order, with their real starts and claims, and the way each
is entered: the robot's previous place (its start, or the task it inspected just before) is
its start (first case), a task p of S (third case), or an outside task Y (second case when
the robot has no earlier visit of S, fourth case otherwise, p its last visit of S). The
hold of a visit is ``[start - travel, start + D]``, travel the straight leg from there, so
``s - c`` is exactly ``a_ij``, ``d_pj`` or ``d_Yj``. The claim is no earlier than the end of
the previous inspection (0 for the first), and a robot reaches any place no sooner than the
straight line allows (triangle inequality over the legs it made, plus a dwell per inspection
on the way): from the start through Y, Y's inspection ends at or after ``a_iY + D``, so
``c >= a_iY + D`` and ``s = c + d_Yj``; from p through Y, Y's ends at or after
``s_p + D + d_pY + D``. The holds at a task of S are those of the full schedule, disjoint;
the counts and ``T`` are the schedule's. A robot inspects Y at most once, and the visit
after it is the only one entered from Y, so it enters S from Y at most once, and only the
``k_Y`` robots that inspect Y enter from it. Hence the optimum of ``R(S)`` is at most the
claim optimum, and CP-SAT's proven bound on ``R(S)`` is a lower bound on it.

Integers: times in units of ``1 / scale`` s, each offset (a sum of travels and dwells, as
written above) rounded down as one number; with ``s' = floor(scale s)`` every constraint of
the real schedule holds for the integer one, as ``floor(x + y) >= floor(x) + floor(y)`` (the
same argument as in :mod:`.cpsat`), so the integer bound is a valid bound on the real optimum.
"""

from __future__ import annotations

import itertools
import math
import time
from collections.abc import Iterable, Sequence
from dataclasses import dataclass

import numpy as np

from .cluster_constraints import (
    floor_units,
    order_by_first_claim,
    robot_entries,
    robot_visits,
    team_constraints,
)
from .cpsat import rounding_units
from .instance import Instance


@dataclass(frozen=True)
class ClusterBound:
    """The bound of one subset: ``tasks`` (indices), ``bound`` (s, proven), ``status``
    (CP-SAT's: ``"OPTIMAL"`` when ``R(tasks)`` was solved exactly), ``wall_time_s``."""

    tasks: tuple[int, ...]
    bound: float
    status: str
    wall_time_s: float


def cluster_model(instance: Instance, tasks: Sequence[int], upper: float,
                  scale: float = 1000.0, pooled: bool = True, ranks: bool = True,
                  shadows: bool = True):
    """The CP-SAT model of ``R(tasks)`` (see the module docstring) with the makespan at most
    ``upper`` (s; a known schedule's makespan keeps ``R`` feasible); returns ``(model, T)``."""
    from ortools.sat.python import cp_model

    if instance.hold != "claim":
        raise ValueError("cluster bounds are for hold='claim'")
    S = [int(j) for j in tasks]
    out = [y for y in range(instance.n_tasks) if y not in S]
    cs = instance.start_time
    k = instance.inspections
    robots = instance.n_robots
    if pooled:
        robots = min(robots, int(sum(k[j] for j in S)))
        cs = np.repeat(cs.min(axis=0, keepdims=True), robots, axis=0)
    m = cp_model.CpModel()
    hi = floor_units(upper, scale) + 1
    T = m.NewIntVar(0, hi, "T")
    held: dict[int, list] = {j: [] for j in S}
    count: dict[int, list] = {j: [] for j in S}
    from_y: dict[int, list] = {y: [] for y in out}
    into: dict[tuple[int, int], list] = {(y, j): [] for y in out for j in S}
    shade: dict[int, list] | None = {y: [] for y in out} if shadows else None
    firsts_claim: list = []
    for i in range(robots):
        used, arcs, start, claim = robot_visits(m, instance, i, S, cs, T, hi, scale, held,
                                                 count)
        by_y: dict[int, list] = {y: [] for y in out}
        firsts = robot_entries(m, instance, i, S, out, cs, arcs, start, claim, by_y, into,
                                shade, hi, scale)
        m.AddCircuit(arcs)
        m.Add(sum(firsts) == used)
        if pooled:  # identical robots: order them by their first claim, unused ones last
            order_by_first_claim(m, i, used, claim, S, firsts, firsts_claim, hi)
        for y in out:
            if by_y[y]:
                m.Add(sum(by_y[y]) <= 1)  # a robot inspects y once: one visit follows it
                from_y[y] += by_y[y]
    team_constraints(m, instance, S, out, held, count, from_y, into, shade, ranks, scale)
    m.Minimize(T)
    return m, T


def _infeasible_below(instance: Instance, tasks: Sequence[int], upper: float, limit: int,
                      work_limit: float, time_limit_s: float, scale: float,
                      pooled: bool, ranks: bool, linearization: int = 1,
                      shadows: bool = True) -> str:
    """CP-SAT's status of ``R(tasks)`` with the integer makespan at most ``limit``."""
    from ortools.sat.python import cp_model

    model, makespan = cluster_model(instance, tasks, upper, scale, pooled, ranks, shadows)
    model.Add(makespan <= limit)
    model.ClearObjective()
    solver = cp_model.CpSolver()
    solver.parameters.num_workers = 1
    solver.parameters.random_seed = 0
    solver.parameters.max_time_in_seconds = max(float(time_limit_s), 1e-3)
    solver.parameters.max_deterministic_time = float(work_limit)
    solver.parameters.linearization_level = int(linearization)
    code = solver.Solve(model)
    if code == cp_model.MODEL_INVALID:
        raise RuntimeError("an invalid cluster model: a bug in baselines.optimal.cluster")
    return solver.StatusName(code)


def cluster_bound(instance: Instance, tasks: Sequence[int], upper: float, lower: float = 0.0,
                  work_limit: float = 10.0, time_limit_s: float = 600.0,
                  scale: float = 1000.0, pooled: bool = True, ranks: bool = True,
                  resolution_s: float = 0.01, shadows: bool = True,
                  top_only: bool = False) -> ClusterBound:
    """A proven lower bound (s) from ``R(tasks)``: the largest integer makespan that CP-SAT
    proves ``R`` cannot meet, plus one unit, found by bisection between ``lower`` (s, a
    known bound) and ``upper`` (s, a known schedule's makespan). It first tries ``upper``
    less the rounding tolerance ``(2 n + 1) / scale`` s (a proof there closes the gap), then
    halves the interval until it is under ``resolution_s``; a test that CP-SAT leaves open
    (``work_limit`` each, one worker) counts as feasible. ``status``: ``"closed"`` when the
    bound is within the tolerance of ``upper``, else ``"open"``. Raises ``RuntimeError`` if
    ``R`` is infeasible below a known schedule (a bug). ``top_only``: the first test only.
    ``pooled``, ``ranks``, ``shadows``: the restrictions of the module docstring."""
    began = time.perf_counter()
    lo = int(math.ceil(lower * scale))  # no test below lo: the makespan is known above it
    proved = float(lower)
    hi = int(math.floor(upper * scale))  # the known schedule fits at hi
    tol = rounding_units(instance.n_tasks)
    tries = [max(hi - tol, lo)]
    while tries:
        limit = tries.pop()
        left = time_limit_s - (time.perf_counter() - began)
        if left <= 0 or limit < lo:
            break
        status = _infeasible_below(instance, tasks, upper, limit, work_limit, left, scale,
                                   pooled, ranks, shadows=shadows)
        if status == "INFEASIBLE":
            if limit >= hi:
                raise RuntimeError(f"R({list(tasks)}) is infeasible at the makespan of a known "
                                   "schedule: a bug in baselines.optimal.cluster")
            lo = limit + 1
            proved = max(proved, lo / scale)
        else:
            hi = limit
        if hi - lo > resolution_s * scale and not top_only:
            tries.append((lo + hi) // 2)
    closed = upper - proved <= tol / scale + 1e-9
    return ClusterBound(tuple(int(j) for j in tasks), proved,
                        "closed" if closed else "open", time.perf_counter() - began)


def subsets(n: int, sizes: Iterable[int]) -> list[tuple[int, ...]]:
    """All subsets of ``range(n)`` of the given sizes, smaller first."""
    return [c for size in sorted(set(sizes)) if 0 < size <= n
            for c in itertools.combinations(range(n), size)]


def best_cluster_bound(instance: Instance, upper: float, lower: float = 0.0,
                       sizes: Iterable[int] = (2,), work_limit: float = 5.0,
                       time_limit_s: float = 600.0, scale: float = 1000.0,
                       resolution_s: float = 0.001) -> tuple[float, list[ClusterBound]]:
    """The largest bound (s) of :func:`cluster_bound` over every subset of the tasks of the
    given sizes but all of them (that is the full model), with each subset's result. First
    one test per subset at ``upper`` (s) less the tolerance, stopping at the first that
    closes the gap; if none does, a bisection per subset, each from the best bound so far
    (``lower`` s at first). Stops when ``time_limit_s`` runs out."""
    results: list[ClusterBound] = []
    best = float(lower)
    began = time.perf_counter()
    todo = [t for t in subsets(instance.n_tasks, sizes) if len(t) < instance.n_tasks]
    for top_only in (True, False):
        for tasks in todo:
            left = time_limit_s - (time.perf_counter() - began)
            if left <= 0:
                return best, results
            res = cluster_bound(instance, tasks, upper, best, work_limit, left, scale,
                                resolution_s=resolution_s, top_only=top_only)
            results.append(res)
            best = max(best, res.bound)
            if res.status == "closed":
                return best, results
    return best, results
