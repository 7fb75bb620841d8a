"""The report's scale section: the look-ahead planner at 50 to 1,000 robots beside the online
Hungarian and greedy, read from the rows ``mrta bench lookahead-scale --csv PATH`` writes (one
row per episode: ``case``, ``seed``, ``policy``, the decisions' count and their mean and largest
wall and CPU time (s), the episode's wall and CPU time (s), its completion time (s) and whether
every task completed).

:func:`scale_table` gives per case and allocator the worlds, the decisions, their mean (ms)
and largest (s) time in wall and CPU time, both as ratios to greedy's in the same episodes,
the episode's wall time (s) and the mean completion time (s); :func:`scale_targets` checks
issue 32's targets against the rows (completion no worse than the best of the others on the
worlds every allocator ran; 100 x 100: mean decision at most 50 ms and largest at most 0.5 s;
1,000 x 1,000: largest decision at most 5 s and the episode within 600 s). A grid's
``report.md`` gets the section when its folder holds :data:`SCALE_CSV`.
"""

from __future__ import annotations

import csv
import os
import statistics
from collections.abc import Mapping, Sequence
from typing import Any

from .report_tables import group, table_head

__all__ = ["SCALE_CSV", "by_case", "read_scale", "scale_figures", "scale_section", "scale_table",
           "scale_targets"]

SCALE_CSV = "scale.csv"  # the scale rows' file name in a grid's folder
REFERENCE = "greedy"  # the allocator the decision times are divided by
JUDGED = "lookahead"  # the allocator the targets are about

Row = Mapping[str, Any]
_FLOATS = ("mean_decision_s", "max_decision_s", "mean_decision_cpu_s", "max_decision_cpu_s",
           "wall_s", "episode_cpu_s", "completion_time")


def read_scale(path: str | os.PathLike[str]) -> list[dict[str, Any]]:
    """The rows of a ``mrta bench lookahead-scale --csv`` file, typed (times in s)."""
    with open(path, encoding="utf-8", newline="") as fh:
        rows = list(csv.DictReader(fh))
    out = []
    for r in rows:
        row: dict[str, Any] = dict(r)
        row["seed"], row["decisions"] = int(r["seed"]), int(r["decisions"])
        for col in _FLOATS:
            row[col] = float(r[col])
        row["all_tasks_complete"] = r["all_tasks_complete"] == "True"
        out.append(row)
    return out


def _case_key(case: str) -> tuple[int, int, float]:
    """``"100x100@20"`` -> (100, 100, 20.0), for ordering."""
    size, arena = case.split("@")
    robots, tasks = size.split("x")
    return int(robots), int(tasks), float(arena)


def scale_figures(rows: Sequence[Row]) -> dict[str, float]:
    """One allocator's figures over a case's episodes: ``worlds``, ``decisions``, the mean
    decision (over all decisions, s: ``mean``, ``cpu_mean``), the largest (s: ``max``,
    ``cpu_max``), the episode's mean and largest wall time (s: ``wall``, ``wall_max``) and
    largest CPU time (``episode_cpu_max``), the mean completion time (s: ``ct``) and
    ``complete`` (1.0 when every episode completed every task)."""
    n = sum(r["decisions"] for r in rows)
    return {"worlds": len(rows), "decisions": n,
            "mean": sum(r["mean_decision_s"] * r["decisions"] for r in rows) / n,
            "cpu_mean": sum(r["mean_decision_cpu_s"] * r["decisions"] for r in rows) / n,
            "max": max(r["max_decision_s"] for r in rows),
            "cpu_max": max(r["max_decision_cpu_s"] for r in rows),
            "wall": statistics.fmean(r["wall_s"] for r in rows),
            "wall_max": max(r["wall_s"] for r in rows),
            "episode_cpu_max": max(r["episode_cpu_s"] for r in rows),
            "ct": statistics.fmean(r["completion_time"] for r in rows),
            "complete": float(all(r["all_tasks_complete"] for r in rows))}


def by_case(rows: Sequence[Row]) -> list[tuple[str, dict[str, list[Row]]]]:
    """(case, {policy: rows}) in case order (robots, tasks, arena), policies as first seen,
    each case's rows only of the worlds (seeds) that every allocator of the case ran, so
    that the ratios and completion times compare the same episodes (a cut run's extra
    episodes are left out)."""
    out = []
    cases = group(rows, lambda r: r["case"])
    for case in sorted(cases, key=_case_key):
        policies = group(cases[case], lambda r: r["policy"])
        seeds = set.intersection(*({r["seed"] for r in v} for v in policies.values()))
        out.append((case, {p: [r for r in v if r["seed"] in seeds]
                           for p, v in policies.items()}))
    return [(case, policies) for case, policies in out if all(policies.values())]


def _ratio(value: float, ref: float) -> str:
    return f"x{value / ref:.0f}" if ref > 0 and value / ref >= 10 else (
        f"x{value / ref:.1f}" if ref > 0 else "-")


