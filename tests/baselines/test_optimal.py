"""baselines.optimal: solvers against exhaustive enumeration, bounds, input checks, the grid
and the command line. The enumeration below is the reference and lives only here."""

from __future__ import annotations

import argparse
import csv
import dataclasses
import itertools
import json
import math
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from baselines.cli_optimal import add_optimal
from baselines.optimal import (
    GRID_COLUMNS,
    Instance,
    ScheduleError,
    evaluate_schedule,
    load_instance,
    lower_bound,
    solve,
    solve_grid,
    thesis_instances,
)
from baselines.optimal import cpsat as cpsat_module
from baselines.optimal.grid import (
    LEGACY_GRID_COLUMNS,
    GridPoint,
    format_summary,
    grid_summary,
    solve_point,
)
from baselines.optimal.heuristic import heuristic_schedule

from .optimal_common import HAS_ORTOOLS, SHIPPED_CSV, SOLVERS
from .optimal_common import dist as _dist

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


def _tiny(seed: int, m: int, n: int, dwell: float = 0.0):
    rng = np.random.default_rng(seed)
    xy = np.round(rng.uniform(-5, 5, (n, 2)), 2)
    starts = np.round(rng.uniform(-5, 5, (m, 2)), 2)
    k = rng.integers(1, m + 1, n)
    return xy, k, starts, float(rng.choice([0.5, 1.0])), dwell


def _tolerance(solver: str, n: int) -> float:
    return (2 * n + 1) / 1000 + 1e-9 if solver == "cpsat" else 1e-5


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


@settings(max_examples=25, deadline=None)
@given(_instances(max_m=3, max_n=3))
def test_lower_bound_below_enumerated_optimum(inst) -> None:
    xy, k, starts, speed, dwell = inst
    if dwell > 0 and len(starts) * len(k) > 6:
        dwell = 0.0  # keep the enumeration of task orders small
    assert lower_bound(xy, k, starts, speed, dwell) <= enumerate_optimum(
        xy, k, starts, speed, dwell) + 1e-9


# ---- inputs, schedules, result ---------------------------------------------------------------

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


# ---- grid and command line ---------------------------------------------------------------

def _world(folder: Path, name: str, rows: list[tuple[float, float, int]]) -> Path:
    folder.mkdir(parents=True, exist_ok=True)
    path = folder / name
    path.write_text("x,y,inspections\n" + "".join(f"{x},{y},{k}\n" for x, y, k in rows))
    return path


def test_thesis_instances_cover_the_grid() -> None:
    points = thesis_instances()
    assert len(points) == 160
    counts = {(m, n): 0 for m in (5, 10, 15, 20) for n in (6, 12, 18, 24)}
    for p in points:
        counts[p.robots, p.tasks] += 1
    assert set(counts.values()) == {10}


def test_solve_grid_is_incremental(tmp_path: Path) -> None:
    a = _world(tmp_path / "w", "t02_w00.csv", [(0.0, 0.0, 2), (3.0, 1.0, 1)])
    b = _world(tmp_path / "w", "t02_w01.csv", [(-4.0, 2.0, 1), (2.0, 5.0, 2)])
    out = tmp_path / "out" / "grid.csv"
    seen: list = []
    solve_grid(out, time_limit_s=5, points=[GridPoint(2, 2, 0, a)], progress=seen.append)
    rows = solve_grid(out, time_limit_s=5, points=[GridPoint(2, 2, 0, a), GridPoint(2, 2, 1, b)],
                      progress=seen.append)
    assert [r["world_file"] for r in seen] == ["t02_w00.csv", "t02_w01.csv"]
    assert [r["world_file"] for r in rows] == ["t02_w00.csv", "t02_w01.csv"]
    with out.open() as fh:
        table = list(csv.DictReader(fh))
    assert tuple(table[0]) == GRID_COLUMNS and len(table) == 2
    assert all(r["status"] == "optimal" for r in table)
    assert json.loads(out.with_suffix(".json").read_text())["time_limit_s"] == 5
    for change in (dict(time_limit_s=7), dict(time_limit_s=5, work_limit=3.0)):
        with pytest.raises(ValueError, match="another time limit"):
            solve_grid(out, points=[GridPoint(2, 2, 0, a)], **change)


def _parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="mrta")
    add_optimal(parser.add_subparsers(dest="command"))
    return parser


def _run(argv: list[str]) -> int:
    args = _parser().parse_args(argv)
    return args.handler(args)


