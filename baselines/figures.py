"""The thesis's figures 4.4-4.7, 4.9 and 4.10 from a summary table (PNG and SVG).

Each ``fig_*`` function draws one figure and returns it; :func:`write_figures` draws those the
grid allows (a ratio needs its baseline point) and saves them. Labels follow the thesis:
DG = greedy, RA = auction, TM = spatial queue, H = Hungarian, plus H-online.
"""

from __future__ import annotations

import math
import os
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
from matplotlib.figure import Figure  # noqa: E402

from .summary import allocator_order, competitive_ratios, label, lookup  # noqa: E402

COLORS = {"greedy": "#1f4e9c", "auction": "#c0392b", "spatial_queue": "#7fae3a",
          "hungarian": "#6c4a9e", "hungarian_online": "#e69f00"}
MARKERS = {"greedy": "D", "auction": "s", "spatial_queue": "^", "hungarian": "x",
           "hungarian_online": "o"}
Table = Mapping[tuple[str, int, int], Mapping[str, Any]]
SD = " (mean ± s.d. over worlds)"


def _style(name: str) -> dict[str, Any]:
    return {"color": COLORS.get(name, "#555555"), "label": label(name)}


def _grid_axes(n: int, title: str) -> tuple[Figure, list[Any]]:
    cols = 1 if n == 1 else 2
    rows = math.ceil(n / cols)
    fig, axes = plt.subplots(rows, cols, figsize=(5.2 * cols, 3.6 * rows + 0.6),
                             squeeze=False, constrained_layout=True)
    flat = list(axes.flat)
    for ax in flat[n:]:
        ax.set_visible(False)
    fig.suptitle(title)
    return fig, flat[:n]


def _legend(fig: Figure, axes: Sequence[Any]) -> None:
    handles, labels = axes[0].get_legend_handles_labels()
    fig.legend(handles, labels, loc="outside lower center", ncol=len(labels), frameon=False)


def _bars(ax: Any, table: Table, allocators: Sequence[str], xs: Sequence[int],
          key: Callable[[str, int], tuple[str, int, int]], stem: str) -> None:
    width = 0.8 / len(allocators)
    for j, name in enumerate(allocators):
        rows = [table.get(key(name, x)) for x in xs]
        means = [r[f"{stem}_mean"] if r else math.nan for r in rows]
        stds = [r[f"{stem}_std"] if r else 0.0 for r in rows]
        pos = [i + (j - (len(allocators) - 1) / 2) * width for i in range(len(xs))]
        ax.bar(pos, means, width, yerr=stds, capsize=2, error_kw={"lw": 0.8},
               **_style(name))
    ax.set_xticks(range(len(xs)), [str(x) for x in xs])
    ax.grid(axis="y", alpha=0.3)


def _lines(ax: Any, table: Table, allocators: Sequence[str], xs: Sequence[int],
           key: Callable[[str, int], tuple[str, int, int]], base: int) -> None:
    for name in allocators:
        ref = table.get(key(name, base))
        ys = []
        for x in xs:
            row = table.get(key(name, x))
            ok = ref and row and ref["completion_time_mean"] > 0
            ys.append(row["completion_time_mean"] / ref["completion_time_mean"]
                      if ok else math.nan)
        ax.plot(xs, ys, marker=MARKERS.get(name, "o"), **_style(name))
    ax.axhline(1.0, color="0.5", lw=0.8, ls=":")
    ax.set_xticks(list(xs))
    ax.grid(alpha=0.3)


def _panel(letter: int, text: str) -> str:
    return f"({'abcdefgh'[letter]}) {text}"


def fig_completion_robots_fixed(table: Table, allocators: Sequence[str],
                                robots: Sequence[int], tasks: Sequence[int]) -> Figure:
    """Fig. 4.4: completion time (s) against task load, one panel per team size."""
    fig, axes = _grid_axes(len(robots), "Completion time with robot levels fixed" + SD)
    for i, (ax, m) in enumerate(zip(axes, robots)):
        _bars(ax, table, allocators, tasks, lambda a, n, m=m: (a, m, n), "completion_time")
        ax.set(title=_panel(i, f"{m} robots"), xlabel="tasks", ylabel="completion time (s)")
    _legend(fig, axes)
    return fig


def fig_ratio_to_fewest_tasks(table: Table, allocators: Sequence[str], robots: Sequence[int],
                              tasks: Sequence[int]) -> Figure:
    """Fig. 4.5: completion time relative to the smallest task load (6 in the thesis)."""
    base = min(tasks)
    fig, axes = _grid_axes(len(robots), f"Completion time relative to {base} tasks")
    for i, (ax, m) in enumerate(zip(axes, robots)):
        _lines(ax, table, allocators, tasks, lambda a, n, m=m: (a, m, n), base)
        ax.set(title=_panel(i, f"{m} robots"), xlabel="tasks",
               ylabel=f"completion time / time at {base} tasks")
    _legend(fig, axes)
    return fig


