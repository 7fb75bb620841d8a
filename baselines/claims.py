"""The quantitative claims of thesis section 4.4, each checked against the runs.

A :class:`Claim` holds the thesis's number, ours, the p-value of a test across worlds, the
number of worlds behind it and a verdict:

- ``holds``: the test shows the claim's direction (p < 0.05) and our number lies within the
  claim's tolerance of the thesis's;
- ``direction only``: the direction is shown, our number lies outside the tolerance;
- ``does not hold``: our runs do not show the direction (p >= 0.05);
- ``too few worlds``: fewer than 5 worlds at some grid point the claim reads: no test at 5%
  can succeed with fewer (:data:`baselines.stats.MIN_WORLDS`), so no verdict is given;
- ``not measured``: the grid lacks the points.

Our numbers are, as in the thesis, of means over worlds (percentages are decreases in mean
completion time, ratios are of means). The tests (:mod:`baselines.stats`) run on per-world
values, paired wherever the same worlds serve both sides: a world is run by every allocator
and every team size of its task tier.

- A comparison (X finishes sooner than Y, more robots finish sooner, a ratio above 1) is a
  one-sided Wilcoxon signed-rank test of the per-world paired differences in the claimed
  direction; a claim about several comparisons (DG farther than each of RA, TM, H) takes
  the largest of their p-values (each must hold).
- A comparison across task tiers (the growth from 6 to 24 tasks) cannot pair worlds: a
  one-sided Mann-Whitney U test of the per-world log-ratios of DG to each other method,
  24-task worlds against 6-task ones.
- A level (the overall distance per robot of one method, a claim with no direction) holds
  when two one-sided signed-rank tests put the per-world values inside the tolerance band
  (TOST, p the larger of the two); otherwise it does not hold.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from .stats import (
    ALPHA,
    MIN_WORLDS,
    Worlds,
    equivalence_p,
    format_p,
    per_world,
    rank_sum_p,
    signed_rank_p,
)
from .styles import label
from .summary import competitive_ratios, lookup

HOLDS, DIRECTION, FAILS = "holds", "direction only", "does not hold"
TOO_FEW, MISSING = "too few worlds", "not measured"
VERDICTS = (HOLDS, DIRECTION, FAILS, TOO_FEW, MISSING)
THESIS_METHODS = ("greedy", "auction", "spatial_queue", "hungarian")
Table = Mapping[tuple[str, int, int], Mapping[str, Any]]
SIGNED_RANK = "Wilcoxon signed-rank, one-sided, paired over worlds"
RANK_SUM = "Mann-Whitney U, one-sided (tiers share no world)"
TOST = "TOST: two one-sided signed-rank tests, per world"


@dataclass(frozen=True)
class Claim:
    """One thesis claim: where it is made, what it says, its number, ours, the verdict; the
    test's ``p`` (NaN when not run), the fewest ``worlds`` at a grid point it reads, and what
    ``test`` gave p."""

    where: str
    text: str
    thesis: str
    ours: str
    verdict: str
    detail: str = ""
    p: float = math.nan
    worlds: int = 0
    test: str = ""


@dataclass(frozen=True)
class Evidence:
    """What a claim's verdict rests on: the test's ``p``, the fewest ``worlds`` at a grid
    point it reads, and the ``test``'s name."""

    p: float
    worlds: int
    test: str


NO_EVIDENCE = Evidence(math.nan, 0, "")


class Runs:
    """The per-world values a claim's test reads: completion time, distance per robot and
    simulation time per robot, by grid point (allocator, robots, tasks) and world."""

    def __init__(self, runs: Iterable[Mapping[str, Any]]) -> None:
        rows = list(runs)
        self.ct: Worlds = per_world(rows, "completion_time")
        self.dist: Worlds = per_world(rows, "mean_distance")
        self.sim: Worlds = per_world(rows, "mean_sim_time")

    @staticmethod
    def paired(values: Worlds, keys: Sequence[tuple[str, int, int]]
               ) -> tuple[dict[Any, tuple[float, ...]], int]:
        """Per world held by every one of ``keys`` (in world order): its values there, in
        key order; and the fewest worlds at any of the keys (0 when one is missing)."""
        found = [values.get(k, {}) for k in keys]
        fewest = min((len(f) for f in found), default=0)
        if not fewest:
            return {}, 0
        common = sorted(set.intersection(*(set(f) for f in found)))
        return {w: tuple(f[w] for f in found) for w in common}, fewest


