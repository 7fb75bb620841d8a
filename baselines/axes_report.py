"""The report's sections on the scenario axes (:mod:`baselines.axes`): distributed
coordination under radio loss and failures, physics against kinematic motion, and the gap to
the optimal makespans of :mod:`baselines.optimal`.

Each section appears only when the rows allow it: distributed runs; both motion models on the
same worlds; kinematic runs on the instances of ``baselines/data/optimal_thesis.csv`` (the
shipped thesis worlds, default start poses, dwell 0, the planning model's speed, no
failures), checked against the grid's ``config.json``.
"""

from __future__ import annotations

import csv
import json
import math
from collections import defaultdict
from collections.abc import Callable, Hashable, Iterable, Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from .summary import allocator_order, label

OPTIMAL_CSV = Path(__file__).resolve().parent / "data" / "optimal_thesis.csv"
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


# ------------------------------------------------------------------ optimality gap
def read_optimal(path: str | Path = OPTIMAL_CSV) -> tuple[dict[tuple, dict[str, Any]],
                                                          dict[str, Any]]:
    """The optimal makespans' rows by (robots, tasks, world file) and the JSON beside them
    (speed, dwell, limits)."""
    path = Path(path)
    with path.open(newline="", encoding="utf-8") as fh:
        rows = {(int(r["robots"]), int(r["tasks"]), r["world_file"]): r
                for r in csv.DictReader(fh)}
    meta = json.loads(path.with_suffix(".json").read_text(encoding="utf-8"))
    return rows, meta


def _planning_model_mismatch(config: Mapping[str, Any] | None, meta: Mapping[str, Any],
                             robots: Iterable[int]) -> list[str]:
    """Why the grid's runs are not the optimal CSV's instances (empty when they are): dwell,
    speed, start poses, arrivals, turning, worlds."""
    if config is None:
        return ["the grid's config.json is missing, so its env config cannot be checked"]
    env = config.get("env_config") or {}
    why = []
    dwell = float(env.get("inspection", {}).get("dwell_time", math.nan))
    if dwell != float(meta.get("dwell", 0.0)):
        why.append(f"inspection dwell {dwell:g} s, the optimum's {meta.get('dwell', 0.0)} s")
    kin = env.get("kinematic", {})
    speed = kin.get("speed") or env.get("robot", {}).get("max_wheel_speed")
    if speed is None or float(speed) != float(meta.get("speed_m_s", math.nan)):
        why.append(f"kinematic speed {speed} m/s, the optimum's {meta.get('speed_m_s')} m/s")
    if kin.get("turn_in_place"):
        why.append("the robots turn in place (kinematic.turn_in_place)")
    if env.get("start_poses") is not None:
        why.append("start poses other than the default deployment")
    if env.get("arrivals", {}).get("mode", "static") != "static":
        why.append(f"arrivals {env['arrivals']['mode']!r}, the optimum's all at t = 0")
    why += _deployment_mismatch(env, robots)
    return why


def _deployment_mismatch(env: Mapping[str, Any], robots: Iterable[int]) -> list[str]:
    """The default deployment of the grid's arena and robot against the optimum's (the
    defaults' arena and robot)."""
    from mrta_env.config import ArenaConfig, EnvConfig, RobotConfig
    from mrta_env.sim.deployment import default_poses

    try:
        cfg = EnvConfig.from_dict({"arena": env.get("arena", {}), "robot": env.get("robot", {}),
                                   "tasks": [{"x": 0.0, "y": 0.0, "inspections": 1}]})
    except (ValueError, TypeError) as exc:
        return [f"the grid's arena and robot config cannot be read back ({exc})"]
    for m in sorted(set(robots)):
        here = np.asarray(default_poses(m, cfg.arena, cfg.robot), dtype=float)[:, :2]
        there = np.asarray(default_poses(m, ArenaConfig(), RobotConfig()), dtype=float)[:, :2]
        if here.shape != there.shape or not np.allclose(here, there):
            return [f"the default deployment of {m} robots differs (another arena or robot)"]
    return []


def _shipped_hashes(config: Mapping[str, Any] | None) -> dict[str, bool]:
    """Per world file of the grid: whether it is the shipped thesis world of that name."""
    from mrta_env.worlds import SHIPPED_DIR

    from .grid import file_hash

    out = {}
    for w in (config or {}).get("worlds", []):
        shipped = SHIPPED_DIR / str(w.get("file"))
        out[str(w.get("file"))] = shipped.is_file() and file_hash(shipped) == w.get("sha1_10")
    return out


