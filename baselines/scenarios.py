"""The scenario suite's evaluation (issue 34): every allocator, priority-aware and
priority-blind, on the shipped worlds of each scenario kind, with the kind's objective.

A **kind** is one entry of the registry :data:`KINDS` (:class:`ScenarioKind`): a folder of
shipped worlds (:func:`mrta_env.worlds.scenario_dir`), the objective it is run with
(:data:`mrta_env.worlds.SCENARIOS`), the metric it is judged by and the scenario features its
worlds use (an allocator that does not handle them is refused; ``mrta evaluate --scenario``
skips it, :func:`unsupported`). Adding a kind is one entry of :data:`KINDS` (beside its
shipped worlds). A kind's worlds run with its team (:func:`mrta_env.worlds.scenario_team`:
mixed speeds and sensor types for ``heterogeneous``, the Corobots otherwise) and its settings
beyond the task file (:data:`mrta_env.worlds.SCENARIO_SETTINGS`: hidden tasks for
``discovery``). Each allocator
that declares it handles the kind's features runs twice: as it is (``priority_aware``: the
objective's cost and the deadline filter of :meth:`policies.SnapshotAllocator._scenario`)
and as the thesis's priority-blind version (``NAME[priority_aware=False]``), or only as it is
for a kind whose :attr:`ScenarioKind.variants` say so (``heterogeneous``, ``discovery``: with
the makespan and no deadlines the blind version would run the same episodes); an allocator
that does not handle them is recorded as refused, with the refusal's message
(:class:`policies.UnsupportedScenarioError`).

One row per run (:data:`COLUMNS`): the kind, allocator, variant, robots, tasks, world, motion,
how the episode ended and the objectives' measures. :func:`report` writes the Markdown
section per kind (each allocator's mean metric, aware and blind, and the change) and
:func:`figure` one PNG, both with the shared code of :mod:`baselines.report_scenarios` (which
also draws the scenario sections of ``mrta evaluate --scenario``). ``mrta scenarios`` runs it
(serially, in this process: episodes of the kinematic model take tens of milliseconds).
"""

from __future__ import annotations

import csv
import math
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from mrta_env.worlds import (
    SCENARIO_SETTINGS,
    SCENARIOS,
    find_worlds,
    scenario_dir,
    scenario_team,
)

from .report_scenarios import draw_bars, group_means

__all__ = ["ALLOCATORS", "COLUMNS", "KINDS", "METRIC", "SCENARIO_CSV", "VARIANTS", "ScenarioKind",
           "check_suite", "figure", "read_rows", "report", "run_suite", "unsupported",
           "write_rows"]


@dataclass(frozen=True)
class ScenarioKind:
    """A kind of scenario world: ``name`` (its folder, :func:`mrta_env.worlds.scenario_dir`,
    and its objective, :data:`mrta_env.worlds.SCENARIOS`), ``metric`` (the row column it is
    judged by, lower is better) in ``unit``, the scenario ``features`` its worlds use
    (:data:`mrta_env.sim.scenario.FEATURES`: an allocator must handle them all), a
    one-line ``summary`` for the reports and the ``variants`` it runs (of :data:`VARIANTS`)."""

    name: str
    metric: str
    unit: str
    features: frozenset[str]
    summary: str
    variants: tuple[str, ...] = ("aware", "blind")

    @property
    def objective(self) -> str:
        """The objective the kind's worlds are run with."""
        return SCENARIOS[self.name]


