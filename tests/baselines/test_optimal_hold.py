"""baselines.optimal under ``hold="claim"`` (the simulator's one-holder rule): the solvers
against an exhaustive enumeration written here, the hold bound, the schedule check, the input
check, the grid and the command line."""

from __future__ import annotations

import argparse
import csv
import functools
import itertools
import json
import math
from pathlib import Path

import numpy as np
import pytest

from baselines.cli_optimal import add_optimal
from baselines.optimal import Instance, ScheduleError, evaluate_schedule, lower_bound, solve
from baselines.optimal import cpsat as cpsat_module
from baselines.optimal.bounds import hold_bound, lower_bound_of
from baselines.optimal.grid import (
    GRID_COLUMNS,
    LEGACY_GRID_COLUMNS,
    GridPoint,
    refine_grid,
    solve_grid,
    thesis_instances,
)
from baselines.optimal.heuristic import heuristic_schedule
from baselines.optimal.instance import retime

from .optimal_common import HAS_ORTOOLS, SHIPPED_CSV, SOLVERS
from .optimal_common import dist as _dist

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


def _tolerance(solver: str, n: int) -> float:
    return (2 * n + 1) / 1000 + 1e-9 if solver == "cpsat" else 1e-5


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


# ---- input checks --------------------------------------------------------------------------

def test_bad_hold_is_rejected(tmp_path: Path) -> None:
    for call in (lambda: Instance.create([[0, 0]], [1], [[1, 1]], 1.0, hold="claims"),
                 lambda: solve([[0, 0]], [1], [[1, 1]], 1.0, hold="Claim"),
                 lambda: lower_bound([[0, 0]], [1], [[1, 1]], 1.0, hold=""),
                 lambda: solve_grid(tmp_path / "g.csv", points=[], hold="x")):
        with pytest.raises(ValueError, match=r"hold must be one of \('inspection', 'claim'\)"):
            call()
    assert Instance.create([[0, 0]], [1], [[1, 1]], 1.0).hold == "inspection"


def test_thesis_instances_by_task_count() -> None:
    points = thesis_instances(tasks=(6, 12))
    assert len(points) == 80 and {p.tasks for p in points} == {6, 12}
    with pytest.raises(ValueError, match=r"task counts \[7\]"):
        thesis_instances(tasks=(6, 7))


# ---- the grid and the command line ---------------------------------------------------------

def _world(folder: Path, name: str, tasks: list[tuple[float, float, int]]) -> Path:
    folder.mkdir(parents=True, exist_ok=True)
    path = folder / name
    with path.open("w", newline="") as fh:
        writer = csv.writer(fh)
        writer.writerow(["x", "y", "inspections"])
        writer.writerows(tasks)
    return path


def test_grid_records_and_separates_the_rules(tmp_path: Path) -> None:
    a = _world(tmp_path / "w", "t02_w00.csv", [(0.0, 0.0, 2), (3.0, 1.0, 1)])
    out = tmp_path / "claim.csv"
    rows = solve_grid(out, time_limit_s=5, points=[GridPoint(2, 2, 0, a)], hold="claim")
    assert rows[0]["hold"] == "claim" and rows[0]["status"] == "optimal"
    with out.open() as fh:
        table = list(csv.DictReader(fh))
    assert tuple(table[0]) == GRID_COLUMNS and table[0]["hold"] == "claim"
    assert json.loads(out.with_suffix(".json").read_text())["hold"] == "claim"
    with pytest.raises(ValueError, match="hold='claim'"):
        solve_grid(out, time_limit_s=5, points=[GridPoint(2, 2, 0, a)])
    # a grid written before the column existed reads as the inspection rule
    old = tmp_path / "old.csv"
    plain = solve_grid(tmp_path / "plain.csv", time_limit_s=5, points=[GridPoint(2, 2, 0, a)])
    with old.open("w", newline="") as fh:
        writer = csv.DictWriter(fh, fieldnames=LEGACY_GRID_COLUMNS, extrasaction="ignore")
        writer.writeheader()
        writer.writerows(plain)
    assert solve_grid(old, time_limit_s=5, points=[GridPoint(2, 2, 0, a)])[0]["hold"] == (
        "inspection")
    with pytest.raises(ValueError, match="hold='inspection'"):
        solve_grid(old, time_limit_s=5, points=[GridPoint(2, 2, 0, a)], hold="claim")


