"""The report's sections on the scenario axes (:mod:`baselines.axes`): distributed
coordination under radio loss and failures, physics against kinematic motion, and the gap to
the optimal makespans of :mod:`baselines.optimal`.

Each section appears only when the rows allow it: distributed runs; both motion models on the
same worlds; kinematic runs on the instances of ``baselines/data/optimal_thesis.csv`` (the
shipped thesis worlds, default start poses, dwell 0, the planning model's speed, no
failures), checked against the grid's ``config.json``.
"""

from __future__ import annotations

import json
import math
from collections import defaultdict
from collections.abc import Callable, Hashable, Iterable, Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from .styles import allocator_order, label

Row = Mapping[str, Any]


def read_config(out: str | Path) -> dict[str, Any] | None:
    """The ``config.json`` of an output folder (None when absent or unreadable)."""
    try:
        return json.loads((Path(out) / "config.json").read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return None


def with_axes(runs: Iterable[Row]) -> list[Row]:
    """The rows with the columns that older rows (or hand-made ones) lack filled in as
    :func:`baselines.results.upgrade_row` does: the axes at their defaults, NaN metrics."""
    from .results import LEGACY_DEFAULTS

    return [r if all(c in r for c in LEGACY_DEFAULTS) else {**LEGACY_DEFAULTS, **r}
            for r in runs]


def _ok(runs: Iterable[Row]) -> list[Row]:
    return [r for r in runs if not r.get("error")]


def _world(r: Row) -> tuple[int, str]:
    return int(r["tasks"]), str(r.get("world_file") or r["world"])


def _mean(values: Sequence[float]) -> float:
    return float(np.mean(values)) if len(values) else math.nan


def _sd(values: Sequence[float]) -> float:
    return float(np.std(values, ddof=1)) if len(values) > 1 else (0.0 if values else math.nan)


def _f(value: float, digits: int = 1, unit: str = "") -> str:
    return "-" if value is None or math.isnan(value) else f"{value:.{digits}f}{unit}"


def _varies(rows: Sequence[Row], col: str) -> bool:
    return len({r[col] for r in rows}) > 1


def _axis_text(col: str, value: Any) -> str:
    if col == "radio_range":
        return "unlimited" if value == math.inf else f"{value:g} m"
    if col == "radio_latency":
        return f"{value:g} s"
    return f"{value:g}" if isinstance(value, float) else str(value)


def _group(rows: Iterable[Row], key: Callable[[Row], Hashable]) -> dict[Any, list[Row]]:
    out: dict[Any, list[Row]] = defaultdict(list)
    for r in rows:
        out[key(r)].append(r)
    return out


def _sorted_groups(groups: Mapping[tuple, list[Row]]) -> list[tuple[tuple, list[Row]]]:
    """Groups keyed ``(allocator, ...)`` in legend order, then by the rest of the key."""
    order = {a: i for i, a in enumerate(allocator_order(k[0] for k in groups))}
    return sorted(groups.items(), key=lambda kv: (order[kv[0][0]], kv[0][1:]))


# ------------------------------------------------------------------ distributed coordination
def _ideal_index(runs: Sequence[Row]) -> dict[tuple, float]:
    """Completion times of the ideal runs at loss 0, by allocator, grid point, world, motion,
    failures, latency and range."""
    return {(r["allocator"], r["robots"], *_world(r), r["motion"], r["failures"],
             r["radio_latency"], r["radio_range"]): float(r["completion_time"])
            for r in _ok(runs) if r["coordination"] == "ideal" and r["radio_loss"] == 0}


def _vs_ideal(r: Row, ideal: Mapping[tuple, float]) -> float:
    """Per cent more completion time than the same world's ideal run at loss 0 (same
    latency and range where run, else the defaults); NaN without one."""
    base = (r["allocator"], r["robots"], *_world(r), r["motion"], r["failures"])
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
             if _varies(dist, c)]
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
    for k, rows in _sorted_groups(_group(dist, key)):
        ok = _ok(rows)
        ct = [float(r["completion_time"]) for r in ok]
        stranded = [r for r in ok if float(r.get("tasks_stranded", 0)) > 0]
        feasible = [r for r in ok if r not in stranded]
        done = sum(bool(r["all_tasks_complete"]) for r in feasible)
        share = f"{done / len(feasible):.0%}" if feasible else "-"
        rel = [v for v in (_vs_ideal(r, ideal) for r in ok) if not math.isnan(v)]
        errs = len(rows) - len(ok)
        cells = [label(k[0]), *(_axis_text(c, v) for c, v in zip(extra, k[1:-1])),
                 f"{k[-1]:g}", f"{len(rows)}" + (f" ({errs} err)" if errs else ""),
                 f"{_f(_mean(ct))} ± {_f(_sd(ct))}", share, str(len(stranded)),
                 str(sum(bool(r["truncated"]) for r in ok)),
                 _f(_mean([float(r["conflicts"]) for r in ok])),
                 _f(_mean([float(r["wasted_travel"]) for r in ok])),
                 _f(_mean([float(r["messages_lost"]) for r in ok]), 0),
                 f"{_mean(rel):+.1f}% (n={len(rel)})" if rel else "-"]
        lines.append("| " + " | ".join(cells) + " |")
    if not ideal:
        lines += ["", "The grid has no ideal runs at loss 0 to compare with (add "
                  "`--coordination ideal,distributed`)."]
    return lines + [""]


