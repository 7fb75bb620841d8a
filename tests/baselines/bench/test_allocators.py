"""The scale benchmark: output format, and the cores' answers at a few hundred robots."""

from __future__ import annotations

import re

import numpy as np

from baselines.bench import allocators as bench


def test_main_prints_one_ratio_line_per_allocator(capsys):
    assert bench.main(["--robots", "40", "--tasks", "30", "--repeats", "2"]) == 0
    out = capsys.readouterr().out
    ratios = dict(re.findall(r"^(\w+)/linear_sum_assignment ratio: ([0-9.]+)$", out, re.M))
    assert set(ratios) == set(bench.cores(np.zeros((1, 2)), np.zeros((1, 2)),
                                          np.ones((1, 1), bool)))
    assert all(float(v) > 0 for v in ratios.values())
    assert "40 robots x 30 tasks" in out


def test_cores_assign_validly_at_scale():
    rng = np.random.default_rng(5)
    robots, tasks = rng.uniform(-10, 10, (300, 2)), rng.uniform(-10, 10, (250, 2))
    eligible = rng.random((300, 250)) < 0.9
    for name, call in bench.cores(robots, tasks, eligible).items():
        out = call()
        if name == "hungarian":  # the planner's first round: one visit per busy robot
            continue
        a = getattr(out, "assignment", out)
        got = a[a >= 0]
        assert len(got) == len(set(got.tolist())), name
        assert eligible[np.flatnonzero(a >= 0), got].all(), name
        assert len(got) >= 240, name  # nearly every task is taken
