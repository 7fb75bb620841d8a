"""The thesis's figures 4.4-4.7, 4.9 and 4.10 from a summary table (300 dpi PNG and SVG).

Each ``fig_*`` function draws one figure and returns it; :func:`write_figures` draws those the
grid allows (a ratio needs its baseline point) and saves them. Grid points (team sizes, task
tiers) are categories, so every allocator is a group of markers, dodged sideways, never a
line: its mean (a large marker) with the 95% interval as a bar, and beside it each world as a
small hollow marker of the same colour and shape. Every figure states its number of worlds
per grid point (n), how its intervals were found and, in the legend, the abbreviations.

Intervals (:mod:`baselines.stats`): percentile bootstrap over worlds with a fixed seed, none
below 5 worlds. A ratio figure's marker is a ratio of means and its bar the interval of that
same ratio: resampled paired where both points hold the same worlds (Fig. 4.7: team sizes;
Fig. 4.10: allocators), independently where they cannot (Fig. 4.5: task tiers hold
different worlds). Its small markers are the per-world ratios (Fig. 4.5: each world's time
over the mean at the smallest load).

Title, note and legend sit in margins measured from their rendered size (long text is
wrapped to the figure's width), and constrained layout places the panels in the rest, so no
text is clipped and the legend never covers data.
"""

from __future__ import annotations

import math
import os
import textwrap
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.figure import Figure  # noqa: E402
from matplotlib.lines import Line2D  # noqa: E402

from .stats import (  # noqa: E402
    INTERVAL_TEXT,
    MIN_WORLDS,
    Interval,
    Key,
    Worlds,
    per_world,
    ratio_interval,
)
from .styles import Style, allocator_order, legend_label, style_of, styles_of  # noqa: E402
from .summary import METRICS, lookup, point_label  # noqa: E402

Table = Mapping[Key, Mapping[str, Any]]
DODGE = 0.7  # share of a category's width that one group of markers spans
PAIRED = "the same worlds in both (paired resampling)"
UNPAIRED = "different worlds in each (independent resampling)"


@dataclass(frozen=True)
class Point:
    """What one allocator shows at one category: the ``value`` (mean or ratio of means)
    with its interval, and the per-world values drawn beside it."""

    value: Interval
    worlds: Sequence[float] = field(default_factory=tuple)


Series = dict[str, list[Point]]  # allocator -> one point per category
MISSING = Point(Interval(math.nan, math.nan, math.nan, 0))


def worlds_note(table: Table, allocators: Iterable[str] | None = None) -> str:
    """``"n = 10 worlds per grid point"`` (a range if the counts differ; failed runs left
    out, as in the summary's means)."""
    names = None if allocators is None else set(allocators)
    counts = sorted({int(r["runs"]) - int(r.get("errors", 0)) for (a, _, _), r in table.items()
                     if names is None or a in names})
    if not counts:
        return "n = 0 worlds per grid point"
    n = str(counts[0]) if len(counts) == 1 else f"{counts[0]}-{counts[-1]}"
    return f"n = {n} worlds per grid point"


def mean_point(table: Table, stem: str, key: Key, worlds: Worlds | None = None) -> Point:
    """Metric ``stem`` at grid point ``key``: the summary's mean and 95% interval, and the
    per-world values (``worlds``: :func:`baselines.stats.per_world` of its run column)."""
    row = table.get(key)
    if row is None:
        return MISSING
    value = Interval(float(row[f"{stem}_mean"]), float(row.get(f"{stem}_ci_low", math.nan)),
                     float(row.get(f"{stem}_ci_high", math.nan)),
                     int(row["runs"]) - int(row.get("errors", 0)))
    found = (worlds or {}).get(key, {})
    return Point(value, tuple(found[w] for w in sorted(found)))


