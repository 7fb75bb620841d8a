"""One pass through evaluation (issue 30, item 3, the harness half): the command line plans
the sweep once (grid, expansion, preflight, the folder's grid), the folder's lock is taken
once, each shard is read and checked once, and the summary is made from the rows as
written; the outputs are the same as reading the files back. Also the folder and table
checks of issue 35 ("a config.json that is a directory", "--report-only on a broken
runs.csv")."""

from __future__ import annotations

import json
import math

import pytest

import baselines.cli_eval
import baselines.lock
import baselines.results
import baselines.runner
from baselines.cli import main as mrta
from baselines.grid import GridSpec
from baselines.lock import OutputLockedError
from baselines.results import (
    KINDS,
    ROBOT_SCHEMA,
    RUN_COLUMNS,
    RUN_SCHEMA,
    SHARDS,
    make_rows,
    read_csv,
)
from baselines.runner import (
    GridMismatchError,
    hold_folder,
    plan_sweep,
    run_grid,
    run_plan,
)

from .harness_common import ROOT
from .harness_common import one_line_error as _one_line_error

GRID = GridSpec(policies=("hungarian", "greedy"), robots=(5,), tasks=(6,), worlds=2)
MODEL = str(ROOT / "policies" / "learned" / "models" / "learned.zip")


@pytest.fixture
def quick_runs(monkeypatch: pytest.MonkeyPatch) -> None:
    """Runs that take no time, and no figures: the harness is under test, not episodes."""

    def fake(spec):
        robots = [{"agent": f"corobot_{i}", "sim_time": 1.0, "inspections": 1}
                  for i in range(spec.robots)]
        metrics = {"completion_time": 1.0 + spec.world, "all_tasks_complete": True,
                   "truncated": False, "tasks_completed": spec.tasks, "robots": robots}
        return make_rows(spec, metrics, 0.0, cpu_time=0.5)

    monkeypatch.setattr("baselines.runner.run_one", fake)
    monkeypatch.setattr("baselines.figures.write_figures", lambda summary, out, **kw: [])


def _count(monkeypatch, owner, name: str) -> list[int]:
    calls: list[int] = []
    real = getattr(owner, name)

    def counted(*args, **kwargs):
        calls.append(1)
        return real(*args, **kwargs)

    monkeypatch.setattr(owner, name, counted)
    return calls


def test_evaluate_plans_the_sweep_once_and_takes_the_lock_once(tmp_path, quick_runs,
                                                               monkeypatch, capsys):
    pytest.importorskip("sb3_contrib")  # --model: the learned allocator's options
    counts = {name: _count(monkeypatch, owner, name) for owner, name in (
        (baselines.runner, "expand"), (baselines.runner, "preflight"),
        (baselines.runner, "check_same_grid"), (baselines.cli_eval, "named_grid"),
        (baselines.lock, "output_lock"), (baselines.results, "check_shard"))}
    argv = ["evaluate", "--policies", "greedy,learned", "--robots", "5", "--tasks", "6",
            "--worlds", "2", "--model", MODEL, "--jobs", "1", "--no-progress",
            "--out", str(tmp_path)]
    assert mrta(argv) == 0
    assert {k: len(v) for k, v in counts.items()} == {
        "expand": 1, "preflight": 1, "check_same_grid": 1, "named_grid": 1,
        "output_lock": 1, "check_shard": 0}
    for calls in counts.values():
        calls.clear()
    assert mrta(argv) == 0  # a resume: each of the 4 shards is read and checked once
    assert {k: len(v) for k, v in counts.items()} == {
        "expand": 1, "preflight": 1, "check_same_grid": 1, "named_grid": 1,
        "output_lock": 1, "check_shard": 4}
    assert "0 runs done, 4 resumed" in capsys.readouterr().out


def test_the_summary_rows_are_the_rows_the_csv_gives_back(tiny_outputs):
    """The sweep hands its rows to the summary instead of reading runs.csv back: they must
    be exactly what the file reads as (floats to 10 digits, NaN included)."""
    written, read = tiny_outputs.sweep.rows, read_csv(tiny_outputs.sweep.runs_csv)
    assert len(written) == len(read) == 4
    for a, b in zip(written, read):
        assert a.keys() == b.keys()
        for col in a:
            same = (a[col] == b[col]) or (isinstance(a[col], float) and math.isnan(a[col])
                                          and math.isnan(b[col]))
            assert same and type(a[col]) is type(b[col]), (col, a[col], b[col])


