"""The thesis's figures 4.4-4.7, 4.9 and 4.10 from a summary table (300 dpi PNG and SVG).

Each ``fig_*`` function draws one figure and returns it; :func:`write_figures` draws those the
grid allows (a ratio needs its baseline point) and saves them. Grid points (team sizes, task
tiers) are categories, so every allocator is a row of markers with error bars, dodged
sideways, never a line. Every figure states its number of worlds per grid point (n), what its
error bars are, and, in the legend, the abbreviations (:func:`legend_label`).

Title, note and legend sit in margins measured from their rendered size (long text is
wrapped to the figure's width), and constrained layout places the panels in the rest, so no
text is clipped and the legend never covers data.
"""

from __future__ import annotations

import math
import os
import textwrap
from collections import defaultdict
from collections.abc import Callable, Hashable, Iterable, Mapping, Sequence
from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.figure import Figure  # noqa: E402

from policies import specs  # noqa: E402

from .summary import METRICS, allocator_order, label, lookup  # noqa: E402

# each plug-in's style (policies.spec.Style): what its abbreviation stands for, its colour
# and marker
DESCRIPTIONS = {s.name: s.style.description for s in specs()}
COLORS = {s.name: s.style.color for s in specs()}
MARKERS = {s.name: s.style.marker for s in specs()}
# for allocators without a style of their own, handed out in legend order
SPARE_COLORS = ("#17becf", "#8c564b", "#e377c2", "#7f7f7f", "#bcbd22", "#2ca02c", "#000000")
SPARE_MARKERS = ("v", "P", "h", "<", ">", "*", "p")
Key = tuple[str, int, int]
Table = Mapping[Key, Mapping[str, Any]]
Worlds = Mapping[Key, Mapping[Hashable, float]]
Series = dict[str, list[tuple[float, float]]]  # allocator -> (value, error) per category
DODGE = 0.7  # share of a category's width that one group of markers spans
PAIRED = "±1 s.d. of the per-world ratio (same world in both)"
PROPAGATED = "±1 s.d. propagated to first order from both means' s.d. (worlds independent)"


def legend_label(name: str) -> str:
    """``"DG = decentralized greedy"`` for a known allocator; the label (``summary.label``)
    alone for one without a description, e.g. ``"lookahead"``."""
    short, long = label(name), DESCRIPTIONS.get(name)
    return f"{short} = {long}" if long and long != short else short


def _styles(allocators: Sequence[str]) -> dict[str, dict[str, Any]]:
    spare = iter(range(len(allocators)))
    out = {}
    for name in allocators:
        if name in COLORS:
            color, marker = COLORS[name], MARKERS[name]
        else:
            k = next(spare)
            color = SPARE_COLORS[k % len(SPARE_COLORS)]
            marker = SPARE_MARKERS[k % len(SPARE_MARKERS)]
        out[name] = {"color": color, "marker": marker, "label": legend_label(name)}
    return out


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


def propagated_ratio_sd(num_mean: float, num_sd: float, den_mean: float, den_sd: float
                        ) -> float:
    """First-order s.d. of the ratio R = x / y of two independent quantities:

    ``s.d.(R) = |R| * sqrt((s.d.(x) / mean(x))**2 + (s.d.(y) / mean(y))**2)``
    with ``R = mean(x) / mean(y)``; NaN when a mean is zero or missing.
    """
    if not (num_mean and den_mean) or math.isnan(num_mean) or math.isnan(den_mean):
        return math.nan
    ratio = num_mean / den_mean
    return abs(ratio) * math.hypot(num_sd / num_mean, den_sd / den_mean)


def per_world(runs: Iterable[Mapping[str, Any]], column: str) -> dict[Key, dict[Hashable, float]]:
    """``column`` of the runs that finished, by grid point and world. A world is its tier and
    file (or index), so the same world pairs across allocators and team sizes, never across
    tiers."""
    out: dict[Key, dict[Hashable, float]] = defaultdict(dict)
    for r in runs:
        if r.get("error"):
            continue
        world = (int(r["tasks"]), str(r.get("world_file") or r["world"]))
        out[(r["allocator"], int(r["robots"]), int(r["tasks"]))][world] = float(r[column])
    return dict(out)