def ratio_point(table: Table, stem: str, num: Key, den: Key, worlds: Worlds | None = None,
                paired: bool = True) -> Point:
    """The ratio of the means of metric ``stem`` at grid point ``num`` over ``den``.

    With ``worlds`` (:func:`baselines.stats.per_world` of the metric's run column): over the
    worlds both points hold when ``paired`` (else over each point's own), with its 95%
    bootstrap interval (:func:`baselines.stats.ratio_interval`) and the per-world ratios
    (``num``'s worlds over ``den``'s mean when not ``paired``). Without: the ratio of the
    summary's means, no interval.
    """
    a, b = table.get(num), table.get(den)
    if a is None or b is None or not b[f"{stem}_mean"] > 0:
        return MISSING
    if worlds is None or num not in worlds or den not in worlds:
        n = min(int(a["runs"]) - int(a.get("errors", 0)), int(b["runs"]) - int(b.get("errors", 0)))
        return Point(Interval(a[f"{stem}_mean"] / b[f"{stem}_mean"], math.nan, math.nan, n))
    x, y = worlds[num], worlds[den]
    value = ratio_interval(x, y, paired)
    if paired:
        dots = tuple(x[w] / y[w] for w in sorted(x) if w in y and y[w] > 0)
    else:
        mean_y = float(np.mean(list(y.values())))
        dots = tuple(x[w] / mean_y for w in sorted(x)) if mean_y > 0 else ()
    return Point(value, dots)


def dodged(ax: Any, series: Series, categories: Sequence[str], styles: Mapping[str, Style]
           ) -> None:
    """Per category one group, per allocator its mean marker with the 95% interval as a bar
    and, to its right, one small hollow marker per world."""
    step = DODGE / max(len(series), 1)
    for j, (name, points) in enumerate(series.items()):
        style = styles[name]
        xs = np.arange(len(points)) + (j - (len(series) - 1) / 2) * step
        ys = np.array([p.value.estimate for p in points], dtype=float)
        low = np.array([p.value.low for p in points], dtype=float)
        high = np.array([p.value.high for p in points], dtype=float)
        err = np.vstack([np.nan_to_num(ys - low), np.nan_to_num(high - ys)])
        ax.errorbar(xs, ys, yerr=err, linestyle="none", markersize=6, capsize=2.5,
                    elinewidth=1.0, zorder=3, **style.as_kwargs())
        world_x: list[np.ndarray] = []
        world_y: list[Sequence[float]] = []
        for x, p in zip(xs, points):
            if not p.worlds:
                continue
            spread = np.linspace(-0.12, 0.12, len(p.worlds)) if len(p.worlds) > 1 else [0.0]
            world_x.append(x + 0.32 * step + np.asarray(spread) * step)
            world_y.append(p.worlds)
        if world_x:  # one artist per allocator: the same markers, drawn much faster
            ax.plot(np.concatenate(world_x), np.concatenate([np.asarray(y, dtype=float)
                                                             for y in world_y]),
                    linestyle="none", marker=style.marker, markersize=3,
                    markerfacecolor="none", markeredgewidth=0.7, color=style.color,
                    alpha=0.75, zorder=2, label="_world")
    ax.set_xticks(range(len(categories)), categories)
    pad = 0.5 if len(categories) == 1 else 0.0  # one category: a group, not the whole width
    ax.set_xlim(-0.5 - pad, len(categories) - 0.5 + pad)
    ax.grid(axis="y", alpha=0.3)


WORLD_HANDLE = (Line2D([], [], linestyle="none", marker="o", markersize=3,
                       markerfacecolor="none", color="0.35"), "one world (small hollow marker)")


def _notes(kind: str, table: Table, allocators: Sequence[str], bars: str = "") -> str:
    """The note under a title: what the markers, bars and small markers are; n."""
    what = "mean over worlds" if kind == "mean" else "ratio of the means over worlds"
    names = set(allocators)
    most = max((int(r["runs"]) - int(r.get("errors", 0)) for (a, _, _), r in table.items()
                if a in names), default=0)
    if most < MIN_WORLDS:
        bars = f"no bars: a 95% interval needs {MIN_WORLDS} worlds or more"
    else:
        bars = f"bars: {INTERVAL_TEXT}" + (f", {bars}" if bars else "")
    return f"markers: {what}; {bars}; {worlds_note(table, allocators)}"


