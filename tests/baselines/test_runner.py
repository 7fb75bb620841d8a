"""The runner: parallel pool, resume after an interrupt or a kill, refusing mixed configs."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from baselines.grid import GridSpec
from baselines.results import SHARDS, read_csv
from baselines.runner import run_grid

GRID = GridSpec(policies=("greedy", "hungarian"), robots=(5,), tasks=(6,), worlds=2)
ROOT = Path(__file__).resolve().parents[2]


def _rows(out: Path) -> tuple[list[dict], list[dict]]:
    return read_csv(out / "runs.csv"), read_csv(out / "robots.csv")


def _strip(rows: list[dict]) -> list[dict]:
    timing = ("wall_time", "cpu_time")
    return sorted(({k: v for k, v in r.items() if k not in timing} for r in rows),
                  key=lambda r: r["key"])


def test_process_pool_gives_the_serial_rows(tmp_path, fixed_code):
    grid = GridSpec(policies=("greedy", "hungarian"), robots=(5,), tasks=(6,), worlds=1)
    res = run_grid(grid, tmp_path / "pool", jobs=2, backend="process", progress=False)
    assert (res.total, res.ran, res.skipped, res.failed) == (2, 2, 0, 0)
    run_grid(grid, tmp_path / "serial", jobs=1, backend="serial", progress=False)
    assert _strip(_rows(tmp_path / "pool")[0]) == _strip(_rows(tmp_path / "serial")[0])


def test_interrupted_sweep_keeps_finished_runs_and_resumes(tmp_path, fixed_code):
    seen = []

    def stop_after_one(result):
        seen.append(result[0]["key"])
        raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        run_grid(GRID, tmp_path, jobs=1, backend="serial", progress=False,
                 on_result=stop_after_one)
    runs, robots = _rows(tmp_path)  # the tables were written on the way out
    assert [r["key"] for r in runs] == seen and len(robots) == 5
    res = run_grid(GRID, tmp_path, jobs=1, backend="serial", progress=False)
    assert (res.skipped, res.ran) == (1, 3)
    runs, robots = _rows(tmp_path)
    assert len(runs) == 4 and len({r["key"] for r in runs}) == 4
    assert len(robots) == 20 and len({(r["key"], r["agent"]) for r in robots}) == 20


def test_killed_sweep_restarted_ends_with_every_row_exactly_once(tmp_path):
    out = tmp_path / "sweep"
    cmd = [sys.executable, "-m", "baselines.cli", "evaluate", "--policies",
           "greedy,hungarian", "--robots", "5", "--tasks", "6", "--worlds", "2",
           "--backend", "serial", "--no-progress", "--out", str(out)]
    env = {**os.environ, "MPLBACKEND": "Agg"}
    proc = subprocess.Popen(cmd, cwd=ROOT, env=env, stdout=subprocess.DEVNULL,
                            stderr=subprocess.DEVNULL)
    shards = out / SHARDS
    deadline = time.monotonic() + 120
    while time.monotonic() < deadline and proc.poll() is None:
        if shards.is_dir() and any(shards.glob("*.json")):
            break
        time.sleep(0.05)
    assert proc.poll() is None, "the sweep ended before it could be killed"
    proc.send_signal(signal.SIGKILL)
    proc.wait()
    before = {p.name: p.stat().st_mtime_ns for p in shards.glob("*.json")}
    assert 1 <= len(before) < 4
    for p in shards.glob("*.json"):  # every shard on disk is whole
        assert set(json.loads(p.read_text())) == {"run", "robots"}
    done = subprocess.run(cmd, cwd=ROOT, env=env, capture_output=True, text=True,
                          timeout=300)
    assert done.returncode == 0, done.stderr
    assert f"{4 - len(before)} runs done, {len(before)} resumed" in done.stdout
    after = {p.name: p.stat().st_mtime_ns for p in shards.glob("*.json")}
    assert all(after[k] == v for k, v in before.items())  # finished runs were not redone
    runs, robots = _rows(out)
    assert sorted(r["key"] for r in runs) == sorted(p[:-5] for p in after)
    assert len(runs) == 4 and len(robots) == 20
    assert len({(r["key"], r["agent"]) for r in robots}) == 20
    assert not [p for p in out.rglob("*") if p.name.endswith(".tmp")]


def test_other_env_config_or_code_gets_other_keys_and_is_run_afresh(tmp_path, monkeypatch):
    small = GridSpec(policies=("hungarian",), robots=(5,), tasks=(6,), worlds=1)
    monkeypatch.setattr("baselines.grid.code_fingerprint", lambda: "aaaaaaaaaaaa")
    first = run_grid(small, tmp_path, jobs=1, progress=False)
    other = GridSpec(policies=("hungarian",), robots=(5,), tasks=(6,), worlds=1,
                     env={"max_time": 900.0})
    res = run_grid(other, tmp_path, jobs=1, progress=False, force=True)  # another grid
    assert (first.ran, res.ran, res.skipped) == (1, 1, 0)
    monkeypatch.setattr("baselines.grid.code_fingerprint", lambda: "bbbbbbbbbbbb")
    res = run_grid(small, tmp_path, jobs=1, progress=False, force=True)
    assert (res.ran, res.skipped) == (1, 0)
    runs = _rows(tmp_path)[0]
    assert len(runs) == 1 and runs[0]["key"].endswith("-cbbbbbbbb")
    assert json.loads((tmp_path / "config.json").read_text())["code_fingerprint"] == \
        "bbbbbbbbbbbb"


def test_a_smaller_grid_in_the_same_folder_reuses_runs_and_lists_only_its_own(tmp_path,
                                                                                fixed_code):
    run_grid(GRID, tmp_path, jobs=1, backend="serial", progress=False)
    sub = GridSpec(policies=("hungarian",), robots=(5,), tasks=(6,), worlds=2)
    res = run_grid(sub, tmp_path, jobs=1, backend="serial", progress=False, force=True)
    assert (res.ran, res.skipped) == (0, 2)
    assert {r["allocator"] for r in _rows(tmp_path)[0]} == {"hungarian"}


def test_bad_backend_and_jobs(tmp_path):
    with pytest.raises(ValueError, match="unknown backend"):
        run_grid(GRID, tmp_path, backend="mpi")
    with pytest.raises(ValueError, match="jobs must be"):
        run_grid(GRID, tmp_path, jobs=0)
