"""baselines.optimal's input checks, schedule check, result, determinism and limits."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from baselines.optimal import Instance, ScheduleError, evaluate_schedule, lower_bound, solve
from baselines.optimal import cpsat as cpsat_module

from .optimal_common import HAS_ORTOOLS, SOLVERS
from .optimal_common import tiny as _tiny

GOOD = dict(task_xy=[[1.0, 2.0], [3.0, 4.0]], inspections=[1, 2],
            start_xy=[[0.0, 0.0], [1.0, 0.0]], speed=0.5, dwell=0.0)


@pytest.mark.parametrize("change,message", [
    (dict(speed=-1.0), "speed"), (dict(speed=float("nan")), "speed"), (dict(speed=0.0), "speed"),
    (dict(dwell=-0.1), "dwell"), (dict(dwell=float("nan")), "dwell"),
    (dict(inspections=[1, 3]), "more distinct robots"), (dict(inspections=[0, 1]), ">= 1"),
    (dict(inspections=[1, 1.5]), "integer"), (dict(inspections=[1]), "one entry per task"),
    (dict(inspections=[True, True]), "integers"), (dict(task_xy=[[1.0, 2.0, 3.0]]), "shape"),
    (dict(task_xy=[[1.0, float("nan")], [0.0, 0.0]]), "task_xy\\[0\\] is not finite"),
    (dict(start_xy=[[0.0, float("nan")]]), "start_xy"), (dict(start_xy=[]), "shape"),
    (dict(start_xy=np.zeros((0, 2))), "no robots"),
])
def test_bad_input_is_rejected(change: dict, message: str) -> None:
    args = {**GOOD, **change}
    with pytest.raises(ValueError, match=message):
        solve(**args)
    with pytest.raises(ValueError, match=message):
        lower_bound(**args)


def test_bad_solver_options() -> None:
    with pytest.raises(ValueError, match="solver"):
        solve(**GOOD, solver="gurobi")
    with pytest.raises(ValueError, match="time_limit_s"):
        solve(**GOOD, time_limit_s=0)
    with pytest.raises(ValueError, match="work_limit"):
        solve(**GOOD, work_limit=-1.0)


def test_evaluate_schedule_rejects_broken_rules() -> None:
    inst = Instance.create([[3.0, 0.0]], [2], [[0.0, 0.0], [0.0, 4.0]], 1.0, dwell=2.0)
    assert evaluate_schedule(inst, (((0, 3.0),), ((0, 5.0),))) == pytest.approx(7.0)
    cases = {"cannot be there": (((0, 2.9),), ((0, 5.0),)),
             "overlap": (((0, 4.0),), ((0, 5.0),)),
             "gets 1 inspections": (((0, 3.0),), ()),
             "more than once": (((0, 3.0), (0, 10.0)), ()),
             "does not exist": (((1, 9.0),), ((0, 5.0),)),
             "robots": (((0, 3.0),),)}
    for message, schedule in cases.items():
        with pytest.raises(ScheduleError, match=message):
            evaluate_schedule(inst, schedule)


def test_result_is_frozen_and_complete() -> None:
    res = solve(**GOOD)
    with pytest.raises(dataclasses.FrozenInstanceError):
        res.makespan = 0.0  # type: ignore[misc]
    assert res.solver in ("cpsat", "highs", "heuristic") and res.wall_time_s > 0
    assert len(res.schedule) == 2
    assert sorted(j for visits in res.schedule for j, _ in visits) == [0, 1, 1]
    assert 0 <= res.gap <= 1


def test_no_tasks_is_trivially_optimal() -> None:
    res = solve(np.zeros((0, 2)), [], [[0.0, 0.0]], 1.0)
    assert (res.status, res.makespan, res.lower_bound, res.schedule) == ("optimal", 0, 0, ((),))


@pytest.mark.parametrize("solver", SOLVERS)
def test_same_input_same_result(solver: str) -> None:
    xy, k, starts, speed, _ = _tiny(11, 3, 4)
    a = solve(xy, k, starts, speed, dwell=1.0, solver=solver)
    b = solve(xy, k, starts, speed, dwell=1.0, solver=solver)
    assert (a.schedule, a.makespan, a.lower_bound, a.status) == (
        b.schedule, b.makespan, b.lower_bound, b.status)


def test_highs_serves_when_ortools_is_absent(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(cpsat_module, "available", lambda: False)
    xy, k, starts, speed, _ = _tiny(0, 2, 3)
    res = solve(xy, k, starts, speed)
    assert res.solver in ("highs", "heuristic") and res.status == "optimal"
    with pytest.raises(ImportError, match="optimal"):
        solve(xy, k, starts, speed, solver="cpsat")


@pytest.mark.parametrize("solver", SOLVERS)
def test_time_limit_gives_a_feasible_schedule_and_a_bound(solver: str) -> None:
    rng = np.random.default_rng(3)
    xy, starts = rng.uniform(-9, 9, (12, 2)), rng.uniform(-9, 9, (5, 2))
    k = rng.integers(3, 6, 12)
    res = solve(xy, k, starts, 0.5, time_limit_s=1.0, solver=solver)
    assert res.status == "feasible"
    assert lower_bound(xy, k, starts, 0.5) <= res.lower_bound < res.makespan
    assert res.evaluate_schedule() == pytest.approx(res.makespan)
    assert res.wall_time_s < 10


@pytest.mark.skipif(not HAS_ORTOOLS, reason="ortools absent")
def test_work_limit_gives_the_same_result_under_any_load() -> None:
    rng = np.random.default_rng(4)
    xy, starts = rng.uniform(-9, 9, (10, 2)), rng.uniform(-9, 9, (4, 2))
    k = rng.integers(2, 5, 10)
    a, b = (solve(xy, k, starts, 0.5, time_limit_s=60, work_limit=0.1, solver="cpsat")
            for _ in range(2))
    assert a.status == "feasible" and a.stopped_by == "work_limit"
    assert (a.schedule, a.makespan, a.lower_bound) == (b.schedule, b.makespan, b.lower_bound)