# ------------------------------------------------------------------ physics vs kinematic
def motion_section(runs: Sequence[Row]) -> list[str]:
    """Per grid point and allocator (and setting, where the other axes vary): the mean of the
    per-world differences of the completion time, physics minus kinematic, in s and %."""
    ok = _ok(runs)
    if {r["motion"] for r in ok} != {"physics", "kinematic"}:
        return []
    others = [c for c in ("coordination", "radio_loss", "radio_latency", "radio_range",
                          "failures") if _varies(ok, c)]
    by_motion: dict[str, dict[tuple, float]] = {"physics": {}, "kinematic": {}}
    for r in ok:
        k = (r["allocator"], r["robots"], r["tasks"], *(r[c] for c in others), _world(r))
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
             "(± s.d. over worlds), in s and in % of the kinematic time: what the pymunk "
             "bodies, sensors, obstacle avoidance and collisions add to the planning model.",
             "", "| " + " | ".join(heads) + " |", "|" + "---|" * len(heads)]
    totals: dict[str, list[float]] = defaultdict(list)
    for k, ps in _sorted_groups(pairs):
        diff = [p - q for p, q in ps]
        pct = [100 * (p - q) / q for p, q in ps]
        totals[k[0]] += pct
        cells = [label(k[0]), str(k[1]), str(k[2]), *(_axis_text(c, v)
                                                     for c, v in zip(others, k[3:])),
                 str(len(ps)), _f(_mean([q for _, q in ps])), _f(_mean([p for p, _ in ps])),
                 f"{_mean(diff):+.1f} ± {_f(_sd(diff))}", f"{_mean(pct):+.1f}%"]
        lines.append("| " + " | ".join(cells) + " |")
    lines += ["", "Over all points: " + "; ".join(
        f"{label(a)} {_mean(v):+.1f}% ({len(v)} worlds)"
        for a, v in ((a, totals[a]) for a in allocator_order(totals))) + ".", ""]
    return lines


def axes_line(runs: Sequence[Row]) -> str:
    """``"; motion kinematic; coordination distributed; radio loss 0, 0.2"``: the axes
    whose values are not only the defaults, for the report's grid line."""
    from .results import LEGACY_DEFAULTS
    from .summary import SETTING_COLUMNS

    parts = []
    for col in SETTING_COLUMNS:
        values = sorted({r.get(col, LEGACY_DEFAULTS[col]) for r in runs})
        if values != [LEGACY_DEFAULTS[col]]:
            shown = ", ".join(_axis_text(col, v) for v in values)
            parts.append(f"; {col.replace('_', ' ')} {shown}")
    failing = [r for r in runs if r.get("failures")]
    if failing:
        parts.append(f" (robots 1..k fail at {float(failing[0]['failure_time']):g} s)")
    return "".join(parts)


def axes_sections(runs: Sequence[Row], config: Mapping[str, Any] | None = None) -> list[str]:
    """The three sections, each where the rows allow it (Markdown lines)."""
    runs = with_axes(runs)
    from .gap_report import gap_sections

    return [*distributed_section(runs), *motion_section(runs), *gap_sections(runs, config)]
