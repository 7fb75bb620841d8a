"""The evaluation report (Markdown): our measurements beside each quantitative claim of
thesis 4.4, a verdict per claim, and diagnostics from the rows that help say why ours differ.
"""

from __future__ import annotations

import math
import os
from collections import defaultdict
from collections.abc import Iterable, Mapping, Sequence
from pathlib import Path
from typing import Any

from .axes_report import axes_line, distributed_section, motion_section, with_axes
from .claims import DIRECTION, FAILS, VERDICT_TEXT, Claim, check_claims, p_cell, tally
from .explain import explain, same_choices
from .gap_report import gap_sections
from .report_scenarios import scenario_sections as kind_sections
from .scale_report import scale_section
from .scenarios import KINDS
from .styles import allocator_order, label
from .summary import (
    at_reference,
    competitive_ratios,
    describe_setting,
    point_label,
    reference_setting,
    settings_in,
    summarize,
    to_markdown,
)
from .versus import versus_markdown, versus_rows

# allocators beyond the thesis's get a table against the best of others: subject -> those
# others (None: every other allocator of the grid)
VERSUS_SUBJECTS: dict[str, tuple[str, ...] | None] = {"learned": None}


def _claims_table(claims: Sequence[Claim]) -> list[str]:
    lines = ["| where | claim | thesis | ours | worlds | p | verdict | detail |",
             "|---|---|---|---|---|---|---|---|"]
    for c in claims:
        verdict = f"**{c.verdict}**" if c.verdict in (FAILS, DIRECTION) else c.verdict
        lines.append(f"| {c.where} | {c.text} | {c.thesis} | {c.ours} | {c.worlds or '-'} | "
                     f"{p_cell(c)} | {verdict} | {c.detail} |")
    return lines


def _health(runs: Sequence[Mapping[str, Any]]) -> list[str]:
    bad = [r for r in runs if r.get("error") or r["truncated"] or not r["all_tasks_complete"]]
    if not bad:
        return [f"All {len(runs)} runs completed every task; none was truncated or failed."]
    lines = [f"{len(bad)} of {len(runs)} runs did not finish cleanly (kept in the rows; "
             "errors are left out of the means, truncated runs count at `max_time`):", ""]
    for r in bad[:20]:
        why = r.get("error") or ("truncated at max_time" if r["truncated"]
                                 else "tasks left incomplete")
        lines.append(f"- `{r['key']}`: {why}")
    if len(bad) > 20:
        lines.append(f"- ... and {len(bad) - 20} more (see `runs.csv`)")
    return lines


def _means(runs: Iterable[Mapping[str, Any]], cols: Sequence[str]) -> dict[str, dict]:
    acc: dict[str, dict[str, list[float]]] = defaultdict(lambda: defaultdict(list))
    for r in runs:
        if not r.get("error"):
            for c in cols:
                acc[r["allocator"]][c].append(float(r[c]))
    return {a: {c: sum(v) / len(v) for c, v in d.items()} for a, d in acc.items()}


def _per_method(runs: Sequence[Mapping[str, Any]]) -> list[str]:
    cols = ("completion_time", "mean_sim_time", "mean_idle_time", "mean_distance",
            "collisions", "messages_sent")
    means = _means(runs, cols)
    lines = ["| method | completion time (s) | sim time per robot (s) | sim / completion | "
             "idle share of sim time | distance per robot (m) | collisions per run | "
             "messages per run |", "|---|---|---|---|---|---|---|---|"]
    for a in allocator_order(means):
        m = means[a]
        share = m["mean_idle_time"] / m["mean_sim_time"] if m["mean_sim_time"] else math.nan
        lines.append(f"| {label(a)} | {m['completion_time']:.1f} | {m['mean_sim_time']:.1f} | "
                     f"{m['mean_sim_time'] / m['completion_time']:.2f} | {share:.0%} | "
                     f"{m['mean_distance']:.1f} | {m['collisions']:.1f} | "
                     f"{m['messages_sent']:.0f} |")
    return lines