def ratio_point(table: Table, stem: str, num: Key, den: Key, worlds: Worlds | None = None
                ) -> tuple[float, float, str]:
    """``(ratio of the means, its s.d., how the s.d. was found)`` of metric ``stem`` at grid
    point ``num`` over ``den``.

    The s.d. is that of the per-world ratios when ``worlds`` (:func:`per_world`) holds at
    least two worlds run at both points (``PAIRED``), else the first-order propagation of the
    two s.d.s of the summary (:func:`propagated_ratio_sd`, ``PROPAGATED``).
    """
    a, b = table.get(num), table.get(den)
    if a is None or b is None or not b[f"{stem}_mean"] > 0:
        return math.nan, math.nan, ""
    ratio = a[f"{stem}_mean"] / b[f"{stem}_mean"]
    if worlds is not None:
        x, y = worlds.get(num, {}), worlds.get(den, {})
        pairs = [x[w] / y[w] for w in x.keys() & y.keys() if y[w] > 0]
        if len(pairs) >= 2:
            return ratio, float(np.std(pairs, ddof=1)), PAIRED
    sd = propagated_ratio_sd(a[f"{stem}_mean"], a[f"{stem}_std"], b[f"{stem}_mean"],
                             b[f"{stem}_std"])
    return ratio, sd, PROPAGATED


def _dodged(ax: Any, series: Series, categories: Sequence[str],
            styles: Mapping[str, Mapping[str, Any]]) -> None:
    """One group of markers with error bars per category, one marker per allocator."""
    step = DODGE / max(len(series), 1)
    for j, (name, points) in enumerate(series.items()):
        shift = (j - (len(series) - 1) / 2) * step
        ys, errs = zip(*points) if points else ((), ())
        ax.errorbar([i + shift for i in range(len(points))], ys, yerr=errs, linestyle="none",
                    markersize=6, capsize=2.5, elinewidth=1.0, **styles[name])
    ax.set_xticks(range(len(categories)), categories)
    ax.set_xlim(-0.5, len(categories) - 0.5)
    ax.grid(axis="y", alpha=0.3)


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


def _frame(fig: Figure, title: str, note: str, axes: Sequence[Any],
           extra: Sequence[tuple[Any, str]] = ()) -> None:
    """Title and note on top, the legend (the axes' entries, then ``extra``) at the bottom,
    panels laid out between them."""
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


def _panels(n: int, sharey: bool, width: float = 5.2, height: float = 3.4
            ) -> tuple[Figure, list[Any]]:
    cols = 1 if n == 1 else 2
    rows = math.ceil(n / cols)
    fig, axes = plt.subplots(rows, cols, figsize=(width * cols, height * rows + 1.6),
                             squeeze=False, sharey=sharey, layout="constrained")
    flat = list(axes.flat)
    for ax in flat[n:]:
        ax.set_visible(False)
    return fig, flat[:n]


def _label(ax: Any, i: int, title: str, xlabel: str, ylabel: str, sharey: bool) -> None:
    """Panel (a), (b), ... and its axis labels; with shared y only the left column's."""
    ax.set(title=f"({chr(ord('a') + i)}) {title}", xlabel=xlabel)
    if not sharey or i % 2 == 0:
        ax.set_ylabel(ylabel)


def _absolute(table: Table, allocators: Sequence[str], panels: Sequence[int],
              xs: Sequence[int], key: Callable[[str, int, int], Key], stem: str,
              words: tuple[str, str, str, str], sharey: bool) -> Figure:
    """Mean ± s.d. of ``stem`` against ``xs``, one panel per value of ``panels``; ``words``
    are the title, the panel unit, the x label and the y label."""
    title, unit, xlabel, ylabel = words
    styles = _styles(allocators)
    fig, axes = _panels(len(panels), sharey)
    for i, (ax, p) in enumerate(zip(axes, panels)):
        rows = {a: [table.get(key(a, p, x)) for x in xs] for a in allocators}
        series = {a: [(r[f"{stem}_mean"], r[f"{stem}_std"]) if r else (math.nan, math.nan)
                      for r in rs] for a, rs in rows.items()}
        _dodged(ax, series, [str(x) for x in xs], styles)
        _label(ax, i, f"{p} {unit}", xlabel, ylabel, sharey)
    note = (f"markers: mean over worlds; error bars: ±1 s.d. over worlds; "
            f"{worlds_note(table, allocators)}")
    _frame(fig, title, note, axes)
    return fig