def _verdict(ours: float, ev: Evidence, size_ok: bool) -> str:
    """A comparison's verdict (see the module docstring)."""
    if math.isnan(ours):
        return MISSING
    if ev.worlds < MIN_WORLDS:
        return TOO_FEW
    if math.isnan(ev.p) or ev.p >= ALPHA:
        return FAILS
    return HOLDS if size_ok else DIRECTION


def _level_verdict(ours: float, ev: Evidence) -> str:
    """A level's verdict: holds when the TOST shows it within its band."""
    if math.isnan(ours):
        return MISSING
    if ev.worlds < MIN_WORLDS:
        return TOO_FEW
    return HOLDS if ev.p < ALPHA else FAILS


def _signed(diffs: Sequence[Sequence[float]], fewest: int) -> Evidence:
    """Each of several per-world difference samples must centre above zero: the largest of
    their one-sided signed-rank p-values."""
    if not diffs or not all(len(d) for d in diffs):
        return Evidence(math.nan, fewest, SIGNED_RANK)
    return Evidence(max(signed_rank_p(d, "greater") for d in diffs), fewest, SIGNED_RANK)


def _ct(t: Table, a: str, m: int, n: int) -> float:
    row = t.get((a, m, n))
    return float(row["completion_time_mean"]) if row else math.nan


def _ratio(num: float, den: float) -> float:
    """``num / den``, NaN (not measured) when ``den`` is not a positive number (a grid of
    episodes cut off at t = 0 has completion times of 0)."""
    return num / den if den > 0 else math.nan


def _decrease(before: float, after: float) -> float:
    """Percent decrease from ``before`` to ``after``."""
    return 100.0 * (before - after) / before if before > 0 else math.nan


def _pct(x: float) -> str:
    return "-" if math.isnan(x) else f"{x:.0f}%"


def _tested(detail: str, ev: Evidence) -> str:
    return f"{detail}; {ev.test}" if ev.test else detail


def _claim(where: str, text: str, thesis: str, ours: str, verdict: str, detail: str,
           ev: Evidence) -> Claim:
    return Claim(where, text, thesis, ours, verdict, _tested(detail, ev), ev.p, ev.worlds,
                 ev.test)


# ------------------------------------------------------------------ Fig. 4.5: growth
def _growth_evidence(r: Runs, others: Sequence[str]) -> Evidence:
    """DG's completion time grows more from 6 to 24 tasks (5 robots) than each other's:
    the per-world log-ratio DG / X is larger in the 24-task worlds than in the 6-task ones."""
    ps, fewest = [], math.inf
    for x in others:
        tiers = []
        for n in (6, 24):
            pairs, k = r.paired(r.ct, [("greedy", 5, n), (x, 5, n)])
            fewest = min(fewest, k)
            tiers.append([math.log(a / b) for a, b in pairs.values() if a > 0 and b > 0])
        if not all(tiers):
            return Evidence(math.nan, 0, RANK_SUM)
        ps.append(rank_sum_p(tiers[1], tiers[0], "greater"))
    if not ps:
        return NO_EVIDENCE
    return Evidence(max(ps), int(fewest), RANK_SUM)


def _growth(t: Table, r: Runs) -> list[Claim]:
    ratio = {a: _ratio(_ct(t, a, 5, 24), _ct(t, a, 5, 6)) for a in THESIS_METHODS}
    others = [a for a in THESIS_METHODS if a != "greedy"]
    ev = _growth_evidence(r, others)
    dg = ratio["greedy"]
    claims = [_claim("4.4, Fig. 4.5a", "With 5 robots DG's completion time nearly triples from "
                     "6 to 24 tasks", "about 3x", "-" if math.isnan(dg) else f"{dg:.2f}x",
                     _verdict(dg, ev, abs(dg - 3.0) <= 0.45),
                     "tolerance ±0.45; direction: DG grows more than every other method", ev)]
    detail = ", ".join(f"{label(a)} {ratio[a]:.2f}x" for a in others
                       if not math.isnan(ratio[a]))
    known = [ratio[a] for a in others]
    worst = math.nan if any(math.isnan(v) for v in known) else max(known, default=math.nan)
    size_ok = all(abs(ratio[a] - 1.55) <= 0.25 for a in others)
    claims.append(_claim("4.4, Fig. 4.5a", "With 5 robots RA, TM and H need only slightly over "
                         "1.5x the 6-task time for 24 tasks", "about 1.5x", detail or "-",
                         _verdict(worst, ev, size_ok),
                         "holds: each in 1.3-1.8x; direction: each grows less than DG", ev))
    return claims