def gap_section(runs: Sequence[Row], config: Mapping[str, Any] | None,
                optimal_csv: str | Path = OPTIMAL_CSV) -> list[str]:
    """Per grid point and allocator (and setting), in the kinematic model without failures:
    the mean gap of the completion time to the optimum (where the CSV has it proven) or to
    the proven lower bound, and the grid points solved to optimality on every world run."""
    kin = [r for r in _ok(runs) if r["motion"] == "kinematic" and r["failures"] == 0]
    if not kin:
        return []
    table, meta = read_optimal(optimal_csv)
    kin = [r for r in kin if (r["robots"], r["tasks"], r["world_file"]) in table]
    if not kin:
        return []
    lines = ["## Optimality gap (kinematic model)", ""]
    why = _planning_model_mismatch(config, meta, {r["robots"] for r in kin})
    shipped = _shipped_hashes(config)
    if not why and not all(shipped.get(r["world_file"], False) for r in kin):
        why.append("world files other than the shipped thesis worlds of the same name")
    if why:
        return lines + ["Not computed: the runs are not the instances of "
                        f"`{Path(optimal_csv).name}` ({'; '.join(why)}).", ""]
    others = [c for c in ("coordination", "radio_loss", "radio_latency", "radio_range")
              if _varies(kin, c)]
    heads = ["method", "robots", "tasks", *(c.replace("radio_", "") for c in others), "worlds",
             "completion (s)", "gap (%)", "measured against", "gap to best known (%)"]
    lines += [f"Completion time over the optimal makespan of the planning model "
              f"(`{Path(optimal_csv).name}`: straight lines at {meta.get('speed_m_s')} m/s, "
              f"dwell {meta.get('dwell')} s, default start poses; {meta.get('solver')}). Where "
              "the solver proved the optimum the gap is exact; elsewhere it is measured "
              "against the proven lower bound, so the true gap is at most that, and at least "
              "the gap to the best schedule the solver found (last column). Mean over worlds; "
              "runs that failed are left out, truncated ones count at `max_time`. The motion "
              "and speed are the same in both, but the planning model lets several robots "
              "drive to one task at once (only inspections take turns), while the ideal mode "
              "holds a task for one robot from its claim to its inspection (the thesis's "
              "rule; the distributed mode does not enforce it), so the optimum is a "
              "relaxation for these runs: part of every gap is that rule, not the "
              "allocator.", "",
              "| " + " | ".join(heads) + " |", "|" + "---|" * len(heads)]
    key = lambda r: (r["allocator"], r["robots"], r["tasks"], *(r[c] for c in others))  # noqa: E731,E501
    below = []
    for k, rows in _sorted_groups(_group(kin, key)):
        gaps, best, proven = [], [], 0
        for r in rows:
            ref = table[(r["robots"], r["tasks"], r["world_file"])]
            ct = float(r["completion_time"])
            opt = ref["status"] == "optimal"
            proven += opt
            bound = float(ref["makespan_s"] if opt else ref["lower_bound_s"])
            gaps.append(100 * (ct - bound) / bound)
            best.append(100 * (ct - float(ref["makespan_s"])) / float(ref["makespan_s"]))
            if ct < float(ref["lower_bound_s"]) * (1 - 1e-6):
                below.append(r["key"])
        against = ("optimum" if proven == len(rows) else "lower bound" if not proven
                   else f"optimum on {proven}, lower bound on {len(rows) - proven}")
        cells = [label(k[0]), str(k[1]), str(k[2]), *(_axis_text(c, v)
                                                     for c, v in zip(others, k[3:])),
                 str(len(rows)), _f(_mean([float(r["completion_time"]) for r in rows])),
                 f"{_mean(gaps):+.1f}", against, f"{_mean(best):+.1f}"]
        lines.append("| " + " | ".join(cells) + " |")
    if below:
        lines += ["", f"**{len(below)} run(s) finished below the proven lower bound**, so their "
                  f"model differs from the planning model: {', '.join(below[:5])}"]
    return lines + ["", *_solved_points(kin, table), ""]


def _solved_points(runs: Sequence[Row], table: Mapping[tuple, Mapping[str, Any]]) -> list[str]:
    """The grid points whose every world run was solved to optimality, with the limits."""
    worlds = _group(runs, lambda r: (r["robots"], r["tasks"]))
    solved, open_ = [], []
    for (m, n), rows in sorted(worlds.items()):
        files = sorted({r["world_file"] for r in rows})
        refs = [table[(m, n, f)] for f in files]
        in_csv = [r for (mm, nn, _), r in table.items() if (mm, nn) == (m, n)]
        csv_opt = sum(r["status"] == "optimal" for r in in_csv)
        limits = sorted({(float(r["time_limit_s"]), r.get("work_limit") or "-") for r in refs})
        limit = ", ".join(f"{t:g} s time limit, work limit {w}" for t, w in limits)
        text = (f"{m} robots x {n} tasks: {len(files)} world(s) run, the CSV proves "
                f"{csv_opt} of its {len(in_csv)} optimal ({refs[0]['solver']}, {limit})")
        (solved if all(r["status"] == "optimal" for r in refs) else open_).append(text)
    lines = ["Grid points solved to optimality on every world run:", ""]
    lines += [f"- {t}" for t in solved] or ["- none"]
    if open_:
        lines += ["", "Grid points with some world only bounded:", "", *(f"- {t}" for t in open_)]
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
    return [*distributed_section(runs), *motion_section(runs), *gap_section(runs, config)]
