"""The report's optimality-gap sections: each kinematic run's completion time against the
optimal makespan (or proven lower bound) of :mod:`baselines.optimal` on the same instance.

Two tables of optima are shipped in ``baselines/data``: ``optimal_thesis.csv``, section 4's
planning model (only inspections take turns at a task, ``hold="inspection"``: a relaxation of
the env's rule), and ``optimal_thesis_hold.csv``, the env's own rule in the ideal mode (a task
has one holder from its claim to the end of its inspection, ``hold="claim"``), whose optimum
is a lower bound on every allocator's kinematic completion time in the ideal mode. Each
section appears only where the grid's runs are those instances (checked against the grid's
``config.json``).
"""

from __future__ import annotations

import csv
import json
import math
from collections.abc import Iterable, Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from .report_tables import (
    Row,
    axis_text,
    group,
    mean,
    number,
    ok_runs,
    sorted_groups,
    table_head,
    varies,
)
from .styles import label

DATA = Path(__file__).resolve().parent / "data"
OPTIMAL_CSV = DATA / "optimal_thesis.csv"
OPTIMAL_HOLD_CSV = DATA / "optimal_thesis_hold.csv"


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


def _hold_of(table: Mapping[tuple, Mapping[str, Any]], meta: Mapping[str, Any]) -> str:
    """The rule of a table of optima: ``"inspection"`` (section 4) or ``"claim"``."""
    rules = {r.get("hold") or "inspection" for r in table.values()}
    rule = str(meta.get("hold") or (rules.pop() if len(rules) == 1 else "mixed"))
    if rule not in ("inspection", "claim"):
        raise ValueError(f"optimal table with rule {rule!r}: expected one of inspection, claim")
    return rule


SECTION4_TEXT = (
    "the solver proved the optimum the gap is exact; elsewhere it is measured against the "
    "proven lower bound, so the true gap is at most that, and at least the gap to the best "
    "schedule the solver found (last column). Mean over worlds; runs that failed are left "
    "out, truncated ones count at `max_time`. The motion and speed are the same in both, but "
    "the planning model lets several robots drive to one task at once (only inspections take "
    "turns), while the ideal mode holds a task for one robot from its claim to its inspection "
    "(the thesis's rule; the distributed mode does not enforce it), so the optimum is a "
    "relaxation for these runs: part of every gap is that rule, not the allocator.")
HOLD_TEXT = (
    "the solver proved the optimum the gap is exact; elsewhere it is measured against the "
    "proven lower bound (the solver's, or the hold bound of `baselines.optimal.bounds`), "
    "so the true gap is at most that, and at least the gap to the best schedule found (last "
    "column). This model is the ideal mode's own rule (a task has one holder from its claim "
    "to the end of its inspection, and a free robot waits where it stands), so every "
    "kinematic run of the ideal mode is one of its schedules and no allocator can finish "
    "below its optimum: the gap is the allocator's alone. Ideal-mode runs only (the "
    "distributed mode does not enforce the rule). Mean over worlds; runs that failed are "
    "left out, truncated ones count at `max_time`.")