def _relative(table: Table, allocators: Sequence[str], panels: Sequence[int],
              xs: Sequence[int], key: Callable[[str, int, int], Key],
              words: tuple[str, str, str, str], worlds: Worlds | None, sharey: bool) -> Figure:
    """Completion time at each x over that at the smallest x, one panel per ``panels``."""
    title, unit, xlabel, ylabel = words
    base, rest = min(xs), [x for x in xs if x != min(xs)]
    styles = _styles(allocators)
    fig, axes = _panels(len(panels), sharey)
    methods: set[str] = set()
    for i, (ax, p) in enumerate(zip(axes, panels)):
        series: Series = {}
        for a in allocators:
            points = [ratio_point(table, "completion_time", key(a, p, x), key(a, p, base),
                                  worlds) for x in rest]
            methods.update(m for _, _, m in points if m)
            series[a] = [(r, sd) for r, sd, _ in points]
        _dodged(ax, series, [str(x) for x in rest], styles)
        ax.axhline(1.0, color="0.5", lw=0.8, ls=":")
        _label(ax, i, f"{p} {unit}", xlabel, ylabel, sharey)
    _frame(fig, title, _ratio_note(methods, table, allocators), axes)
    return fig


def _ratio_note(methods: set[str], table: Table, allocators: Sequence[str]) -> str:
    bars = "; or ".join(m for m in (PAIRED, PROPAGATED) if m in methods) or "none"
    return (f"markers: ratio of the means over worlds; error bars: {bars}; "
            f"{worlds_note(table, allocators)}")


def fig_completion_robots_fixed(table: Table, allocators: Sequence[str],
                                robots: Sequence[int], tasks: Sequence[int], *,
                                sharey: bool = True) -> Figure:
    """Fig. 4.4: completion time (s) against task load, one panel per team size."""
    words = ("Completion time with robot levels fixed", "robots", "tasks",
             "completion time (s)")
    return _absolute(table, allocators, robots, tasks, lambda a, m, n: (a, m, n),
                     "completion_time", words, sharey)


def fig_ratio_to_fewest_tasks(table: Table, allocators: Sequence[str], robots: Sequence[int],
                              tasks: Sequence[int], *, worlds: Worlds | None = None,
                              sharey: bool = True) -> Figure:
    """Fig. 4.5: completion time relative to the smallest task load (6 in the thesis). The
    tiers hold different worlds, so the error bars are always propagated."""
    base = min(tasks)
    words = (f"Completion time relative to {base} tasks", "robots", "tasks",
             f"completion time / time at {base} tasks")
    return _relative(table, allocators, robots, tasks, lambda a, m, n: (a, m, n), words,
                     worlds, sharey)


def fig_completion_tasks_fixed(table: Table, allocators: Sequence[str],
                               robots: Sequence[int], tasks: Sequence[int], *,
                               sharey: bool = True) -> Figure:
    """Fig. 4.6: completion time (s) against team size, one panel per task load."""
    words = ("Completion time with task load fixed", "tasks", "robots", "completion time (s)")
    return _absolute(table, allocators, tasks, robots, lambda a, n, m: (a, m, n),
                     "completion_time", words, sharey)


def fig_ratio_to_fewest_robots(table: Table, allocators: Sequence[str],
                               robots: Sequence[int], tasks: Sequence[int], *,
                               worlds: Worlds | None = None, sharey: bool = True) -> Figure:
    """Fig. 4.7: completion time relative to the smallest team (5 robots in the thesis); a
    world serves every team size, so with ``worlds`` the error bars come from its ratios."""
    base = min(robots)
    words = (f"Completion time relative to {base} robots", "tasks", "robots",
             f"completion time / time with {base} robots")
    return _relative(table, allocators, tasks, robots, lambda a, n, m: (a, m, n), words,
                     worlds, sharey)


