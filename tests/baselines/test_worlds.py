"""The world generator follows the thesis's rules (4.3); the shipped worlds are its output."""

from __future__ import annotations

import tempfile
from pathlib import Path

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from baselines.worlds import SHIPPED_DIR, TIERS, find_worlds, generate_worlds
from mrta_env.sim.taskfile import read_task_file


def _check_rules(path: Path, n: int) -> None:
    tasks = read_task_file(path)
    assert len(tasks) == n
    xy = np.array([(t.x, t.y) for t in tasks])
    assert np.all(np.abs(xy) <= 9.0 + 1e-9)  # 20 x 20 m arena, at least 1 m from the walls
    assert np.allclose(xy, np.round(xy, 2), atol=1e-9)  # to the hundredths
    d = np.sqrt(((xy[:, None] - xy[None]) ** 2).sum(-1)) + np.eye(n) * 1e9
    assert d.min() >= 2.0 - 1e-9  # at least 2 m apart
    assert all(3 <= t.inspections <= 5 for t in tasks)
    assert all(t.arrival_time == 0.0 for t in tasks)
    for line in path.read_text().splitlines()[1:]:  # written to the hundredths
        x, y, _ = line.split(",")
        assert len(x.partition(".")[2]) <= 2 and len(y.partition(".")[2]) <= 2


@settings(max_examples=15, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), n=st.integers(1, 30), per_tier=st.integers(1, 3))
def test_generated_worlds_follow_the_rules(seed, n, per_tier):
    with tempfile.TemporaryDirectory() as tmp:
        paths = generate_worlds(tmp, seed=seed, tiers=(n,), per_tier=per_tier)
        assert [p.name for p in paths] == [f"t{n:02d}_w{k:02d}.csv" for k in range(per_tier)]
        for p in paths:
            _check_rules(p, n)


@settings(max_examples=5, deadline=None)
@given(seed=st.integers(0, 2**32 - 1))
def test_inspections_cover_3_to_5_and_worlds_differ(seed):
    with tempfile.TemporaryDirectory() as tmp:
        paths = generate_worlds(tmp, seed=seed, tiers=(24,), per_tier=2)
        counts = [t.inspections for p in paths for t in read_task_file(p)]
        assert set(counts) <= {3, 4, 5} and len(set(counts)) >= 2
        assert paths[0].read_text() != paths[1].read_text()


def test_shipped_worlds_are_40_that_follow_the_rules_and_are_seed_2013(tmp_path):
    found = find_worlds()
    assert {n: len(p) for n, p in found.items()} == {n: 10 for n in TIERS}
    for n, paths in found.items():
        for p in paths:
            _check_rules(p, n)
    generate_worlds(tmp_path, seed=2013)
    for p in SHIPPED_DIR.glob("*.csv"):
        assert (tmp_path / p.name).read_bytes() == p.read_bytes()


def test_same_seed_same_worlds_and_a_tier_does_not_depend_on_the_others(tmp_path):
    generate_worlds(tmp_path / "a", seed=7, tiers=(6, 12))
    generate_worlds(tmp_path / "b", seed=7, tiers=(12,))
    assert (tmp_path / "a" / "t12_w03.csv").read_text() == \
        (tmp_path / "b" / "t12_w03.csv").read_text()
