"""baselines.optimal: solvers against exhaustive enumeration, and the lower bound. The
enumeration below is the reference and lives only here; input checks, schedules and limits are
in test_optimal_inputs.py, the grid, the command line and the shipped results in
test_optimal_grid.py."""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import mrta_env.worlds
from baselines.optimal import Instance, evaluate_schedule, load_instance, lower_bound, solve
from baselines.optimal.bounds import (
    arc_legs,
    entry_legs,
    forced_bound,
    hold_bound,
    lower_bound_of,
    task_bound,
    transport_bound,
    work_bound,
)
from baselines.optimal.heuristic import heuristic_schedule

from .optimal_common import SOLVERS
from .optimal_common import dist as _dist
from .optimal_common import tiny as _tiny
from .optimal_common import tolerance as _tolerance

# ---- the reference: exhaustive enumeration -------------------------------------------------

def _earliest(xy, starts, speed, dwell, orders, task_orders) -> float | None:
    """Makespan of earliest starts for fixed robot and task orders; None if they conflict."""
    nodes = [(i, p) for i, seq in enumerate(orders) for p in range(len(seq))]
    preds: dict = {v: [] for v in nodes}
    for i, seq in enumerate(orders):
        for p, j in enumerate(seq):
            if p:
                preds[i, p].append(((i, p - 1), dwell + _dist(xy[seq[p - 1]], xy[j]) / speed))
    for j, visitors in enumerate(task_orders):
        for a, b in zip(visitors[:-1], visitors[1:]):
            preds[b, orders[b].index(j)].append(((a, orders[a].index(j)), dwell))
    start: dict = {}
    while len(start) < len(nodes):
        ready = [v for v in nodes if v not in start and all(u in start for u, _ in preds[v])]
        if not ready:
            return None  # the orders contradict each other
        for v in ready:
            i, p = v
            first = _dist(starts[i], xy[orders[i][0]]) / speed if p == 0 else 0.0
            start[v] = max([first] + [start[u] + w for u, w in preds[v]])
    return max([start[i, len(s) - 1] + dwell for i, s in enumerate(orders) if s] + [0.0])


def enumerate_optimum(xy, k, starts, speed, dwell=0.0, one_at_a_time=True) -> float:
    """The optimal makespan by trying every assignment, every order, every task order."""
    m, best = len(starts), math.inf
    for chosen in itertools.product(*[itertools.combinations(range(m), kj) for kj in k]):
        sets = [[j for j, who in enumerate(chosen) if i in who] for i in range(m)]
        for orders in itertools.product(*[itertools.permutations(s) for s in sets]):
            if dwell == 0 or not one_at_a_time:
                finish = [(_dist(starts[i], xy[s[0]]) + sum(_dist(xy[a], xy[b]) for a, b
                          in zip(s[:-1], s[1:]))) / speed + dwell * len(s)
                          for i, s in enumerate(orders) if s]
                best = min(best, max(finish + [0.0]))
                continue
            for t_orders in itertools.product(*[itertools.permutations(w) for w in chosen]):
                value = _earliest(xy, starts, speed, dwell, orders, t_orders)
                if value is not None:
                    best = min(best, value)
    return best


def _check_against(res, opt: float, solver: str) -> None:
    n = res.instance.n_tasks
    assert res.status == "optimal"
    assert res.makespan >= opt - 1e-9  # a feasible schedule cannot beat the optimum
    assert res.makespan <= opt + _tolerance(solver, n)
    assert res.lower_bound <= opt + 1e-9  # a valid bound
    assert res.makespan - res.lower_bound <= _tolerance(solver, n)
    assert res.evaluate_schedule() == pytest.approx(res.makespan, abs=1e-9)


# ---- solvers against enumeration -----------------------------------------------------------

@pytest.mark.parametrize("solver", SOLVERS)
@pytest.mark.parametrize("seed,m,n", [(0, 2, 3), (1, 3, 3), (2, 3, 2), (3, 1, 3), (4, 3, 4)])
def test_matches_enumeration_without_dwell(solver: str, seed: int, m: int, n: int) -> None:
    xy, k, starts, speed, _ = _tiny(seed, m, n)
    res = solve(xy, k, starts, speed, solver=solver, time_limit_s=20)
    _check_against(res, enumerate_optimum(xy, k, starts, speed), solver)