# ------------------------------------------------------------------ Fig. 4.6: TM, RA vs DG
IMPROVEMENTS = ((12, 5, 23.0), (18, 5, 31.0), (18, 10, 14.0), (24, 5, 37.0), (24, 10, 38.0),
                (24, 15, 26.0))


def _improvement(t: Table, r: Runs) -> list[Claim]:
    claims = []
    for n, m, target in IMPROVEMENTS:
        dg = _ct(t, "greedy", m, n)
        each = {a: _decrease(dg, _ct(t, a, m, n)) for a in ("spatial_queue", "auction")}
        ours = sum(each.values()) / 2
        pairs, fewest = r.paired(r.ct, [("greedy", m, n), ("spatial_queue", m, n),
                                        ("auction", m, n)])
        ev = _signed([[g - (tm + ra) / 2 for g, tm, ra in pairs.values()]], fewest)
        detail = (f"TM {_pct(each['spatial_queue'])}, RA {_pct(each['auction'])}; tolerance "
                  "±10 points; direction: DG's time minus the mean of TM's and RA's, per "
                  "world, above 0")
        claims.append(_claim("4.4, Fig. 4.6", f"TM and RA finish {target:.0f}% sooner than DG "
                             f"at {n} tasks, {m} robots", f"{target:.0f}%", _pct(ours),
                             _verdict(ours, ev, abs(ours - target) <= 10.0), detail, ev))
    return claims


def _team_gain(t: Table, r: Runs, n: int, target: float, where: str) -> Claim:
    each = {a: _decrease(_ct(t, a, 5, n), _ct(t, a, 10, n)) for a in THESIS_METHODS}
    ours = sum(each.values()) / len(each)
    keys = [(a, m, n) for a in THESIS_METHODS for m in (5, 10)]
    pairs, fewest = r.paired(r.ct, keys)
    gains = [float(np.mean([1 - _ratio(v[2 * k + 1], v[2 * k])
                             for k in range(len(THESIS_METHODS))]))
             for v in pairs.values()]
    ev = _signed([gains], fewest)
    detail = (", ".join(f"{label(a)} {_pct(v)}" for a, v in each.items()) + "; tolerance ±10 "
              "points; direction: per world, the methods' mean relative gain above 0")
    return _claim(where, f"Going from 5 to 10 robots cuts the completion time of {n} tasks by "
                  f"{target:.0f}% (mean of the four methods)", f"{target:.0f}%", _pct(ours),
                  _verdict(ours, ev, abs(ours - target) <= 10.0), detail, ev)


# ------------------------------------------------------------------ Fig. 4.9: distances
DISTANCES = {"auction": 50.0, "spatial_queue": 53.0, "hungarian": 53.0, "greedy": 65.0}


def _overall(t: Table, a: str, stem: str, points: Sequence[tuple[int, int]]) -> float:
    vals = [float(t[(a, m, n)][f"{stem}_mean"]) for m, n in points if (a, m, n) in t]
    return sum(vals) / len(vals) if vals and len(vals) == len(points) else math.nan


def _world_means(values: Worlds, a: str, points: Sequence[tuple[int, int]]
                 ) -> tuple[dict[tuple[int, str], float], int]:
    """Per world: ``a``'s value averaged over the team sizes of the grid at its tier (worlds
    run at every one of them); and the fewest worlds at a grid point."""
    out: dict[tuple[int, str], float] = {}
    fewest = math.inf
    for n in sorted({n for _, n in points}):
        keys = [(a, m, nn) for m, nn in points if nn == n]
        pairs, k = Runs.paired(values, keys)
        fewest = min(fewest, k)
        out.update({w: float(np.mean(v)) for w, v in pairs.items()})
    return out, int(fewest) if out else 0