def _ratio_split(summary: Sequence[Mapping[str, Any]]) -> list[str]:
    """TM's, RA's, the Hungarians' and CBBA's mean improvement over DG where tasks outnumber
    robots and elsewhere."""
    t = {(s["allocator"], s["robots"], s["tasks"]): s["completion_time_mean"] for s in summary}
    out = []
    for a in ("spatial_queue", "auction", "hungarian", "hungarian_online", "cbba"):
        groups: dict[str, list[float]] = {"tasks > robots": [], "tasks <= robots": []}
        for (name, m, n), ct in t.items():
            dg = t.get(("greedy", m, n))
            if name == a and dg:
                groups["tasks > robots" if n > m else "tasks <= robots"].append(
                    100 * (dg - ct) / dg)
        parts = [f"{k}: {sum(v) / len(v):+.0f}% over {len(v)} points" for k, v in
                 groups.items() if v]
        if parts:
            out.append(f"- {label(a)} vs DG, mean decrease in completion time, "
                       + "; ".join(parts))
    return out


def _diagnostics(runs: Sequence[Mapping[str, Any]], summary: Sequence[Mapping[str, Any]]
                 ) -> list[str]:
    lines = ["## Diagnostics (what the rows show)", "", "### Run health", "", *_health(runs),
             "", "### Per method, over all runs", "", *_per_method(runs), "",
             "`sim / completion` below 1 means robots stop before the last inspection (H's "
             "robots retire when their schedule is done); the competitive ratio of Fig. 4.10 "
             "divides every method's sim time per robot by H's.", "",
             "### Path planning vs the greedy choice", "", *_ratio_split(summary), ""]
    names = {r["allocator"] for r in runs}
    for a, b in (("greedy", "auction"), ("greedy", "spatial_queue"),
                 ("hungarian", "hungarian_online")):
        if a in names and b in names:
            same, total = same_choices(runs, a, b)
            lines.append(f"- {label(a)} and {label(b)} had identical episodes (same "
                         f"completion time and team distance) in {same} of {total} episodes.")
    cr = competitive_ratios(summary)
    if cr:
        points = sorted({(k[1], k[2]) for k in cr})
        lines += ["", "### Competitive ratio per grid point (Fig. 4.10)", "",
                  "| method | " + " | ".join(point_label(m, n) for m, n in points) + " |"]
        lines.append("|---|" + "---|" * len(points))
        for a in allocator_order({k[0] for k in cr}):
            lines.append(f"| {label(a)} | " + " | ".join(
                f"{cr[(a, m, n)]:.2f}" if (a, m, n) in cr else "-" for m, n in points) + " |")
    return lines


def _versus(summary: Sequence[Mapping[str, Any]]) -> list[str]:
    lines: list[str] = []
    present = sorted({s["allocator"] for s in summary})
    for subject, against in VERSUS_SUBJECTS.items():
        if subject not in present:
            continue
        others = tuple(a for a in present if a != subject) if against is None else against
        rows = versus_rows(summary, subject, others)
        if rows:
            names = ", ".join(label(a) for a in allocator_order(others))
            lines += ["", f"## {label(subject)} against the best of {names}", "",
                      *versus_markdown(rows)]
    return lines


def _variants(runs: Sequence[Mapping[str, Any]]) -> list[str]:
    """The line explaining variant labels, when the grid runs variants."""
    if not any("[" in r["allocator"] for r in runs):
        return []
    return ["A label with values in brackets is a variant (`policies.VARIANTS`): TM(own) "
            "gives each robot its own transition matrix over the tasks it has not inspected "
            "(TM: one matrix over every incomplete task, shared); X(at_end) keeps every robot "
            "running until all work is done, X(when_useless) stops a robot once it can "
            "inspect nothing more. Unbracketed labels follow the thesis's text: TM and H "
            "stop robots when they can do nothing more, DG and RA run them to the end."]


