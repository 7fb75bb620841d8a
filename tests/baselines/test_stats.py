"""Intervals and tests over worlds (baselines.stats): known answers and properties."""

from __future__ import annotations

import math

import numpy as np
import pytest

from baselines.stats import (
    MIN_WORLDS,
    equivalence_p,
    format_interval,
    format_p,
    mean_interval,
    per_world,
    rank_sum_p,
    ratio_interval,
    signed_rank_p,
)


def test_the_interval_of_a_two_valued_sample_is_the_binomial_quantiles():
    # the mean of 10 draws from {0, 1} (five of each) is Binomial(10, 1/2) / 10, whose 2.5%
    # and 97.5% quantiles are 2/10 and 8/10 (P(X <= 1) = 0.011, P(X <= 2) = 0.055)
    iv = mean_interval([0.0] * 5 + [1.0] * 5)
    assert (iv.estimate, iv.low, iv.high, iv.n) == (0.5, 0.2, 0.8, 10)


def test_intervals_are_fixed_by_the_seed_and_hold_their_mean():
    values = [88.0, 95.5, 101.0, 104.2, 131.0, 97.3]
    first, again = mean_interval(values), mean_interval(values)
    assert first == again and first.low < first.estimate < first.high
    assert mean_interval([5.0] * 7) == mean_interval([5.0] * 7)
    assert (mean_interval([5.0] * 7).low, mean_interval([5.0] * 7).high) == (5.0, 5.0)


def test_a_large_normal_sample_gives_about_the_normal_interval():
    rng = np.random.default_rng(1)
    x = rng.normal(100.0, 10.0, size=400)
    iv = mean_interval(x)
    half = 1.96 * x.std(ddof=1) / math.sqrt(len(x))
    assert (iv.high - iv.low) / 2 == pytest.approx(half, rel=0.1)


def test_coverage_of_the_mean_is_near_95_percent_at_ten_worlds():
    rng = np.random.default_rng(7)
    covered = 0
    trials = 300
    for _ in range(trials):
        iv = mean_interval(rng.normal(0.0, 1.0, size=10))
        covered += iv.low <= 0.0 <= iv.high
    assert 0.85 <= covered / trials <= 0.98  # the percentile bootstrap: about 0.91


def test_below_five_worlds_there_is_no_interval():
    iv = mean_interval([1.0, 2.0, 3.0, 4.0])
    assert iv.estimate == 2.5 and iv.n == 4 and not iv.has_bounds
    assert mean_interval([1.0, 2.0, 3.0, 4.0, 5.0]).has_bounds and MIN_WORLDS == 5
    assert math.isnan(mean_interval([]).estimate)
    assert format_interval(iv) == "2.5" and format_interval(mean_interval([])) == "-"


def test_a_paired_ratio_of_means_is_exact_when_every_world_has_the_ratio():
    den = {w: float(10 * (w + 1)) for w in range(6)}
    num = {w: 2.0 * v for w, v in den.items()}
    iv = ratio_interval(num, den, paired=True)
    assert (iv.estimate, iv.low, iv.high, iv.n) == (2.0, 2.0, 2.0, 6)
    unpaired = ratio_interval(num, den, paired=False)  # the same numbers as two samples
    assert unpaired.estimate == 2.0 and unpaired.low < 1.8 and unpaired.high > 2.2


def test_an_unpaired_ratio_resamples_each_side_alone():
    # numerator constant 2; denominator five 1s and five 3s: its resampled mean is
    # 1 + 2 X / 10 with X ~ Binomial(10, 1/2), so the ratio runs 2/2.6 .. 2/1.4
    num = {("a", w): 2.0 for w in range(5)}
    den = {("b", w): 1.0 if w < 5 else 3.0 for w in range(10)}
    iv = ratio_interval(num, den, paired=False)
    assert iv.estimate == 1.0 and iv.n == 5
    assert (iv.low, iv.high) == (pytest.approx(2 / 2.6), pytest.approx(2 / 1.4))
    assert math.isnan(ratio_interval(num, den, paired=True).estimate)  # no world in common


def test_signed_rank_p_values_of_known_samples():
    assert signed_rank_p([1, 2, 3, 4, 5]) == pytest.approx(1 / 32)  # all 2^5 signs
    assert signed_rank_p([1, 2, 3, 4]) == pytest.approx(1 / 16)  # 4 worlds: never < 0.05
    assert signed_rank_p([1, 2, 3, -4, 5, 6]) == pytest.approx(14 / 128)
    assert signed_rank_p([-1, -2, -3, -4, -5], "less") == pytest.approx(1 / 32)
    assert signed_rank_p([1, 2, 3, 4, 5], "two-sided") == pytest.approx(2 / 32)
    assert signed_rank_p([0, 0, 0, 0, 0]) == 1.0 and signed_rank_p([]) == 1.0
    assert signed_rank_p([0, 1, 2, 3, 4, 5]) == pytest.approx(1 / 32)  # zeros dropped


def test_rank_sum_and_equivalence_p_values():
    assert rank_sum_p([6, 7, 8, 9, 10], [1, 2, 3, 4, 5]) == pytest.approx(1 / 252)
    assert rank_sum_p([1, 2, 3, 4, 5], [6, 7, 8, 9, 10]) == pytest.approx(1.0)
    assert equivalence_p([49, 50, 51, 50.5, 49.5], 45, 55) == pytest.approx(1 / 32)
    assert equivalence_p([49, 50, 51, 50.5, 70], 45, 55) > 0.05


def test_per_world_pairs_a_world_across_allocators_and_team_sizes_not_tiers():
    runs = [{"allocator": a, "robots": m, "tasks": n, "world": 0, "world_file": f"t{n}_w0",
             "completion_time": 10.0 * m + n, "error": ""}
            for a in ("greedy", "auction") for m in (5, 10) for n in (6, 12)]
    runs.append({**runs[0], "allocator": "random", "error": "boom"})
    worlds = per_world(runs, "completion_time")
    assert ("random", 5, 6) not in worlds  # failed runs are left out
    assert set(worlds[("greedy", 5, 6)]) == set(worlds[("auction", 10, 6)]) == {(6, "t6_w0")}
    assert set(worlds[("greedy", 5, 6)]).isdisjoint(worlds[("greedy", 5, 12)])


def test_p_values_read_as_text():
    assert format_p(0.03125) == "p = 0.031" and format_p(0.0001) == "p < 0.001"
    assert format_p(math.nan) == "-"