def test_cli_one_instance(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    world = _world(tmp_path, "t03_w00.csv", [(0.0, 0.0, 2), (3.0, 1.0, 1), (-2.0, 4.0, 2)])
    assert _run(["optimal", "--task-file", str(world), "--robots", "2", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["status"] == "optimal" and out["speed_m_s"] == 0.5
    inst = Instance.create([[0, 0], [3, 1], [-2, 4]], [2, 1, 2], [[-0.5, -9.2], [0.5, -9.2]],
                           0.5)
    schedule = [[(int(j), t) for j, t in visits] for visits in out["schedule"]]
    assert evaluate_schedule(inst, schedule) == pytest.approx(out["makespan_s"])
    assert _run(["optimal", "--task-file", str(world), "--robots", "2", "--dwell", "1"]) == 0
    text = capsys.readouterr().out
    assert "status optimal" in text and "robot 1:" in text and "lower bound" in text


def test_cli_rejects_bad_combinations(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    world = _world(tmp_path, "t01_w00.csv", [(0.0, 0.0, 2)])
    assert _run(["optimal"]) == 2
    assert _run(["optimal", "--task-file", str(world)]) == 2
    assert _run(["optimal", "--grid", "thesis"]) == 2
    assert _run(["optimal", "--task-file", str(world), "--robots", "1"]) == 2  # 2 > 1 robot
    assert "more distinct robots" in capsys.readouterr().err
    with pytest.raises(SystemExit):
        _parser().parse_args(["optimal", "--grid", "thesis", "--time-limit", "-1"])


def test_cli_grid(tmp_path: Path, monkeypatch: pytest.MonkeyPatch,
                  capsys: pytest.CaptureFixture[str]) -> None:
    world = _world(tmp_path / "w", "t02_w00.csv", [(0.0, 0.0, 2), (3.0, 1.0, 1)])
    monkeypatch.setattr("baselines.optimal.thesis_instances",
                        lambda tasks=None: [GridPoint(5, 2, 0, world)])
    out = tmp_path / "grid.csv"
    assert _run(["optimal", "--grid", "thesis", "--out", str(out), "--time-limit", "5"]) == 0
    text = capsys.readouterr().out
    assert "1 solved to optimality" in text and "| 5 | 2 | 1/1 |" in text
    assert out.read_text().count("t02_w00.csv") == 1


# ---- the shipped results -----------------------------------------------------------------

def test_grid_summary_counts_and_means() -> None:
    rows = [{"robots": 5, "tasks": 6, "status": "optimal", "makespan_s": 10.0,
             "lower_bound_s": 10.0, "gap": 0.0},
            {"robots": 5, "tasks": 6, "status": "feasible", "makespan_s": 20.0,
             "lower_bound_s": 15.0, "gap": 0.25},
            {"robots": 10, "tasks": 6, "status": "optimal", "makespan_s": 8.0,
             "lower_bound_s": 8.0, "gap": 0.0}]
    first, second = grid_summary(rows)
    assert (first["robots"], first["instances"], first["optimal"]) == (5, 2, 1)
    assert first["mean_makespan_s"] == 15.0 and first["mean_lower_bound_s"] == 12.5
    assert first["mean_gap"] == 0.125 and first["max_gap"] == 0.25
    assert (second["robots"], second["optimal"]) == (10, 1)
    assert "| 5 | 6 | 1/2 | 15.00 | 12.50 | 12.50 % | 25.00 % |" in format_summary([first])


def test_shipped_thesis_results_are_consistent() -> None:
    with SHIPPED_CSV.open() as fh:
        rows = list(csv.DictReader(fh))
    # written before the hold column existed: read as hold="inspection"
    assert len(rows) == 160 and tuple(rows[0]) == LEGACY_GRID_COLUMNS
    points = {(p.robots, p.path.name): p for p in thesis_instances()}
    assert {(int(r["robots"]), r["world_file"]) for r in rows} == set(points)
    for r in rows:
        makespan, bound = float(r["makespan_s"]), float(r["lower_bound_s"])
        inst = load_instance(points[int(r["robots"]), r["world_file"]].path, int(r["robots"]))
        cheap = lower_bound(inst.task_xy, inst.inspections, inst.start_xy, inst.speed)
        assert cheap - 1e-5 <= bound <= makespan  # solve reports max(solver, cheap)
        assert float(r["gap"]) == pytest.approx((makespan - bound) / makespan, abs=1e-5)
        if r["status"] == "optimal":
            assert makespan - bound <= (2 * int(r["tasks"]) + 1) / 1000 + 1e-5


@pytest.mark.slow
@pytest.mark.skipif(not HAS_ORTOOLS, reason="ortools absent")
def test_solvers_agree_on_small_thesis_worlds() -> None:
    for p in [q for q in thesis_instances(robots=(5, 20)) if q.tasks == 6][:4]:
        a = solve_point(p, time_limit_s=120, solver="cpsat")
        b = solve_point(p, time_limit_s=300, solver="highs")
        assert a["status"] == b["status"] == "optimal"
        assert abs(a["makespan_s"] - b["makespan_s"]) <= _tolerance("cpsat", p.tasks)
