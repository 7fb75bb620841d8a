"""The evaluation harness protects its results (issue 11, "The evaluation harness"): damaged
shards are moved aside and rerun, an output folder is locked and bound to one grid, default
folders do not collide and stale figures go. Workers and signals are in
test_harness_signals.py, the early failures of bad paths and values in test_cli_errors.py."""

from __future__ import annotations

import json
import os
import subprocess
import sys

import pytest

from baselines.cli import main as mrta
from baselines.evaluate import write_outputs
from baselines.grid import GridSpec
from baselines.lock import OutputLockedError, output_lock
from baselines.results import SHARDS, make_rows, read_csv, to_csv
from baselines.runner import GridMismatchError, run_grid

from .harness_common import ENV, ROOT
from .harness_common import one_line_error as _one_line_error
from .synthetic import rows

GRID = GridSpec(policies=("hungarian",), robots=(5,), tasks=(6,), worlds=2)


@pytest.fixture
def quick_runs(monkeypatch: pytest.MonkeyPatch) -> None:
    """Runs that take no time: the harness is under test here, not the episodes (the
    serial backend calls ``baselines.runner.run_one``)."""

    def fake(spec):
        robots = [{"agent": f"corobot_{i}", "sim_time": 1.0, "inspections": 1}
                  for i in range(spec.robots)]
        metrics = {"completion_time": 1.0, "all_tasks_complete": True, "truncated": False,
                   "tasks_completed": spec.tasks, "robots": robots}
        return make_rows(spec, metrics, 0.0, cpu_time=0.0)

    monkeypatch.setattr("baselines.runner.run_one", fake)


