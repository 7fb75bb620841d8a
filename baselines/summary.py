"""The summary table: per allocator and grid point, the mean over worlds with its 95% interval.

As in the thesis (4.4), each grid point (robots, tasks) is averaged over its worlds. Each mean
comes with its 95% percentile-bootstrap interval over worlds (``*_ci_low``, ``*_ci_high``;
:mod:`baselines.stats`; empty below 5 worlds) and the sample standard deviation (``*_std``,
kept in the CSV for readers of the earlier columns). Runs that
raised an error are left out of the means and counted in ``errors``; truncated runs (the
episode hit ``max_time`` with work left) stay in, with their completion time at ``max_time``,
and are counted in ``truncated``.

A grid with scenario axes (:mod:`baselines.axes`: motion, coordination, radio, failures) is
summarised per allocator, grid point and setting of the axes; the Markdown table shows the
axes that vary. The thesis's claims and figures read one setting, the reference
(:func:`reference_setting`: the defaults where the grid has them).
"""

from __future__ import annotations

import math
from collections import defaultdict
from collections.abc import Iterable, Mapping, Sequence
from typing import Any

import numpy as np

from .results import LEGACY_DEFAULTS
from .stats import MIN_WORLDS, mean_interval
from .styles import allocator_order, label

# summary column stem -> (run column, heading in the Markdown table)
METRICS = {
    "completion_time": ("completion_time", "completion time (s)"),
    "distance_per_robot": ("mean_distance", "distance per robot (m)"),
    "idle_time": ("mean_idle_time", "idle time per robot (s)"),
    "messages": ("messages_sent", "messages sent"),
    "sim_time": ("mean_sim_time", "sim time per robot (s)"),
}
# the axes a summary row is grouped by (run columns; radio_range inf = unlimited)
SETTING_COLUMNS = ("motion", "coordination", "radio_loss", "radio_latency", "radio_range",
                   "failures")
# more summary columns (mean, s.d. and interval over worlds), not drawn: stem -> run column
COORDINATION_METRICS = {"messages_lost": "messages_lost", "conflicts": "conflicts",
                        "wasted_travel": "wasted_travel"}
SUMMARY_COLUMNS = ("allocator", "label", "robots", "tasks", *SETTING_COLUMNS, "runs", "errors",
                   "truncated", "stranded") + \
    tuple(f"{stem}_{stat}" for stem in (*METRICS, *COORDINATION_METRICS)
          for stat in ("mean", "std", "ci_low", "ci_high"))
STATS = ("mean", "std", "ci_low", "ci_high")
Setting = tuple[Any, ...]  # the values of SETTING_COLUMNS


def setting_of(row: Mapping[str, Any]) -> Setting:
    """The values of :data:`SETTING_COLUMNS` of a run or summary row (a row without them:
    the axes' defaults)."""
    return tuple(row.get(c, LEGACY_DEFAULTS[c]) for c in SETTING_COLUMNS)


def settings_in(rows: Iterable[Mapping[str, Any]]) -> list[Setting]:
    """The distinct settings of ``rows``, sorted."""
    return sorted({setting_of(r) for r in rows})


def varying(rows: Iterable[Mapping[str, Any]]) -> list[str]:
    """The setting columns with more than one value among ``rows``."""
    found = settings_in(rows)
    return [c for i, c in enumerate(SETTING_COLUMNS) if len({s[i] for s in found}) > 1]


def reference_setting(rows: Iterable[Mapping[str, Any]]) -> Setting | None:
    """The setting the thesis's claims and figures read: per axis its default where the rows
    have it (physics, ideal, loss 0, latency 0, unlimited range, no failures), else its
    smallest value; the most common setting if that combination was not run; None for no
    rows."""
    rows = list(rows)
    found = settings_in(rows)
    if not found:
        return None
    pick = []
    for i, col in enumerate(SETTING_COLUMNS):
        values = sorted({s[i] for s in found})
        default = LEGACY_DEFAULTS[col]
        pick.append(default if default in values else values[0])
    if tuple(pick) in found:
        return tuple(pick)
    counts: dict[Setting, int] = defaultdict(int)
    for r in rows:
        counts[setting_of(r)] += 1
    return max(found, key=lambda s: counts[s])


def at_reference(rows: Sequence[Mapping[str, Any]]) -> list[Mapping[str, Any]]:
    """The rows at :func:`reference_setting` (all of them when only one setting was run)."""
    ref = reference_setting(rows)
    return [r for r in rows if setting_of(r) == ref]


def point_label(robots: int, tasks: int) -> str:
    """``"5 robots, 6 tasks"``: a grid point in words, for table headings and figure
    categories."""
    return f"{robots} robot{'s' * (robots != 1)}, {tasks} task{'s' * (tasks != 1)}"


def describe_setting(setting: Setting, columns: Sequence[str] = SETTING_COLUMNS) -> str:
    """``"kinematic, distributed, loss 0.2"``: the named ``columns`` of a setting."""
    words = []
    for col in columns:
        v = setting[SETTING_COLUMNS.index(col)]
        if col in ("motion", "coordination"):
            words.append(str(v))
        elif col == "radio_range":
            words.append("unlimited range" if v == float("inf") else f"range {v:g} m")
        elif col == "radio_latency":
            words.append(f"latency {v:g} s")
        elif col == "radio_loss":
            words.append(f"loss {v:g}")
        elif v:
            words.append(f"robots 1..{int(v)} failing" if v > 1 else "robot 1 failing")
        else:
            words.append("no failures")
    return ", ".join(words)


