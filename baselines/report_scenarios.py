"""Tables and figures of scenario rows (issue 34), shared by ``mrta scenarios``
(:func:`baselines.scenarios.report`, :func:`baselines.scenarios.figure`) and the scenario
sections of ``mrta evaluate --scenario`` (:func:`scenario_sections`,
:func:`write_scenario_figures`).

A scenario row is one episode (:data:`baselines.scenarios.COLUMNS`): its ``scenario`` kind,
``allocator``, ``variant`` (``aware`` or ``blind``), ``motion``, how it ended
(``end_reason``; ``refused`` for an allocator that does not handle the kind) and the
objectives' measures. The kinds (their metric and unit) come from the registry,
:data:`baselines.scenarios.KINDS`, passed in by the callers.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from typing import Any

__all__ = ["draw_bars", "group_means", "scenario_sections", "write_scenario_figures"]

Row = Mapping[str, Any]
BAR_COLOURS = ("#0072B2", "#E69F00", "#009E73", "#CC79A7")  # Okabe-Ito, colour-blind safe


def ran(rows: Sequence[Row], kind: str) -> list[Row]:
    """The rows of ``kind`` that ran (not refused, no error)."""
    return [r for r in rows if r["scenario"] == kind and r["end_reason"] != "refused"
            and not r.get("error")]


def group_means(rows: Sequence[Row], kind: str, metric: str,
                column: Callable[[Row], str]) -> dict[str, dict[str, float]]:
    """allocator -> ``column(row)`` -> the mean of ``metric`` over the rows of ``kind`` that
    ran, allocators in the order they first appear."""
    out: dict[str, dict[str, list[float]]] = {}
    for r in ran(rows, kind):
        out.setdefault(r["allocator"], {}).setdefault(column(r), []).append(float(r[metric]))
    return {a: {c: sum(x) / len(x) for c, x in d.items()} for a, d in out.items()}


def draw_bars(ax: Any, means: Mapping[str, Mapping[str, float]], columns: Sequence[str],
              labels: Sequence[str], title: str, ylabel: str) -> None:
    """Grouped bars on matplotlib axes ``ax``: per allocator of ``means``, one bar per
    column (labelled ``labels``; NaN where an allocator lacks a column)."""
    names = list(means)
    width = 0.8 / max(1, len(columns))
    for i, (col, text) in enumerate(zip(columns, labels)):
        xs = [x - 0.4 + width * (i + 0.5) for x in range(len(names))]
        ax.bar(xs, [means[n].get(col, math.nan) for n in names], width, label=text,
               color=BAR_COLOURS[i % len(BAR_COLOURS)])
    ax.set_xticks(list(range(len(names))), names, rotation=30, ha="right")
    ax.set_title(title)
    ax.set_ylabel(ylabel)
    if len(columns) > 1:
        ax.legend()


def _ends(rows: Sequence[Row], name: str) -> str:
    ends: dict[str, int] = {}
    for r in rows:
        if r["allocator"] == name:
            ends[r["end_reason"]] = ends.get(r["end_reason"], 0) + 1
    return ", ".join(f"{k} {v}" for k, v in sorted(ends.items()))


def scenario_sections(rows: Sequence[Row], kinds: Mapping[str, Any]) -> list[str]:
    """The main report's sections on the scenario kinds (``mrta evaluate --scenario``), one
    per kind of ``rows``: each allocator's mean of the kind's metric per motion model, its
    mean ``tasks_missed``, how its episodes ended; then the allocators skipped (Markdown
    lines; none without rows). ``kinds``: :data:`baselines.scenarios.KINDS`."""
    lines: list[str] = []
    for kind in dict.fromkeys(r["scenario"] for r in rows):
        spec = kinds[kind]
        done = ran(rows, kind)
        motions = list(dict.fromkeys(r["motion"] for r in done))
        means = group_means(rows, kind, spec.metric, lambda r: r["motion"])
        missed = group_means(rows, kind, "tasks_missed", lambda r: r["motion"])
        lines += [f"## Scenario: {kind} (objective {spec.objective})", "", spec.summary, "",
                  f"{len(done)} runs on the shipped {kind} worlds; {spec.metric} "
                  f"({spec.unit}, lower is better) and tasks_missed, mean over the runs of "
                  "each allocator (figure `scenario_" + kind + ".png`).", "",
                  "| allocator | " + " | ".join(f"{spec.metric}, {m}" for m in motions)
                  + " | " + " | ".join(f"tasks_missed, {m}" for m in motions) + " | ends |",
                  "|---|" + "---:|" * (2 * len(motions)) + "---|"]
        for name, by in means.items():
            cells = [f"{by.get(m, math.nan):.1f}" for m in motions]
            cells += [f"{missed[name].get(m, math.nan):.2f}" for m in motions]
            mine = [r for r in done if r["allocator"] == name]
            lines.append(f"| {name} | " + " | ".join(cells) + f" | {_ends(mine, name)} |")
        for r in rows:
            if r["scenario"] == kind and r["end_reason"] == "refused":
                lines.append(f"\n{r['allocator']}: not run: {r['error']}")
        lines.append("")
    return lines


def write_scenario_figures(rows: Sequence[Row], kinds: Mapping[str, Any],
                           out_dir: str | Path, dpi: int = 150) -> list[Path]:
    """One figure per kind of ``rows``, ``scenario_KIND.png`` (and ``.svg``) in ``out_dir``:
    each allocator's mean of the kind's metric, a bar per motion model; returns the PNG
    paths."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    out = Path(out_dir)
    paths = []
    for kind in dict.fromkeys(r["scenario"] for r in rows):
        spec = kinds[kind]
        means = group_means(rows, kind, spec.metric, lambda r: r["motion"])
        if not means:
            continue
        out.mkdir(parents=True, exist_ok=True)
        motions = list(dict.fromkeys(r["motion"] for r in ran(rows, kind)))
        fig, ax = plt.subplots(figsize=(7, 4))
        draw_bars(ax, means, motions, motions, f"{kind}: {spec.metric}",
                  f"mean {spec.metric} ({spec.unit})")
        fig.tight_layout()
        path = out / f"scenario_{kind}.png"
        fig.savefig(path, dpi=dpi)
        fig.savefig(path.with_suffix(".svg"))
        plt.close(fig)
        paths.append(path)
    return paths
