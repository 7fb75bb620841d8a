"""The claim rule (``hold="claim"``): input checks, grid, command line, shipped results, refines."""

from __future__ import annotations

import argparse
import csv
import json
from pathlib import Path

import pytest

from baselines.cli_optimal import add_optimal
from baselines.optimal import Instance, evaluate_schedule, lower_bound, solve
from baselines.optimal.bounds import hold_bound, lower_bound_of
from baselines.optimal.grid import (
    GRID_COLUMNS,
    LEGACY_GRID_COLUMNS,
    GridPoint,
    rebound_grid,
    refine_grid,
    solve_grid,
    thesis_instances,
)

from .optimal_common import SHIPPED_CSV
from .optimal_common import world as _world


def _write_table(path: Path, rows, columns=GRID_COLUMNS) -> None:
    """Rows of a grid CSV written by hand (columns the row lacks stay empty)."""
    with path.open("w", newline="") as fh:
        writer = csv.DictWriter(fh, fieldnames=columns, extrasaction="ignore")
        writer.writeheader()
        writer.writerows(rows)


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
    _write_table(old, plain, LEGACY_GRID_COLUMNS)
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
    assert "--refine and --rebound are for --grid" in capsys.readouterr().err
    # every row is proven: a refinement has nothing to do and keeps the file as it was
    before = out.read_text()
    assert _run(["optimal", "--grid", "thesis", "--out", str(out), "--refine",
                 "--work-limit", "20"]) == 0
    assert out.read_text() == before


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
    _write_table(out, table)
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


def _rebound_worlds(folder: Path) -> tuple[Path, Path]:
    return (_world(folder, "t02_w00.csv", [(0.0, 0.0, 2), (3.0, 1.0, 1)]),
            _world(folder, "t03_w00.csv", [(4.0, 0.0, 2), (-2.0, 1.0, 1), (0.0, 3.0, 2)]))


def test_rebound_raises_weak_bounds_only_and_keeps_the_columns(tmp_path: Path) -> None:
    from baselines.optimal import load_instance
    from baselines.optimal.solve import proof_tolerance_s

    folder = tmp_path / "w"
    a, b = _rebound_worlds(folder)
    for hold, columns in (("claim", GRID_COLUMNS), ("inspection", LEGACY_GRID_COLUMNS)):
        out = tmp_path / f"{hold}.csv"
        rows = solve_grid(out, time_limit_s=5, points=[GridPoint(2, 2, 0, a),
                                                       GridPoint(2, 3, 0, b)], hold=hold)
        table = [dict(r) for r in rows]
        makespan = float(table[1]["makespan_s"]) + 2.0  # a schedule 2 s worse, a weak bound
        table[1].update(status="feasible", makespan_s=makespan, lower_bound_s=0.5,
                        gap=round((makespan - 0.5) / makespan, 6))
        _write_table(out, table, columns)
        first = out.read_text().splitlines()[1]
        new, raised, proven = rebound_grid(out, worlds_dir=folder)
        cheap = lower_bound_of(load_instance(b, 2, hold=hold))
        assert (raised, proven) == (1, 0)
        assert float(new[1]["lower_bound_s"]) == pytest.approx(cheap, abs=1e-6)
        assert float(new[1]["makespan_s"]) == makespan and new[1]["status"] == "feasible"
        assert float(new[1]["gap"]) == pytest.approx((makespan - cheap) / makespan, abs=1e-6)
        assert makespan - cheap > proof_tolerance_s(3)
        text = out.read_text().splitlines()
        assert text[0] == ",".join(columns) and text[1] == first  # a proven row stays
        meta = json.loads(out.with_suffix(".json").read_text())
        assert meta["rebounds"][-1] == {"bounds": "baselines.optimal.bounds.lower_bound_of",
                                        "rows": 2, "raised": 1, "proven": 0}
        assert rebound_grid(out, worlds_dir=folder)[1:] == (0, 0)  # nothing left to raise


def test_rebound_proves_a_row_its_bound_meets_and_refuses_another_instance(
        tmp_path: Path) -> None:
    from baselines.optimal import load_instance

    folder = tmp_path / "w"
    _, b = _rebound_worlds(folder)
    out = tmp_path / "meet.csv"
    rows = [dict(r) for r in solve_grid(out, time_limit_s=5, points=[GridPoint(2, 3, 0, b)],
                                        hold="claim")]
    cheap = lower_bound_of(load_instance(b, 2, hold="claim"))
    rows[0].update(status="feasible", makespan_s=cheap, lower_bound_s=0.5)
    _write_table(out, rows)
    new, raised, proven = rebound_grid(out, worlds_dir=folder)
    assert (raised, proven) == (1, 1) and new[0]["status"] == "optimal"
    # a makespan below a proven bound is another instance's
    rows[0].update(makespan_s=cheap - 1.0)
    _write_table(out, rows)
    with pytest.raises(ValueError, match="below the proven bound"):
        rebound_grid(out, worlds_dir=folder)
    empty = tmp_path / "empty.csv"
    empty.write_text(",".join(GRID_COLUMNS) + "\n")
    with pytest.raises(ValueError, match="no rows"):
        rebound_grid(empty)


