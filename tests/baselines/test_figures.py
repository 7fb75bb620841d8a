"""The thesis's figures: files, layout (nothing clipped or covered), what each figure says
(n, abbreviations, intervals), markers not lines, each world beside its mean, shared y axes,
the ratio intervals, category labels and the palette."""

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
    UNPAIRED,
    fig_competitive_ratio,
    fig_completion_robots_fixed,
    fig_completion_tasks_fixed,
    fig_distance,
    fig_ratio_to_fewest_robots,
    fig_ratio_to_fewest_tasks,
    ratio_point,
    write_figures,
)
from baselines.stats import INTERVAL_TEXT, per_world, ratio_interval
from baselines.styles import allocator_order, colours, legend_label, style_of, styles_of
from baselines.summary import lookup, point_label, summarize
from mrta_env.render import palette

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


WORLDS = 5  # per grid point: the fewest that get an interval


def _draw(kind):
    """Figure ``kind`` from a 3 x 3 synthetic grid with six allocators and 5 worlds."""
    runs = rows(methods=ALL, robots=SMALL_R, tasks=SMALL_T, worlds=WORLDS)
    summary = summarize(runs)
    table, names = lookup(summary), allocator_order(ALL)
    R, T = SMALL_R, SMALL_T
    ct = per_world(runs, "completion_time")
    draw = {
        "4.4": lambda: fig_completion_robots_fixed(table, names, R, T, worlds=ct),
        "4.5": lambda: fig_ratio_to_fewest_tasks(table, names, R, T, worlds=ct),
        "4.6": lambda: fig_completion_tasks_fixed(table, names, R, T, worlds=ct),
        "4.7": lambda: fig_ratio_to_fewest_robots(table, names, R, T, worlds=ct),
        "4.9": lambda: fig_distance(table, names, R, T,
                                    worlds=per_world(runs, "mean_distance")),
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
    assert f"n = {WORLDS} worlds per grid point" in _note(fig)
    assert INTERVAL_TEXT in _note(fig)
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


def _bar_ends(ax):
    """Per allocator, the (low, high) ends of its bars at each category."""
    out = []
    for c in ax.containers:
        (segments,) = [lc.get_segments() for lc in c.lines[2]]
        out.append([(s[0][1], s[1][1]) for s in segments])
    return out


def _world_markers(ax, style):
    """The small hollow markers of one allocator's style: (x, y) pairs."""
    out = []
    for line in ax.lines:
        if (line.get_label() == "_world" and line.get_color() == style.color
                and line.get_marker() == style.marker):
            out += list(zip(line.get_xdata(), line.get_ydata()))
    return out


def test_each_world_is_drawn_beside_its_mean():
    values = {("greedy", 5, 6): [90, 95, 100, 105, 135], ("greedy", 5, 12): [200] * 5}
    runs = _runs(values)
    fig = fig_completion_robots_fixed(lookup(summarize(runs)), ["greedy"], [5], [6, 12],
                                      worlds=per_world(runs, "completion_time"))
    (ax,) = _axes(fig)
    dots = _world_markers(ax, style_of("greedy"))
    assert sorted(y for _, y in dots) == sorted([*values[("greedy", 5, 6)], *[200] * 5])
    means = ax.containers[0].lines[0].get_xdata()
    for x, y in dots:  # beside its own category's mean, to its right
        k = 0 if y < 150 else 1
        assert 0 < x - means[k] < 0.5
    assert "one world (small hollow marker)" in _legend(fig)
    assert ax.containers[0].lines[0].get_ydata()[0] == pytest.approx(105.0)
    plt.close(fig)


def test_absolute_bars_are_the_summarys_95_percent_interval():
    runs = _runs({("greedy", 5, 6): [90, 95, 100, 105, 135]})
    table = lookup(summarize(runs))
    fig = fig_completion_robots_fixed(table, ["greedy"], [5], [6])
    (ax,) = _axes(fig)
    row = table[("greedy", 5, 6)]
    (low, high), = _bar_ends(ax)[0]
    assert (low, high) == (pytest.approx(row["completion_time_ci_low"]),
                           pytest.approx(row["completion_time_ci_high"]))
    assert low < row["completion_time_mean"] < high
    plt.close(fig)


def test_below_five_worlds_no_interval_is_drawn():
    runs = _runs({("greedy", 5, 6): [90, 95, 100, 140]})
    fig = fig_completion_robots_fixed(lookup(summarize(runs)), ["greedy"], [5], [6])
    (ax,) = _axes(fig)
    (low, high), = _bar_ends(ax)[0]
    assert low == high == pytest.approx(106.25)  # a bar of length 0: the mean alone
    assert "no bars: a 95% interval needs 5 worlds or more" in _note(fig)
    plt.close(fig)


def test_paired_ratio_is_the_ratio_of_means_with_that_ratios_interval():
    # the mean of the per-world ratios (1.35) is not the ratio of the means (1.2): the
    # marker must be the latter, and its bar the interval of the same ratio
    sim = {("greedy", 5, 6): [100, 110, 120, 300, 330], ("hungarian", 5, 6): [50, 55, 60, 300, 330]}
    runs = _runs(sim, "mean_sim_time")
    worlds = per_world(runs, "mean_sim_time")
    summary = summarize(runs)
    fig = fig_competitive_ratio(summary, ["greedy", "hungarian"], [5], [6], worlds=worlds)
    (ax,) = fig.axes
    marker = ax.containers[0].lines[0].get_ydata()[0]
    assert marker == pytest.approx(sum(sim[("greedy", 5, 6)]) / sum(sim[("hungarian", 5, 6)]))
    expected = ratio_interval(worlds[("greedy", 5, 6)], worlds[("hungarian", 5, 6)], True)
    (low, high), = _bar_ends(ax)[0]
    assert (low, high) == (pytest.approx(expected.low), pytest.approx(expected.high))
    assert low < marker < high
    dots = sorted(y for _, y in _world_markers(ax, style_of("greedy")))
    assert dots == pytest.approx(sorted([2.0, 2.0, 2.0, 1.0, 1.0]))  # per-world ratios
    assert PAIRED in _note(fig)
    plt.close(fig)


def test_paired_ratio_has_no_spread_when_every_world_has_the_same_ratio():
    runs = _runs({("greedy", 5, 6): [100, 200, 300, 400, 500],
                  ("greedy", 10, 6): [50, 100, 150, 200, 250]})
    point = ratio_point(lookup(summarize(runs)), "completion_time", ("greedy", 10, 6),
                        ("greedy", 5, 6), per_world(runs, "completion_time"))
    assert (point.value.estimate, point.value.low, point.value.high) == (
        pytest.approx(0.5), pytest.approx(0.5), pytest.approx(0.5))
    assert point.worlds == pytest.approx([0.5] * 5)


def test_tiers_never_pair_so_fig_4_5_resamples_them_apart():
    runs = _runs({("greedy", 5, 6): [100, 110, 120, 130, 140],
                  ("greedy", 5, 12): [200, 220, 240, 260, 280]})
    table, worlds = lookup(summarize(runs)), per_world(runs, "completion_time")
    unpaired = ratio_point(table, "completion_time", ("greedy", 5, 12), ("greedy", 5, 6),
                           worlds, paired=False)
    paired = ratio_point(table, "completion_time", ("greedy", 5, 12), ("greedy", 5, 6),
                         worlds)  # worlds of two tiers share no key: nothing pairs
    assert unpaired.value.estimate == pytest.approx(2.0) and unpaired.value.low < 2.0
    assert paired.value.n == 0 and math.isnan(paired.value.estimate)
    fig = fig_ratio_to_fewest_tasks(table, ["greedy"], [5], [6, 12], worlds=worlds)
    assert UNPAIRED in _note(fig)
    (ax,) = _axes(fig)
    assert ax.containers[0].lines[0].get_ydata()[0] == pytest.approx(2.0)
    plt.close(fig)


def test_a_single_category_is_a_group_in_the_middle_of_its_panel():
    runs = rows(methods=("greedy", "auction", "hungarian"), robots=(5,), tasks=(6,), worlds=5)
    summary = summarize(runs)
    fig = fig_competitive_ratio(summary, ["greedy", "auction", "hungarian"], [5], [6],
                                worlds=per_world(runs, "mean_sim_time"))
    (ax,) = fig.axes
    lo, hi = ax.get_xlim()
    xs = [x for c in ax.containers for x in c.lines[0].get_xdata()]
    assert [t.get_text() for t in ax.get_xticklabels()] == ["5 robots,\n6 tasks"]
    assert max(xs) - min(xs) < 0.25 * (hi - lo)  # the markers form one group
    assert lo < min(xs) and max(xs) < hi and abs((lo + hi) / 2) < 1e-9
    plt.close(fig)


def test_grid_points_read_robots_and_tasks():
    assert point_label(5, 6) == "5 robots, 6 tasks"
    assert point_label(1, 1) == "1 robot, 1 task"


def test_figures_take_every_colour_from_the_okabe_ito_palette(figures):
    okabe = {palette.hex_colour(c) for c in palette.OKABE_ITO.values()}
    for kind in KINDS:
        for ax in _axes(figures[kind]):
            assert {c.lines[0].get_color() for c in ax.containers} <= okabe
    # each plug-in's own colour (its spec's style) is one of the palette's
    assert all(palette.is_palette_colour(tuple(int(c[k:k + 2], 16) for k in (1, 3, 5)))
               for c in colours().values())
    # one palette for figures and video: the same hues, from mrta_env.render.palette
    from mrta_env.render.renderer import STATUS_COLOURS, TASK_WAITING
    from mrta_env.sim.records import Status

    assert style_of("auction").color == palette.hex_colour(TASK_WAITING)
    assert style_of("greedy").color == palette.hex_colour(STATUS_COLOURS[Status.ASSIGNED])
    spares = styles_of(["lookahead", "random", "learned", "dplan"])
    assert len({(s.color, s.marker) for s in spares.values()}) == 4
    # every plug-in apart by its colour and marker together (ten allocators, eight hues)
    every = colours()
    assert len({(style_of(n).color, style_of(n).marker) for n in every}) == len(every)


@pytest.mark.parametrize("kind", ["4.4", "4.6", "4.9"])
def test_absolute_figures_say_their_bars_are_95_percent_intervals(figures, kind):
    note = _note(figures[kind])
    assert "markers: mean over worlds; bars: 95% confidence interval, percentile bootstrap" \
        in note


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
    assert "Hungarian" in ax.get_ylabel() and ax.get_xlabel() == "grid point"
    assert _legend(fig) == ["DG = decentralized greedy", "RA = repeated auctions",
                            "TM = spatial queue (transition matrix)",
                            "H = Hungarian, offline (baseline = 1)"]
    dg = ax.containers[0].lines[0].get_ydata()
    assert len(dg) == 16 and np.allclose(dg, 1.47)
    ticks = [t.get_text() for t in ax.get_xticklabels()]
    assert ticks[0] == "5 robots, 6 tasks" and ticks[-1] == "20 robots, 24 tasks"
    assert not any("-" in t for t in ticks)
    plt.close(fig)


def test_variants_get_styles_apart_when_the_palette_is_taken():
    # the registry's allocators take all eight hues: a figure of the thesis grid (its
    # variants included) still gives every line a style of its own, in the palette
    from baselines.grid import named_grid

    names = list(dict.fromkeys([*named_grid("thesis").policies, "cbba", "dplan", "learned"]))
    styles = styles_of(names)
    assert len({(s.color, s.marker) for s in styles.values()}) == len(names)
    okabe = {palette.hex_colour(c) for c in palette.OKABE_ITO.values()}
    assert {s.color for s in styles.values()} <= okabe | {palette.hex_colour(palette.DARK_GREY)}