def _fit_width(text: Any, renderer: Any, width: float) -> None:
    """Wrap ``text`` (each of its lines) until it is at most ``width`` pixels wide."""
    original = text.get_text()
    chars = max(len(line) for line in original.split("\n"))
    while text.get_window_extent(renderer).width > width and chars > 10:
        chars -= max(1, chars // 20)
        text.set_text("\n".join(textwrap.fill(p, chars) for p in original.split("\n")))


def _fit_legend(fig: Figure, handles: list[Any], labels: list[str], renderer: Any,
                width: float, y: float) -> Any:
    """A frameless legend centred at the bottom, in as few balanced rows as fit ``width``,
    entries in reading order (row by row)."""
    n = len(labels)
    for ncol in range(n, 0, -1):
        ncol = math.ceil(n / math.ceil(n / ncol))
        order = [k for j in range(ncol) for k in range(j, n, ncol)]  # read row by row
        legend = fig.legend([handles[k] for k in order], [labels[k] for k in order],
                            loc="lower center", frameon=False, bbox_to_anchor=(0.5, y),
                            ncol=ncol)
        if ncol == 1 or legend.get_window_extent(renderer).width <= width:
            legend.set_in_layout(False)
            return legend
        legend.remove()
    raise AssertionError("unreachable")


def frame_figure(fig: Figure, title: str, note: str, axes: Sequence[Any],
           extra: Sequence[tuple[Any, str]] = ()) -> None:
    """Title and note on top, the legend (the axes' entries, then ``extra``) at the bottom,
    panels laid out between them. Entries whose label starts with ``_`` stay out."""
    renderer = fig.canvas.get_renderer()
    width, height = fig.bbox.width, fig.bbox.height
    pad = 6 / 72 * fig.dpi
    top = height - pad
    for text, size, color in ((title, "large", "black"), (note, "small", "0.3")):
        artist = fig.text(0.5, top / height, text, ha="center", va="top", fontsize=size,
                          color=color)
        _fit_width(artist, renderer, width - 2 * pad)
        top -= artist.get_window_extent(renderer).height + pad / 2
    entries: dict[str, Any] = {}
    for ax in axes:
        for h, lab in zip(*ax.get_legend_handles_labels()):
            entries.setdefault(lab, h)
    entries.update({lab: h for h, lab in extra})
    bottom = pad
    if entries:
        legend = _fit_legend(fig, list(entries.values()), list(entries), renderer,
                             width - 2 * pad, pad / height)
        bottom += legend.get_window_extent(renderer).height + pad
    fig.get_layout_engine().set(rect=(0, bottom / height, 1, (top - bottom) / height))


def panels(n: int, sharey: bool, width: float = 5.2, height: float = 3.4
            ) -> tuple[Figure, list[Any]]:
    """A figure of ``n`` panels in two columns (one for a single panel), ``width`` by
    ``height`` inches each; the unused cells of the grid hidden."""
    cols = 1 if n == 1 else 2
    rows = math.ceil(n / cols)
    fig, axes = plt.subplots(rows, cols, figsize=(width * cols, height * rows + 1.6),
                             squeeze=False, sharey=sharey, layout="constrained")
    flat = list(axes.flat)
    for ax in flat[n:]:
        ax.set_visible(False)
    return fig, flat[:n]


def label_panel(ax: Any, i: int, title: str, xlabel: str, ylabel: str, sharey: bool) -> None:
    """Panel (a), (b), ... and its axis labels; with shared y only the left column's."""
    ax.set(title=f"({chr(ord('a') + i)}) {title}", xlabel=xlabel)
    if not sharey or i % 2 == 0:
        ax.set_ylabel(ylabel)


def _has_worlds(series: Series) -> bool:
    return any(p.worlds for points in series.values() for p in points)


def _absolute(table: Table, allocators: Sequence[str], panel_values: Sequence[int],
              xs: Sequence[int], key: Callable[[str, int, int], Key], stem: str,
              words: tuple[str, str, str, str], worlds: Worlds | None, sharey: bool
              ) -> Figure:
    """Mean and 95% interval of ``stem`` against ``xs``, each world beside them, one panel
    per value of ``panel_values``; ``words`` are the title, the panel unit, the x label and
    the y label."""
    title, unit, xlabel, ylabel = words
    styles = styles_of(allocators)
    fig, axes = panels(len(panel_values), sharey)
    dots = False
    for i, (ax, p) in enumerate(zip(axes, panel_values)):
        series = {a: [mean_point(table, stem, key(a, p, x), worlds) for x in xs]
                  for a in allocators}
        dots |= _has_worlds(series)
        dodged(ax, series, [str(x) for x in xs], styles)
        label_panel(ax, i, f"{p} {unit}", xlabel, ylabel, sharey)
    frame_figure(fig, title, _notes("mean", table, allocators), axes,
                 [WORLD_HANDLE] if dots else [])
    return fig


def _relative(table: Table, allocators: Sequence[str], panel_values: Sequence[int],
              xs: Sequence[int], key: Callable[[str, int, int], Key],
              words: tuple[str, str, str, str], worlds: Worlds | None, paired: bool,
              sharey: bool) -> Figure:
    """Completion time at each x over that at the smallest x, one panel per
    ``panel_values``."""
    title, unit, xlabel, ylabel = words
    base, rest = min(xs), [x for x in xs if x != min(xs)]
    styles = styles_of(allocators)
    fig, axes = panels(len(panel_values), sharey)
    dots = False
    for i, (ax, p) in enumerate(zip(axes, panel_values)):
        series = {a: [ratio_point(table, "completion_time", key(a, p, x), key(a, p, base),
                                  worlds, paired) for x in rest] for a in allocators}
        dots |= _has_worlds(series)
        dodged(ax, series, [str(x) for x in rest], styles)
        ax.axhline(1.0, color="0.5", lw=0.8, ls=":")
        label_panel(ax, i, f"{p} {unit}", xlabel, ylabel, sharey)
    how = PAIRED if paired else UNPAIRED
    frame_figure(fig, title, _notes("ratio", table, allocators, how if worlds else ""), axes,
                 [WORLD_HANDLE] if dots else [])
    return fig


def fig_completion_robots_fixed(table: Table, allocators: Sequence[str],
                                robots: Sequence[int], tasks: Sequence[int], *,
                                worlds: Worlds | None = None, sharey: bool = True) -> Figure:
    """Fig. 4.4: completion time (s) against task load, one panel per team size
    (``worlds``: per-world completion times, drawn beside the means)."""
    words = ("Completion time with robot levels fixed", "robots", "tasks",
             "completion time (s)")
    return _absolute(table, allocators, robots, tasks, lambda a, m, n: (a, m, n),
                     "completion_time", words, worlds, sharey)


def fig_ratio_to_fewest_tasks(table: Table, allocators: Sequence[str], robots: Sequence[int],
                              tasks: Sequence[int], *, worlds: Worlds | None = None,
                              sharey: bool = True) -> Figure:
    """Fig. 4.5: completion time relative to the smallest task load (6 in the thesis). The
    tiers hold different worlds, so the interval resamples each tier on its own."""
    base = min(tasks)
    words = (f"Completion time relative to {base} tasks", "robots", "tasks",
             f"completion time / time at {base} tasks")
    return _relative(table, allocators, robots, tasks, lambda a, m, n: (a, m, n), words,
                     worlds, False, sharey)


def fig_completion_tasks_fixed(table: Table, allocators: Sequence[str],
                               robots: Sequence[int], tasks: Sequence[int], *,
                               worlds: Worlds | None = None, sharey: bool = True) -> Figure:
    """Fig. 4.6: completion time (s) against team size, one panel per task load."""
    words = ("Completion time with task load fixed", "tasks", "robots", "completion time (s)")
    return _absolute(table, allocators, tasks, robots, lambda a, n, m: (a, m, n),
                     "completion_time", words, worlds, sharey)


def fig_ratio_to_fewest_robots(table: Table, allocators: Sequence[str],
                               robots: Sequence[int], tasks: Sequence[int], *,
                               worlds: Worlds | None = None, sharey: bool = True) -> Figure:
    """Fig. 4.7: completion time relative to the smallest team (5 robots in the thesis); a
    world serves every team size, so the interval resamples the worlds paired."""
    base = min(robots)
    words = (f"Completion time relative to {base} robots", "tasks", "robots",
             f"completion time / time with {base} robots")
    return _relative(table, allocators, tasks, robots, lambda a, n, m: (a, m, n), words,
                     worlds, True, sharey)


def fig_distance(table: Table, allocators: Sequence[str], robots: Sequence[int],
                 tasks: Sequence[int], *, worlds: Worlds | None = None,
                 sharey: bool = True) -> Figure:
    """Fig. 4.9: distance travelled per robot (m) against task load, one panel per team."""
    words = ("Distance travelled per robot", "robots", "tasks", "distance per robot (m)")
    return _absolute(table, allocators, robots, tasks, lambda a, m, n: (a, m, n),
                     "distance_per_robot", words, worlds, sharey)


def fig_competitive_ratio(summary: Sequence[Mapping[str, Any]], allocators: Sequence[str],
                          robots: Sequence[int], tasks: Sequence[int], *,
                          worlds: Worlds | None = None) -> Figure:
    """Fig. 4.10: mean simulation time per robot over that of the offline Hungarian
    schedule, at every grid point. All allocators run the same episodes, so with ``worlds``
    (of ``mean_sim_time``) the marker is the ratio of the means over the worlds both ran,
    its bar that ratio's paired-bootstrap interval, and the small markers the per-world
    ratios."""
    table, baseline = lookup(summary), "hungarian"
    points = [(m, n) for m in robots for n in tasks]
    others = [a for a in allocators if a != baseline]
    styles = styles_of(allocators)
    many = len(points) > 8  # then one slanted line per label, else two level lines
    width = 0.8 * len(points) + 1.5 if many else 1.1 * len(points) + 1.5
    fig, (ax,) = panels(1, False, width=max(6.5, width), height=3.8)
    series = {a: [ratio_point(table, "sim_time", (a, m, n), (baseline, m, n), worlds)
                  for m, n in points] for a in others}
    names = [point_label(m, n) if many else point_label(m, n).replace(", ", ",\n")
             for m, n in points]
    dodged(ax, series, names, styles)
    line = ax.axhline(1.0, color=style_of(baseline).color, lw=1.0, ls="--")
    if many:
        for tick in ax.get_xticklabels():
            tick.set(rotation=40, ha="right", rotation_mode="anchor")
    ax.set(xlabel="grid point", ylabel="sim time per robot / Hungarian's")
    title = "Competitive ratio of simulation time against the offline Hungarian schedule"
    extra = [(line, f"{legend_label(baseline)} (baseline = 1)")]
    if _has_worlds(series):
        extra.append(WORLD_HANDLE)
    frame_figure(fig, title, _notes("ratio", table, allocators, PAIRED if worlds else ""),
                 [ax], extra)
    return fig


FIGURES = ("fig4_4_completion_robots_fixed", "fig4_5_ratio_to_fewest_tasks",
           "fig4_6_completion_tasks_fixed", "fig4_7_ratio_to_fewest_robots",
           "fig4_9_distance_per_robot", "fig4_10_competitive_ratio")


def write_figures(summary: Sequence[Mapping[str, Any]], out_dir: str | os.PathLike[str], *,
                  runs: Iterable[Mapping[str, Any]] | None = None, sharey: bool = True,
                  dpi: int = 300) -> list[Path]:
    """Draw every figure the summary allows into ``out_dir`` as PNG (``dpi``) and SVG;
    returns the PNG paths.

    ``runs`` (the run rows the summary came from) give each world's marker and the ratio
    figures' intervals; without them the figures draw the summary's means (with their
    intervals) and the ratios of those means alone. ``sharey`` (default True) gives the
    panels of a figure one y scale, so that panels compare at a glance (team size against
    task load); False scales each panel to its own data.
    """
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    table = lookup(summary)
    allocators = allocator_order(s["allocator"] for s in summary)
    robots = sorted({s["robots"] for s in summary})
    tasks = sorted({s["tasks"] for s in summary})
    runs = None if runs is None else list(runs)

    def worlds(stem: str) -> Worlds | None:
        return None if runs is None else per_world(runs, METRICS[stem][0])

    ct, dist, sim = worlds("completion_time"), worlds("distance_per_robot"), worlds("sim_time")
    args = (table, allocators, robots, tasks)
    todo: list[tuple[str, Callable[[], Figure]]] = [
        (FIGURES[0], lambda: fig_completion_robots_fixed(*args, worlds=ct, sharey=sharey)),
        (FIGURES[2], lambda: fig_completion_tasks_fixed(*args, worlds=ct, sharey=sharey)),
        (FIGURES[4], lambda: fig_distance(*args, worlds=dist, sharey=sharey)),
    ]
    if len(tasks) > 1:
        todo.append((FIGURES[1], lambda: fig_ratio_to_fewest_tasks(*args, worlds=ct,
                                                                    sharey=sharey)))
    if len(robots) > 1:
        todo.append((FIGURES[3], lambda: fig_ratio_to_fewest_robots(*args, worlds=ct,
                                                                     sharey=sharey)))
    if "hungarian" in allocators and len(allocators) > 1:
        todo.append((FIGURES[5], lambda: fig_competitive_ratio(summary, allocators, robots,
                                                                tasks, worlds=sim)))
    paths = []
    for name, draw in sorted(todo, key=lambda t: FIGURES.index(t[0])):
        fig = draw()
        fig.savefig(out / f"{name}.png", dpi=dpi)
        fig.savefig(out / f"{name}.svg")
        plt.close(fig)
        paths.append(out / f"{name}.png")
    return paths
