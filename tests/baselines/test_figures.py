"""The thesis's figures: files, layout (nothing clipped or covered), what each figure says
(n, abbreviations, error bars), markers not lines, shared y axes and the ratio uncertainties."""

from __future__ import annotations

import inspect
import math

import matplotlib.image as mpimg
import matplotlib.pyplot as plt
import numpy as np
import pytest
from matplotlib.container import ErrorbarContainer
from PIL import Image

from baselines.figures import (
    FIGURES,
    PAIRED,
    PROPAGATED,
    fig_competitive_ratio,
    fig_completion_robots_fixed,
    fig_completion_tasks_fixed,
    fig_distance,
    fig_ratio_to_fewest_robots,
    fig_ratio_to_fewest_tasks,
    legend_label,
    per_world,
    propagated_ratio_sd,
    ratio_point,
    write_figures,
)
from baselines.summary import allocator_order, lookup, summarize

from .synthetic import rows

PNG_MAGIC = b"\x89PNG\r\n\x1a\n"
ROBOTS, TASKS = [5, 10, 15, 20], [6, 12, 18, 24]
SMALL_R, SMALL_T = [5, 10, 15], [6, 12, 18]  # three panels: one of the 2 x 2 stays empty
ALL = ["greedy", "auction", "spatial_queue", "hungarian", "hungarian_online", "lookahead"]


def _check_png(path):
    data = path.read_bytes()
    assert data[:8] == PNG_MAGIC and len(data) > 10_000
    img = mpimg.imread(path)[..., :3]
    assert img.shape[0] > 300 and img.shape[1] > 500
    assert (img < 0.5).mean() > 0.01  # something is drawn: not a blank canvas
    assert path.with_suffix(".svg").stat().st_size > 10_000


def _runs(values, column="completion_time"):
    """Run rows from {(allocator, robots, tasks): [value per world]}; other metrics fixed."""
    out = []
    for (a, m, n), per in values.items():
        for w, v in enumerate(per):
            row = {"allocator": a, "robots": m, "tasks": n, "world": w,
                   "world_file": f"t{n:02d}_w{w:02d}.csv", "completion_time": 100.0,
                   "mean_distance": 50.0, "mean_idle_time": 1.0, "messages_sent": 10,
                   "mean_sim_time": 100.0, "truncated": False, "error": ""}
            row[column] = float(v)
            out.append(row)
    return out


def _draw(kind):
    """Figure ``kind`` from a 3 x 3 synthetic grid with six allocators."""
    runs = rows(methods=ALL, robots=SMALL_R, tasks=SMALL_T)
    summary = summarize(runs)
    table, names = lookup(summary), allocator_order(ALL)
    R, T = SMALL_R, SMALL_T
    draw = {
        "4.4": lambda: fig_completion_robots_fixed(table, names, R, T),
        "4.5": lambda: fig_ratio_to_fewest_tasks(table, names, R, T),
        "4.6": lambda: fig_completion_tasks_fixed(table, names, R, T),
        "4.7": lambda: fig_ratio_to_fewest_robots(
            table, names, R, T, worlds=per_world(runs, "completion_time")),
        "4.9": lambda: fig_distance(table, names, R, T),
        "4.10": lambda: fig_competitive_ratio(summary, names, R, T,
                                              worlds=per_world(runs, "mean_sim_time")),
    }[kind]
    fig = draw()
    fig.canvas.draw()
    return fig


@pytest.fixture(scope="module")
def figures():
    figs = {k: _draw(k) for k in ("4.4", "4.5", "4.6", "4.7", "4.9", "4.10")}
    yield figs
    for fig in figs.values():
        plt.close(fig)


def _axes(fig):
    return [ax for ax in fig.axes if ax.get_visible()]


def _note(fig):
    return " ".join(t.get_text() for t in fig.texts).replace("\n", " ")


def _legend(fig):
    (legend,) = fig.legends
    return [t.get_text() for t in legend.get_texts()]


def _inside(inner, outer, tol=1.0):
    return (inner.x0 >= outer.x0 - tol and inner.y0 >= outer.y0 - tol
            and inner.x1 <= outer.x1 + tol and inner.y1 <= outer.y1 + tol)


def _overlap(a, b):
    return a.x0 < b.x1 and b.x0 < a.x1 and a.y0 < b.y1 and b.y0 < a.y1


KINDS = ("4.4", "4.5", "4.6", "4.7", "4.9", "4.10")


@pytest.mark.parametrize("kind", KINDS)
def test_no_text_is_clipped_and_the_legend_covers_no_panel(figures, kind):
    fig = figures[kind]
    renderer = fig.canvas.get_renderer()
    frame = fig.bbox
    titles = list(fig.texts) + [ax.title for ax in _axes(fig)]
    assert titles and all(_inside(t.get_window_extent(renderer), frame) for t in titles)
    assert _inside(fig.get_tightbbox(renderer).transformed(fig.dpi_scale_trans), frame)
    legend = fig.legends[0].get_window_extent(renderer)
    assert _inside(legend, frame)
    for ax in _axes(fig):
        box = ax.get_tightbbox(renderer)
        assert not _overlap(legend, box)
        assert not any(_overlap(t.get_window_extent(renderer), box) for t in fig.texts)


