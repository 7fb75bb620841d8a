"""The thesis's figures: files written, non-empty PNGs, what each needs from the grid."""

from __future__ import annotations

import matplotlib.image as mpimg
import numpy as np

from baselines.figures import FIGURES, fig_competitive_ratio, write_figures
from baselines.summary import summarize

from .synthetic import rows

PNG_MAGIC = b"\x89PNG\r\n\x1a\n"


def _check_png(path):
    data = path.read_bytes()
    assert data[:8] == PNG_MAGIC and len(data) > 10_000
    img = mpimg.imread(path)[..., :3]
    assert img.shape[0] > 300 and img.shape[1] > 500
    assert (img < 0.5).mean() > 0.01  # something is drawn: not a blank canvas
    assert path.with_suffix(".svg").stat().st_size > 10_000


def test_all_six_figures_from_a_full_grid(tmp_path):
    paths = write_figures(summarize(rows()), tmp_path)
    assert [p.stem for p in paths] == list(FIGURES)
    for p in paths:
        _check_png(p)


def test_tiny_grid_draws_the_figures_it_can(tiny_outputs):
    names = [p.stem for p in tiny_outputs.figures]
    # one robot count and one task load: no ratio to 6 tasks or to 5 robots
    assert names == ["fig4_4_completion_robots_fixed", "fig4_6_completion_tasks_fixed",
                     "fig4_9_distance_per_robot", "fig4_10_competitive_ratio"]
    for p in tiny_outputs.figures:
        _check_png(p)


def test_competitive_ratio_figure_has_labels_legend_and_the_points():
    summary = summarize(rows())
    fig = fig_competitive_ratio(summary, ["greedy", "auction", "spatial_queue", "hungarian"],
                                [5, 10, 15, 20], [6, 12, 18, 24])
    (ax,) = fig.axes
    assert "Hungarian" in ax.get_ylabel() and ax.get_xlabel() == "robots-tasks"
    labels = [t.get_text() for t in ax.get_legend().get_texts()]
    assert labels == ["DG", "RA", "TM", "H (baseline = 1)"]
    dg = ax.get_lines()[0].get_ydata()
    assert len(dg) == 16 and np.allclose(dg, 1.47)
