"""Statistics over worlds: per-world values, 95% intervals and the paired tests behind the
claims' verdicts.

Every grid point (allocator, robots, tasks) is run on the same worlds of its task tier, so a
world pairs across allocators and team sizes, never across tiers (:func:`world_of`).

- **Intervals** (:func:`mean_interval`, :func:`ratio_interval`): 95% percentile bootstrap
  over worlds, :data:`RESAMPLES` resamples drawn from a generator seeded with :data:`SEED`
  on every call, so the same values always give the same interval. A ratio of means is
  resampled *paired* (one draw of worlds for numerator and denominator, when both hold the
  same worlds) or independently (two task tiers). Below :data:`MIN_WORLDS` worlds no
  interval is given (NaN bounds): a bootstrap over 2-4 values understates the uncertainty.
- **Tests** (:func:`signed_rank_p`, :func:`rank_sum_p`, :func:`equivalence_p`): the Wilcoxon
  signed-rank test of ``scipy.stats.wilcoxon`` on per-world paired differences (zero
  differences dropped, the exact distribution for small samples without ties), one-sided in
  the claimed direction; the Mann-Whitney U test (``scipy.stats.mannwhitneyu``) where the
  samples come from two tiers, which share no world; and two one-sided signed-rank tests
  (TOST) for a claim that a value lies within a tolerance band. With 5 worlds the smallest
  one-sided signed-rank p is 1/32 = 0.031, with 4 it is 1/16 = 0.0625: 5 worlds per point is
  the least that can show anything at :data:`ALPHA` = 0.05, hence :data:`MIN_WORLDS`.
"""

from __future__ import annotations

import math
import warnings
from collections import defaultdict
from collections.abc import Hashable, Iterable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from scipy import stats as _scipy_stats

CONFIDENCE = 0.95
ALPHA = 0.05
MIN_WORLDS = 5
RESAMPLES = 10_000
SEED = 2013
INTERVAL_TEXT = (f"95% confidence interval, percentile bootstrap over worlds ({RESAMPLES:,} "
                 f"resamples, seed {SEED}; none below {MIN_WORLDS} worlds)")
Key = tuple[str, int, int]  # allocator, robots, tasks
World = tuple[int, str]  # task tier, world file (or index)
Worlds = Mapping[Key, Mapping[Hashable, float]]


@dataclass(frozen=True)
class Interval:
    """An estimate with its 95% interval over ``n`` worlds (``low``/``high`` NaN when
    ``n`` is below :data:`MIN_WORLDS`; all NaN without data)."""

    estimate: float
    low: float
    high: float
    n: int

    @property
    def has_bounds(self) -> bool:
        """True when the interval has finite bounds."""
        return not (math.isnan(self.low) or math.isnan(self.high))


def world_of(row: Mapping[str, Any]) -> World:
    """A run's world: its task tier and file (or index). The same world pairs across
    allocators and team sizes, never across tiers."""
    return int(row["tasks"]), str(row.get("world_file") or row["world"])


def per_world(runs: Iterable[Mapping[str, Any]], column: str) -> dict[Key, dict[World, float]]:
    """``column`` of the runs that finished (no ``error``), by grid point and world; rows of
    other settings of the scenario axes must be filtered out first (one value per world)."""
    out: dict[Key, dict[World, float]] = defaultdict(dict)
    for r in runs:
        if r.get("error"):
            continue
        out[(r["allocator"], int(r["robots"]), int(r["tasks"]))][world_of(r)] = float(r[column])
    return dict(out)


def _finite(values: Iterable[float]) -> np.ndarray:
    arr = np.asarray(list(values), dtype=float)
    return arr[np.isfinite(arr)]


def _draws(n: int, rng: np.random.Generator) -> np.ndarray:
    """Bootstrap indices (RESAMPLES, n)."""
    return rng.integers(0, n, size=(RESAMPLES, n))


def _bounds(samples: np.ndarray) -> tuple[float, float]:
    tail = (1.0 - CONFIDENCE) / 2
    low, high = np.quantile(samples, [tail, 1.0 - tail])
    return float(low), float(high)


