"""Arrival processes and placement rules."""

import numpy as np
import pytest

from mrta_env.config import ArrivalConfig, TaskSpec
from mrta_env.sim.arrivals import ListArrivals, PoissonArrivals
from mrta_env.sim.placement import PlacementError, sample_tasks


def test_static_all_at_zero_scheduled_at_their_times():
    tasks = [TaskSpec(0, 0, 1, arrival_time=5.0), TaskSpec(1, 1, 1, arrival_time=2.0)]
    static = ListArrivals(tasks, scheduled=False)
    assert [i for i, _ in static.pop_due(0.0, np.zeros((0, 2)))] == [0, 1]
    sched = ListArrivals(tasks, scheduled=True)
    assert sched.pop_due(1.0, np.zeros((0, 2))) == []
    assert [i for i, _ in sched.pop_due(2.0, np.zeros((0, 2)))] == [1]
    assert sched.next_time == 5.0
    assert [i for i, _ in sched.pop_due(10.0, np.zeros((0, 2)))] == [0]
    assert sched.next_time == np.inf


def _poisson_times(rate, n, seed):
    p = PoissonArrivals(ArrivalConfig(mode="poisson", rate=rate, max_tasks=n), (10.0, 10.0))
    p.reset(np.random.default_rng(seed))
    return p._times.copy(), p


def test_poisson_statistics():
    rate, n = 0.2, 4000
    times, _ = _poisson_times(rate, n, 7)
    gaps = np.diff(np.concatenate([[0.0], times]))
    assert gaps.mean() == pytest.approx(1 / rate, rel=0.05)
    assert gaps.std() == pytest.approx(1 / rate, rel=0.07)  # exponential: std = mean
    counts = np.histogram(times, bins=np.arange(0, times[-1], 50.0))[0]
    assert counts.mean() == pytest.approx(rate * 50, rel=0.05)
    assert counts.var() == pytest.approx(rate * 50, rel=0.25)  # Poisson: var = mean


def test_poisson_is_seeded():
    a, _ = _poisson_times(0.1, 50, 3)
    b, _ = _poisson_times(0.1, 50, 3)
    c, _ = _poisson_times(0.1, 50, 4)
    assert np.array_equal(a, b) and not np.array_equal(a, c)


def test_poisson_placement_follows_the_rules():
    times, p = _poisson_times(1.0, 30, 1)
    xy = np.zeros((0, 2))
    got = []
    for _, spec in p.pop_due(times[-1], xy):
        got.append(spec)
    pts = np.array([(s.x, s.y) for s in got])
    d = np.hypot(*(pts[:, None] - pts[None]).transpose(2, 0, 1))
    d[np.diag_indices(len(pts))] = np.inf
    assert len(got) == 30
    assert d.min() >= 2.0 - 1e-9
    assert np.abs(pts).max() <= 9.0
    assert {s.inspections for s in got} <= {3, 4, 5}


def test_sample_tasks_hundredths():
    tasks = sample_tasks(np.random.default_rng(0), 12)
    for t in tasks:
        assert round(t.x, 2) == t.x and round(t.y, 2) == t.y


def test_overcrowded_placement_fails_clearly():
    with pytest.raises(PlacementError, match="at most 112 do"):  # no placement exists
        sample_tasks(np.random.default_rng(0), 200)
    with pytest.raises(PlacementError, match="could not place"):  # random placement jams
        sample_tasks(np.random.default_rng(0), 100)