@pytest.mark.parametrize("robots, tasks", [([5], [6]), ([5, 10], [6, 12])])
def test_competitive_ratio_title_fits_a_narrow_figure(robots, tasks):
    # the small grids give Fig. 4.10 its narrowest width, where its title used to be cut
    summary = summarize(rows(robots=robots, tasks=tasks))
    fig = fig_competitive_ratio(summary, allocator_order(ALL[:4]), robots, tasks)
    fig.canvas.draw()
    renderer = fig.canvas.get_renderer()
    assert all(_inside(t.get_window_extent(renderer), fig.bbox)
               for t in list(fig.texts) + [ax.title for ax in fig.axes])
    assert _inside(fig.legends[0].get_window_extent(renderer), fig.bbox)
    plt.close(fig)


@pytest.mark.parametrize("kind", KINDS)
def test_every_figure_states_n_and_spells_out_the_abbreviations(figures, kind):
    fig = figures[kind]
    assert "n = 2 worlds per grid point" in _note(fig)
    labels = _legend(fig)
    for expected in ("DG = decentralized greedy", "RA = repeated auctions",
                     "TM = spatial queue (transition matrix)", "H-online = Hungarian, online",
                     "lookahead = look-ahead planner"):
        assert expected in labels
    assert any(lab.startswith("H = Hungarian, offline") for lab in labels)


def test_legend_entries_come_from_the_summary_labels():
    assert legend_label("hungarian") == "H = Hungarian, offline"
    assert legend_label("random") == "random = random claims"
    assert legend_label("learned") == "learned = learned policy (RL)"
    assert legend_label("lookahead") == "lookahead = look-ahead planner"
    assert legend_label("mine") == "mine"  # not a registered allocator: its own name


def test_new_allocators_get_their_own_colour_and_marker(figures):
    (ax, *_) = _axes(figures["4.4"])
    styles = {(c.lines[0].get_color(), c.lines[0].get_marker()) for c in ax.containers}
    assert len(styles) == len(ALL)


def test_worlds_per_point_shows_a_range_when_runs_failed():
    runs = rows(methods=("greedy", "hungarian"), robots=(5,), tasks=(6,), worlds=3)
    runs[0]["error"] = "boom"
    summary = summarize(runs)
    fig = fig_completion_robots_fixed(lookup(summary), ["greedy", "hungarian"], [5], [6])
    assert "n = 2-3 worlds per grid point" in _note(fig)
    plt.close(fig)


@pytest.mark.parametrize("kind", KINDS)
def test_markers_with_error_bars_dodged_per_allocator_and_no_lines(figures, kind):
    fig = figures[kind]
    for ax in _axes(fig):
        bars = ax.containers  # no bar charts: every container is a row of error bars
        assert bars and all(isinstance(c, ErrorbarContainer) for c in bars)
        assert all(c.lines[0].get_linestyle() == "None" for c in bars)
        assert not [line for line in ax.lines if line.get_linestyle() not in ("None", ":")
                    and len(line.get_xdata()) > 2]  # nothing joins the categories
        assert all(c.lines[0].get_marker() not in ("", "None", None) for c in bars)
        xs = np.array([c.lines[0].get_xdata() for c in bars], dtype=float)
        # at each category one marker per allocator, all at distinct x, near the category
        assert all(len(set(col)) == len(bars) for col in xs.T)
        assert np.all(np.abs(xs - np.round(xs.mean(axis=0))) < 0.5)
        ticks = [t.get_text() for t in ax.get_xticklabels()]
        assert len(ticks) == xs.shape[1] and all("." not in t for t in ticks)


def test_ratio_figures_leave_out_the_baseline_category(figures):
    (ax, *_) = _axes(figures["4.5"])
    assert [t.get_text() for t in ax.get_xticklabels()] == ["12", "18"]
    (ax, *_) = _axes(figures["4.7"])
    assert [t.get_text() for t in ax.get_xticklabels()] == ["10", "15"]


@pytest.mark.parametrize("sharey", [True, False])
def test_shared_y_axes_are_an_option(sharey):
    summary = summarize(rows(methods=("greedy", "hungarian")))
    fig = fig_distance(lookup(summary), ["greedy", "hungarian"], ROBOTS, TASKS, sharey=sharey)
    first, *rest = _axes(fig)
    assert all(first.get_shared_y_axes().joined(first, ax) == sharey for ax in rest)
    plt.close(fig)
    assert inspect.signature(write_figures).parameters["sharey"].default is True


def test_propagated_ratio_sd_is_the_first_order_formula():
    assert propagated_ratio_sd(10.0, 1.0, 5.0, 0.5) == pytest.approx(2 * math.sqrt(0.02))
    assert propagated_ratio_sd(10.0, 0.0, 5.0, 0.0) == 0.0
    assert math.isnan(propagated_ratio_sd(10.0, 1.0, 0.0, 0.5))