def gap_section(runs: Sequence[Row], config: Mapping[str, Any] | None,
                optimal_csv: str | Path = OPTIMAL_CSV) -> list[str]:
    """Per grid point and allocator (and setting), in the kinematic model without failures:
    the mean gap of the completion time to the optimum (where the CSV has it proven) or to
    the proven lower bound, and the grid points solved to optimality on every world run.
    A table of the one-holder rule (``hold="claim"``) is compared with ideal-mode runs
    only."""
    kin = [r for r in ok_runs(runs) if r["motion"] == "kinematic" and r["failures"] == 0]
    if not kin:
        return []
    table, meta = read_optimal(optimal_csv)
    hold = _hold_of(table, meta)
    kin = [r for r in kin if (r["robots"], r["tasks"], r["world_file"]) in table
           and (hold == "inspection" or r["coordination"] == "ideal")]
    if not kin:
        return []
    title = ("## Optimality gap (kinematic model)" if hold == "inspection" else
             "## Optimality gap under the env's one-holder rule (kinematic model, ideal mode)")
    lines = [title, ""]
    why = _planning_model_mismatch(config, meta, {r["robots"] for r in kin})
    shipped = _shipped_hashes(config)
    if not why and not all(shipped.get(r["world_file"], False) for r in kin):
        why.append("world files other than the shipped thesis worlds of the same name")
    if why:
        return lines + ["Not computed: the runs are not the instances of "
                        f"`{Path(optimal_csv).name}` ({'; '.join(why)}).", ""]
    others = [c for c in ("coordination", "radio_loss", "radio_latency", "radio_range")
              if varies(kin, c)]
    heads = ["method", "robots", "tasks", *(c.replace("radio_", "") for c in others), "worlds",
             "completion (s)", "gap (%)", "measured against", "gap to best known (%)"]
    lines += [f"Completion time over the optimal makespan of the planning model "
              f"(`{Path(optimal_csv).name}`: straight lines at {meta.get('speed_m_s')} m/s, "
              f"dwell {meta.get('dwell')} s, default start poses; {meta.get('solver')}). Where "
              + (SECTION4_TEXT if hold == "inspection" else HOLD_TEXT), "",
              *table_head(heads)]
    key = lambda r: (r["allocator"], r["robots"], r["tasks"], *(r[c] for c in others))  # noqa: E731,E501
    below = []
    for k, rows in sorted_groups(group(kin, key)):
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
        cells = [label(k[0]), str(k[1]), str(k[2]), *(axis_text(c, v)
                                                     for c, v in zip(others, k[3:])),
                 str(len(rows)), number(mean([float(r["completion_time"]) for r in rows])),
                 f"{mean(gaps):+.1f}", against, f"{mean(best):+.1f}"]
        lines.append("| " + " | ".join(cells) + " |")
    if below:
        lines += ["", f"**{len(below)} run(s) finished below the proven lower bound**, so their "
                  f"model differs from the planning model: {', '.join(below[:5])}"]
    return lines + ["", *_solved_points(kin, table), "", *_refinements(meta), ""]


def gap_sections(runs: Sequence[Row], config: Mapping[str, Any] | None) -> list[str]:
    """The gap to section 4's optima, then to the one-holder rule's (where shipped)."""
    out = gap_section(runs, config, OPTIMAL_CSV)
    if OPTIMAL_HOLD_CSV.is_file():
        out += gap_section(runs, config, OPTIMAL_HOLD_CSV)
    return out


def _refinements(meta: Mapping[str, Any]) -> list[str]:
    """The CSV's refinements (``mrta optimal --refine``, recorded in the JSON beside it): the
    limits, task tiers and options of each, the rows it was to solve and those it did; then
    its passes of the cheap bounds (``mrta optimal --rebound``)."""
    found = meta.get("refinements") or []
    rebounds = [f"Bounds raised without a solver (`mrta optimal --rebound`, the cheap bounds "
                f"of `baselines.optimal.bounds`): {e['raised']} of {e['rows']} row(s), "
                f"{e['proven']} of them proven by it" for e in meta.get("rebounds") or []]
    if not found:
        return rebounds
    lines = ["Refinements of the CSV (`mrta optimal --refine`), in order:", ""]
    for k, e in enumerate(found, 1):
        tiers = ", ".join(str(t) for t in e["tasks"]) if e.get("tasks") else "all"
        options = [f"linearization {e['linearization']}"] if e.get("linearization") else []
        if e.get("clusters"):
            options.append("cluster bounds on task subsets of size "
                           + ", ".join(str(c) for c in e["clusters"]))
        done = ""
        if "done" in e:
            cut = " (interrupted)" if int(e["done"]) < int(e.get("rows", 0)) else ""
            done = f", {e['done']} done{cut}"
        lines.append(f"{k}. {float(e['time_limit_s']):g} s time limit, work limit "
                     f"{e.get('work_limit') or '-'}, {tiers}-task rows"
                     f"{'; ' + ', '.join(options) if options else ''}: "
                     f"{e.get('rows', '?')} row(s) to solve{done}")
    return lines + (["", *rebounds] if rebounds else [])


def _solved_points(runs: Sequence[Row], table: Mapping[tuple, Mapping[str, Any]]) -> list[str]:
    """The grid points whose every world run was solved to optimality, with the limits."""
    worlds = group(runs, lambda r: (r["robots"], r["tasks"]))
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
