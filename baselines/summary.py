"""The summary table: per allocator and grid point, mean and standard deviation over worlds.

As in the thesis (4.4), each grid point (robots, tasks) is averaged over its worlds. Runs that
raised an error are left out of the means and counted in ``errors``; truncated runs (the
episode hit ``max_time`` with work left) stay in, with their completion time at ``max_time``,
and are counted in ``truncated``.
"""

from __future__ import annotations

import math
from collections import defaultdict
from collections.abc import Iterable, Mapping, Sequence
from typing import Any

import numpy as np

from policies.variants import parse_name, variant_suffix

LABELS = {"greedy": "DG", "auction": "RA", "spatial_queue": "TM", "hungarian": "H",
          "hungarian_online": "H-online"}
ORDER = ("greedy", "auction", "spatial_queue", "hungarian", "hungarian_online")
# summary column stem -> (run column, heading in the Markdown table)
METRICS = {
    "completion_time": ("completion_time", "completion time (s)"),
    "distance_per_robot": ("mean_distance", "distance per robot (m)"),
    "idle_time": ("mean_idle_time", "idle time per robot (s)"),
    "messages": ("messages_sent", "messages sent"),
    "sim_time": ("mean_sim_time", "sim time per robot (s)"),
}
SUMMARY_COLUMNS = ("allocator", "label", "robots", "tasks", "runs", "errors", "truncated") + \
    tuple(f"{stem}_{stat}" for stem in METRICS for stat in ("mean", "std"))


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
    """One summary row per (allocator, robots, tasks), in allocator then grid order."""
    groups: dict[tuple[str, int, int], list[Mapping[str, Any]]] = defaultdict(list)
    for row in runs:
        groups[(row["allocator"], int(row["robots"]), int(row["tasks"]))].append(row)
    order = {n: i for i, n in enumerate(allocator_order(k[0] for k in groups))}
    out = []
    for (name, m, n), rows in sorted(groups.items(), key=lambda kv: (order[kv[0][0]],
                                                                      kv[0][1], kv[0][2])):
        ok = [r for r in rows if not r.get("error")]
        entry: dict[str, Any] = {"allocator": name, "label": label(name), "robots": m,
                                 "tasks": n, "runs": len(rows), "errors": len(rows) - len(ok),
                                 "truncated": sum(bool(r["truncated"]) for r in ok)}
        for stem, (col, _) in METRICS.items():
            entry[f"{stem}_mean"], entry[f"{stem}_std"] = _mean_std([float(r[col]) for r in ok])
        out.append(entry)
    return out


def lookup(summary: Iterable[Mapping[str, Any]]) -> dict[tuple[str, int, int], Mapping]:
    """Summary rows by (allocator, robots, tasks)."""
    return {(s["allocator"], s["robots"], s["tasks"]): s for s in summary}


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


def _fmt(mean: float, std: float, digits: int) -> str:
    if math.isnan(mean):
        return "-"
    return f"{mean:.{digits}f} ± {std:.{digits}f}"


def to_markdown(summary: Sequence[Mapping[str, Any]]) -> str:
    """The summary as a Markdown table (mean ± standard deviation over worlds)."""
    heads = ["allocator", "robots", "tasks", "runs"] + [h for s, (_, h) in METRICS.items()
                                                        if s != "sim_time"]
    lines = ["| " + " | ".join(heads) + " |", "|" + "---|" * len(heads)]
    for s in summary:
        runs = f"{s['runs']}"
        if s["errors"] or s["truncated"]:
            runs += f" ({s['errors']} err, {s['truncated']} trunc)"
        cells = [f"{s['label']}", str(s["robots"]), str(s["tasks"]), runs,
                 _fmt(s["completion_time_mean"], s["completion_time_std"], 1),
                 _fmt(s["distance_per_robot_mean"], s["distance_per_robot_std"], 1),
                 _fmt(s["idle_time_mean"], s["idle_time_std"], 1),
                 _fmt(s["messages_mean"], s["messages_std"], 0)]
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"