def test_shipped_grid_reads_as_the_inspection_rule() -> None:
    with SHIPPED_CSV.open() as fh:
        rows = list(csv.DictReader(fh))
    assert tuple(rows[0]) == LEGACY_GRID_COLUMNS
    from baselines.optimal.grid import _check_resumable

    run = {"time_limit_s": 240.0, "work_limit": 6.0, "dwell": 0.0, "hold": "inspection"}
    _check_resumable(SHIPPED_CSV, rows, run)
    with pytest.raises(ValueError, match="hold="):
        _check_resumable(SHIPPED_CSV, rows, {**run, "hold": "claim"})


def _run(argv: list[str]) -> int:
    parser = argparse.ArgumentParser(prog="mrta")
    add_optimal(parser.add_subparsers(dest="command"))
    args = parser.parse_args(argv)
    return args.handler(args)


def test_cli_hold_claim_on_a_shipped_world(capsys: pytest.CaptureFixture[str]) -> None:
    point = thesis_instances(robots=(5,), tasks=(6,))[0]
    assert _run(["optimal", "--task-file", str(point.path), "--robots", "5", "--hold",
                 "claim", "--work-limit", "0.5", "--time-limit", "20", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["hold"] == "claim" and out["status"] in ("optimal", "feasible")
    assert out["lower_bound_s"] <= out["makespan_s"]
    from baselines.optimal import load_instance

    inst = load_instance(point.path, 5, hold="claim")
    schedule = [[(int(j), t) for j, t in visits] for visits in out["schedule"]]
    assert evaluate_schedule(inst, schedule) == pytest.approx(out["makespan_s"])
    assert out["lower_bound_s"] >= hold_bound(inst) - 1e-6
    assert _run(["optimal", "--task-file", str(point.path), "--robots", "5", "--hold",
                 "claim", "--work-limit", "0.2", "--time-limit", "20"]) == 0
    text = capsys.readouterr().out
    assert "hold claim" in text and "makespan" in text and "robot 4:" in text


def test_cli_grid_tasks_and_hold(tmp_path: Path, monkeypatch: pytest.MonkeyPatch,
                                 capsys: pytest.CaptureFixture[str]) -> None:
    a = _world(tmp_path / "w", "t02_w00.csv", [(0.0, 0.0, 2), (3.0, 1.0, 1)])
    _world(tmp_path / "w", "t01_w00.csv", [(1.0, 0.0, 2)])
    monkeypatch.setattr("baselines.optimal.thesis_instances",
                        lambda tasks=None: thesis_instances(tmp_path / "w", (2,), tasks))
    out = tmp_path / "grid.csv"
    assert _run(["optimal", "--grid", "thesis", "--out", str(out), "--time-limit", "5",
                 "--hold", "claim", "--tasks", "2"]) == 0
    assert "1 solved to optimality" in capsys.readouterr().out
    with out.open() as fh:
        table = list(csv.DictReader(fh))
    assert [(r["world_file"], r["hold"]) for r in table] == [("t02_w00.csv", "claim")]
    assert _run(["optimal", "--grid", "thesis", "--out", str(out), "--tasks", "3"]) == 2
    err = capsys.readouterr().err
    assert "--tasks" in err and "[3]" in err and "[1, 2]" in err  # what is there, too
    assert _run(["optimal", "--grid", "thesis", "--out", str(out), "--tasks", "2"]) == 2
    assert "hold='claim'" in capsys.readouterr().err  # refuses to mix the rules
    assert _run(["optimal", "--task-file", str(a), "--robots", "2", "--tasks", "2"]) == 2
    assert _run(["optimal", "--task-file", str(a), "--robots", "2", "--refine"]) == 2
    assert "--refine are for --grid" in capsys.readouterr().err
    # every row is proven: a refinement has nothing to do and keeps the file as it was
    before = out.read_text()
    assert _run(["optimal", "--grid", "thesis", "--out", str(out), "--refine",
                 "--work-limit", "20"]) == 0
    assert out.read_text() == before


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


def test_shipped_claim_results_are_consistent() -> None:
    """``optimal_thesis_hold.csv``: the 6- and 12-task tiers under the claim rule."""
    from baselines.optimal import load_instance

    path = SHIPPED_CSV.with_name("optimal_thesis_hold.csv")
    with path.open() as fh:
        rows = list(csv.DictReader(fh))
    assert len(rows) == 80 and tuple(rows[0]) == GRID_COLUMNS
    config = json.loads(path.with_suffix(".json").read_text())
    assert config["hold"] == "claim" and config["work_limit"] == 10.0
    points = {(p.robots, p.path.name): p for p in thesis_instances(tasks=(6, 12))}
    assert {(int(r["robots"]), r["world_file"]) for r in rows} == set(points)
    for r in rows:
        assert r["hold"] == "claim"
        makespan, bound = float(r["makespan_s"]), float(r["lower_bound_s"])
        inst = load_instance(points[int(r["robots"]), r["world_file"]].path, int(r["robots"]),
                             hold="claim")
        assert lower_bound_of(inst) - 1e-5 <= bound <= makespan
        if r["status"] == "optimal":
            assert makespan - bound <= (2 * int(r["tasks"]) + 1) / 1000 + 1e-5


def test_refine_solves_again_only_the_unproven_rows_and_records_the_limits(
        tmp_path: Path) -> None:
    folder = tmp_path / "w"
    a = _world(folder, "t02_w00.csv", [(0.0, 0.0, 2), (3.0, 1.0, 1)])
    b = _world(folder, "t03_w00.csv", [(1.0, 0.0, 2), (-2.0, 1.0, 1), (0.0, 3.0, 2)])
    out = tmp_path / "g.csv"
    rows = solve_grid(out, time_limit_s=5, points=[GridPoint(2, 2, 0, a), GridPoint(2, 3, 0, b)],
                      hold="claim")
    assert [r["status"] for r in rows] == ["optimal", "optimal"]
    # pretend the second was stopped early: a worse schedule and a weaker bound
    table = [dict(r) for r in rows]
    true_makespan = float(table[1]["makespan_s"])
    table[1].update(status="feasible", makespan_s=true_makespan + 5.0, lower_bound_s=1.0,
                    stopped_by="work_limit", work_limit=0.001)
    with out.open("w", newline="") as fh:
        writer = csv.DictWriter(fh, fieldnames=GRID_COLUMNS)
        writer.writeheader()
        writer.writerows(table)
    first = dict(table[0])
    refined = refine_grid(out, time_limit_s=5, work_limit=50.0, worlds_dir=folder)
    assert {k: str(v) for k, v in refined[0].items()} == {k: str(v) for k, v in first.items()}
    assert refined[1]["status"] == "optimal" and refined[1]["hold"] == "claim"
    assert float(refined[1]["makespan_s"]) == pytest.approx(true_makespan, abs=1e-6)
    assert float(refined[1]["work_limit"]) == 50.0
    meta = json.loads(out.with_suffix(".json").read_text())
    assert meta["refinements"][-1]["rows"] == meta["refinements"][-1]["done"] == 1
    assert meta["hold"] == "claim"
    with out.open() as fh:
        assert [r["status"] for r in csv.DictReader(fh)] == ["optimal", "optimal"]
    empty = tmp_path / "empty.csv"
    empty.write_text(",".join(GRID_COLUMNS) + "\n")
    with pytest.raises(ValueError, match="no rows"):
        refine_grid(empty, time_limit_s=5)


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


def test_a_refined_row_keeps_the_better_makespan_and_the_larger_bound() -> None:
    from baselines.optimal.grid import merged_row

    old = {"status": "feasible", "makespan_s": 70.2, "lower_bound_s": 59.7, "gap": 0.15,
           "work_limit": 10.0, "stopped_by": "work_limit"}
    worse = {**old, "makespan_s": 70.3, "lower_bound_s": 61.0, "work_limit": 30.0}
    row = merged_row(old, worse)
    assert (row["makespan_s"], row["lower_bound_s"], row["work_limit"]) == (70.2, 61.0, 30.0)
    assert row["status"] == "feasible"
    assert row["gap"] == pytest.approx((70.2 - 61.0) / 70.2, abs=1e-6)
    proven = {**old, "status": "optimal", "makespan_s": 70.2, "lower_bound_s": 70.199,
              "stopped_by": ""}
    assert merged_row(old, proven)["status"] == "optimal"
    meets = {**worse, "lower_bound_s": 70.2}
    assert merged_row(old, meets)["status"] == "optimal"
    # with the task count, the tolerance of a CP-SAT proof: (2 n + 1) ms
    near = {**worse, "tasks": 6, "lower_bound_s": 70.19}
    assert merged_row(old, near)["status"] == "optimal"
    assert merged_row(old, {**near, "lower_bound_s": 70.18})["status"] == "feasible"