def fig_completion_tasks_fixed(table: Table, allocators: Sequence[str],
                               robots: Sequence[int], tasks: Sequence[int]) -> Figure:
    """Fig. 4.6: completion time (s) against team size, one panel per task load."""
    fig, axes = _grid_axes(len(tasks), "Completion time with task load fixed" + SD)
    for i, (ax, n) in enumerate(zip(axes, tasks)):
        _bars(ax, table, allocators, robots, lambda a, m, n=n: (a, m, n), "completion_time")
        ax.set(title=_panel(i, f"{n} tasks"), xlabel="robots", ylabel="completion time (s)")
    _legend(fig, axes)
    return fig


def fig_ratio_to_fewest_robots(table: Table, allocators: Sequence[str],
                               robots: Sequence[int], tasks: Sequence[int]) -> Figure:
    """Fig. 4.7: completion time relative to the smallest team (5 robots in the thesis)."""
    base = min(robots)
    fig, axes = _grid_axes(len(tasks), f"Completion time relative to {base} robots")
    for i, (ax, n) in enumerate(zip(axes, tasks)):
        _lines(ax, table, allocators, robots, lambda a, m, n=n: (a, m, n), base)
        ax.set(title=_panel(i, f"{n} tasks"), xlabel="robots",
               ylabel=f"completion time / time with {base} robots")
    _legend(fig, axes)
    return fig


def fig_distance(table: Table, allocators: Sequence[str], robots: Sequence[int],
                 tasks: Sequence[int]) -> Figure:
    """Fig. 4.9: distance travelled per robot (m) against task load, one panel per team."""
    fig, axes = _grid_axes(len(robots), "Distance travelled per robot" + SD)
    for i, (ax, m) in enumerate(zip(axes, robots)):
        _bars(ax, table, allocators, tasks, lambda a, n, m=m: (a, m, n),
              "distance_per_robot")
        ax.set(title=_panel(i, f"{m} robots"), xlabel="tasks",
               ylabel="distance per robot (m)")
    _legend(fig, axes)
    return fig


def fig_competitive_ratio(summary: Sequence[Mapping[str, Any]], allocators: Sequence[str],
                          robots: Sequence[int], tasks: Sequence[int]) -> Figure:
    """Fig. 4.10: mean simulation time per robot over that of the offline Hungarian
    schedule, at every grid point (robots-tasks)."""
    ratios = competitive_ratios(summary)
    points = [(m, n) for m in robots for n in tasks]
    fig, ax = plt.subplots(figsize=(max(6.0, 0.55 * len(points) + 2), 4.2),
                           constrained_layout=True)
    xs = range(len(points))
    for name in allocators:
        if name == "hungarian":
            continue
        ys = [ratios.get((name, m, n), math.nan) for m, n in points]
        ax.plot(xs, ys, marker=MARKERS.get(name, "o"), **_style(name))
    ax.axhline(1.0, color=COLORS["hungarian"], lw=1.0, ls="--", label="H (baseline = 1)")
    ax.set_xticks(list(xs), [f"{m}-{n}" for m, n in points], rotation=45, ha="right")
    ax.set(xlabel="robots-tasks", ylabel="sim time per robot / Hungarian's",
           title="Competitive ratio of simulation time against the Hungarian schedule")
    ax.grid(alpha=0.3)
    ax.legend(loc="upper left", frameon=False)
    return fig


FIGURES = ("fig4_4_completion_robots_fixed", "fig4_5_ratio_to_fewest_tasks",
           "fig4_6_completion_tasks_fixed", "fig4_7_ratio_to_fewest_robots",
           "fig4_9_distance_per_robot", "fig4_10_competitive_ratio")


def write_figures(summary: Sequence[Mapping[str, Any]], out_dir: str | os.PathLike[str]
                  ) -> list[Path]:
    """Draw every figure the summary allows into ``out_dir`` as PNG and SVG; returns the
    PNG paths."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    table = lookup(summary)
    allocators = allocator_order(s["allocator"] for s in summary)
    robots = sorted({s["robots"] for s in summary})
    tasks = sorted({s["tasks"] for s in summary})
    todo: list[tuple[str, Callable[[], Figure]]] = [
        (FIGURES[0], lambda: fig_completion_robots_fixed(table, allocators, robots, tasks)),
        (FIGURES[2], lambda: fig_completion_tasks_fixed(table, allocators, robots, tasks)),
        (FIGURES[4], lambda: fig_distance(table, allocators, robots, tasks)),
    ]
    if len(tasks) > 1:
        todo.append((FIGURES[1], lambda: fig_ratio_to_fewest_tasks(table, allocators, robots,
                                                                    tasks)))
    if len(robots) > 1:
        todo.append((FIGURES[3], lambda: fig_ratio_to_fewest_robots(table, allocators, robots,
                                                                     tasks)))
    if "hungarian" in allocators and len(allocators) > 1:
        todo.append((FIGURES[5], lambda: fig_competitive_ratio(summary, allocators, robots,
                                                                tasks)))
    paths = []
    for name, draw in sorted(todo, key=lambda t: FIGURES.index(t[0])):
        fig = draw()
        for suffix in (".png", ".svg"):
            fig.savefig(out / f"{name}{suffix}", dpi=120)
        plt.close(fig)
        paths.append(out / f"{name}.png")
    return paths
