"""Sentences and tables computed from the rows that help say why our numbers differ from the
thesis's.

Every sentence states a measured fact (counts, shares, ratios); none is written in advance.
Besides the episode-level comparisons, the run rows carry per-episode measurements
(:mod:`policies.common.stats` for the decisions, :mod:`baselines.measures` for the paths), reported
per allocator and grid point (:data:`MEASURED`): the share of claims that skip the claimer's
nearest free task, the share of decisions identical to greedy's on the same snapshot, each
robot's tour excess over the best visiting order of its own tasks, the mean final leg, and
the endgame (3 or fewer tasks left). Then every reading of the algorithms against the claims
(:mod:`baselines.readings`) and the check of the offline Hungarian schedule against the
optimum on tiny worlds (:mod:`baselines.hungarian_check`).
"""

from __future__ import annotations

import math
from collections import defaultdict
from collections.abc import Mapping, Sequence
from typing import Any

from .claims import DISTANCES, RATIOS
from .readings import readings_section
from .styles import allocator_order, base_name, label
from .summary import lookup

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


# run column (or "endgame_share": endgame_time / completion_time) -> (what, format)
MEASURED = {
    "skip_share": ("share of claims skipping the claimer's nearest free task", "pct"),
    "rounds_as_greedy": ("share of decisions identical to greedy's on the same snapshot",
                         "pct"),
    "tour_excess": ("tour excess: each robot's straight-line path over the best order of "
                    "its own tasks, minus 1 (mean over robots with 2+ tasks)", "pct"),
    "last_leg": ("mean final leg of each robot (m)", "m"),
    "endgame_time": ("endgame: from 3 or fewer tasks left to the last completion (s)", "s"),
    "endgame_share": ("endgame share of the completion time", "pct"),
}


def _value(row: Mapping[str, Any], col: str) -> float:
    if col == "endgame_share":
        ct = float(row.get("completion_time", math.nan))
        return float(row.get("endgame_time", math.nan)) / ct if ct > 0 else math.nan
    v = row.get(col, math.nan)
    return math.nan if v is None or v == "" else float(v)


def point_means(runs: Rows, col: str) -> dict[tuple[str, int, int], float]:
    """Mean over worlds of ``col`` per (allocator, robots, tasks), NaN values left out."""
    acc: dict[tuple[str, int, int], list[float]] = defaultdict(list)
    for r in runs:
        v = _value(r, col)
        if not r.get("error") and not math.isnan(v):
            acc[(r["allocator"], int(r["robots"]), int(r["tasks"]))].append(v)
    return {k: sum(v) / len(v) for k, v in acc.items()}


def overall_means(runs: Rows, col: str) -> dict[str, float]:
    """Mean over every run of each allocator of ``col`` (NaN values left out)."""
    acc: dict[str, list[float]] = defaultdict(list)
    for r in runs:
        v = _value(r, col)
        if not r.get("error") and not math.isnan(v):
            acc[r["allocator"]].append(v)
    return {a: sum(v) / len(v) for a, v in acc.items()}


def _fmt(v: float, kind: str) -> str:
    if math.isnan(v):
        return "-"
    return {"pct": f"{100 * v:.0f}%", "m": f"{v:.2f}", "s": f"{v:.0f}"}[kind]


def measurement_tables(runs: Rows) -> list[str]:
    """Markdown lines: one table per measurement of :data:`MEASURED`, allocators by grid
    point (empty when the rows lack the columns)."""
    points = sorted({(int(r["robots"]), int(r["tasks"])) for r in runs})
    lines: list[str] = []
    for col, (what, kind) in MEASURED.items():
        means = point_means(runs, col)
        if not means:
            continue
        lines += [f"#### {what[0].upper()}{what[1:]}", "",
                  "| method | " + " | ".join(f"{m}-{n}" for m, n in points) + " | all |",
                  "|---|" + "---|" * (len(points) + 1)]
        overall = overall_means(runs, col)
        for a in allocator_order({k[0] for k in means}):
            cells = [_fmt(means.get((a, m, n), math.nan), kind) for m, n in points]
            lines.append(f"| {label(a)} | " + " | ".join(cells)
                         + f" | {_fmt(overall.get(a, math.nan), kind)} |")
        lines.append("")
    return lines