def mean_interval(values: Iterable[float]) -> Interval:
    """The mean of the finite ``values`` (one per world) and its 95% bootstrap interval."""
    x = _finite(values)
    if len(x) == 0:
        return Interval(math.nan, math.nan, math.nan, 0)
    mean = float(x.mean())
    if len(x) < MIN_WORLDS:
        return Interval(mean, math.nan, math.nan, len(x))
    rng = np.random.default_rng(SEED)
    low, high = _bounds(x[_draws(len(x), rng)].mean(axis=1))
    return Interval(mean, min(low, mean), max(high, mean), len(x))


def ratio_interval(num: Mapping[Hashable, float], den: Mapping[Hashable, float],
                   paired: bool) -> Interval:
    """The ratio of the means ``mean(num) / mean(den)`` (values by world) and its 95%
    bootstrap interval. ``paired``: over the worlds both hold, resampled together (the
    same worlds in both, e.g. two allocators or team sizes); else each side over its own
    worlds, resampled independently (two task tiers). ``n``: the worlds of the smaller
    side. NaN estimate when a mean is missing or the denominator's is not positive."""
    if paired:
        common = [w for w in num if w in den and math.isfinite(num[w]) and math.isfinite(den[w])]
        x = np.array([num[w] for w in common], dtype=float)
        y = np.array([den[w] for w in common], dtype=float)
    else:
        x, y = _finite(num.values()), _finite(den.values())
    n = min(len(x), len(y))
    if n == 0 or not y.mean() > 0:
        return Interval(math.nan, math.nan, math.nan, n)
    ratio = float(x.mean() / y.mean())
    if n < MIN_WORLDS:
        return Interval(ratio, math.nan, math.nan, n)
    rng = np.random.default_rng(SEED)
    ix = _draws(len(x), rng)
    iy = ix if paired else _draws(len(y), rng)
    with np.errstate(divide="ignore", invalid="ignore"):
        samples = x[ix].mean(axis=1) / y[iy].mean(axis=1)
    low, high = _bounds(samples[np.isfinite(samples)])
    return Interval(ratio, min(low, ratio), max(high, ratio), n)


def signed_rank_p(differences: Sequence[float], alternative: str = "greater") -> float:
    """p of the Wilcoxon signed-rank test that the paired ``differences`` (one per world)
    centre above zero (``alternative="greater"``), below it (``"less"``) or away from it
    (``"two-sided"``). Zero differences are dropped (``zero_method="wilcox"``); all zero
    (or none): 1.0, nothing shown; NaN differences are left out."""
    d = _finite(differences)
    if not np.any(d != 0):
        return 1.0
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)  # a normal approximation with ties
        return float(_scipy_stats.wilcoxon(d, alternative=alternative).pvalue)


def rank_sum_p(x: Sequence[float], y: Sequence[float], alternative: str = "greater"
               ) -> float:
    """p of the Mann-Whitney U test that ``x`` tends above ``y`` (``"greater"``): for
    samples of different worlds (two task tiers), where no pairing exists. 1.0 for an
    empty sample."""
    a, b = _finite(x), _finite(y)
    if len(a) == 0 or len(b) == 0:
        return 1.0
    return float(_scipy_stats.mannwhitneyu(a, b, alternative=alternative).pvalue)


def equivalence_p(values: Sequence[float], low: float, high: float) -> float:
    """p of the claim that ``values`` (one per world) centre inside ``[low, high]``: two
    one-sided signed-rank tests (TOST), above ``low`` and below ``high``; the larger p."""
    x = _finite(values)
    return max(signed_rank_p(x - low, "greater"), signed_rank_p(x - high, "less"))


def format_p(p: float) -> str:
    """``"p = 0.031"``, ``"p < 0.001"``, or ``"-"`` for NaN."""
    if math.isnan(p):
        return "-"
    return "p < 0.001" if p < 0.001 else f"p = {p:.3f}"


def format_interval(iv: Interval, digits: int = 1) -> str:
    """``"100.0 [95.2, 104.9]"``; the estimate alone without bounds; ``"-"`` for none."""
    if math.isnan(iv.estimate):
        return "-"
    if not iv.has_bounds:
        return f"{iv.estimate:.{digits}f}"
    return f"{iv.estimate:.{digits}f} [{iv.low:.{digits}f}, {iv.high:.{digits}f}]"
