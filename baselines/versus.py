"""One allocator against the best of others, grid point by grid point: the comparison table
of the report for an allocator that is not one of the thesis's (for example ``learned``).

Per grid point (robots, tasks): the subject's mean completion time over worlds, the best
(lowest mean) of the ``against`` allocators and its mean, their ratio, the ratio to greedy,
and how many worlds back each mean.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping, Sequence
from typing import Any

from policies import THESIS

from .styles import label
from .summary import lookup

__all__ = ["VERSUS_COLUMNS", "versus_markdown", "versus_rows"]

VERSUS_COLUMNS = ("robots", "tasks", "worlds", "subject", "subject_mean", "best", "best_mean",
                  "ratio_to_best", "ratio_to_greedy")


def versus_rows(summary: Iterable[Mapping[str, Any]], subject: str,
                against: Sequence[str] = THESIS) -> list[dict[str, Any]]:
    """One row per grid point where ``subject`` and some of ``against`` ran."""
    table = lookup(summary)
    points = sorted({(m, n) for (a, m, n) in table if a == subject})
    out = []
    for m, n in points:
        mine = table[(subject, m, n)]
        others = {a: table[(a, m, n)]["completion_time_mean"] for a in against
                  if a != subject and (a, m, n) in table
                  and not math.isnan(table[(a, m, n)]["completion_time_mean"])}
        if not others:
            continue
        best = min(others, key=lambda a: (others[a], a))
        greedy = table.get(("greedy", m, n))
        ratio_greedy = (mine["completion_time_mean"] / greedy["completion_time_mean"]
                        if greedy is not None else math.nan)
        out.append({"robots": m, "tasks": n, "worlds": mine["runs"] - mine["errors"],
                    "subject": subject, "subject_mean": mine["completion_time_mean"],
                    "best": best, "best_mean": others[best],
                    "ratio_to_best": mine["completion_time_mean"] / others[best],
                    "ratio_to_greedy": ratio_greedy})
    return out


def versus_markdown(rows: Sequence[Mapping[str, Any]]) -> list[str]:
    """Markdown lines: the table and one line of totals (points better than the best, mean
    ratios)."""
    if not rows:
        return []
    subject = label(rows[0]["subject"])
    lines = [f"| robots x tasks | worlds | {subject} (s) | best of the others (s) | "
             f"{subject} / best | {subject} / DG |", "|---|---|---|---|---|---|"]
    for r in rows:
        lines.append(f"| {r['robots']}x{r['tasks']} | {r['worlds']} | {r['subject_mean']:.1f} | "
                     f"{label(r['best'])} {r['best_mean']:.1f} | {r['ratio_to_best']:.3f} | "
                     f"{r['ratio_to_greedy']:.3f} |")
    better = sum(r["ratio_to_best"] < 1.0 for r in rows)
    mean_best = sum(r["ratio_to_best"] for r in rows) / len(rows)
    finite = [r["ratio_to_greedy"] for r in rows if not math.isnan(r["ratio_to_greedy"])]
    tail = f", mean ratio to DG {sum(finite) / len(finite):.3f}" if finite else ""
    lines += ["", f"{subject} is below the best of the others at {better} of {len(rows)} "
              f"grid points; mean ratio to the best {mean_best:.3f}{tail}."]
    return lines
