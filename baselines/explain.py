"""Sentences computed from the rows that help say why our numbers differ from the thesis's.

Every sentence states a measured fact (counts, shares, ratios); none is written in advance.
"""

from __future__ import annotations

import math
from collections import defaultdict
from collections.abc import Mapping, Sequence
from typing import Any

from .claims import DISTANCES, RATIOS
from .summary import label, lookup

Rows = Sequence[Mapping[str, Any]]


def _episodes(runs: Rows) -> dict[tuple[str, int, int, int], Mapping[str, Any]]:
    return {(r["allocator"], r["robots"], r["tasks"], r["world"]): r for r in runs
            if not r.get("error")}


def same_choices(runs: Rows, a: str, b: str, robots: int | None = None) -> tuple[int, int]:
    """Episodes where ``a`` and ``b`` ended alike (completion time within 0.05 s, team
    distance within 1 cm), out of those both ran (at ``robots`` robots only, when given)."""
    eps = _episodes(runs)
    same = total = 0
    for (name, m, n, w), ra in eps.items():
        rb = eps.get((b, m, n, w))
        if name != a or rb is None or (robots is not None and m != robots):
            continue
        total += 1
        same += (abs(ra["completion_time"] - rb["completion_time"]) < 0.05
                 and abs(ra["total_distance"] - rb["total_distance"]) < 0.01)
    return same, total


def _mean(runs: Rows, a: str, col: str) -> float:
    vals = [float(r[col]) for r in runs if r["allocator"] == a and not r.get("error")]
    return sum(vals) / len(vals) if vals else math.nan


def _slower_points(summary: Rows, a: str, than: str = "greedy") -> tuple[int, int]:
    t = lookup(summary)
    pts = [(m, n) for (x, m, n) in t if x == a and (than, m, n) in t]
    slower = sum(t[(a, m, n)]["completion_time_mean"] > t[(than, m, n)]["completion_time_mean"]
                 for m, n in pts)
    return slower, len(pts)


def _greedy_vs_auction(runs: Rows) -> list[str]:
    same, total = same_choices(runs, "greedy", "auction")
    same5, total5 = same_choices(runs, "greedy", "auction", robots=5)
    if not total:
        return []
    tail = (": where the auction settles on each robot's nearest task it makes the greedy "
            "allocation, so RA can improve on DG only where bids conflict"
            if same >= 0.2 * total else "")
    return [f"- RA ended exactly like DG (same completion time and team distance) in {same} "
            f"of {total} episodes ({same5} of {total5} with 5 robots){tail}."]


def _spatial_queue(runs: Rows, summary: Rows) -> list[str]:
    slower, pts = _slower_points(summary, "spatial_queue")
    if not pts:
        return []
    share = {a: _mean(runs, a, "mean_idle_time") / _mean(runs, a, "mean_sim_time")
             for a in ("spatial_queue", "greedy")}
    coll = {a: _mean(runs, a, "collisions") for a in ("spatial_queue", "greedy")}
    tail = (": TM's robots wait more, held in the queue for tasks further ahead instead of "
            "taking the nearest open one"
            if share["spatial_queue"] > share["greedy"] and slower > pts / 2 else "")
    return [f"- TM's mean completion time is above DG's at {slower} of {pts} grid points. "
            f"Its robots idle {share['spatial_queue']:.0%} of their simulation time against "
            f"DG's {share['greedy']:.0%}, and its runs count {coll['spatial_queue']:.1f} "
            f"collisions against DG's {coll['greedy']:.1f}{tail}."]


def _hungarian(runs: Rows, summary: Rows) -> list[str]:
    if not any(r["allocator"] == "hungarian" for r in runs):
        return []
    ratio = _mean(runs, "hungarian", "mean_sim_time") / _mean(runs, "hungarian",
                                                             "completion_time")
    slower, pts = _slower_points(summary, "hungarian")
    out = [f"- H's robots are in simulation {ratio:.0%} of the completion time on average "
           "(they retire when their schedule is done), which is what makes H the baseline "
           "of Fig. 4.10."]
    if pts:
        out.append(f"- H's completion time is above DG's at {slower} of {pts} grid points.")
    return out


def _distance_scale(summary: Rows) -> list[str]:
    t = lookup(summary)
    scale = {}
    for a, thesis in DISTANCES.items():
        vals = [s["distance_per_robot_mean"] for (x, _, _), s in t.items() if x == a]
        if vals:
            scale[a] = sum(vals) / len(vals) / thesis
    if len(scale) < 2:
        return []
    lo, hi = min(scale.values()), max(scale.values())
    parts = ", ".join(f"{label(a)} {v:.2f}" for a, v in scale.items())
    tail = ""
    others = [v for a, v in scale.items() if a != "greedy"]
    if "greedy" in scale and others and scale["greedy"] < 0.9 * min(others):
        tail = ("; DG's factor is the smallest: our DG does not make the long detours the "
                "thesis's DG made")
    elif hi / lo < 1.25:
        tail = ("; the factor is about the same for every method, so the difference lies in "
                "what all share (motion model, paths, inspection radius), not in the "
                "allocators")
    return [f"- Our distance per robot is {lo:.2f}-{hi:.2f} times the thesis's "
            f"({parts}){tail}."]


def _ratio_levels(summary: Rows) -> list[str]:
    from .summary import competitive_ratios

    cr = competitive_ratios(summary)
    by: dict[str, dict[int, list[float]]] = defaultdict(lambda: defaultdict(list))
    for (a, m, _), v in cr.items():
        if a in RATIOS:
            by[a][m].append(v)
    if not by:
        return []
    parts, grows = [], True
    for a in RATIOS:
        if a in by:
            means = [(m, sum(v) / len(v)) for m, v in sorted(by[a].items())]
            parts.append(f"{label(a)} ({', '.join(f'{m}: {v:.2f}' for m, v in means)})")
            grows = grows and len(means) > 1 and means[-1][1] > means[0][1]
    tail = (" It grows with the team: robots that win no task keep their clocks running in "
            "every method but H, whose robots with an empty schedule stop at once."
            if grows else "")
    return ["- Mean competitive ratio by team size: " + "; ".join(parts) + "." + tail]


def explain(runs: Rows, summary: Rows) -> list[str]:
    """Markdown lines: the measured facts behind the differences from the thesis."""
    lines = [*_greedy_vs_auction(runs), *_spatial_queue(runs, summary),
             *_hungarian(runs, summary), *_distance_scale(summary), *_ratio_levels(summary)]
    if not lines:
        return []
    return ["## Why ours differ (from the rows)", "", *lines, ""]
