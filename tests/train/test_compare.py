"""``python -m train.compare``: the per-point table of learned against lookahead and the
thesis's four from runs.csv files (merged, only worlds every allocator ran), the two targets'
verdicts, and the figure."""

from __future__ import annotations

import csv

import pytest

from train.compare import compare, main

FIELDS = ["key", "allocator", "robots", "tasks", "world", "motion", "coordination",
          "failures", "completion_time", "error"]


def write(path, times, motion="physics"):
    """``times``: {allocator: {world: completion time}} at 5 robots x 6 tasks."""
    with path.open("w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=FIELDS)
        w.writeheader()
        for name, per_world in times.items():
            for world, t in per_world.items():
                w.writerow({"key": f"{name}-{world}-{motion}", "allocator": name, "robots": 5,
                            "tasks": 6, "world": world, "motion": motion,
                            "coordination": "ideal", "failures": 0, "completion_time": t,
                            "error": ""})


def test_the_table_merges_files_and_gives_both_verdicts(tmp_path):
    four = {n: {0: 120.0, 1: 120.0} for n in ("spatial_queue", "greedy", "auction")}
    write(tmp_path / "a.csv", {"lookahead": {0: 100.0, 1: 100.0, 2: 50.0},
                               "hungarian": {0: 110.0, 1: 120.0}, **four})
    write(tmp_path / "b.csv", {"learned": {0: 104.0, 1: 98.0}})
    (row,) = compare([tmp_path / "a.csv", tmp_path / "b.csv"])
    assert row["worlds"] == 2  # world 2: only lookahead ran it
    assert row["lookahead"] == 100.0 and row["learned"] == 101.0
    assert row["best_four"] == "hungarian" and row["best_four_mean"] == 115.0
    assert row["within_5pct_of_lookahead"] and row["ten_pct_below_four"]
    write(tmp_path / "b.csv", {"learned": {0: 110.0, 1: 110.0}})
    (row,) = compare([tmp_path / "a.csv", tmp_path / "b.csv"])
    assert not row["within_5pct_of_lookahead"] and not row["ten_pct_below_four"]
    assert compare([tmp_path / "a.csv", tmp_path / "b.csv"], motion="kinematic") == []


def test_main_writes_the_markdown_and_the_figure(tmp_path, capsys):
    pytest.importorskip("matplotlib")
    names = ("learned", "lookahead", "spatial_queue", "greedy", "auction", "hungarian")
    write(tmp_path / "r.csv", {n: {0: 100.0 + k} for k, n in enumerate(names)})
    assert main([str(tmp_path / "r.csv"), "--markdown", str(tmp_path / "t.md"),
                 "--figure", str(tmp_path / "f.png")]) == 0
    assert "Within 5% of lookahead at 1 of 1 points" in capsys.readouterr().out
    assert (tmp_path / "t.md").read_text().startswith("| robots | tasks |")
    assert (tmp_path / "f.png").read_bytes()[:4] == b"\x89PNG"
