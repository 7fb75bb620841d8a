"""baselines.optimal's thesis grid, command line and shipped results."""

from __future__ import annotations

import argparse
import csv
import json
from pathlib import Path

import pytest

from baselines.cli_optimal import add_optimal
from baselines.optimal import (
    GRID_COLUMNS,
    Instance,
    evaluate_schedule,
    load_instance,
    lower_bound,
    solve_grid,
    thesis_instances,
)
from baselines.optimal.grid import (
    LEGACY_GRID_COLUMNS,
    GridPoint,
    format_summary,
    grid_summary,
    solve_point,
)

from .optimal_common import HAS_ORTOOLS, SHIPPED_CSV
from .optimal_common import tolerance as _tolerance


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
