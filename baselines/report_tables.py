"""Helpers that the report's sections share: filtering, grouping and formatting run rows into
Markdown table cells.

Each section module (:mod:`baselines.axes_report` for the scenario axes,
:mod:`baselines.gap_report` for the optimality gap) builds its own table from these and
imports no other section; :mod:`baselines.report` puts the sections together.
"""

from __future__ import annotations

import math
from collections import defaultdict
from collections.abc import Callable, Hashable, Iterable, Mapping, Sequence
from typing import Any

import numpy as np

from .styles import allocator_order

Row = Mapping[str, Any]


def ok_runs(runs: Iterable[Row]) -> list[Row]:
    """The runs that finished without an error."""
    return [r for r in runs if not r.get("error")]


def mean(values: Sequence[float]) -> float:
    """The mean of ``values``; NaN for none."""
    return float(np.mean(values)) if len(values) else math.nan


def sd(values: Sequence[float]) -> float:
    """The sample standard deviation of ``values``: 0 for one value, NaN for none."""
    return float(np.std(values, ddof=1)) if len(values) > 1 else (0.0 if values else math.nan)


def number(value: float | None, digits: int = 1, unit: str = "") -> str:
    """``value`` with ``digits`` decimals and ``unit``; ``"-"`` for None or NaN."""
    return "-" if value is None or math.isnan(value) else f"{value:.{digits}f}{unit}"


def varies(rows: Sequence[Row], col: str) -> bool:
    """True when ``col`` takes more than one value among ``rows``."""
    return len({r[col] for r in rows}) > 1


def axis_text(col: str, value: Any) -> str:
    """A value of a scenario axis as a table cell: ``"unlimited"``, ``"50 m"``, ``"0.5 s"``."""
    if col == "radio_range":
        return "unlimited" if value == math.inf else f"{value:g} m"
    if col == "radio_latency":
        return f"{value:g} s"
    return f"{value:g}" if isinstance(value, float) else str(value)


def group(rows: Iterable[Row], key: Callable[[Row], Hashable]) -> dict[Any, list[Row]]:
    """The rows grouped by ``key(row)``, in first-seen order."""
    out: dict[Any, list[Row]] = defaultdict(list)
    for r in rows:
        out[key(r)].append(r)
    return out


def sorted_groups(groups: Mapping[tuple, list[Row]]) -> list[tuple[tuple, list[Row]]]:
    """Groups keyed ``(allocator, ...)`` in legend order, then by the rest of the key."""
    order = {a: i for i, a in enumerate(allocator_order(k[0] for k in groups))}
    return sorted(groups.items(), key=lambda kv: (order[kv[0][0]], kv[0][1:]))


def table_head(heads: Sequence[str]) -> list[str]:
    """The two Markdown lines that open a table with columns ``heads``."""
    return ["| " + " | ".join(heads) + " |", "|" + "---|" * len(heads)]