def test_one_schema_declares_every_column_once_with_one_kind():
    assert tuple(c.name for c in RUN_SCHEMA) == RUN_COLUMNS
    for table in (RUN_SCHEMA, ROBOT_SCHEMA):
        names = [c.name for c in table]
        assert len(names) == len(set(names))
    for col in (*RUN_SCHEMA, *ROBOT_SCHEMA):  # a name means one thing in both tables
        assert KINDS[col.name] == col.kind, col.name
    assert {c.name for c in RUN_SCHEMA if c.counted} == {"robots_failed", "tasks_released"}


def test_run_plan_needs_the_folder_held(tmp_path, quick_runs):
    plan = plan_sweep(GRID, tmp_path)
    with pytest.raises(RuntimeError, match="hold_folder"):
        run_plan(plan, backend="serial", progress=False)
    with hold_folder(plan):
        with pytest.raises(OutputLockedError, match="already holds"), hold_folder(plan):
            pass
        res = run_plan(plan, backend="serial", progress=False)
    assert (res.total, res.ran) == (4, 4)


def test_a_grid_written_into_the_folder_after_planning_is_refused(tmp_path, quick_runs):
    plan = plan_sweep(GRID, tmp_path)
    other = GridSpec(policies=("random",), robots=(5,), tasks=(6,), worlds=1)
    run_grid(other, tmp_path, backend="serial", progress=False)  # another sweep, meanwhile
    changed = "changed while this sweep was being planned"
    with pytest.raises(GridMismatchError, match=changed), hold_folder(plan):
        pass
    assert json.loads((tmp_path / "config.json").read_text())["grid"]["policies"] == ["random"]


@pytest.mark.parametrize("entry, kind", [("config.json", "dir"), ("runs.csv", "dir"),
                                         ("runs", "file"), ("figures", "file")])
def test_an_entry_of_the_wrong_kind_in_the_folder_fails_before_any_run(tmp_path, entry,
                                                                       kind, capsys):
    out = tmp_path / "out"
    out.mkdir()
    if kind == "dir":
        (out / entry).mkdir()
    else:
        (out / entry).write_text("x")
    err = _one_line_error(capsys, "evaluate", "--policies", "greedy", "--robots", "5",
                          "--tasks", "6", "--worlds", "1", "--jobs", "1", "--no-progress",
                          "--out", str(out))
    assert "--out" in err and entry in err
    assert not (out / SHARDS).is_dir()


def test_report_only_on_a_broken_runs_csv_says_what_is_wrong(tmp_path, quick_runs, capsys):
    out = tmp_path / "out"
    run_grid(GRID, out, backend="serial", progress=False)
    good = (out / "runs.csv").read_text()
    header, *lines = good.splitlines()
    cases = {
        "lacks cpu_time": (header.replace(",cpu_time", "") + "\n", "lacks cpu_time"),
        "a bad cell": (header + "\n" + _cell(lines[0], header, "robots", "five") + "\n",
                       "runs.csv:2"),
        "a short row": (header + "\n" + lines[0].rsplit(",", 5)[0] + "\n", "runs.csv:2"),
        "no rows": (header + "\n", "has no rows"),
        "binary": ("\x00\x01\x02 garbage", "runs.csv"),
    }
    for name, (text, expected) in cases.items():
        (out / "runs.csv").write_text(text)
        err = _one_line_error(capsys, "evaluate", "--report-only", "--out", str(out))
        assert "--report-only" in err and expected in err, (name, err)
    (out / "runs.csv").write_text(good)
    assert mrta(["evaluate", "--report-only", "--out", str(out)]) == 0


def _cell(line: str, header: str, column: str, value: str) -> str:
    cells = line.split(",")
    cells[header.split(",").index(column)] = value
    return ",".join(cells)


def test_max_time_below_a_control_tick_is_refused_before_any_run(capsys):
    err = _one_line_error(capsys, "evaluate", "--max-time", "1e-9")
    assert "--max-time" in err and "at least 0.1 s" in err


def test_claims_of_a_grid_cut_off_at_t0_are_not_measured_not_a_crash():
    from baselines.claims import check_claims
    from baselines.summary import summarize

    from .synthetic import rows

    runs = rows(ct=lambda a, m, n: 0.0, spread=0.0)
    for r in runs:
        r["mean_distance"] = r["mean_sim_time"] = 0.0
    claims, further = check_claims(summarize(runs), runs)
    assert {c.verdict for c in claims + further} <= {"not measured", "direction only",
                                                     "does not hold", "holds",
                                                     "too few worlds"}
    assert any(c.verdict == "not measured" for c in claims)