def _headlines(runs: Rows) -> list[str]:
    out = []
    for col, (what, kind) in MEASURED.items():
        means = overall_means(runs, col)
        if means:
            parts = ", ".join(f"{label(a)} {_fmt(means[a], kind)}"
                              for a in allocator_order(means))
            out.append(f"- {what[0].upper()}{what[1:]}, over all runs: {parts}.")
    by_team: dict[int, list[float]] = defaultdict(list)
    for (a, m, _), v in point_means(runs, "rounds_as_greedy").items():
        if a == "auction":
            by_team[m].append(v)
    if by_team:
        out.append("- RA's decisions are greedy's on the same snapshot in "
                   + ", ".join(f"{100 * sum(v) / len(v):.0f}% of rounds with {m} robots"
                               for m, v in sorted(by_team.items()))
                   + ": where they agree RA cannot do better than DG.")
    return out


EVIDENCE_POINTS = ((5, 12), (5, 18), (5, 24), (10, 18), (10, 24), (15, 24))  # Fig. 4.6 claims
THESIS_BASES = ("greedy", "auction", "spatial_queue")


def evidence_table(runs: Rows) -> list[str]:
    """Markdown lines: at the grid points of the thesis's gains over DG (and 5 x 6 for its
    growth), every reading's completion time, its change against DG, and what its decisions
    and paths measured: why a gain is there or not."""
    names = {r["allocator"] for r in runs}
    readings = [a for a in allocator_order(names) if base_name(a) in THESIS_BASES]
    cols = {c: point_means(runs, c) for c in ("completion_time", "skip_share",
                                              "rounds_as_greedy", "tour_excess",
                                              "endgame_time")}
    if not cols["skip_share"] or "greedy" not in names:
        return []
    lines = ["| point | reading | completion time (s) | vs DG | skips nearest | decisions as "
             "greedy's | tour excess | endgame (s) |", "|---|---|---|---|---|---|---|---|"]
    for m, n in ((5, 6), *EVIDENCE_POINTS):
        dg = cols["completion_time"].get(("greedy", m, n))
        for a in readings:
            ct = cols["completion_time"].get((a, m, n))
            if ct is None or dg is None:
                continue
            get = {c: v.get((a, m, n), math.nan) for c, v in cols.items()}
            lines.append(f"| {m}x{n} | {label(a)} | {ct:.1f} | {100 * (ct - dg) / dg:+.1f}% | "
                         f"{_fmt(get['skip_share'], 'pct')} | "
                         f"{_fmt(get['rounds_as_greedy'], 'pct')} | "
                         f"{_fmt(get['tour_excess'], 'pct')} | "
                         f"{_fmt(get['endgame_time'], 's')} |")
    if len(lines) == 2:
        return []
    return ["The evidence behind those verdicts, at the grid points of the claims (means over "
            "worlds; 'vs DG' is against the thesis's DG, whose robots run to the end; the "
            "tour excess compares each robot's straight-line path with the best order of its "
            "own tasks, ignoring that a task may be held by another robot: reordering its "
            "tasks alone could not save more; above 12 tasks per robot the best order is a "
            "local-search bound, see `baselines.measures`):", "", *lines, ""]


def _hungarian_optimum() -> list[str]:
    from .hungarian_check import compare

    check = compare(30, 1)
    return ["### The thesis's Hungarian schedule is not an optimum", "",
            "4.2.1 calls the offline Hungarian schedule \"an optimal schedule\". It is not: "
            f"{check.sentence()} (`baselines.hungarian_check.compare(30, 1)`, checked by "
            "`tests/baselines/test_hungarian_check.py`; the optimum by exhaustive "
            "enumeration in the schedule's own planning model).", ""]


def explain(runs: Rows, summary: Rows) -> list[str]:
    """Markdown lines: the measured facts behind the differences from the thesis."""
    lines = [*_greedy_vs_auction(runs), *_spatial_queue(runs, summary),
             *_hungarian(runs, summary), *_distance_scale(summary), *_ratio_levels(summary)]
    if not lines:
        return []
    out = ["## Why ours differ (from the rows)", "", *lines, ""]
    tables = measurement_tables(runs)
    if tables:
        out += ["### Measured in every episode", "", *_headlines(runs), "", *tables]
    section = readings_section(summary)
    out += section + (evidence_table(runs) if section else [])
    if any(r["allocator"] == "hungarian" for r in runs):
        out += _hungarian_optimum()
    return out
