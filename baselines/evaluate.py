"""The evaluation pipeline: run a grid, then write the summary, the figures and the report.

>>> from baselines.evaluate import evaluate
>>> from baselines.grid import named_grid
>>> outputs = evaluate(named_grid("small"), "out/eval-small", jobs=2)  # doctest: +SKIP

Everything lands in the output folder: ``runs.csv``, ``robots.csv``, ``config.json``,
``summary.csv``, ``summary.md``, ``report.md`` and ``figures/*.png|svg``. The sweep is
planned once (:func:`baselines.runner.plan_sweep`; the command line builds the plan itself
and calls :func:`evaluate_plan`), the folder is locked once for the whole call
(:func:`baselines.runner.hold_folder`), the summary is made from the rows as written (not
read back), and figures that the current grid does not draw (left by an earlier grid in the
same folder) are removed, so that every file there describes the same runs.
"""

from __future__ import annotations

import os
import time
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from .grid import GridSpec
from .results import atomic_write_text, read_csv, to_csv
from .runner import SweepPlan, SweepResult, hold_folder, package_version, plan_sweep, run_plan
from .summary import SUMMARY_COLUMNS, at_reference, summarize, to_markdown


@dataclass
class Outputs:
    """Paths written by :func:`evaluate`, and the sweep's counts."""

    sweep: SweepResult
    summary_csv: Path
    summary_md: Path
    report_md: Path
    figures: list[Path]
    wall_time: float  # s for the whole call, runs skipped on resume included


def write_summary(runs: Sequence[Mapping[str, Any]], out: Path
                  ) -> tuple[list[dict[str, Any]], Path, Path]:
    """``summary.csv`` and ``summary.md`` from run rows; returns the summary rows too."""
    summary = summarize(runs)
    csv_path, md_path = out / "summary.csv", out / "summary.md"
    atomic_write_text(csv_path, to_csv(summary, SUMMARY_COLUMNS))
    atomic_write_text(md_path, to_markdown(summary))
    return summary, csv_path, md_path


def write_outputs(runs_csv: Path, out: Path, context: Mapping[str, Any] | None = None,
                  runs: Sequence[Mapping[str, Any]] | None = None
                  ) -> tuple[Path, Path, Path, list[Path]]:
    """Summary, figures and report from the rows of ``runs.csv`` (``runs``: those rows as
    the file gives them back, :attr:`SweepResult.rows`; None: read from the file) and the
    ``config.json`` beside it, which says whether the runs match the optimal makespans'
    instances, and the scale rows of :data:`baselines.scale_report.SCALE_CSV` where the
    folder holds them (``mrta bench lookahead-scale --csv OUT/scale.csv``), and the scenario
    kinds' rows of ``scenario_runs.csv`` where it holds them (``mrta evaluate --scenario``: a
    figure ``scenario_KIND.png`` and a report section per kind). The thesis's
    figures draw the runs at the reference setting of the axes
    (:func:`baselines.summary.at_reference`); the scenario figures the others."""
    from .axes_report import read_config
    from .figures import write_figures
    from .figures_axes import write_axes_figures
    from .report import build_report
    from .report_scenarios import write_scenario_figures
    from .scale_report import SCALE_CSV, read_scale
    from .scenarios import KINDS, SCENARIO_CSV, read_rows

    runs = read_csv(runs_csv) if runs is None else list(runs)
    if not runs:
        raise RuntimeError(f"{runs_csv} has no rows: nothing to summarise")
    summary, csv_path, md_path = write_summary(runs, out)
    reference = at_reference(runs)
    # one setting of the axes (the common case): the figures' summary is the one just made
    at_ref = summary if len(reference) == len(runs) else summarize(reference)
    figures = write_figures(at_ref, out / "figures", runs=reference)
    figures += write_axes_figures(runs, out / "figures")
    kinds_csv = out / SCENARIO_CSV
    scenario_rows = read_rows(kinds_csv) if kinds_csv.is_file() else []
    figures += write_scenario_figures(scenario_rows, KINDS, out / "figures")
    remove_stale_figures(out / "figures", figures)
    report = out / "report.md"
    scale = out / SCALE_CSV
    atomic_write_text(report, build_report(runs, summary, figures, context=context,
                                           config=read_config(out),
                                           scale=read_scale(scale) if scale.is_file() else (),
                                           scenarios=scenario_rows))
    return csv_path, md_path, report, figures


def remove_stale_figures(folder: Path, drawn: Sequence[Path]) -> list[Path]:
    """Delete the PNG and SVG files of the thesis's (and the axes') figures in ``folder``
    that are not in ``drawn`` (PNG paths), left by an earlier grid; other files are not
    touched. Returns the paths deleted."""
    from .figures import FIGURES
    from .figures_axes import AXES_FIGURES
    from .scenarios import KINDS

    keep = {p.stem for p in drawn}
    ours = set(FIGURES) | set(AXES_FIGURES) | {f"scenario_{k}" for k in KINDS}
    gone = []
    for path in sorted(folder.glob("*")):
        if path.suffix in (".png", ".svg") and path.stem in ours and path.stem not in keep:
            path.unlink()
            gone.append(path)
    return gone


def evaluate(spec: GridSpec, out_dir: str | os.PathLike[str], jobs: int = 1,
             backend: str = "process", address: str | None = None,
             progress: bool = True, force: bool = False) -> Outputs:
    """Run (or resume) ``spec`` into ``out_dir`` and write every table, figure and the
    report. ``force``: run into a folder that holds another grid (see
    :func:`baselines.runner.run_grid`)."""
    return evaluate_plan(plan_sweep(spec, out_dir, force), jobs=jobs, backend=backend,
                         address=address, progress=progress)


def evaluate_plan(plan: SweepPlan, jobs: int = 1, backend: str = "process",
                  address: str | None = None, progress: bool = True) -> Outputs:
    """:func:`evaluate` of a plan already made (:func:`baselines.runner.plan_sweep`), holding
    its folder once for the sweep and the outputs."""
    start = time.perf_counter()
    with hold_folder(plan):
        sweep = run_plan(plan, jobs=jobs, backend=backend, address=address, progress=progress)
        wall = time.perf_counter() - start
        cpu = cpu_seconds(sweep.rows)
        jobs = sweep.jobs
        context = {
            "mrta version": package_version(),
            "runs this call": f"{sweep.ran} new, {sweep.skipped} already done (resumed), "
                              f"{sweep.failed} failed",
            "sweep wall time": f"{wall:.0f} s with {jobs} job(s), backend {backend}",
            "CPU time of all runs listed": f"{cpu:.0f} s ({cpu / jobs:.0f} s over {jobs} "
                                           "busy cores)",
            "worlds": plan.spec.worlds_dir or "the shipped worlds (mrta_env/worlds/data, "
                                              "seed 2013)",
            "config": "config.json beside this report"}
        csv_path, md_path, report, figures = write_outputs(sweep.runs_csv, plan.out, context,
                                                           runs=sweep.rows)
    return Outputs(sweep, csv_path, md_path, report, figures, time.perf_counter() - start)


def cpu_seconds(runs: str | Path | Sequence[Mapping[str, Any]]) -> float:
    """The CPU time (s) of every run listed (rows, or a ``runs.csv`` to read; runs without
    one left out). ValueError when the rows have no ``cpu_time`` column."""
    rows = read_csv(runs) if isinstance(runs, (str, Path)) else runs
    try:
        return sum(r["cpu_time"] for r in rows if r["cpu_time"] == r["cpu_time"])
    except KeyError:
        raise ValueError("the rows have no cpu_time column") from None
