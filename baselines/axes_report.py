"""The report's sections on the scenario axes (:mod:`baselines.axes`): distributed
coordination under radio loss and failures, and physics against kinematic motion; the grid
line naming the axes; the rows filled in with the axes' defaults (:func:`with_axes`).

Each section appears only when the rows allow it: distributed runs; both motion models on the
same worlds. The optimality gap has a section module of its own (:mod:`baselines.gap_report`);
both build their tables with :mod:`baselines.report_tables`, and :mod:`baselines.report`
puts them together.
"""

from __future__ import annotations

import json
import math
from collections import defaultdict
from collections.abc import Iterable, Mapping, Sequence
from pathlib import Path
from typing import Any

from .report_tables import (
    Row,
    axis_text,
    group,
    mean,
    number,
    ok_runs,
    sd,
    sorted_groups,
    table_head,
    varies,
)
from .results import LEGACY_DEFAULTS
from .stats import mean_interval, world_of
from .styles import allocator_order, label
from .summary import SETTING_COLUMNS


def read_config(out: str | Path) -> dict[str, Any] | None:
    """The ``config.json`` of an output folder (None when absent or unreadable)."""
    try:
        return json.loads((Path(out) / "config.json").read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return None


def with_axes(runs: Iterable[Row]) -> list[Row]:
    """The rows with the columns that older rows (or hand-made ones) lack filled in as
    :func:`baselines.results.upgrade_row` does: the axes at their defaults, NaN metrics."""
    return [r if all(c in r for c in LEGACY_DEFAULTS) else {**LEGACY_DEFAULTS, **r}
            for r in runs]


# ------------------------------------------------------------------ distributed coordination
def _ideal_index(runs: Sequence[Row]) -> dict[tuple, float]:
    """Completion times of the ideal runs at loss 0, by allocator, grid point, world, motion,
    failures, latency and range."""
    return {(r["allocator"], r["robots"], *world_of(r), r["motion"], r["failures"],
             r["radio_latency"], r["radio_range"]): float(r["completion_time"])
            for r in ok_runs(runs) if r["coordination"] == "ideal" and r["radio_loss"] == 0}


def _vs_ideal(r: Row, ideal: Mapping[tuple, float]) -> float:
    """Per cent more completion time than the same world's ideal run at loss 0 (same
    latency and range where run, else the defaults); NaN without one."""
    base = (r["allocator"], r["robots"], *world_of(r), r["motion"], r["failures"])
    ref = ideal.get((*base, r["radio_latency"], r["radio_range"]),
                    ideal.get((*base, 0.0, math.inf)))
    if ref is None or not ref > 0:
        return math.nan
    return 100.0 * (float(r["completion_time"]) - ref) / ref


def distributed_section(runs: Sequence[Row]) -> list[str]:
    """Per allocator and radio loss (and failures, motion, latency, range where they vary):
    completion time, completion share, truncations, conflicts, wasted travel, lost
    messages, and the completion time against the ideal mode at loss 0."""
    dist = [r for r in runs if r["coordination"] == "distributed"]
    if not dist:
        return []
    extra = [c for c in ("motion", "failures", "radio_latency", "radio_range")
             if varies(dist, c)]
    ideal = _ideal_index(runs)
    heads = ["method", *(c.replace("radio_", "") for c in extra), "loss", "runs",
             "completion time (s)", "complete", "stranded", "truncated", "conflicts",
             "wasted travel (m)", "messages lost", "vs ideal at loss 0"]
    lines = ["## Distributed coordination", "",
             "Each robot runs its own allocator on its own belief, built from the radio "
             "messages it received. Means over all grid points and worlds of each row; "
             "completion time ± s.d. over runs (truncated runs count at `max_time`); "
             "`complete`: share of the runs that completed every task, among those not left "
             "with stranded tasks (tasks that failures made impossible: more inspections "
             "needed than robots left that have not inspected them), which `stranded` counts; "
             "`vs ideal`: mean per-world difference of the completion time to the ideal mode "
             "at loss 0 on the same world (same team, motion and failures).", "",
             "| " + " | ".join(heads) + " |", "|" + "---|" * len(heads)]
    key = lambda r: (r["allocator"], *(r[c] for c in extra), r["radio_loss"])  # noqa: E731
    for k, rows in sorted_groups(group(dist, key)):
        ok = ok_runs(rows)
        ct = [float(r["completion_time"]) for r in ok]
        stranded = [r for r in ok if float(r.get("tasks_stranded", 0)) > 0]
        feasible = [r for r in ok if r not in stranded]
        done = sum(bool(r["all_tasks_complete"]) for r in feasible)
        share = f"{done / len(feasible):.0%}" if feasible else "-"
        rel = [v for v in (_vs_ideal(r, ideal) for r in ok) if not math.isnan(v)]
        errs = len(rows) - len(ok)
        cells = [label(k[0]), *(axis_text(c, v) for c, v in zip(extra, k[1:-1])),
                 f"{k[-1]:g}", f"{len(rows)}" + (f" ({errs} err)" if errs else ""),
                 f"{number(mean(ct))} ± {number(sd(ct))}", share, str(len(stranded)),
                 str(sum(bool(r["truncated"]) for r in ok)),
                 number(mean([float(r["conflicts"]) for r in ok])),
                 number(mean([float(r["wasted_travel"]) for r in ok])),
                 number(mean([float(r["messages_lost"]) for r in ok]), 0),
                 f"{mean(rel):+.1f}% (n={len(rel)})" if rel else "-"]
        lines.append("| " + " | ".join(cells) + " |")
    if not ideal:
        lines += ["", "The grid has no ideal runs at loss 0 to compare with (add "
                  "`--coordination ideal,distributed`)."]
    return lines + [""]


# ------------------------------------------------------------------ physics vs kinematic
def _signed_interval(values: Sequence[float]) -> str:
    """``"+4.2 [+1.0, +7.9]"``: the mean with its 95% interval (the mean alone below 5)."""
    iv = mean_interval(values)
    if not iv.has_bounds:
        return f"{iv.estimate:+.1f}"
    return f"{iv.estimate:+.1f} [{iv.low:+.1f}, {iv.high:+.1f}]"


def motion_section(runs: Sequence[Row]) -> list[str]:
    """Per grid point and allocator (and setting, where the other axes vary): the mean of the
    per-world differences of the completion time, physics minus kinematic, in s and %."""
    ok = ok_runs(runs)
    if {r["motion"] for r in ok} != {"physics", "kinematic"}:
        return []
    others = [c for c in ("coordination", "radio_loss", "radio_latency", "radio_range",
                          "failures") if varies(ok, c)]
    by_motion: dict[str, dict[tuple, float]] = {"physics": {}, "kinematic": {}}
    for r in ok:
        k = (r["allocator"], r["robots"], r["tasks"], *(r[c] for c in others), world_of(r))
        by_motion[r["motion"]][k] = float(r["completion_time"])
    pairs: dict[tuple, list[tuple[float, float]]] = defaultdict(list)
    for k, kin in by_motion["kinematic"].items():
        if k in by_motion["physics"] and kin > 0:
            pairs[k[:-1]].append((by_motion["physics"][k], kin))
    if not pairs:
        return []
    heads = ["method", "robots", "tasks", *(c.replace("radio_", "") for c in others),
             "worlds", "kinematic (s)", "physics (s)", "physics adds (s)", "physics adds (%)"]
    lines = ["## Physics against kinematic motion", "",
             "The same worlds, seeds and allocators in both motion models; per grid point the "
             "mean over worlds of the difference physics - kinematic of the completion time "
             "[95% interval over worlds: percentile bootstrap, none below 5 worlds], in s and "
             "in % of the kinematic time: what the pymunk bodies, sensors, obstacle avoidance "
             "and collisions add to the planning model.", "", *table_head(heads)]
    totals: dict[str, list[float]] = defaultdict(list)
    for k, ps in sorted_groups(pairs):
        diff = [p - q for p, q in ps]
        pct = [100 * (p - q) / q for p, q in ps]
        totals[k[0]] += pct
        cells = [label(k[0]), str(k[1]), str(k[2]), *(axis_text(c, v)
                                                     for c, v in zip(others, k[3:])),
                 str(len(ps)), number(mean([q for _, q in ps])), number(mean([p for p, _ in ps])),
                 _signed_interval(diff), f"{mean(pct):+.1f}%"]
        lines.append("| " + " | ".join(cells) + " |")
    lines += ["", "Over all points: " + "; ".join(
        f"{label(a)} {mean(v):+.1f}% ({len(v)} worlds)"
        for a, v in ((a, totals[a]) for a in allocator_order(totals))) + ".", ""]
    return lines


def axes_line(runs: Sequence[Row]) -> str:
    """``"; motion kinematic; coordination distributed; radio loss 0, 0.2"``: the axes
    whose values are not only the defaults, for the report's grid line."""
    parts = []
    for col in SETTING_COLUMNS:
        values = sorted({r.get(col, LEGACY_DEFAULTS[col]) for r in runs})
        if values != [LEGACY_DEFAULTS[col]]:
            shown = ", ".join(axis_text(col, v) for v in values)
            parts.append(f"; {col.replace('_', ' ')} {shown}")
    failing = [r for r in runs if r.get("failures")]
    if failing:
        parts.append(f" (robots 1..k fail at {float(failing[0]['failure_time']):g} s)")
    return "".join(parts)
