"""The quantitative claims of thesis section 4.4, each checked against a summary table.

A :class:`Claim` holds the thesis's number, ours, and a verdict: ``holds`` (within the
claim's tolerance), ``direction only`` (the same sign or ordering, another size), ``does not
hold``, or ``not measured`` (the grid lacks the points). Percentages are decreases in mean
completion time; ratios are of means over worlds, as the thesis averages first per grid point.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any

from .summary import competitive_ratios, label, lookup

HOLDS, DIRECTION, FAILS, MISSING = "holds", "direction only", "does not hold", "not measured"
THESIS_METHODS = ("greedy", "auction", "spatial_queue", "hungarian")
Table = Mapping[tuple[str, int, int], Mapping[str, Any]]


@dataclass(frozen=True)
class Claim:
    """One thesis claim: where it is made, what it says, its number, ours, the verdict."""

    where: str
    text: str
    thesis: str
    ours: str
    verdict: str
    detail: str = ""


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


def _judge(ours: float, target: float, tol: float, same_direction: bool) -> str:
    if math.isnan(ours):
        return MISSING
    if abs(ours - target) <= tol:
        return HOLDS
    return DIRECTION if same_direction else FAILS


def _judge_order(ours: float, target: float, tol: float, order: bool) -> str:
    """For a claim that is first an ordering (``order``), then a number."""
    if math.isnan(ours):
        return MISSING
    if not order:
        return FAILS
    return HOLDS if abs(ours - target) <= tol else DIRECTION


def _pct(x: float) -> str:
    return "-" if math.isnan(x) else f"{x:.0f}%"


def _growth(t: Table) -> list[Claim]:
    r = {a: _ratio(_ct(t, a, 5, 24), _ct(t, a, 5, 6)) for a in THESIS_METHODS}
    others = [a for a in THESIS_METHODS if a != "greedy"]
    dg = r["greedy"]
    worst_other = max((r[a] for a in others), default=math.nan)
    claims = [Claim("4.4, Fig. 4.5a", "With 5 robots DG's completion time nearly triples from "
                    "6 to 24 tasks", "about 3x", "-" if math.isnan(dg) else f"{dg:.2f}x",
                    _judge(dg, 3.0, 0.45, dg > worst_other),
                    "tolerance ±0.45; direction: DG grows more than every other method")]
    detail = ", ".join(f"{label(a)} {r[a]:.2f}x" for a in others if not math.isnan(r[a]))
    ok = [not math.isnan(r[a]) for a in others]
    if not all(ok):
        verdict = MISSING
    elif all(abs(r[a] - 1.55) <= 0.25 for a in others):
        verdict = HOLDS
    else:
        verdict = DIRECTION if all(r[a] < dg for a in others) else FAILS
    claims.append(Claim("4.4, Fig. 4.5a", "With 5 robots RA, TM and H need only slightly over "
                        "1.5x the 6-task time for 24 tasks", "about 1.5x", detail or "-",
                        verdict, "holds: each in 1.3-1.8x; direction: each below DG's"))
    return claims


IMPROVEMENTS = ((12, 5, 23.0), (18, 5, 31.0), (18, 10, 14.0), (24, 5, 37.0), (24, 10, 38.0),
                (24, 15, 26.0))


def _improvement(t: Table) -> list[Claim]:
    claims = []
    for n, m, target in IMPROVEMENTS:
        dg = _ct(t, "greedy", m, n)
        each = {a: _decrease(dg, _ct(t, a, m, n)) for a in ("spatial_queue", "auction")}
        ours = sum(each.values()) / 2
        detail = f"TM {_pct(each['spatial_queue'])}, RA {_pct(each['auction'])}"
        claims.append(Claim("4.4, Fig. 4.6", f"TM and RA finish {target:.0f}% sooner than DG "
                            f"at {n} tasks, {m} robots", f"{target:.0f}%", _pct(ours),
                            _judge(ours, target, 10.0, ours > 0), detail))
    return claims


def _team_gain(t: Table, n: int, target: float, where: str) -> Claim:
    each = {a: _decrease(_ct(t, a, 5, n), _ct(t, a, 10, n)) for a in THESIS_METHODS}
    ours = sum(each.values()) / len(each)
    detail = ", ".join(f"{label(a)} {_pct(v)}" for a, v in each.items())
    return Claim(where, f"Going from 5 to 10 robots cuts the completion time of {n} tasks by "
                 f"{target:.0f}% (mean of the four methods)", f"{target:.0f}%", _pct(ours),
                 _judge(ours, target, 10.0, ours > 0), detail)


DISTANCES = {"auction": 50.0, "spatial_queue": 53.0, "hungarian": 53.0, "greedy": 65.0}


def _overall(t: Table, a: str, stem: str, points: Sequence[tuple[int, int]]) -> float:
    vals = [float(t[(a, m, n)][f"{stem}_mean"]) for m, n in points if (a, m, n) in t]
    return sum(vals) / len(vals) if vals and len(vals) == len(points) else math.nan


def _distance(t: Table, points: Sequence[tuple[int, int]]) -> list[Claim]:
    ours = {a: _overall(t, a, "distance_per_robot", points) for a in DISTANCES}
    claims = []
    for a, target in DISTANCES.items():
        claims.append(Claim("4.4, Fig. 4.9", f"Overall mean distance per robot of {label(a)}",
                            f"{target:.0f} m", "-" if math.isnan(ours[a]) else f"{ours[a]:.0f} m",
                            _judge(ours[a], target, 0.15 * target, True),
                            "mean over the grid points; tolerance ±15%"))
    rest = [ours[a] for a in DISTANCES if a != "greedy"]
    gap = math.nan if any(math.isnan(v) for v in ours.values()) else \
        _ratio(ours["greedy"], max(rest)) - 1.0
    if math.isnan(gap):
        verdict = MISSING
    else:
        verdict = HOLDS if gap >= 0.1 else (DIRECTION if gap > 0 else FAILS)
    claims.append(Claim("4.4, Fig. 4.9", "DG travels clearly farther than RA, TM and H, which "
                        "are comparable", "65 m vs 50-53 m (+23%)",
                        "-" if verdict == MISSING else
                        f"{ours['greedy']:.0f} m vs {min(rest):.0f}-{max(rest):.0f} m "
                        f"({100 * gap:+.0f}%)", verdict,
                        "holds: DG at least 10% above the farthest of the others"))
    return claims


RATIOS = {"greedy": 1.47, "auction": 1.25, "spatial_queue": 1.27}


def _competitive(summary: Sequence[Mapping[str, Any]],
                 points: Sequence[tuple[int, int]]) -> list[Claim]:
    cr = competitive_ratios(summary)
    ours = {}
    for a in RATIOS:
        vals = [cr[(a, m, n)] for m, n in points if (a, m, n) in cr]
        ours[a] = sum(vals) / len(vals) if vals and len(vals) == len(points) else math.nan
    claims = []
    for a, target in RATIOS.items():
        ahead = a == "greedy" or (not math.isnan(ours[a]) and ours[a] < ours["greedy"])
        claims.append(Claim("4.4, Fig. 4.10", f"Overall competitive ratio of {label(a)}'s "
                            "simulation time against H", f"{target:.2f}",
                            "-" if math.isnan(ours[a]) else f"{ours[a]:.2f}",
                            _judge(ours[a], target, 0.10, ours[a] > 1.0 and ahead),
                            "mean of the per-point ratios; tolerance ±0.10; direction: above "
                            "1 (and below DG's for RA, TM)"))
    return claims


def _further(t: Table, summary: Sequence[Mapping[str, Any]]) -> list[Claim]:
    claims = [_team_gain(t, 12, 15.0, "4.4, Fig. 4.6b"),
              _team_gain(t, 18, 25.0, "4.4, Fig. 4.6c"),
              _team_gain(t, 24, 24.0, "4.4, Fig. 4.6d")]
    gains = {}
    for a in THESIS_METHODS:
        vals = [_decrease(_ct(t, a, 5, n), _ct(t, a, m, n)) for m in (10, 15, 20)
                for n in (12, 18, 24)]
        gains[a] = sum(vals) / len(vals)
    for a, target, word in (("greedy", 35.0, "the most"), ("hungarian", 15.0, "the least")):
        others = [v for b, v in gains.items() if b != a and not math.isnan(v)]
        order = bool(others) and (gains[a] >= max(others) if a == "greedy"
                                  else gains[a] <= min(others))
        claims.append(Claim("4.4, Fig. 4.7", f"{label(a)} gains {word} from 10, 15 and 20 "
                            "robots over 5 (12-24 tasks)", f"{target:.0f}%", _pct(gains[a]),
                            _judge_order(gains[a], target, 10.0, order) if others else MISSING,
                            ", ".join(f"{label(b)} {_pct(v)}" for b, v in gains.items())))
    cr = competitive_ratios(summary)
    for m, target in ((15, 1.86), (20, 1.97)):
        vals = [cr.get((a, m, 6), math.nan) for a in RATIOS]
        ours = sum(vals) / len(vals)
        claims.append(Claim("4.4, Fig. 4.10", f"Spike of the competitive ratio at {m} robots, "
                            "6 tasks (mean of DG, RA, TM)", f"{target:.2f}",
                            "-" if math.isnan(ours) else f"{ours:.2f}",
                            _judge(ours, target, 0.2, ours > 1.3), "direction: above 1.3"))
    return claims


def check_claims(summary: Sequence[Mapping[str, Any]]) -> tuple[list[Claim], list[Claim]]:
    """The claims the issue lists, and further claims of 4.4, checked against ``summary``."""
    t = lookup(summary)
    points = sorted({(s["robots"], s["tasks"]) for s in summary})
    main = [*_growth(t), *_improvement(t), _team_gain(t, 6, 35.0, "4.4, Fig. 4.6a"),
            *_distance(t, points), *_competitive(summary, points)]
    return main, _further(t, summary)


def tally(claims: Iterable[Claim]) -> dict[str, int]:
    """How many claims got each verdict."""
    out = {HOLDS: 0, DIRECTION: 0, FAILS: 0, MISSING: 0}
    for c in claims:
        out[c.verdict] += 1
    return out

