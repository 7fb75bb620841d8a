"""Every reading of the algorithms against the claims of 4.4 that the thesis's defaults do not
reproduce: which claims some reading reproduces, and which none does, with the numbers.

A *reading* is an allocator of the grid with a thesis base (``spatial_queue``, ``greedy``,
``auction``) and any options: ``spatial_queue`` (matrix over every incomplete task) and
``spatial_queue[matrix=own]``, ``greedy`` (robots run to the end) and
``greedy[retire=when_useless]``, and so on. Each claim is checked with every reading (every
pairing of readings for a claim about two methods) at the tolerance of
:mod:`baselines.claims`; a claim is *reproduced by* the readings within the tolerance, or
*no reading reproduces it*.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from typing import Any

from .claims import IMPROVEMENTS, RATIOS
from .styles import allocator_order, base_name, label
from .summary import competitive_ratios, lookup

Rows = Sequence[Mapping[str, Any]]
GROWTH_TOLERANCE = 0.45  # x, as the claim of Fig. 4.5a in baselines.claims
GAIN_TOLERANCE = 10.0  # percentage points, as the claims of Fig. 4.6
RATIO_TOLERANCE = 0.10  # as the claims of Fig. 4.10


def readings(names: Sequence[str], base: str) -> list[str]:
    """The allocators of ``names`` that are readings of ``base`` (itself first)."""
    return [n for n in allocator_order(names) if base_name(n) == base]


def _ct(t: Mapping, a: str, m: int, n: int) -> float:
    row = t.get((a, m, n))
    return float(row["completion_time_mean"]) if row else math.nan


def _verdict(hits: Sequence[str]) -> str:
    return ("reproduced by " + ", ".join(hits)) if hits else "**no reading reproduces it**"


def _growth(t: Mapping, names: Sequence[str]) -> list[str]:
    dg = readings(names, "greedy")
    vals = {a: _ct(t, a, 5, 24) / _ct(t, a, 5, 6) for a in dg}
    vals = {a: v for a, v in vals.items() if not math.isnan(v)}
    if not vals:
        return []
    hits = [label(a) for a, v in vals.items() if abs(v - 3.0) <= GROWTH_TOLERANCE]
    ours = ", ".join(f"{label(a)} {v:.2f}x" for a, v in vals.items())
    return [f"| 4.4, Fig. 4.5a: DG nearly triples from 6 to 24 tasks with 5 robots | about 3x "
            f"(±{GROWTH_TOLERANCE}) | {ours} | {_verdict(hits)} |"]


def _gains(t: Mapping, names: Sequence[str]) -> list[str]:
    dg = readings(names, "greedy")
    others = readings(names, "spatial_queue") + readings(names, "auction")
    lines = []
    for n, m, target in IMPROVEMENTS:
        vals = {}
        for a in others:
            for g in dg:
                base, ct = _ct(t, g, m, n), _ct(t, a, m, n)
                if base > 0 and not math.isnan(ct):
                    vals[(a, g)] = 100.0 * (base - ct) / base
        if not vals:
            continue
        hits = [f"{label(a)} vs {label(g)}" for (a, g), v in vals.items()
                if abs(v - target) <= GAIN_TOLERANCE]
        best = max(vals, key=lambda k: vals[k])
        ours = (f"{min(vals.values()):+.0f}% to {max(vals.values()):+.0f}% over {len(vals)} "
                f"pairings (best: {label(best[0])} vs {label(best[1])})")
        lines.append(f"| 4.4, Fig. 4.6: TM and RA finish {target:.0f}% sooner than DG at {n} "
                     f"tasks, {m} robots | {target:.0f}% (±{GAIN_TOLERANCE:.0f}) | {ours} | "
                     f"{_verdict(hits)} |")
    return lines


def _ratios(summary: Rows, names: Sequence[str]) -> list[str]:
    cr = competitive_ratios(summary)
    points = sorted({(m, n) for (_, m, n) in cr})
    lines = []
    for base, target in RATIOS.items():
        vals = {}
        for a in readings(names, base):
            got = [cr[(a, m, n)] for m, n in points if (a, m, n) in cr]
            if got and len(got) == len(points):
                vals[a] = sum(got) / len(got)
        if not vals:
            continue
        hits = [label(a) for a, v in vals.items() if abs(v - target) <= RATIO_TOLERANCE]
        ours = ", ".join(f"{label(a)} {v:.2f}" for a, v in vals.items())
        lines.append(f"| 4.4, Fig. 4.10: overall competitive ratio of {label(base)} against H "
                     f"| {target:.2f} (±{RATIO_TOLERANCE:.2f}) | {ours} | {_verdict(hits)} |")
    return lines


def readings_section(summary: Rows) -> list[str]:
    """Markdown lines: the claims checked with every reading in the grid (empty when the
    grid runs one reading of each)."""
    names = sorted({s["allocator"] for s in summary})
    if all(len(readings(names, b)) <= 1 for b in ("greedy", "auction", "spatial_queue")):
        return []
    t = lookup(summary)
    rows = [*_growth(t, names), *_gains(t, names), *_ratios(summary, names)]
    if not rows:
        return []
    listed = ", ".join(label(a) for a in allocator_order(names)
                       if base_name(a) in ("greedy", "auction", "spatial_queue"))
    none = sum("no reading reproduces" in r for r in rows)
    return ["### Every reading against the claims", "",
            f"Readings in this grid: {listed}. A claim is reproduced by the readings (or "
            "pairings of readings) whose number lies within the tolerance of the claims "
            f"table; {none} of {len(rows)} claims are reproduced by no reading.", "",
            "| claim | thesis | ours, every reading | verdict |", "|---|---|---|---|", *rows, ""]