def scenario_sections(runs: Sequence[Mapping[str, Any]],
                      config: Mapping[str, Any] | None = None) -> list[str]:
    """The sections on distributed coordination, physics against kinematic motion and the
    optimality gap, each where the rows allow it (Markdown lines)."""
    runs = with_axes(runs)
    return [*distributed_section(runs), *motion_section(runs), *gap_sections(runs, config)]


def build_report(runs: Sequence[Mapping[str, Any]], summary: Sequence[Mapping[str, Any]],
                 figures: Sequence[os.PathLike[str] | str] = (), title: str = "",
                 context: Mapping[str, Any] | None = None,
                 config: Mapping[str, Any] | None = None,
                 scale: Sequence[Mapping[str, Any]] = (),
                 scenarios: Sequence[Mapping[str, Any]] = ()) -> str:
    """The report's Markdown text. With several settings of the scenario axes, the thesis's
    claims and diagnostics read the runs at the reference setting
    (:func:`baselines.summary.reference_setting`), and sections on distributed coordination,
    physics against kinematic motion and the optimality gap follow
    (:func:`scenario_sections`; the gap needs ``config``, the grid's
    ``config.json``). ``scale``: the rows of ``mrta bench lookahead-scale --csv``, for the
    scale section (:func:`baselines.scale_report.scale_section`; none without them).
    ``scenarios``: the rows of ``mrta evaluate --scenario`` (:mod:`baselines.scenarios`), a
    section per scenario kind (:func:`baselines.report_scenarios.scenario_sections`; none
    without them)."""
    all_runs, full_summary = runs, summary
    several = len(settings_in(runs)) > 1
    if several:
        runs = at_reference(all_runs)
        summary = summarize(runs)
    main, further = check_claims(summary, runs)
    counts = tally(main)
    robots = sorted({s["robots"] for s in full_summary})
    tasks = sorted({s["tasks"] for s in full_summary})
    per_tier = {n: len({r["world"] for r in all_runs if r["tasks"] == n}) for n in tasks}
    worlds = ", ".join(f"{k} with {n} tasks" for n, k in per_tier.items())
    names = ", ".join(label(a) for a in allocator_order(r["allocator"] for r in all_runs))
    lines = [f"# {title or 'Evaluation against Lenagh (2013), section 4.4'}", "",
             f"Grid: allocators {names}; "
             f"robots {robots}; tasks {tasks}; worlds: {worlds}{axes_line(all_runs)}; "
             f"{len(all_runs)} runs.",
             "Labels: DG = greedy, RA = auction, TM = spatial queue, H = offline Hungarian, "
             "H-online = Hungarian re-planned online (not in the thesis).", *_variants(runs),
             ""]
    for key, value in (context or {}).items():
        lines.append(f"- {key}: {value}")
    setting = reference_setting(all_runs)
    if several and setting is not None:
        lines += ["", f"The grid runs {len(settings_in(all_runs))} settings of the scenario "
                  f"axes; the claims, diagnostics and figures 4.4-4.10 read the "
                  f"{len(runs)} runs at the reference setting ({describe_setting(setting)}); "
                  "the summary at the end and the sections after the claims read them all."]
    lines += ["", "## Claims of section 4.4", "",
              f"Verdicts: {', '.join(f'{v} {k}' for k, v in counts.items())}. "
              + VERDICT_TEXT + " `worlds`: the fewest at a grid point the claim reads. "
              "Our numbers are of means over worlds, as the thesis's.",
              "", *_claims_table(main), "", "### Further numbers of 4.4", "",
              *_claims_table(further), "", *explain(runs, summary),
              *_diagnostics(runs, summary), *_versus(summary),
              *scenario_sections(all_runs, config), *scale_section(scale),
              *kind_sections(scenarios, KINDS), "",
              "## Summary (mean and 95% interval over worlds)", "",
              to_markdown(full_summary)]
    if figures:
        lines += ["## Figures", ""]
        lines += [f"- `{Path(f).name}` (and `.svg`)" for f in figures]
    return "\n".join(lines).rstrip() + "\n"
