"""The learned allocator against lookahead and the thesis's four, per grid point, from the
``runs.csv`` of one or more ``mrta evaluate`` runs (merged; each row once by its key).

    python -m train.compare RUNS.csv [RUNS.csv ...] [--motion physics] [--markdown out.md]

Per grid point (robots x tasks): the number of worlds every allocator ran (only worlds that
all of them ran count), each allocator's mean completion time (s), the best of
spatial_queue, greedy, auction and hungarian, and the two targets of the learned allocator:
its mean within 5% of lookahead's (``learned / lookahead <= 1.05``), and, where lookahead is
at least 10% below the best of the four, the learned mean also at least 10% below it
(``learned / best four <= 0.90``; "n/a" where lookahead is not).
"""

from __future__ import annotations

import argparse
import csv
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

__all__ = ["FOUR", "compare", "main", "markdown"]

FOUR = ("spatial_queue", "greedy", "auction", "hungarian")


def _rows(paths: Sequence[str | Path], motion: str) -> list[dict[str, str]]:
    seen: dict[str, dict[str, str]] = {}
    for path in paths:
        with open(path, newline="") as f:
            for row in csv.DictReader(f):
                if row["motion"] == motion and row["coordination"] == "ideal" \
                        and row["failures"] in ("0", "") and not row.get("error"):
                    seen[row["key"]] = row
    return list(seen.values())


def compare(paths: Sequence[str | Path], motion: str = "physics",
            learned: str = "learned") -> list[dict[str, Any]]:
    """One dict per grid point (see the module docstring)."""
    rows = _rows(paths, motion)
    names = (learned, "lookahead", *FOUR)
    by: dict[tuple[int, int], dict[str, dict[int, float]]] = {}
    for r in rows:
        if r["allocator"] in names:
            point = (int(r["robots"]), int(r["tasks"]))
            by.setdefault(point, {}).setdefault(r["allocator"], {})[int(r["world"])] = \
                float(r["completion_time"])
    out = []
    for point in sorted(by):
        have = by[point]
        if not all(n in have for n in names):
            continue
        worlds = sorted(set.intersection(*(set(have[n]) for n in names)))
        if not worlds:
            continue
        mean = {n: float(np.mean([have[n][w] for w in worlds])) for n in names}
        best_name = min(FOUR, key=lambda n: mean[n])
        best = mean[best_name]
        look_gain = mean["lookahead"] <= 0.90 * best
        out.append({"robots": point[0], "tasks": point[1], "worlds": len(worlds), **mean,
                    "best_four": best_name, "best_four_mean": best,
                    "learned_vs_lookahead": mean[learned] / mean["lookahead"],
                    "learned_vs_best_four": mean[learned] / best,
                    "lookahead_vs_best_four": mean["lookahead"] / best,
                    "within_5pct_of_lookahead": mean[learned] <= 1.05 * mean["lookahead"],
                    "ten_pct_below_four": (mean[learned] <= 0.90 * best) if look_gain
                    else None})
    return out


def markdown(table: list[dict[str, Any]], learned: str = "learned") -> str:
    """The table as Markdown, with a summary line."""
    head = ("| robots | tasks | worlds | learned | lookahead | spatial_queue | greedy | auction "
            "| hungarian | best of four | learned / lookahead | learned / best four | "
            "lookahead / best four | within 5% of lookahead | 10% below the four |")
    lines = [head, "|" + "---|" * 15]
    for r in table:
        ten = "n/a" if r["ten_pct_below_four"] is None else \
            ("yes" if r["ten_pct_below_four"] else "no")
        lines.append(
            f"| {r['robots']} | {r['tasks']} | {r['worlds']} | {r[learned]:.1f} | "
            f"{r['lookahead']:.1f} | {r['spatial_queue']:.1f} | {r['greedy']:.1f} | "
            f"{r['auction']:.1f} | {r['hungarian']:.1f} | {r['best_four']} "
            f"{r['best_four_mean']:.1f} | {r['learned_vs_lookahead']:.3f} | "
            f"{r['learned_vs_best_four']:.3f} | {r['lookahead_vs_best_four']:.3f} | "
            f"{'yes' if r['within_5pct_of_lookahead'] else 'no'} | {ten} |")
    within = sum(r["within_5pct_of_lookahead"] for r in table)
    asked = [r for r in table if r["ten_pct_below_four"] is not None]
    below = sum(bool(r["ten_pct_below_four"]) for r in asked)
    lines.append("")
    lines.append(f"Within 5% of lookahead at {within} of {len(table)} points; at least 10% "
                 f"below the best of the four at {below} of the {len(asked)} points where "
                 f"lookahead is. Mean over points: learned / lookahead "
                 f"{np.mean([r['learned_vs_lookahead'] for r in table]):.3f}, learned / best "
                 f"of four {np.mean([r['learned_vs_best_four'] for r in table]):.3f}.")
    return "\n".join(lines)


def main(argv: Sequence[str] | None = None) -> int:
    """Command line: see the module docstring."""
    p = argparse.ArgumentParser(prog="python -m train.compare", description=__doc__)
    p.add_argument("runs", nargs="+")
    p.add_argument("--motion", default="physics")
    p.add_argument("--learned", default="learned", help="the allocator name in runs.csv")
    p.add_argument("--markdown", default=None)
    args = p.parse_args(argv)
    text = markdown(compare(args.runs, args.motion, args.learned), args.learned)
    print(text)
    if args.markdown:
        Path(args.markdown).write_text(text + "\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