def _distance(t: Table, r: Runs, points: Sequence[tuple[int, int]]) -> list[Claim]:
    ours = {a: _overall(t, a, "distance_per_robot", points) for a in DISTANCES}
    per = {a: _world_means(r.dist, a, points) for a in DISTANCES}
    claims = []
    for a, target in DISTANCES.items():
        values, fewest = per[a]
        ev = Evidence(equivalence_p(list(values.values()), 0.85 * target, 1.15 * target)
                      if values else math.nan, fewest, TOST)
        claims.append(_claim("4.4, Fig. 4.9", f"Overall mean distance per robot of {label(a)}",
                             f"{target:.0f} m",
                             "-" if math.isnan(ours[a]) else f"{ours[a]:.0f} m",
                             _level_verdict(ours[a], ev),
                             "mean over the grid points; holds: within ±15%", ev))
    rest = [a for a in DISTANCES if a != "greedy"]
    dg, fewest = per["greedy"]
    diffs = []
    for a in rest:
        values, k = per[a]
        fewest = min(fewest, k)
        diffs.append([dg[w] - values[w] for w in sorted(dg) if w in values])
    ev = _signed(diffs, fewest)
    if any(math.isnan(v) for v in ours.values()):
        gap, text = math.nan, "-"
    else:
        far = max(ours[a] for a in rest)
        gap = _ratio(ours["greedy"], far) - 1.0
        text = (f"{ours['greedy']:.0f} m vs {min(ours[a] for a in rest):.0f}-{far:.0f} m "
                f"({100 * gap:+.0f}%)")
    claims.append(_claim("4.4, Fig. 4.9", "DG travels clearly farther than RA, TM and H, which "
                         "are comparable", "65 m vs 50-53 m (+23%)", text,
                         _verdict(gap, ev, gap >= 0.1),
                         "holds: DG at least 10% above the farthest of the others; direction: "
                         "DG's distance per world above each other's", ev))
    return claims


# ------------------------------------------------------------------ Fig. 4.10: ratios
RATIOS = {"greedy": 1.47, "auction": 1.25, "spatial_queue": 1.27}


def _world_ratios(r: Runs, a: str, points: Sequence[tuple[int, int]]
                  ) -> tuple[dict[tuple[int, str], float], int]:
    """Per world: ``a``'s simulation time over H's, averaged over the team sizes of its tier;
    and the fewest worlds at a grid point."""
    ratios: Worlds = {}
    for m, n in points:
        x, y = r.sim.get((a, m, n), {}), r.sim.get(("hungarian", m, n), {})
        ratios[(a, m, n)] = {w: x[w] / y[w] for w in x if w in y and y[w] > 0}
    return _world_means(ratios, a, points)


def _competitive(summary: Sequence[Mapping[str, Any]], r: Runs,
                 points: Sequence[tuple[int, int]]) -> list[Claim]:
    cr = competitive_ratios(summary)
    ours, per = {}, {}
    for a in RATIOS:
        vals = [cr[(a, m, n)] for m, n in points if (a, m, n) in cr]
        ours[a] = sum(vals) / len(vals) if vals and len(vals) == len(points) else math.nan
        per[a] = _world_ratios(r, a, points)
    claims = []
    for a, target in RATIOS.items():
        values, fewest = per[a]
        diffs = [[v - 1.0 for v in values.values()]]
        if a != "greedy":
            dg, k = per["greedy"]
            fewest = min(fewest, k)
            diffs.append([dg[w] - values[w] for w in sorted(values) if w in dg])
        ev = _signed(diffs, fewest)
        claims.append(_claim("4.4, Fig. 4.10", f"Overall competitive ratio of {label(a)}'s "
                             "simulation time against H", f"{target:.2f}",
                             "-" if math.isnan(ours[a]) else f"{ours[a]:.2f}",
                             _verdict(ours[a], ev, abs(ours[a] - target) <= 0.10),
                             "mean of the per-point ratios; tolerance ±0.10; direction: above "
                             "1 (and below DG's for RA, TM)", ev))
    return claims


