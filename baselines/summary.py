"""The summary table: per allocator and grid point, mean and standard deviation over worlds.

As in the thesis (4.4), each grid point (robots, tasks) is averaged over its worlds. Runs that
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

from policies import specs
from policies.variants import parse_name, variant_suffix

from .results import LEGACY_DEFAULTS

LABELS = {s.name: s.style.label for s in specs()}  # each plug-in's abbreviation
ORDER = ("greedy", "auction", "spatial_queue", "hungarian", "hungarian_online")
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
# more summary columns (mean and s.d. over worlds), not drawn: stem -> run column
COORDINATION_METRICS = {"messages_lost": "messages_lost", "conflicts": "conflicts",
                        "wasted_travel": "wasted_travel"}
SUMMARY_COLUMNS = ("allocator", "label", "robots", "tasks", *SETTING_COLUMNS, "runs", "errors",
                   "truncated", "stranded") + \
    tuple(f"{stem}_{stat}" for stem in (*METRICS, *COORDINATION_METRICS)
          for stat in ("mean", "std"))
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


def base_name(name: str) -> str:
    """The registry name of an allocator or variant (``"spatial_queue[matrix=own]"`` ->
    ``"spatial_queue"``); a name it cannot read is its own base."""
    try:
        return parse_name(name)[0]
    except ValueError:
        return name


def label(name: str) -> str:
    """The thesis's label of an allocator (DG, RA, TM, H), or its own name; a variant adds
    its option values: ``TM(own)`` for ``spatial_queue[matrix=own]``, ``DG(when_useless)``
    for ``greedy[retire=when_useless]``."""
    base = base_name(name)
    if base == name:
        return LABELS.get(name, name)
    return LABELS.get(base, base) + variant_suffix(name)


def allocator_order(names: Iterable[str]) -> list[str]:
    """Allocators in the thesis's legend order (DG, RA, TM, H), then the others by name;
    each variant right after its allocator."""
    def key(name: str) -> tuple[int, str, bool, str]:
        base = base_name(name)
        rank = ORDER.index(base) if base in ORDER else len(ORDER)
        return rank, base, name != base, name

    return sorted(set(names), key=key)


def _mean_std(values: Sequence[float]) -> tuple[float, float]:
    if not values:
        return math.nan, math.nan
    arr = np.asarray(values, dtype=float)
    return float(arr.mean()), float(arr.std(ddof=1)) if len(arr) > 1 else 0.0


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
        for stem, (col, _) in METRICS.items():
            entry[f"{stem}_mean"], entry[f"{stem}_std"] = _mean_std([float(r[col]) for r in ok])
        for stem, col in COORDINATION_METRICS.items():
            entry[f"{stem}_mean"], entry[f"{stem}_std"] = _mean_std(
                [float(r.get(col, math.nan)) for r in ok])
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


def _fmt(mean: float, std: float, digits: int) -> str:
    if math.isnan(mean):
        return "-"
    return f"{mean:.{digits}f} ± {std:.{digits}f}"


def to_markdown(summary: Sequence[Mapping[str, Any]]) -> str:
    """The summary as a Markdown table (mean ± standard deviation over worlds), with a
    column for each axis that varies."""
    axes = varying(summary)
    heads = ["allocator", *(c.replace("_", " ") for c in axes), "robots", "tasks", "runs"] + \
        [h for s, (_, h) in METRICS.items() if s != "sim_time"]
    lines = ["| " + " | ".join(heads) + " |", "|" + "---|" * len(heads)]
    for s in summary:
        runs = f"{s['runs']}"
        if s["errors"] or s["truncated"]:
            runs += f" ({s['errors']} err, {s['truncated']} trunc)"
        if s.get("stranded"):
            runs += f" ({s['stranded']} stranded)"
        where = [_axis_cell(c, s.get(c, LEGACY_DEFAULTS[c])) for c in axes]
        cells = [f"{s['label']}", *where, str(s["robots"]), str(s["tasks"]), runs,
                 _fmt(s["completion_time_mean"], s["completion_time_std"], 1),
                 _fmt(s["distance_per_robot_mean"], s["distance_per_robot_std"], 1),
                 _fmt(s["idle_time_mean"], s["idle_time_std"], 1),
                 _fmt(s["messages_mean"], s["messages_std"], 0)]
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"