def test_ratio_sd_comes_from_per_world_ratios_when_the_worlds_pair():
    # 10 robots take exactly half the time of 5 in every world: the ratio has no spread
    runs = _runs({("greedy", 5, 6): [100, 200, 300], ("greedy", 10, 6): [50, 100, 150]})
    table = lookup(summarize(runs))
    paired = ratio_point(table, "completion_time", ("greedy", 10, 6), ("greedy", 5, 6),
                         per_world(runs, "completion_time"))
    assert paired == (pytest.approx(0.5), pytest.approx(0.0), PAIRED)
    alone = ratio_point(table, "completion_time", ("greedy", 10, 6), ("greedy", 5, 6))
    assert alone[0] == pytest.approx(0.5) and alone[2] == PROPAGATED
    assert alone[1] == pytest.approx(0.5 * math.hypot(50 / 100, 100 / 200))


def test_tiers_never_pair_so_fig_4_5_propagates():
    runs = _runs({("greedy", 5, 6): [100, 120], ("greedy", 5, 12): [200, 240]})
    table = lookup(summarize(runs))
    _, sd, how = ratio_point(table, "completion_time", ("greedy", 5, 12), ("greedy", 5, 6),
                             per_world(runs, "completion_time"))
    assert how == PROPAGATED and sd > 0


def _half_bars(ax):
    """Per allocator, the half-lengths of its error bars."""
    out = []
    for c in ax.containers:
        (segments,) = [lc.get_segments() for lc in c.lines[2]]
        out.append([(s[1][1] - s[0][1]) / 2 for s in segments])
    return out


def test_ratio_figures_draw_and_name_their_error_bars():
    runs = _runs({("greedy", 5, 6): [100, 200], ("greedy", 10, 6): [50, 100],
                  ("hungarian", 5, 6): [80, 120], ("hungarian", 10, 6): [40, 60]})
    summary = summarize(runs)
    table, names = lookup(summary), ["greedy", "hungarian"]
    paired = fig_ratio_to_fewest_robots(table, names, [5, 10], [6],
                                        worlds=per_world(runs, "completion_time"))
    assert _half_bars(paired.axes[0]) == [[pytest.approx(0.0)], [pytest.approx(0.0, abs=1e-9)]]
    assert PAIRED in _note(paired) and PROPAGATED not in _note(paired)
    alone = fig_ratio_to_fewest_robots(table, names, [5, 10], [6])
    expected = ratio_point(table, "completion_time", ("greedy", 10, 6), ("greedy", 5, 6))[1]
    assert _half_bars(alone.axes[0])[0] == [pytest.approx(expected)] and expected > 0
    assert PROPAGATED in _note(alone)
    sim = _runs({("greedy", 5, 6): [150, 220], ("hungarian", 5, 6): [100, 200]},
                "mean_sim_time")
    ratio = fig_competitive_ratio(summarize(sim), names, [5], [6],
                                  worlds=per_world(sim, "mean_sim_time"))
    sd = float(np.std([1.5, 1.1], ddof=1))
    assert _half_bars(ratio.axes[0]) == [[pytest.approx(sd)]] and PAIRED in _note(ratio)
    for fig in (paired, alone, ratio):
        plt.close(fig)


@pytest.mark.parametrize("kind", ["4.4", "4.6", "4.9"])
def test_absolute_figures_say_their_error_bars_are_one_sd_over_worlds(figures, kind):
    assert "error bars: ±1 s.d. over worlds" in _note(figures[kind])


def test_all_six_figures_from_a_full_grid(tmp_path):
    runs = rows(robots=(5, 10), tasks=(6, 12))
    paths = write_figures(summarize(runs), tmp_path, runs=runs, dpi=100)
    assert [p.stem for p in paths] == list(FIGURES)
    for p in paths:
        _check_png(p)


def test_tiny_grid_draws_the_figures_it_can_at_300_dpi(tiny_outputs):
    names = [p.stem for p in tiny_outputs.figures]
    # one robot count and one task load: no ratio to 6 tasks or to 5 robots
    assert names == ["fig4_4_completion_robots_fixed", "fig4_6_completion_tasks_fixed",
                     "fig4_9_distance_per_robot", "fig4_10_competitive_ratio"]
    for p in tiny_outputs.figures:
        _check_png(p)
        with Image.open(p) as img:
            assert img.info["dpi"] == pytest.approx((300, 300), abs=0.1)
            assert min(img.size) >= 1500  # 5 in or more at 300 dpi


def test_competitive_ratio_figure_has_labels_legend_and_the_points():
    summary = summarize(rows())
    fig = fig_competitive_ratio(summary, ["greedy", "auction", "spatial_queue", "hungarian"],
                                ROBOTS, TASKS)
    (ax,) = fig.axes
    assert "Hungarian" in ax.get_ylabel() and ax.get_xlabel() == "robots-tasks"
    assert _legend(fig) == ["DG = decentralized greedy", "RA = repeated auctions",
                            "TM = spatial queue (transition matrix)",
                            "H = Hungarian, offline (baseline = 1)"]
    dg = ax.containers[0].lines[0].get_ydata()
    assert len(dg) == 16 and np.allclose(dg, 1.47)
    plt.close(fig)