def fig_distance(table: Table, allocators: Sequence[str], robots: Sequence[int],
                 tasks: Sequence[int], *, sharey: bool = True) -> Figure:
    """Fig. 4.9: distance travelled per robot (m) against task load, one panel per team."""
    words = ("Distance travelled per robot", "robots", "tasks", "distance per robot (m)")
    return _absolute(table, allocators, robots, tasks, lambda a, m, n: (a, m, n),
                     "distance_per_robot", words, sharey)


def fig_competitive_ratio(summary: Sequence[Mapping[str, Any]], allocators: Sequence[str],
                          robots: Sequence[int], tasks: Sequence[int], *,
                          worlds: Worlds | None = None) -> Figure:
    """Fig. 4.10: mean simulation time per robot over that of the offline Hungarian
    schedule, at every grid point (robots-tasks). All allocators run the same episodes, so
    with ``worlds`` (of ``mean_sim_time``) the error bars come from the per-world ratios."""
    table, baseline = lookup(summary), "hungarian"
    points = [(m, n) for m in robots for n in tasks]
    others = [a for a in allocators if a != baseline]
    styles = _styles(allocators)
    fig, (ax,) = _panels(1, False, width=max(6.5, 0.7 * len(points) + 1.5), height=3.8)
    methods: set[str] = set()
    series: Series = {}
    for a in others:
        found = [ratio_point(table, "sim_time", (a, m, n), (baseline, m, n), worlds)
                 for m, n in points]
        methods.update(k for _, _, k in found if k)
        series[a] = [(r, sd) for r, sd, _ in found]
    _dodged(ax, series, [f"{m}-{n}" for m, n in points], styles)
    line = ax.axhline(1.0, color=_styles([baseline])[baseline]["color"], lw=1.0, ls="--")
    if len(points) > 8:
        ax.tick_params(axis="x", labelrotation=45)
    ax.set(xlabel="robots-tasks", ylabel="sim time per robot / Hungarian's")
    title = "Competitive ratio of simulation time against the offline Hungarian schedule"
    _frame(fig, title, _ratio_note(methods, table, allocators), [ax],
           [(line, f"{legend_label(baseline)} (baseline = 1)")])
    return fig


FIGURES = ("fig4_4_completion_robots_fixed", "fig4_5_ratio_to_fewest_tasks",
           "fig4_6_completion_tasks_fixed", "fig4_7_ratio_to_fewest_robots",
           "fig4_9_distance_per_robot", "fig4_10_competitive_ratio")


def write_figures(summary: Sequence[Mapping[str, Any]], out_dir: str | os.PathLike[str], *,
                  runs: Iterable[Mapping[str, Any]] | None = None, sharey: bool = True,
                  dpi: int = 300) -> list[Path]:
    """Draw every figure the summary allows into ``out_dir`` as PNG (``dpi``) and SVG;
    returns the PNG paths.

    ``runs`` (the run rows the summary came from) gives the ratio figures 4.7 and 4.10 error
    bars from the per-world ratios; without them the two s.d.s are propagated. ``sharey``
    (default True) gives the panels of a figure one y scale, so that panels compare at a
    glance (team size against task load); False scales each panel to its own data.
    """
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    table = lookup(summary)
    allocators = allocator_order(s["allocator"] for s in summary)
    robots = sorted({s["robots"] for s in summary})
    tasks = sorted({s["tasks"] for s in summary})
    runs = None if runs is None else list(runs)
    ct = None if runs is None else per_world(runs, METRICS["completion_time"][0])
    sim = None if runs is None else per_world(runs, METRICS["sim_time"][0])
    args = (table, allocators, robots, tasks)
    todo: list[tuple[str, Callable[[], Figure]]] = [
        (FIGURES[0], lambda: fig_completion_robots_fixed(*args, sharey=sharey)),
        (FIGURES[2], lambda: fig_completion_tasks_fixed(*args, sharey=sharey)),
        (FIGURES[4], lambda: fig_distance(*args, sharey=sharey)),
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
