"""Figures of the scenario axes (:mod:`baselines.axes`), drawn like the thesis's figures of
:mod:`baselines.figures` (300 dpi PNG and SVG, the same styles, margins and legend).

``completion_vs_loss``: in the distributed mode, completion time against radio loss, one
panel per grid point ("5 robots, 6 tasks"), one line of markers per allocator: the mean over
worlds with its 95% interval (:mod:`baselines.stats`: percentile bootstrap, none below 5
worlds) and each world as a small hollow marker beside it; the ideal mode's mean at loss 0,
where the grid has it, is a large hollow marker of the allocator's colour at loss 0.
"""

from __future__ import annotations

import os
from collections import defaultdict
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.figure import Figure  # noqa: E402
from matplotlib.lines import Line2D  # noqa: E402

from .axes_report import with_axes  # noqa: E402
from .figures import WORLD_HANDLE, frame_figure, label_panel, panels  # noqa: E402
from .stats import INTERVAL_TEXT, MIN_WORLDS, mean_interval  # noqa: E402
from .styles import allocator_order, styles_of  # noqa: E402
from .summary import describe_setting, point_label, reference_setting, setting_of  # noqa: E402

AXES_FIGURES = ("completion_vs_loss",)
Row = Mapping[str, Any]


def _loss_slice(runs: Sequence[Row]) -> tuple[list[Row], list[Row], str]:
    """The distributed runs that the figure draws (one value of each axis but the loss:
    the reference one), the ideal runs at loss 0 of the same slice, and the slice's text."""
    ok = [r for r in with_axes(runs) if not r.get("error")]
    dist = [r for r in ok if r["coordination"] == "distributed"]
    ref = reference_setting(dist)
    if ref is None:
        return [], [], ""
    keep = [0, 3, 4, 5]  # motion, latency, range, failures
    same = [r for r in dist if all(setting_of(r)[i] == ref[i] for i in keep)]
    ideal = [r for r in ok if r["coordination"] == "ideal" and r["radio_loss"] == 0
             and all(setting_of(r)[i] == ref[i] for i in keep)]
    cols = ("motion", "radio_latency", "radio_range", "failures")
    return same, ideal, describe_setting(ref, cols)


def _values(rows: Sequence[Row]) -> list[float]:
    return [float(r["completion_time"]) for r in rows]


def fig_completion_vs_loss(runs: Sequence[Row]) -> Figure:
    """Completion time (s) against radio loss in the distributed mode (see the module)."""
    dist, ideal, where = _loss_slice(runs)
    allocators = allocator_order(r["allocator"] for r in dist)
    styles = {a: st.as_kwargs() for a, st in styles_of(allocators).items()}
    points = sorted({(int(r["robots"]), int(r["tasks"])) for r in dist})
    losses = sorted({float(r["radio_loss"]) for r in dist})
    cells: dict[tuple, list[Row]] = defaultdict(list)
    for r in dist:
        cells[(r["allocator"], int(r["robots"]), int(r["tasks"]), float(r["radio_loss"]))
              ].append(r)
    base: dict[tuple, list[Row]] = defaultdict(list)
    for r in ideal:
        base[(r["allocator"], int(r["robots"]), int(r["tasks"]))].append(r)
    fig, axes = panels(len(points), sharey=False)
    span = (losses[-1] - losses[0]) or 1.0
    step = 0.012 * span
    for i, (ax, (m, n)) in enumerate(zip(axes, points)):
        for j, a in enumerate(allocators):
            shift = (j - (len(allocators) - 1) / 2) * step
            found = [mean_interval(_values(cells[(a, m, n, x)])) for x in losses]
            ys = np.array([iv.estimate for iv in found])
            err = np.vstack([np.nan_to_num(ys - [iv.low for iv in found]),
                             np.nan_to_num([iv.high for iv in found] - ys)])
            ax.errorbar([x + shift for x in losses], ys, yerr=err, markersize=5, capsize=2.5,
                        elinewidth=1.0, linewidth=1.2, zorder=3, **styles[a])
            for x in losses:
                vals = _values(cells[(a, m, n, x)])
                ax.plot([x + shift + 0.5 * step] * len(vals), vals, linestyle="none",
                        marker=styles[a]["marker"], markersize=3, markerfacecolor="none",
                        markeredgewidth=0.7, color=styles[a]["color"], alpha=0.75, zorder=2)
            if base.get((a, m, n)):
                y0 = float(np.mean(_values(base[(a, m, n)])))
                ax.plot([losses[0] + shift], [y0], linestyle="none", marker=styles[a]["marker"],
                        markersize=8, markerfacecolor="none", color=styles[a]["color"])
        ax.set_xticks(losses, [f"{x:g}" for x in losses])
        ax.grid(alpha=0.3)
        label_panel(ax, i, point_label(m, n), "radio loss probability", "completion time (s)",
                    sharey=False)
    worlds = sorted({len(v) for v in cells.values()})
    n_text = str(worlds[0]) if len(worlds) == 1 else f"{worlds[0]}-{worlds[-1]}"
    bars = (f"bars: {INTERVAL_TEXT}" if worlds and worlds[-1] >= MIN_WORLDS else
            f"no bars: a 95% interval needs {MIN_WORLDS} worlds or more")
    note = (f"distributed coordination, {where}; markers: mean over worlds; {bars}; n = "
            f"{n_text} worlds per point")
    extra = [WORLD_HANDLE]
    if ideal:
        extra.append((Line2D([], [], linestyle="none", marker="o", markerfacecolor="none",
                             color="0.3"), "large hollow: ideal coordination at loss 0"))
    frame_figure(fig, "Completion time against radio loss", note, axes, extra)
    return fig


def write_axes_figures(runs: Sequence[Row], out_dir: str | os.PathLike[str], *,
                       dpi: int = 300) -> list[Path]:
    """Draw the figures the rows allow into ``out_dir`` (PNG at ``dpi`` and SVG); returns the
    PNG paths. ``completion_vs_loss`` needs distributed runs at two or more losses."""
    dist, _, _ = _loss_slice(runs)
    if len({float(r["radio_loss"]) for r in dist}) < 2:
        return []
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    fig = fig_completion_vs_loss(runs)
    path = out / "completion_vs_loss.png"
    fig.savefig(path, dpi=dpi)
    fig.savefig(path.with_suffix(".svg"))
    plt.close(fig)
    return [path]