def scale_table(rows: Sequence[Row]) -> list[str]:
    """The scale table (Markdown lines): a row per case and allocator (see the module
    docstring), over the worlds every allocator of the case ran (:func:`by_case`); the
    ratios read greedy's episodes of the same worlds."""
    heads = ["robots x tasks @ arena", "allocator", "worlds", "decisions",
             "mean decision (ms): wall / CPU", "max decision (s): wall / CPU",
             "vs greedy's (wall mean / max; CPU mean / max)", "episode wall (s): mean / max",
             "completion (s)"]
    lines = table_head(heads)
    for case, policies in by_case(rows):
        ref = scale_figures(policies[REFERENCE]) if REFERENCE in policies else None
        robots, tasks, arena = _case_key(case)
        for name, mine in policies.items():
            f = scale_figures(mine)
            vs = "-" if ref is None or name == REFERENCE else (
                f"{_ratio(f['mean'], ref['mean'])} / {_ratio(f['max'], ref['max'])}; "
                f"{_ratio(f['cpu_mean'], ref['cpu_mean'])} / "
                f"{_ratio(f['cpu_max'], ref['cpu_max'])}")
            done = "" if f["complete"] else " (not all complete)"
            lines.append(
                f"| {robots} x {tasks} @ {arena:g} m | {name} | {f['worlds']} | "
                f"{f['decisions']:,} | {f['mean'] * 1e3:.1f} / {f['cpu_mean'] * 1e3:.1f} | "
                f"{f['max']:.2f} / {f['cpu_max']:.2f} | {vs} | {f['wall']:.1f} / "
                f"{f['wall_max']:.1f} | {f['ct']:.1f}{done} |")
    return lines


def _met(value: float, limit: float) -> str:
    return "met" if value <= limit else "**not met**"


def scale_targets(rows: Sequence[Row]) -> list[str]:
    """Issue 32's targets checked against the rows (Markdown bullets; see the module
    docstring): completion on the worlds every allocator of the case ran, and the decision
    and episode times that apply, in wall and CPU time."""
    out = []
    for case, policies in by_case(rows):
        if JUDGED not in policies:
            continue
        robots, tasks, arena = _case_key(case)
        head = f"- {robots} x {tasks} @ {arena:g} m:"
        others = [p for p in policies if p != JUDGED]
        seeds = {r["seed"] for r in policies[JUDGED]}  # the same for all (:func:`by_case`)
        parts = []
        if others and seeds:
            ct = {p: statistics.fmean(r["completion_time"] for r in policies[p]
                                      if r["seed"] in seeds) for p in policies}
            best = min(others, key=lambda p: (ct[p], p))
            gap = 100 * (ct[JUDGED] / ct[best] - 1)
            per = {p: {r["seed"]: r["completion_time"] for r in policies[p]} for p in policies}
            wins = sum(per[JUDGED][s] <= min(per[p][s] for p in others) for s in seeds)
            parts.append(f"completion {ct[JUDGED]:.1f} s against {ct[best]:.1f} s ({best}, "
                         f"the best of {', '.join(others)}) on {len(seeds)} worlds: "
                         f"{gap:+.1f}%, {_met(ct[JUDGED], ct[best])} (no worse than both on "
                         f"{wins} of the {len(seeds)} worlds)")
        f = scale_figures(policies[JUDGED])
        if (robots, tasks) == (100, 100):
            parts.append(f"mean decision {f['mean'] * 1e3:.1f} ms wall "
                         f"({_met(f['mean'], 0.05)}), {f['cpu_mean'] * 1e3:.1f} ms CPU "
                         f"({_met(f['cpu_mean'], 0.05)}) against 50 ms; largest "
                         f"{f['max']:.2f} s wall ({_met(f['max'], 0.5)}), "
                         f"{f['cpu_max']:.2f} s CPU ({_met(f['cpu_max'], 0.5)}) against 0.5 s")
        if (robots, tasks) == (1000, 1000):
            parts.append(f"every episode complete: {'yes' if f['complete'] else '**no**'}; "
                         f"largest decision {f['max']:.2f} s wall ({_met(f['max'], 5)}), "
                         f"{f['cpu_max']:.2f} s CPU ({_met(f['cpu_max'], 5)}) against 5 s; "
                         f"longest episode {f['wall_max']:.0f} s wall "
                         f"({_met(f['wall_max'], 600)}), {f['episode_cpu_max']:.0f} s CPU "
                         f"({_met(f['episode_cpu_max'], 600)}) against 600 s")
        out.append(head + " " + "; ".join(parts) + ".")
    return out


def scale_section(rows: Sequence[Row]) -> list[str]:
    """The report's scale section (Markdown lines); none without rows."""
    if not rows:
        return []
    return ["## Scale: lookahead at 50 to 1,000 robots", "",
            "Kinematic episodes on random worlds (`mrta bench lookahead-scale`: tasks at t = 0 "
            "in a square arena of the side given, the thesis's placement rules; the robots in "
            "the default deployment; world and episode seed = the world's number), every "
            "allocator on the same worlds in one process, one after the other. Decision "
            "times are of each `decide` call (wall: `perf_counter`; CPU: `process_time`, "
            "which leaves out the other processes' turns on a shared host); the mean is over "
            "all decisions of the case's episodes.", "", *scale_table(rows), "",
            "Targets (issue 32):", "", *scale_targets(rows), ""]