@pytest.mark.parametrize("solver", SOLVERS)
@pytest.mark.parametrize("seed,m,n", [(5, 2, 3), (6, 3, 2), (7, 2, 2)])
def test_matches_enumeration_with_dwell(solver: str, seed: int, m: int, n: int) -> None:
    xy, k, starts, speed, dwell = _tiny(seed, m, n, dwell=4.0)
    res = solve(xy, k, starts, speed, dwell=dwell, solver=solver, time_limit_s=20)
    _check_against(res, enumerate_optimum(xy, k, starts, speed, dwell), solver)


@pytest.mark.parametrize("solver", SOLVERS)
def test_one_at_a_time_rule_binds(solver: str) -> None:
    """Three robots close together, two tasks needing all three, long inspections."""
    xy = np.array([[0.0, 0.0], [1.0, 0.0]])
    starts = np.array([[0.0, -1.0], [0.5, -1.0], [1.0, -1.0]])
    k, speed, dwell = [3, 3], 1.0, 10.0
    opt = enumerate_optimum(xy, k, starts, speed, dwell)
    relaxed = enumerate_optimum(xy, k, starts, speed, dwell, one_at_a_time=False)
    assert opt > relaxed + 5  # the rule costs real time here
    res = solve(xy, k, starts, speed, dwell=dwell, solver=solver)
    _check_against(res, opt, solver)


@pytest.mark.parametrize("solver", SOLVERS)
def test_coincident_tasks_without_dwell(solver: str) -> None:
    """Two tasks at one point: zero-length legs must not let a subtour through."""
    xy = np.array([[2.0, 2.0], [2.0, 2.0], [-3.0, 1.0]])
    starts = np.array([[0.0, 0.0], [1.0, -4.0]])
    k = [2, 1, 1]
    res = solve(xy, k, starts, 1.0, solver=solver)
    _check_against(res, enumerate_optimum(xy, k, starts, 1.0), solver)


@pytest.mark.parametrize("solver", SOLVERS)
@pytest.mark.parametrize("dwell", [0.0, 3.0])
def test_robots_sharing_a_start(solver: str, dwell: float) -> None:
    """Interchangeable robots get ordered by travel (CP-SAT): no optimum may be lost."""
    xy = np.array([[2.0, 1.0], [-1.0, 3.0], [0.5, -2.0]])
    starts = np.array([[0.0, 0.0], [0.0, 0.0], [4.0, 0.0]])[: 3 if dwell == 0 else 2]
    k = [2, 1, 2] if dwell == 0 else [2, 1, 1]
    res = solve(xy, k, starts, 1.0, dwell=dwell, solver=solver)
    _check_against(res, enumerate_optimum(xy, k, starts, 1.0, dwell), solver)


def test_hand_example_meets_the_task_bound() -> None:
    """One task 5, 10, 10 s away from three robots, two inspections of 3 s: 5-8, 10-13."""
    xy, starts, k = [[10.0, 0.0]], [[0.0, 0.0], [5.0, 0.0], [20.0, 0.0]], [2]
    assert lower_bound(xy, k, starts, 1.0) == pytest.approx(10.0)
    assert lower_bound(xy, k, starts, 1.0, dwell=3.0) == pytest.approx(13.0)
    res = solve(xy, k, starts, 1.0, dwell=3.0)
    assert res.status == "optimal"
    assert res.makespan == pytest.approx(13.0)
    assert res.lower_bound == pytest.approx(13.0)


def test_forced_tasks_bound() -> None:
    """Every robot must visit both tasks: the spanning tree from each start is a bound."""
    xy, starts = [[0.0, 10.0], [0.0, 20.0]], [[0.0, 0.0], [1.0, 0.0]]
    bound = lower_bound(xy, [2, 2], starts, 1.0)
    assert bound == pytest.approx(math.hypot(1, 10) + 10)
    assert solve(xy, [2, 2], starts, 1.0).makespan == pytest.approx(bound)


