"""baselines.optimal under ``hold="claim"`` (the simulator's one-holder rule): the solvers
against an exhaustive enumeration written here, a hand-worked case, the schedule check and
retiming, the hold bound, the heuristic and the CP-SAT model. The input check, the grid, the
command line and the shipped results are in test_optimal_hold_grid.py."""

from __future__ import annotations

import functools
import itertools
import math

import numpy as np
import pytest

from baselines.optimal import Instance, ScheduleError, evaluate_schedule, lower_bound, solve
from baselines.optimal import cpsat as cpsat_module
from baselines.optimal.bounds import hold_bound, lower_bound_of
from baselines.optimal.grid import thesis_instances
from baselines.optimal.heuristic import heuristic_schedule
from baselines.optimal.instance import retime

from .optimal_common import HAS_ORTOOLS, SOLVERS
from .optimal_common import dist as _dist
from .optimal_common import tolerance as _tolerance

# ---- the reference: exhaustive enumeration under the claim rule ----------------------------

def _claim_earliest(xy, starts, speed, dwell, orders, task_orders) -> float | None:
    """Makespan (s) of the earliest claim-rule times for fixed robot orders and visitor
    orders at each task; None when the orders contradict each other.

    Visit (i, p) of task j = orders[i][p] has travel tr (from i's start or previous task);
    its claim start - tr must be >= i's previous end and >= the previous visitor's end at j.
    """
    travel = {}
    for i, seq in enumerate(orders):
        for p, j in enumerate(seq):
            here = starts[i] if p == 0 else xy[seq[p - 1]]
            travel[i, p] = _dist(here, xy[j]) / speed
    preds: dict = {v: [] for v in travel}
    for i, seq in enumerate(orders):
        for p in range(1, len(seq)):
            preds[i, p].append(((i, p - 1), dwell + travel[i, p]))
    for j, visitors in enumerate(task_orders):
        for a, b in zip(visitors[:-1], visitors[1:]):
            pb = orders[b].index(j)
            preds[b, pb].append(((a, orders[a].index(j)), dwell + travel[b, pb]))
    start: dict = {}
    while len(start) < len(travel):
        ready = [v for v in travel if v not in start and all(u in start for u, _ in preds[v])]
        if not ready:
            return None
        for v in ready:
            start[v] = max([travel[v] if v[1] == 0 else 0.0]
                           + [start[u] + w for u, w in preds[v]])
    return max([t + dwell for t in start.values()] + [0.0])


def claim_optimum(xy, k, starts, speed, dwell=0.0) -> float:
    """The optimal makespan (s) under the claim rule: every assignment of distinct robots,
    every visiting order of each robot, every order of the visitors at each task."""
    m, best = len(starts), math.inf
    for chosen in itertools.product(*[itertools.combinations(range(m), kj) for kj in k]):
        sets = [[j for j, who in enumerate(chosen) if i in who] for i in range(m)]
        for orders in itertools.product(*[itertools.permutations(s) for s in sets]):
            for t_orders in itertools.product(*[itertools.permutations(w) for w in chosen]):
                value = _claim_earliest(xy, starts, speed, dwell, orders, t_orders)
                if value is not None:
                    best = min(best, value)
    return best


def _tiny(seed: int, m: int, n: int, kmax: int):
    rng = np.random.default_rng(seed)
    xy = np.round(rng.uniform(-5, 5, (n, 2)), 2)
    starts = np.round(rng.uniform(-5, 5, (m, 2)), 2)
    k = rng.integers(1, min(m, kmax) + 1, n)
    return xy, k, starts, float(rng.choice([0.5, 1.0]))


CASES = [(10, 2, 2, 2), (11, 2, 3, 2), (12, 3, 2, 3), (20, 3, 3, 3), (21, 3, 3, 3),
         (14, 2, 4, 2), (22, 3, 4, 2)]
"""(seed, robots, tasks, most inspections): in most of them the heuristic is not optimal or
the cheap bound not tight, so the solver has to work."""


@functools.cache
def _case_optimum(seed: int, m: int, n: int, kmax: int, dwell: float) -> float:
    xy, k, starts, speed = _tiny(seed, m, n, kmax)
    return claim_optimum(xy, k, starts, speed, dwell)


# ---- solvers against enumeration -----------------------------------------------------------