# ------------------------------------------------------------------ damaged shards
DAMAGE = {
    "truncated": lambda text: text[: len(text) // 2],
    "garbage": lambda text: "\x00\x13 not json at all {{{",
    "empty": lambda text: "",
    "missing": lambda text: json.dumps({"run": {"key": json.loads(text)["run"]["key"]}}),
    "types": lambda text: text.replace('"robots": 5', '"robots": "five"', 1),
}


def test_damaged_shards_are_moved_aside_named_and_rerun(tmp_path, fixed_code, quick_runs,
                                                        capsys):
    grid = GridSpec(policies=("hungarian", "greedy", "random"), robots=(5,), tasks=(6,),
                    worlds=2)
    run_grid(grid, tmp_path, jobs=1, backend="serial", progress=False)
    shards = sorted((tmp_path / SHARDS).glob("*.json"))
    assert len(shards) == 6
    damaged = dict(zip(DAMAGE, shards))
    for kind, path in damaged.items():
        path.write_text(DAMAGE[kind](path.read_text()))
    capsys.readouterr()
    res = run_grid(grid, tmp_path, jobs=1, backend="serial", progress=False)
    assert (res.ran, res.skipped) == (len(DAMAGE), 6 - len(DAMAGE))
    err = capsys.readouterr().err
    bad = tmp_path / SHARDS / "bad"
    for path in damaged.values():
        assert path.name in err
        assert len(list(bad.glob(path.name + ".*"))) == 1
    assert "not valid JSON" in err and "empty" in err and "robots" in err
    runs = read_csv(tmp_path / "runs.csv")
    assert len(runs) == 6 and all(r["error"] == "" for r in runs)


def test_a_shard_whose_key_differs_from_its_name_is_moved_aside(tmp_path, fixed_code,
                                                                quick_runs, capsys):
    run_grid(GRID, tmp_path, jobs=1, backend="serial", progress=False)
    a, b = sorted((tmp_path / SHARDS).glob("*.json"))
    a.write_text(b.read_text())  # a copy under the wrong name
    res = run_grid(GRID, tmp_path, jobs=1, backend="serial", progress=False)
    assert res.ran == 1 and a.name in capsys.readouterr().err


# ------------------------------------------------------------------ one sweep per folder
HOLD = ("import sys, time\nfrom baselines.lock import output_lock\n"
        "with output_lock(sys.argv[1]):\n    print('held', flush=True)\n    time.sleep(60)\n")


def test_a_locked_folder_is_refused_and_a_killed_holder_leaves_no_lock(tmp_path, fixed_code,
                                                                       quick_runs):
    holder = subprocess.Popen([sys.executable, "-c", HOLD, str(tmp_path)], cwd=ROOT, env=ENV,
                              stdout=subprocess.PIPE, text=True)
    try:
        assert holder.stdout.readline().strip() == "held"
        with pytest.raises(OutputLockedError, match=rf"pid {holder.pid}.*{tmp_path.name}"):
            run_grid(GRID, tmp_path, jobs=1, backend="serial", progress=False)
        assert not (tmp_path / SHARDS).exists()
    finally:
        holder.kill()
        holder.wait()
    res = run_grid(GRID, tmp_path, jobs=1, backend="serial", progress=False)
    assert res.ran == 2


def test_the_lock_is_taken_once_in_one_process_and_exclusive_across(tmp_path):
    from baselines.lock import is_held

    with output_lock(tmp_path):
        assert is_held(tmp_path)
        with pytest.raises(OutputLockedError, match="already holds"), output_lock(tmp_path):
            pass
        assert is_held(tmp_path)  # the refused second take left the first in place
    assert not is_held(tmp_path)
    with output_lock(tmp_path):
        probe = subprocess.run([sys.executable, "-c",
                                "import sys\nfrom baselines.lock import output_lock\n"
                                "try:\n    output_lock(sys.argv[1]).__enter__()\n"
                                "except Exception as e:\n    print(type(e).__name__)\n",
                                str(tmp_path)], cwd=ROOT, env=ENV, capture_output=True,
                               text=True, timeout=60)
    assert probe.stdout.strip() == "OutputLockedError"


def test_another_grid_in_the_same_folder_is_refused_unless_forced(tmp_path, fixed_code,
                                                                   quick_runs):
    run_grid(GRID, tmp_path, jobs=1, backend="serial", progress=False)
    other = GridSpec(policies=("greedy",), robots=(5,), tasks=(6,), worlds=2)
    with pytest.raises(GridMismatchError, match="policies.*--force"):
        run_grid(other, tmp_path, jobs=1, backend="serial", progress=False)
    res = run_grid(other, tmp_path, jobs=1, backend="serial", progress=False, force=True)
    assert res.ran == 2
    assert {r["allocator"] for r in read_csv(tmp_path / "runs.csv")} == {"greedy"}
    config = json.loads((tmp_path / "config.json").read_text())
    assert config["grid"]["policies"] == ["greedy"]


def test_the_cli_names_force_when_the_grid_differs(tmp_path, quick_runs, capsys, monkeypatch):
    monkeypatch.setattr("baselines.figures.write_figures", lambda summary, out, **kw: [])  # speed
    base = ["evaluate", "--robots", "5", "--tasks", "6", "--worlds", "1", "--jobs", "1",
            "--no-progress", "--out", str(tmp_path)]
    assert mrta([*base, "--policies", "hungarian"]) == 0
    capsys.readouterr()
    assert mrta([*base, "--policies", "greedy"]) == 2
    err = capsys.readouterr().err.strip()
    assert "--force" in err and len(err.splitlines()) == 1
    assert mrta([*base, "--policies", "greedy", "--force"]) == 0


def test_default_out_folders_differ_between_grids_and_stay_put_for_one(capsys):
    from baselines.cli_eval import default_out
    from baselines.grid import named_grid

    readme = named_grid("small", policies=("greedy", "auction"), robots=(5, 10),
                        tasks=(6, 12), worlds=3)
    a, b, c = (default_out(g, "small") for g in (readme, named_grid("small"),
                                                  named_grid("small")))
    assert a != b and b == c
    assert str(b).startswith(os.path.join("out", "eval-small-"))
    assert default_out(named_grid("thesis"), "thesis") != b
    # the command line uses it: --report-only without --out looks there
    err = _one_line_error(capsys, "evaluate", "--report-only")
    assert str(b) in err


def test_trusting_a_model_does_not_make_another_grid(tmp_path):
    from baselines.cli_eval import default_out
    from baselines.grid import expand, named_grid

    model = str(ROOT / "policies" / "learned" / "models" / "learned.zip")
    plain, trusted = (named_grid("small", policies=("learned",), robots=(5,), tasks=(6,),
                                 worlds=1, options={"learned": opts})
                      for opts in ({"path": model}, {"path": model, "trust": True}))
    assert plain.identity() == trusted.identity()
    assert default_out(plain, "small") == default_out(trusted, "small")
    assert [r.key for r in expand(plain)] == [r.key for r in expand(trusted)]


def test_figures_of_an_earlier_grid_are_removed(tmp_path):
    wide = tmp_path / "wide.csv"
    two = ("greedy", "hungarian")
    wide.write_text(to_csv(rows(robots=(5, 10), tasks=(6,), methods=two), list(rows()[0])))
    _, _, _, figures = write_outputs(wide, tmp_path)
    assert "fig4_7_ratio_to_fewest_robots" in {p.stem for p in figures}
    narrow = tmp_path / "narrow.csv"
    narrow.write_text(to_csv(rows(robots=(5,), tasks=(6,), methods=two), list(rows()[0])))
    _, _, _, figures = write_outputs(narrow, tmp_path)
    on_disk = {p.name for p in (tmp_path / "figures").iterdir()}
    assert on_disk == {f"{p.stem}{s}" for p in figures for s in (".png", ".svg")}