# the registry of scenario kinds: adding a kind is one entry
KINDS: dict[str, ScenarioKind] = {k.name: k for k in (
    ScenarioKind("priorities", "weighted_completion_time", "s", frozenset({"priorities"}),
                 "The thesis's worlds with task priorities 1, 2 or 4, run with objective "
                 "weighted_completion: the sum over tasks of priority x completion time."),
    ScenarioKind("deadlines", "missed_weighted", "priority units",
                 frozenset({"priorities", "deadlines"}),
                 "The thesis's worlds with priorities and absolute deadlines (a task leaves "
                 "the board at its deadline), run with objective missed_weighted: the "
                 "priority of the tasks missed."),
    ScenarioKind("heterogeneous", "completion_time", "s", frozenset({"sensors", "speeds"}),
                 "The thesis's worlds with a required sensor type and confidence per task, "
                 "run with a team of mixed speeds and sensors (scenario_team) and objective "
                 "makespan.", variants=("aware",)),
    ScenarioKind("discovery", "completion_time", "s", frozenset({"discovery"}),
                 "The thesis's worlds with every task hidden until a robot comes within its "
                 "detection radius (free robots explore), run with objective makespan.",
                 variants=("aware",)),
)}
# the metric each kind is judged by (lower is better), with its unit
METRIC: dict[str, tuple[str, str]] = {k: (v.metric, v.unit) for k, v in KINDS.items()}
COLUMNS = ("scenario", "allocator", "variant", "robots", "tasks", "world", "motion", "seed",
           "end_reason", "completion_time", "weighted_completion_time", "tasks_missed",
           "missed_weighted", "weighted_lateness", "tasks_completed", "error",
           "mean_time_to_discover", "max_time_to_discover", "coverage")
ALLOCATORS = ("greedy", "auction", "hungarian", "hungarian_online", "spatial_queue", "random",
              "lookahead", "learned")
SCENARIO_CSV = "scenario_runs.csv"  # the rows' file of mrta scenarios and evaluate --scenario
VARIANTS = ("aware", "blind")  # as named; NAME[priority_aware=False]
_NUMBERS = frozenset(COLUMNS[9:15] + COLUMNS[16:]) | {"robots", "tasks", "seed"}


def unsupported(kind: str, allocators: Iterable[str]) -> list[str]:
    """The ``allocators`` (names, variants allowed) that do not handle every feature of
    ``kind``'s worlds (:attr:`policies.spec.AllocatorSpec.handles`), in the order given; a
    name the registry does not know counts as handling them (its runs say what happens)."""
    import policies

    need = KINDS[kind].features
    out = []
    for name in allocators:
        try:
            handles = policies.spec(policies.check_name(name)[0]).handles
        except (TypeError, ValueError):
            continue
        if not need <= handles:
            out.append(name)
    return out


def _one(name: str, variant: str, kind: str, world: Path, robots: int, motion: str,
         seed: int, max_time: float) -> dict[str, Any]:
    """One episode's row (``variant``: ``aware`` or ``blind``)."""
    import policies

    full = name if variant == "aware" else f"{name}[priority_aware=False]"
    row: dict[str, Any] = {"scenario": kind, "allocator": name, "variant": variant,
                           "robots": robots, "world": world.stem, "motion": motion,
                           "seed": seed, "error": ""}
    try:
        alloc = policies.make_allocator(full)
        team = scenario_team(kind, robots)
        env = policies.make_env(alloc, num_robots=robots, task_file=str(world), motion=motion,
                                objective=KINDS[kind].objective, max_time=max_time,
                                **({} if team is None else {"team": team}),
                                **SCENARIO_SETTINGS.get(kind, {}))
        row["tasks"] = env.max_tasks
        m = policies.rollout(env, alloc, seed=seed)
    except policies.UnsupportedScenarioError as exc:
        row["end_reason"] = "refused"
        row["error"] = str(exc).splitlines()[0]
        return row
    row.update({k: m[k] for k in COLUMNS if k in m and k not in row})
    return row