# ------------------------------------------------------------------ further numbers
def _gain_order(t: Table, r: Runs) -> list[Claim]:
    """DG gains the most, H the least, from 10, 15 and 20 robots over 5 (12-24 tasks)."""
    grid = [(m, n) for m in (10, 15, 20) for n in (12, 18, 24)]
    gains = {a: float(np.mean([_decrease(_ct(t, a, 5, n), _ct(t, a, m, n)) for m, n in grid]))
             for a in THESIS_METHODS}
    per: dict[str, dict] = {a: {} for a in THESIS_METHODS}
    fewest = math.inf
    for a in THESIS_METHODS:
        for n in (12, 18, 24):
            keys = [(a, 5, n)] + [(a, m, n) for m in (10, 15, 20)]
            pairs, k = r.paired(r.ct, keys)
            fewest = min(fewest, k)
            per[a].update({w: float(np.mean([1 - _ratio(v, p[0]) for v in p[1:]]))
                           for w, p in pairs.items()})
    claims = []
    for a, target, word, above in (("greedy", 35.0, "the most", True),
                                   ("hungarian", 15.0, "the least", False)):
        diffs = []
        for b in THESIS_METHODS:
            if b == a:
                continue
            mine, theirs = per[a], per[b]
            diffs.append([(mine[w] - theirs[w]) * (1 if above else -1) for w in sorted(mine)
                          if w in theirs])
        ev = _signed(diffs, int(fewest) if per[a] else 0)
        measured = all(not math.isnan(v) for v in gains.values())  # an ordering needs all
        claims.append(_claim("4.4, Fig. 4.7", f"{label(a)} gains {word} from 10, 15 and 20 "
                             "robots over 5 (12-24 tasks)", f"{target:.0f}%", _pct(gains[a]),
                             _verdict(gains[a] if measured else math.nan, ev,
                                      abs(gains[a] - target) <= 10.0),
                             ", ".join(f"{label(b)} {_pct(v)}" for b, v in gains.items())
                             + f"; direction: per world, {label(a)}'s relative gain "
                             + ("above" if above else "below") + " each other's", ev))
    return claims


def _spikes(summary: Sequence[Mapping[str, Any]], r: Runs) -> list[Claim]:
    cr = competitive_ratios(summary)
    claims = []
    for m, target in ((15, 1.86), (20, 1.97)):
        ours = float(np.mean([cr.get((a, m, 6), math.nan) for a in RATIOS]))
        keys = [(a, m, 6) for a in RATIOS] + [("hungarian", m, 6)]
        pairs, fewest = r.paired(r.sim, keys)
        spread = [float(np.mean([v / p[-1] for v in p[:-1]])) - 1.3 for p in pairs.values()
                  if p[-1] > 0]
        ev = _signed([spread], fewest)
        claims.append(_claim("4.4, Fig. 4.10", f"Spike of the competitive ratio at {m} robots, "
                             "6 tasks (mean of DG, RA, TM)", f"{target:.2f}",
                             "-" if math.isnan(ours) else f"{ours:.2f}",
                             _verdict(ours, ev, abs(ours - target) <= 0.2),
                             "tolerance ±0.2; direction: above 1.3", ev))
    return claims


def _further(t: Table, r: Runs, summary: Sequence[Mapping[str, Any]]) -> list[Claim]:
    return [_team_gain(t, r, 12, 15.0, "4.4, Fig. 4.6b"),
            _team_gain(t, r, 18, 25.0, "4.4, Fig. 4.6c"),
            _team_gain(t, r, 24, 24.0, "4.4, Fig. 4.6d"), *_gain_order(t, r), *_spikes(summary, r)]


def check_claims(summary: Sequence[Mapping[str, Any]], runs: Iterable[Mapping[str, Any]]
                 ) -> tuple[list[Claim], list[Claim]]:
    """The claims the issue lists, and further claims of 4.4, checked against ``summary``
    and the ``runs`` it summarises (one setting of the scenario axes)."""
    t, r = lookup(summary), Runs(runs)
    points = sorted({(s["robots"], s["tasks"]) for s in summary})
    main = [*_growth(t, r), *_improvement(t, r), _team_gain(t, r, 6, 35.0, "4.4, Fig. 4.6a"),
            *_distance(t, r, points), *_competitive(summary, r, points)]
    return main, _further(t, r, summary)


def tally(claims: Iterable[Claim]) -> dict[str, int]:
    """How many claims got each verdict (every verdict listed, in :data:`VERDICTS` order)."""
    out = dict.fromkeys(VERDICTS, 0)
    for c in claims:
        out[c.verdict] += 1
    return out


def p_cell(claim: Claim) -> str:
    """The p-value as a table cell (``"p = 0.031"``; ``"-"`` when no test ran)."""
    return format_p(claim.p)


VERDICT_TEXT = (
    "'holds' = the claimed direction shown by a test across worlds (p < 0.05; the test in "
    "the detail column) and our number within the tolerance given there; 'direction only' = "
    "direction shown, another size; 'does not hold' = our runs do not show it (p >= 0.05; "
    "for a level: not shown within its tolerance); 'too few worlds' = below "
    f"{MIN_WORLDS} worlds per grid point, where no such test can reach p < 0.05, so no "
    "verdict; 'not measured' = the grid lacks the points.")

