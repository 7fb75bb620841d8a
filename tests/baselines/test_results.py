"""The CSV schema, error rows, atomic writes and determinism of the rows."""

from __future__ import annotations

import dataclasses
import json
import math

from baselines.grid import GridSpec, expand
from baselines.results import (
    ROBOT_COLUMNS,
    RUN_COLUMNS,
    ResultStore,
    atomic_write_text,
    make_rows,
    read_csv,
)
from baselines.runner import run_one

REQUIRED_RUN = ("allocator", "robots", "tasks", "world", "seed", "completion_time",
                "mean_distance", "total_distance", "mean_idle_time", "messages_sent",
                "bytes_sent", "total_energy", "collisions", "wall_time", "cpu_time",
                "all_tasks_complete", "truncated", "error")


def test_schema_of_runs_and_robots_csv(tiny_outputs):
    sweep = tiny_outputs.sweep
    header = sweep.runs_csv.read_text().splitlines()[0].split(",")
    assert tuple(header) == RUN_COLUMNS
    assert set(REQUIRED_RUN) <= set(header)
    assert tuple(sweep.robots_csv.read_text().splitlines()[0].split(",")) == ROBOT_COLUMNS
    runs, robots = read_csv(sweep.runs_csv), read_csv(sweep.robots_csv)
    assert len(runs) == 4 and len(robots) == 4 * 5
    for r in runs:
        assert isinstance(r["robots"], int) and isinstance(r["all_tasks_complete"], bool)
        assert r["completion_time"] > 0 and r["error"] == ""
        assert r["world_file"] in ("t06_w00.csv", "t06_w01.csv")
        mine = [x for x in robots if x["key"] == r["key"]]
        assert sorted(x["agent"] for x in mine) == [f"corobot_{i}" for i in range(5)]
        # run totals are the sums of the robot rows
        assert math.isclose(sum(x["distance"] for x in mine), r["total_distance"],
                            rel_tol=1e-6)
        assert math.isclose(max(x["sim_time"] for x in mine), r["completion_time"],
                            rel_tol=1e-6)


def test_config_json_records_grid_env_config_worlds_and_version(tiny_outputs):
    cfg = json.loads(tiny_outputs.sweep.config_json.read_text())
    assert cfg["mrta_version"] and len(cfg["code_fingerprint"]) == 12
    assert cfg["grid"]["policies"] == ["greedy", "hungarian"] and cfg["runs"] == 4
    assert cfg["env_config"]["max_time"] == 1800.0
    assert cfg["env_config"]["start_poses"] is None
    assert [w["file"] for w in cfg["worlds"]] == ["t06_w00.csv", "t06_w01.csv"]


def test_a_failing_allocator_becomes_an_error_row_not_an_exception(tmp_path):
    spec = expand(GridSpec(policies=("no_such_allocator",), robots=(5,), tasks=(6,),
                           worlds=1))[0]
    run, robots = run_one(spec)
    assert "ValueError" in run["error"] and "no_such_allocator" in run["error"]
    assert math.isnan(run["completion_time"]) and robots == []
    assert run["all_tasks_complete"] is False
    store = ResultStore(tmp_path)
    store.save(run, robots)
    runs_csv, _ = store.write_tables()
    back = read_csv(runs_csv)[0]
    assert back["error"] == run["error"] and math.isnan(back["completion_time"])


def test_same_seed_and_config_give_the_same_rows_with_or_without_the_file(tmp_path):
    spec = expand(GridSpec(policies=("greedy",), robots=(5,), tasks=(6,), worlds=1))[0]
    assert len(spec.task_specs) == 6
    # a worker elsewhere (Ray) gets the tasks in the spec and needs no world file
    elsewhere = dataclasses.replace(spec, world_file=str(tmp_path / "absent" / "t06_w00.csv"))
    from_file = dataclasses.replace(spec, task_specs=())
    (a, ra), (b, rb) = run_one(elsewhere), run_one(from_file)
    for row in (a, b):
        row.pop("wall_time"), row.pop("cpu_time")
    assert a == b and ra == rb


def test_atomic_write_leaves_no_temporary_file(tmp_path):
    path = tmp_path / "x.csv"
    atomic_write_text(path, "a\n")
    atomic_write_text(path, "b\n")
    assert path.read_text() == "b\n"
    assert [p.name for p in tmp_path.iterdir()] == ["x.csv"]


def test_a_killed_writers_temporaries_are_removed_and_nothing_else(tmp_path):
    store = ResultStore(tmp_path)
    stale = [tmp_path / ".runs.csv.0a1b2c3d.tmp", store.shards / ".greedy-r5.json.ffff0000.tmp"]
    kept = [tmp_path / "notes.tmp", store.shards / ".x.json.XYZ.tmp", tmp_path / "report.md",
            store.shards / "bad.json"]
    for path in stale + kept:
        path.write_text("?")
    (store.shards / "bad").mkdir()
    (store.shards / "bad" / ".y.json.12345678.tmp").write_text("?")  # not ours to judge
    assert sorted(store.remove_stale_temporaries()) == sorted(stale)
    assert not any(p.exists() for p in stale) and all(p.exists() for p in kept)
    assert (store.shards / "bad" / ".y.json.12345678.tmp").exists()
    assert store.remove_stale_temporaries() == []


def test_a_sweep_removes_a_killed_sweeps_temporaries(tmp_path):
    from baselines.runner import run_grid

    spec = GridSpec(policies=("greedy",), robots=(5,), tasks=(6,), worlds=1,
                    motion=("kinematic",))
    left = tmp_path / "runs" / ".greedy.json.89abcdef.tmp"
    left.parent.mkdir(parents=True)
    left.write_text('{"run": ')
    result = run_grid(spec, tmp_path, progress=False)
    assert result.ran == 1 and not left.exists()
    assert not list(tmp_path.rglob("*.tmp"))


def test_make_rows_without_metrics_fills_nan():
    spec = expand(GridSpec(policies=("greedy",), robots=(5,), tasks=(6,), worlds=1))[0]
    run, robots = make_rows(spec, None, 0.5, error="boom")
    assert set(run) == set(RUN_COLUMNS) and robots == []
    assert run["error"] == "boom" and run["wall_time"] == 0.5