def check_suite(kinds: Sequence[str], robots: Sequence[int], tiers: Sequence[int],
                worlds: int, flag: str = "--kinds") -> None:
    """Refuse, before any run, a suite the shipped worlds cannot give (``ValueError`` naming
    the flag: ``flag`` for the kinds, ``--tasks``, ``--worlds``) or a team too large to build
    (``--robots``: the tables of robot pairs would pass
    :data:`~mrta_env.config.limits.MAX_STATE_BYTES`)."""
    from types import SimpleNamespace

    from mrta_env.config.limits import check_state_size

    for kind in kinds:
        if kind not in KINDS:
            raise ValueError(f"{flag}: unknown scenario {kind!r}; the suite's kinds: "
                             f"{', '.join(KINDS)}")
        found = find_worlds(scenario_dir(kind))
        missing = [t for t in tiers if not found.get(t)]
        if missing:
            shipped = sorted(found)
            raise ValueError(f"--tasks: no shipped {kind} worlds with "
                             f"{', '.join(map(str, missing))} tasks (shipped tiers: "
                             f"{', '.join(map(str, shipped))})")
        fewest = min(len(found[t]) for t in tiers)
        if worlds > fewest:
            raise ValueError(f"--worlds: the {kind} suite ships {fewest} worlds per tier, "
                             f"not {worlds}")
    for m in robots:
        try:
            check_state_size(SimpleNamespace(num_robots=m, coordination="ideal"), max(tiers))
        except ValueError as exc:
            raise ValueError(f"--robots: {exc}") from None


def run_suite(kinds: Sequence[str], robots: Sequence[int], tiers: Sequence[int],
              worlds: int, motion: str = "kinematic", allocators: Iterable[str] = ALLOCATORS,
              seed: int = 0, max_time: float = 1800.0, progress: bool = False,
              variants: Sequence[str] = VARIANTS) -> list[dict[str, Any]]:
    """Run the suite; one row per (kind, allocator, variant, robots, world). An allocator
    refused on a kind is run (and recorded) once per kind, not per world. ``variants``: a
    subset of :data:`VARIANTS` (``("aware",)``: each allocator only as named), of which each
    kind runs those it has (:attr:`ScenarioKind.variants`)."""
    rows: list[dict[str, Any]] = []
    allocators = tuple(allocators)
    for kind in kinds:
        if kind not in KINDS:
            raise ValueError(f"unknown scenario {kind!r}; the suite's kinds: "
                             f"{', '.join(KINDS)}")
        files = [p for tier in find_worlds(scenario_dir(kind), tiers).values()
                 for p in tier[:worlds]]
        for name in allocators:
            for variant in [v for v in variants if v in KINDS[kind].variants]:
                refused = False
                for m in robots:
                    for path in files:
                        row = _one(name, variant, kind, path, m, motion, seed, max_time)
                        rows.append(row)
                        refused = row["end_reason"] == "refused"
                        if refused:
                            break
                    if refused:
                        break
                if refused:
                    break
                if progress:
                    print(f"{kind} {name} {variant}: done", flush=True)
    return rows


def write_rows(rows: Sequence[dict[str, Any]], path: Path) -> None:
    """The rows as CSV (:data:`COLUMNS`)."""
    with open(path, "w", newline="", encoding="utf-8") as fh:
        writer = csv.DictWriter(fh, fieldnames=COLUMNS, extrasaction="ignore")
        writer.writeheader()
        writer.writerows(rows)


def read_rows(path: Path) -> list[dict[str, Any]]:
    """Rows written by :func:`write_rows`, numbers parsed (empty cells: NaN)."""
    with open(path, newline="", encoding="utf-8") as fh:
        rows = list(csv.DictReader(fh))
    for r in rows:
        for k in _NUMBERS & set(r):
            r[k] = float(r[k]) if r[k] not in ("", None) else math.nan
    return rows