@pytest.mark.parametrize("solver", SOLVERS)
@pytest.mark.parametrize("dwell", [0.0, 2.5])
@pytest.mark.parametrize("seed,m,n,kmax", CASES)
def test_claim_matches_enumeration(solver: str, dwell: float, seed: int, m: int, n: int,
                                   kmax: int) -> None:
    xy, k, starts, speed = _tiny(seed, m, n, kmax)
    opt = _case_optimum(seed, m, n, kmax, dwell)
    res = solve(xy, k, starts, speed, dwell=dwell, solver=solver, time_limit_s=30,
                hold="claim")
    assert res.instance.hold == "claim"
    assert res.status == "optimal"
    assert opt - 1e-9 <= res.makespan <= opt + _tolerance(solver, n)
    assert res.lower_bound <= opt + 1e-9
    assert res.makespan - res.lower_bound <= _tolerance(solver, n)
    assert res.evaluate_schedule() == pytest.approx(res.makespan, abs=1e-9)
    # the claim rule only restricts: its optimum is no better than the inspection rule's,
    # and a claim schedule is feasible under the inspection rule
    plain = solve(xy, k, starts, speed, dwell=dwell, solver=solver, time_limit_s=30)
    assert plain.makespan <= res.makespan + _tolerance(solver, n)
    assert evaluate_schedule(plain.instance, res.schedule) == pytest.approx(res.makespan)


def test_enumeration_sees_the_rule() -> None:
    """Two robots, one task needing both, dwell 0: inspection rule max(travels), claim rule
    the sum (the far one claims only when the near one has inspected)."""
    xy, starts = [[3.0, 0.0]], [[0.0, 0.0], [10.0, 0.0]]
    assert claim_optimum(xy, [2], starts, 1.0) == pytest.approx(3.0 + 7.0)


# ---- a hand-worked case --------------------------------------------------------------------

@pytest.mark.parametrize("solver", SOLVERS)
@pytest.mark.parametrize("dwell", [0.0, 2.0])
def test_hand_worked_two_robots_one_task(solver: str, dwell: float) -> None:
    """Robots at x = 0 m and x = 10 m, one task at x = 3 m needing both, 1 m/s. The near
    robot claims at 0, arrives at 3 s, inspects until 3 + D; the far one waits at its start,
    claims then and travels 7 s: 3 + D + 7 + D. Under the inspection rule it is 7 + D (the
    far robot arrives at 7 s, after the near one's inspection ends at 3 + D <= 7)."""
    xy, starts = [[3.0, 0.0]], [[0.0, 0.0], [10.0, 0.0]]
    res = solve(xy, [2], starts, 1.0, dwell=dwell, solver=solver, hold="claim")
    assert res.status == "optimal"
    assert res.makespan == pytest.approx(3.0 + dwell + 7.0 + dwell, abs=1e-6)
    assert res.schedule == (((0, 3.0),), ((0, 3.0 + dwell + 7.0),))
    assert lower_bound(xy, [2], starts, 1.0, dwell, hold="claim") == pytest.approx(
        10.0 + 2 * dwell)
    plain = solve(xy, [2], starts, 1.0, dwell=dwell, solver=solver)
    assert plain.makespan == pytest.approx(7.0 + dwell, abs=1e-6)


@pytest.mark.parametrize("solver", SOLVERS)
def test_solver_must_order_the_visitors(solver: str) -> None:
    """Three robots, two tasks needing two each, dwell 1, against the enumeration."""
    xy = np.array([[0.0, 0.0], [4.0, 0.0]])
    starts = np.array([[0.0, -3.0], [4.0, -3.0], [2.0, -1.0]])
    opt = claim_optimum(xy, [2, 2], starts, 1.0, 1.0)
    res = solve(xy, [2, 2], starts, 1.0, dwell=1.0, solver=solver, hold="claim")
    assert res.status == "optimal"
    assert opt - 1e-9 <= res.makespan <= opt + _tolerance(solver, 2)


# ---- the schedule check and retiming -------------------------------------------------------

def test_evaluate_schedule_rejects_an_overlapping_claim() -> None:
    xy, starts = [[3.0, 0.0]], [[0.0, 0.0], [10.0, 0.0]]
    claim = Instance.create(xy, [2], starts, 1.0, hold="claim")
    plain = Instance.create(xy, [2], starts, 1.0)
    both_at_once = [[(0, 3.0)], [(0, 7.0)]]  # the far robot claimed at 0 s, as did the near
    assert evaluate_schedule(plain, both_at_once) == pytest.approx(7.0)
    with pytest.raises(ScheduleError, match=r"robots 0 and 1 hold task 0"):
        evaluate_schedule(claim, both_at_once)
    assert evaluate_schedule(claim, [[(0, 3.0)], [(0, 10.0)]]) == pytest.approx(10.0)
    assert evaluate_schedule(claim, [[(0, 17.0)], [(0, 7.0)]]) == pytest.approx(17.0)
    with pytest.raises(ScheduleError, match="hold task 0"):  # [6, 9] s against [0, 7] s
        evaluate_schedule(claim, [[(0, 9.0)], [(0, 7.0)]])