def _stats(values: Sequence[float]) -> tuple[float, float, float, float]:
    """Mean, sample s.d. (0 for one value) and the 95% interval's bounds (NaN below
    :data:`baselines.stats.MIN_WORLDS` values) of ``values``; a NaN among them (a column
    older rows lack) makes every statistic NaN."""
    arr = np.asarray(values, dtype=float)
    if not len(arr):
        return math.nan, math.nan, math.nan, math.nan
    mean, sd = float(arr.mean()), float(arr.std(ddof=1)) if len(arr) > 1 else 0.0
    if not np.isfinite(arr).all():
        return mean, sd, math.nan, math.nan
    iv = mean_interval(arr)
    return mean, sd, iv.low, iv.high


def summarize(runs: Iterable[Mapping[str, Any]]) -> list[dict[str, Any]]:
    """One summary row per (allocator, robots, tasks, setting of the axes), in allocator,
    setting, then grid order. ``stranded``: runs left with tasks that could never complete
    (after failures)."""
    groups: dict[tuple[str, Setting, int, int], list[Mapping[str, Any]]] = defaultdict(list)
    for row in runs:
        groups[(row["allocator"], setting_of(row), int(row["robots"]),
                int(row["tasks"]))].append(row)
    order = {n: i for i, n in enumerate(allocator_order(k[0] for k in groups))}
    out = []
    for (name, setting, m, n), rows in sorted(groups.items(),
                                              key=lambda kv: (order[kv[0][0]], *kv[0][1:])):
        ok = [r for r in rows if not r.get("error")]
        entry: dict[str, Any] = {"allocator": name, "label": label(name), "robots": m,
                                 "tasks": n, **dict(zip(SETTING_COLUMNS, setting)),
                                 "runs": len(rows), "errors": len(rows) - len(ok),
                                 "truncated": sum(bool(r["truncated"]) for r in ok),
                                 "stranded": sum(float(r.get("tasks_stranded", 0)) > 0
                                                 for r in ok)}
        columns = {stem: col for stem, (col, _) in METRICS.items()} | COORDINATION_METRICS
        for stem, col in columns.items():
            values = _stats([float(r.get(col, math.nan)) for r in ok])
            entry.update({f"{stem}_{stat}": v for stat, v in zip(STATS, values)})
        out.append(entry)
    return out


def lookup(summary: Iterable[Mapping[str, Any]]) -> dict[tuple[str, int, int], Mapping]:
    """Summary rows by (allocator, robots, tasks), of one setting of the axes (ValueError
    for a summary of several: take :func:`at_reference` of it first)."""
    out: dict[tuple[str, int, int], Mapping] = {}
    for s in summary:
        key = (s["allocator"], s["robots"], s["tasks"])
        if key in out:
            raise ValueError(f"the summary holds {key} under several settings of the axes; "
                             "look up one setting (baselines.summary.at_reference)")
        out[key] = s
    return out


def competitive_ratios(summary: Iterable[Mapping[str, Any]], baseline: str = "hungarian"
                       ) -> dict[tuple[str, int, int], float]:
    """Mean simulation time per robot of each allocator over that of ``baseline`` (the
    offline Hungarian schedule, whose robots retire when done), per grid point (Fig. 4.10)."""
    table = lookup(summary)
    out = {}
    for (name, m, n), row in table.items():
        base = table.get((baseline, m, n))
        if base is not None and base["sim_time_mean"] > 0:
            out[(name, m, n)] = row["sim_time_mean"] / base["sim_time_mean"]
    return out


def _axis_cell(col: str, value: Any) -> str:
    if col == "radio_range" and value == math.inf:
        return "unlimited"
    return f"{value:g}" if isinstance(value, float) else str(value)


def _fmt(row: Mapping[str, Any], stem: str, digits: int) -> str:
    """``"100.0 [95.2, 104.9]"``: the mean and its 95% interval; the mean alone when the
    interval is missing (fewer than 5 worlds); ``"-"`` without a mean."""
    mean = float(row[f"{stem}_mean"])
    if math.isnan(mean):
        return "-"
    low, high = float(row.get(f"{stem}_ci_low", math.nan)), float(row.get(f"{stem}_ci_high",
                                                                          math.nan))
    if math.isnan(low) or math.isnan(high):
        return f"{mean:.{digits}f}"
    return f"{mean:.{digits}f} [{low:.{digits}f}, {high:.{digits}f}]"


SUMMARY_NOTE = (f"Mean over worlds [95% interval: percentile bootstrap over worlds, none below "
                f"{MIN_WORLDS} worlds]; `runs`: worlds per row.")


def to_markdown(summary: Sequence[Mapping[str, Any]]) -> str:
    """The summary as a Markdown table: per row the mean over worlds with its 95% interval
    in brackets (the mean alone below 5 worlds), a column for each axis that varies; a
    line saying so above it."""
    axes = varying(summary)
    heads = ["allocator", *(c.replace("_", " ") for c in axes), "robots", "tasks", "runs"] + \
        [h for s, (_, h) in METRICS.items() if s != "sim_time"]
    lines = [SUMMARY_NOTE, "", "| " + " | ".join(heads) + " |", "|" + "---|" * len(heads)]
    for s in summary:
        runs = f"{s['runs']}"
        if s["errors"] or s["truncated"]:
            runs += f" ({s['errors']} err, {s['truncated']} trunc)"
        if s.get("stranded"):
            runs += f" ({s['stranded']} stranded)"
        where = [_axis_cell(c, s.get(c, LEGACY_DEFAULTS[c])) for c in axes]
        cells = [f"{s['label']}", *where, str(s["robots"]), str(s["tasks"]), runs,
                 _fmt(s, "completion_time", 1), _fmt(s, "distance_per_robot", 1),
                 _fmt(s, "idle_time", 1), _fmt(s, "messages", 0)]
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"