def test_cli_rebound(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """On a row of a shipped world with a weak bound; and the flags it refuses."""
    with SHIPPED_CSV.with_name("optimal_thesis_hold.csv").open() as fh:
        shipped = next(r for r in csv.DictReader(fh)
                       if (r["robots"], r["world_file"]) == ("5", "t12_w03.csv"))
    one = tmp_path / "one.csv"
    _write_table(one, [{**shipped, "lower_bound_s": 1.0}])
    assert _run(["optimal", "--grid", "thesis", "--out", str(one), "--rebound"]) == 0
    assert "1 row(s) of" in capsys.readouterr().out
    with one.open() as fh:
        assert float(next(csv.DictReader(fh))["lower_bound_s"]) == pytest.approx(
            float(shipped["lower_bound_s"]), abs=1e-6)  # the shipped row was rebounded
    assert _run(["optimal", "--grid", "thesis", "--out", str(one), "--rebound",
                 "--refine"]) == 2
    assert "--rebound takes every row" in capsys.readouterr().err
    a, _ = _rebound_worlds(tmp_path / "w")
    assert _run(["optimal", "--task-file", str(a), "--robots", "2", "--rebound"]) == 2
    assert "--rebound are for --grid" in capsys.readouterr().err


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


def test_refine_by_team_size_solves_only_those_rows(tmp_path: Path) -> None:
    folder = tmp_path / "w"
    a = _world(folder, "t02_w00.csv", [(0.0, 0.0, 2), (3.0, 1.0, 1)])
    out = tmp_path / "g.csv"
    rows = solve_grid(out, time_limit_s=5, points=[GridPoint(2, 2, 0, a), GridPoint(3, 2, 0, a)],
                      hold="claim")
    table = [dict(r) for r in rows]
    for r in table:  # both pretended unproven
        r.update(status="feasible", makespan_s=float(r["makespan_s"]) + 5.0, lower_bound_s=0.5,
                 stopped_by="work_limit")
    _write_table(out, table)
    for bad, word in (((4,), r"team sizes \[4\] not among the rows' \[2, 3\]"),
                      ((), r"team sizes \(none\)")):
        with pytest.raises(ValueError, match=word):
            refine_grid(out, time_limit_s=5, worlds_dir=folder, robots=bad)
    with pytest.raises(ValueError, match=r"task counts \[6\] not among the rows' \[2\]"):
        refine_grid(out, time_limit_s=5, worlds_dir=folder, tasks=(6,))
    refined = refine_grid(out, time_limit_s=5, work_limit=50.0, worlds_dir=folder, robots=(3,))
    assert [r["status"] for r in refined] == ["feasible", "optimal"]
    assert float(refined[0]["lower_bound_s"]) == 0.5  # the 2-robot row is as it was
    meta = json.loads(out.with_suffix(".json").read_text())
    assert meta["refinements"][-1]["robots"] == [3] and meta["refinements"][-1]["done"] == 1


def test_cli_grid_by_team_size(tmp_path: Path, monkeypatch: pytest.MonkeyPatch,
                               capsys: pytest.CaptureFixture[str]) -> None:
    a = _world(tmp_path / "w", "t02_w00.csv", [(0.0, 0.0, 2), (3.0, 1.0, 1)])
    monkeypatch.setattr("baselines.optimal.thesis_instances",
                        lambda tasks=None: thesis_instances(tmp_path / "w", (2, 3), tasks))
    out = tmp_path / "grid.csv"
    assert _run(["optimal", "--grid", "thesis", "--out", str(out), "--time-limit", "5",
                 "--hold", "claim", "--robots", "3"]) == 0
    with out.open() as fh:
        assert [(r["robots"], r["world_file"]) for r in csv.DictReader(fh)] == [
            ("3", "t02_w00.csv")]
    assert _run(["optimal", "--grid", "thesis", "--out", str(out), "--robots", "4"]) == 2
    err = capsys.readouterr().err
    assert "--robots" in err and "[4]" in err and "[2, 3]" in err
    assert _run(["optimal", "--task-file", str(a), "--robots", "2,3"]) == 2
    assert "needs one team size" in capsys.readouterr().err