def test_retime_follows_the_claim_rule() -> None:
    xy, starts = [[3.0, 0.0], [3.0, 4.0]], [[0.0, 0.0], [10.0, 0.0]]
    inst = Instance.create(xy, [2, 1], starts, 1.0, dwell=1.0, hold="claim")
    # keys put robot 1 first at task 0: it claims at 0, arrives at 7, ends at 8; robot 0
    # claims then, arrives at 11, ends at 12, and goes on to task 1 (4 m): 16, ends 17
    sched = retime(inst, [[0, 1], [0]], keys=[[5.0, 20.0], [1.0]])
    assert sched == (((0, 11.0), (1, 16.0)), ((0, 7.0),))
    assert evaluate_schedule(inst, sched) == pytest.approx(17.0)
    free = retime(inst, [[0, 1], [0]])  # no keys: the earliest claim goes first (robot 0)
    assert free == (((0, 3.0), (1, 8.0)), ((0, 4.0 + 7.0),))
    assert evaluate_schedule(inst, free) == pytest.approx(12.0)


# ---- bounds and the heuristic --------------------------------------------------------------

def _weaker_hold_bound(inst: Instance) -> float:
    """``bench/lookahead_targets.py``'s form, generalised to dwell: nearest start + the
    k - 1 smallest of every start and each other task repeated k_Y times."""
    best = 0.0
    for x in range(inst.n_tasks):
        slots = list(inst.start_time[:, x])
        for y in range(inst.n_tasks):
            if y != x:
                slots += [float(inst.task_time[y, x])] * int(inst.inspections[y])
        slots.sort()
        k = int(inst.inspections[x])
        best = max(best, float(inst.start_time[:, x].min()) + sum(slots[:k - 1])
                   + k * inst.dwell)
    return best


@pytest.mark.parametrize("seed", range(12))
def test_lower_bound_below_optimum_and_heuristic(seed: int) -> None:
    rng = np.random.default_rng(100 + seed)
    m, n = int(rng.integers(2, 4)), int(rng.integers(2, 4))
    xy, k, starts, speed = _tiny(200 + seed, m, n, 3 if n <= 2 else 2)
    dwell = float(rng.choice([0.0, 1.5]))
    inst = Instance.create(xy, k, starts, speed, dwell, hold="claim")
    bound = lower_bound_of(inst)
    assert bound >= hold_bound(inst) >= _weaker_hold_bound(inst) - 1e-9
    assert bound >= lower_bound_of(Instance.create(xy, k, starts, speed, dwell))
    schedule, makespan = heuristic_schedule(inst)
    assert evaluate_schedule(inst, schedule) == pytest.approx(makespan)
    assert bound <= makespan + 1e-9
    assert bound <= claim_optimum(xy, k, starts, speed, dwell) + 1e-9


def test_heuristic_is_feasible_on_a_thesis_world() -> None:
    point = thesis_instances(robots=(10,), tasks=(12,))[0]
    from baselines.optimal import load_instance

    inst = load_instance(point.path, 10, hold="claim")
    schedule, makespan = heuristic_schedule(inst)
    assert evaluate_schedule(inst, schedule) == pytest.approx(makespan)
    assert lower_bound_of(inst) <= makespan


# ---- the CP-SAT model ----------------------------------------------------------------------

@pytest.mark.skipif(not HAS_ORTOOLS, reason="ortools absent")
@pytest.mark.parametrize("dwell", [0.0, 1.5])
def test_cpsat_hint_obeys_the_rounded_claim_model(dwell: float) -> None:
    """The heuristic's integer hint (``_int_times``) is a solution of the rounded model:
    CP-SAT with every variable fixed to its hint finds it, at the hint's makespan."""
    from ortools.sat.python import cp_model

    from baselines.optimal import load_instance

    point = thesis_instances(robots=(5,), tasks=(6,))[2]
    plain = load_instance(point.path, 5, dwell=dwell)
    inst = Instance.create(plain.task_xy, plain.inspections, plain.start_xy, plain.speed,
                           dwell, hold="claim")
    hint, _ = heuristic_schedule(inst)
    model = cpsat_module._Model(inst, hint, lower_bound_of(inst), 1000.0)
    model.add_hint()
    solver = cp_model.CpSolver()
    solver.parameters.num_workers = 1
    solver.parameters.fix_variables_to_their_hinted_value = True
    solver.parameters.max_time_in_seconds = 20.0
    assert solver.Solve(model.m) in (cp_model.OPTIMAL, cp_model.FEASIBLE)
    assert solver.Value(model.T) == model.horizon


@pytest.mark.skipif(not HAS_ORTOOLS, reason="ortools absent")
def test_every_linearization_level_finds_the_same_claim_optimum() -> None:
    xy, k, starts, speed = _tiny(20, 3, 3, 3)
    found = {lin: solve(xy, k, starts, speed, hold="claim", solver="cpsat", time_limit_s=20,
                        linearization=lin) for lin in (0, 1, 2)}
    assert {r.status for r in found.values()} == {"optimal"}
    assert max(r.makespan for r in found.values()) - min(
        r.makespan for r in found.values()) < 0.01
    for bad in (3, -1, 1.5):
        with pytest.raises(ValueError, match="linearization"):
            solve(xy, k, starts, speed, hold="claim", linearization=bad)