def test_entering_legs_by_hand() -> None:
    """Three robots at the origin, tasks A (10, 0) and B (10, 1) with two inspections each.
    The cheapest entering legs: two starts into A's visits (10 m each) and B's visits from
    A's (1 m each); B's two visits are the last of the two robots that at least inspect
    something. 22 m over three robots at 1 m/s; the optimum is 11 s (one robot inspects A,
    one B, and one both)."""
    xy, starts, k = [[10.0, 0.0], [10.0, 1.0]], [[0.0, 0.0]] * 3, [2, 2]
    inst = Instance.create(xy, k, starts, 1.0)
    assert entry_legs(inst) == pytest.approx(22.0)
    assert transport_bound(inst) == pytest.approx(22.0 / 3)
    # halving the speed doubles the legs; a dwell of 2 s adds 4 x 2 s of work over 3 robots
    slow = Instance.create(xy, k, starts, 0.5, dwell=2.0)
    assert transport_bound(slow) == pytest.approx((44.0 + 8.0) / 3)
    assert solve(xy, k, starts, 1.0).makespan == pytest.approx(11.0)
    # one visit: entered from the nearer robot's start, 7 m away
    one = Instance.create([[10.0, 0.0]], [1], [[0.0, 0.0], [3.0, 0.0]], 1.0)
    assert entry_legs(one) == pytest.approx(7.0)


def test_entering_legs_bound_on_a_thesis_world() -> None:
    """5 robots on ``t12_w03`` under the env's rule: the entering legs give the strongest
    cheap bound (about 69.7 s, against 58.2 s for the others), below the best schedule
    shipped in ``optimal_thesis_hold.csv`` (98.69 s)."""
    inst = load_instance(mrta_env.worlds.path("t12_w03"), 5, hold="claim")
    others = max(task_bound(inst), work_bound(inst), forced_bound(inst), hold_bound(inst))
    assert transport_bound(inst) > others + 10.0
    assert lower_bound_of(inst) == transport_bound(inst)
    assert transport_bound(inst) < 98.69


def _schedule_legs(instance: Instance, schedule) -> float:
    """Total travel time (s) of a schedule's legs, each robot from its start in visit order."""
    total = 0.0
    for i, visits in enumerate(schedule):
        here = instance.start_xy[i]
        for j, _ in visits:
            total += float(np.hypot(*(instance.task_xy[j] - here))) / instance.speed
            here = instance.task_xy[j]
    return total


# ---- lower bound properties -----------------------------------------------------------------

@st.composite
def _instances(draw, max_m: int = 4, max_n: int = 5):
    m = draw(st.integers(1, max_m))
    n = draw(st.integers(1, max_n))
    coord = st.floats(-8, 8, allow_nan=False)
    xy = [[draw(coord), draw(coord)] for _ in range(n)]
    if n > 1 and draw(st.booleans()):
        xy[1] = list(xy[0])  # coincident tasks
    starts = [[draw(coord), draw(coord)] for _ in range(m)]
    k = [draw(st.integers(1, m)) for _ in range(n)]
    speed = draw(st.sampled_from([0.25, 0.5, 1.0, 2.0]))
    dwell = draw(st.sampled_from([0.0, 0.0, 1.0, 6.0]))
    return np.array(xy), k, np.array(starts), speed, dwell


def _naive_schedule_makespan(xy, k, starts, speed, dwell) -> float:
    """A feasible schedule made here: task j goes to robots 0..k_j-1, in task order."""
    m = len(starts)
    orders = [[j for j in range(len(k)) if i < k[j]] for i in range(m)]
    t_orders = [list(range(kj)) for kj in k]
    value = _earliest(xy, starts, speed, dwell, orders, t_orders)
    assert value is not None
    return value


@settings(max_examples=60, deadline=None)
@given(_instances())
def test_lower_bound_below_feasible_schedules(inst) -> None:
    xy, k, starts, speed, dwell = inst
    bound = lower_bound(xy, k, starts, speed, dwell)
    assert 0 <= bound <= _naive_schedule_makespan(xy, k, starts, speed, dwell) + 1e-9
    instance = Instance.create(xy, k, starts, speed, dwell)
    schedule, makespan = heuristic_schedule(instance)
    assert evaluate_schedule(instance, schedule) == pytest.approx(makespan)
    assert bound <= makespan + 1e-9
    # bound (e): the least entering legs are no longer than this schedule's legs, and no
    # shorter than the arcs of bound (b), each task alone
    assert entry_legs(instance) <= _schedule_legs(instance, schedule) + 1e-9
    assert entry_legs(instance) + 1e-9 >= arc_legs(instance)


@settings(max_examples=25, deadline=None)
@given(_instances(max_m=3, max_n=3))
def test_lower_bound_below_enumerated_optimum(inst) -> None:
    xy, k, starts, speed, dwell = inst
    if dwell > 0 and len(starts) * len(k) > 6:
        dwell = 0.0  # keep the enumeration of task orders small
    assert lower_bound(xy, k, starts, speed, dwell) <= enumerate_optimum(
        xy, k, starts, speed, dwell) + 1e-9