def report(rows: Sequence[dict[str, Any]]) -> str:
    """The Markdown report: one section per kind, each allocator's mean metric (aware,
    blind, change), how its episodes ended, and the refusals."""
    lines = ["# The scenario suite", ""]
    for kind in dict.fromkeys(r["scenario"] for r in rows):
        if SCENARIO_SETTINGS.get(kind, {}).get("discovery"):
            lines += _one_variant_section(rows, kind)
            continue
        metric, unit = METRIC[kind]
        mine = [r for r in rows if r["scenario"] == kind]
        done = [r for r in mine if r["end_reason"] != "refused"]
        single = KINDS[kind].variants == ("aware",)
        lines += [f"## {kind} (objective {KINDS[kind].objective})", "",
                  f"{len(done)} runs; {metric} ({unit}, lower is better), mean over the "
                  "runs of each allocator" + (
                      " (with the kind's team: scenario_team)." if single else
                      "; aware: with the objective's cost and the deadline filter; blind: "
                      "the thesis's allocator, priority_aware=False."), "",
                  "| allocator | mean | ends |" if single else
                  "| allocator | aware | blind | change | ends (aware) |",
                  "|---|---:|---|" if single else "|---|---:|---:|---:|---|"]
        for name, means in group_means(rows, kind, metric, lambda r: r["variant"]).items():
            aware, blind = means.get("aware", math.nan), means.get("blind", math.nan)
            change = (aware - blind) / blind * 100 if blind else math.nan
            ends: dict[str, int] = {}
            for r in done:
                if r["allocator"] == name and r["variant"] == "aware":
                    ends[r["end_reason"]] = ends.get(r["end_reason"], 0) + 1
            told = ", ".join(f"{k} {v}" for k, v in sorted(ends.items())) + " |"
            lines.append(f"| {name} | {aware:.1f} | {told}" if single else
                         f"| {name} | {aware:.1f} | {blind:.1f} | {change:+.1f} % | {told}")
        for r in mine:
            if r["end_reason"] == "refused" and r["variant"] == "aware":
                lines.append(f"\n{r['allocator']}: refused: {r['error']}")
        lines.append("")
    return "\n".join(lines)


def _one_variant_section(rows: Sequence[dict[str, Any]], kind: str) -> list[str]:
    """The report section of a kind run without a blind variant (discovery): each
    allocator's mean metric, its mean and largest time to discover (s), how its episodes
    ended, and the refusals."""
    metric, unit = METRIC[kind]
    mine = [r for r in rows if r["scenario"] == kind]
    done = [r for r in mine if r["end_reason"] != "refused"]
    lines = [f"## {kind} (objective {SCENARIOS[kind]})", "",
             f"{len(done)} runs; {metric} ({unit}, lower is better) and the time to discover "
             "(s from a task's arrival to its discovery), means over each allocator's runs.",
             "", "| allocator | " + metric + " | mean time to discover | max time to discover "
             "| ends |", "|---|---:|---:|---:|---|"]
    for name in dict.fromkeys(r["allocator"] for r in done):
        runs = [r for r in done if r["allocator"] == name]

        def mean(key: str, runs: list[dict[str, Any]] = runs) -> float:
            vals = [float(r[key]) for r in runs if r.get(key) not in (None, "")]
            return sum(vals) / len(vals) if vals else math.nan

        ends: dict[str, int] = {}
        for r in runs:
            ends[r["end_reason"]] = ends.get(r["end_reason"], 0) + 1
        lines.append(f"| {name} | {mean(metric):.1f} | {mean('mean_time_to_discover'):.1f} | "
                     f"{mean('max_time_to_discover'):.1f} | "
                     + ", ".join(f"{k} {v}" for k, v in sorted(ends.items())) + " |")
    for r in mine:
        if r["end_reason"] == "refused":
            lines.append(f"\n{r['allocator']}: refused: {r['error']}")
    lines.append("")
    return lines


def figure(rows: Sequence[dict[str, Any]], path: Path) -> Path:
    """One PNG: per kind, each allocator's mean metric, aware and blind side by side (aware
    alone for a kind that runs only that variant)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    kinds = list(dict.fromkeys(r["scenario"] for r in rows))
    fig, axes = plt.subplots(1, len(kinds), figsize=(6 * len(kinds), 4), squeeze=False)
    for ax, kind in zip(axes[0], kinds):
        metric, unit = METRIC[kind]
        shown = KINDS[kind].variants  # a kind run aware only has no blind bars
        draw_bars(ax, group_means(rows, kind, metric, lambda r: r["variant"]), shown,
                  [{"aware": "priority-aware", "blind": "priority-blind"}[v] for v in shown],
                  f"{kind}: {metric}", f"mean {metric} ({unit})")
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path
