"""The training curves as a PNG, from a run's ``episodes.csv`` and ``eval.csv``.

    python -m train.plot RUN_DIR [--out curve.png]

:func:`plot_recipe` (a run of ``mrta train``, :mod:`train.recipe`): left, the validation
ratio to the teacher and to hungarian_online after every stage (bc, dagger1.., the PPO
validations, final); right, the completion time of PPO's training episodes per team size.
:func:`plot_curve` (a run of the first-generation trainer, :func:`train.train.train`):

Left: the completion time (s) of training episodes against training steps, a running mean
per team size. Right: on the held-out validation worlds, the deterministic policy's mean
completion time divided by greedy's, per grid point and averaged (below 1: better than
greedy).
"""

from __future__ import annotations

import argparse
import csv
import os
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

__all__ = ["main", "plot_curve", "plot_recipe", "read_csv", "stage_points", "xlimits"]


def read_csv(path: str | os.PathLike[str]) -> list[dict[str, str]]:
    """Rows of a CSV file (empty when it does not exist)."""
    path = Path(path)
    if not path.is_file():
        return []
    with path.open(newline="") as f:
        return list(csv.DictReader(f))


def _running_mean(x: np.ndarray, window: int) -> np.ndarray:
    """Mean of the last ``window`` values (fewer at the start)."""
    c = np.cumsum(np.insert(np.asarray(x, dtype=float), 0, 0.0))
    hi = np.arange(1, len(x) + 1)
    lo = np.maximum(hi - window, 0)
    return (c[hi] - c[lo]) / (hi - lo)


def plot_curve(run_dir: str | os.PathLike[str], out: str | os.PathLike[str] | None = None,
               window: int = 30) -> Path:
    """Write the curve PNG (default ``RUN_DIR/curve.png``); returns its path."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    run = Path(run_dir)
    out = Path(out) if out else run / "curve.png"
    episodes = read_csv(run / "episodes.csv")
    evals = read_csv(run / "eval.csv")
    fig, (ax1, ax2) = plt.subplots(1, 2, figsize=(11, 4), dpi=100)
    for m in sorted({int(r["robots"]) for r in episodes}):
        rows = [r for r in episodes if int(r["robots"]) == m]
        x = np.array([float(r["timesteps"]) for r in rows])
        y = np.array([float(r["completion_time"]) for r in rows])
        ax1.plot(x, _running_mean(y, window), label=f"{m} robots")
    ax1.set_xlabel("training steps (robot decisions)")
    ax1.set_ylabel(f"completion time, s (running mean of {window} episodes)")
    ax1.set_title("training episodes (generated worlds)")
    if episodes:
        ax1.legend()
    if evals:
        x = np.array([float(r["timesteps"]) for r in evals])
        for key in [k for k in evals[0] if k.startswith("ratio_")]:
            ax2.plot(x, [float(r[key]) for r in evals], marker="o",
                     label=f"learned / {key[6:]}")
        ax2.axhline(1.0, color="grey", lw=0.8, ls="--")
        ax2.axhline(1.1, color="red", lw=0.8, ls=":", label="+10%")
        ax2.legend()
        ax2.set_xlim(*xlimits(x))
    ax2.set_xlabel("training steps (robot decisions)")
    ax2.set_ylabel("mean completion time ratio")
    ax2.set_title("validation (held-out generated worlds)")
    fig.tight_layout()
    fig.savefig(out)
    plt.close(fig)
    return out


def xlimits(x: np.ndarray) -> tuple[float, float]:
    """An x axis from 0 to past the largest point (steps), even for one point: matplotlib
    would otherwise span +-4% around a lone value (-0.04..0.04 for a point at 0)."""
    hi = max(float(np.max(x)) if len(x) else 1.0, 1.0)
    return -0.05 * hi, 1.05 * hi


def stage_points(evals: list[dict[str, str]]) -> list[dict[str, Any]]:
    """The validation rows of a recipe run by stage: per stage (``bc``, ``dagger1``, ...,
    ``ppo 20k``, ``final``) its ratios to the teacher and to hungarian_online as fitted
    (wait bias 0) and with its best wait bias (the calibration rows ``"<stage>, wait bias
    b"``), and whether it holds the run's best model."""
    out: dict[str, dict[str, Any]] = {}
    best_row = max((i for i, r in enumerate(evals) if r.get("best") == "1"), default=-1)
    for i, r in enumerate(evals):
        parts = [p.strip() for p in r["stage"].split(",")]
        base = parts[0]
        if base == "ppo":
            base = f"ppo {int(r['ppo_steps']) // 1000}k"
        bias = float(parts[-1].split()[-1]) if len(parts) > 1 else 0.0
        p = out.setdefault(base, {"stage": base, "fitted": None, "calibrated": None,
                                  "bias": 0.0, "best": False})
        ratios = (float(r["ratio_teacher"]), float(r["ratio_hungarian_online"]))
        if len(parts) == 1 and p["fitted"] is None:
            p["fitted"] = ratios
        if p["calibrated"] is None or ratios[0] < p["calibrated"][0]:
            p["calibrated"], p["bias"] = ratios, bias
        p["best"] = p["best"] or i == best_row
    return list(out.values())


def plot_recipe(run_dir: str | os.PathLike[str], out: str | os.PathLike[str] | None = None,
                window: int = 30) -> Path:
    """Write the recipe's curves (default ``RUN_DIR/curve.png``); returns its path."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    run = Path(run_dir)
    out = Path(out) if out else run / "curve.png"
    points = stage_points(read_csv(run / "eval.csv"))
    episodes = read_csv(run / "episodes.csv")
    fig, (ax1, ax2) = plt.subplots(1, 2, figsize=(12, 4.4), dpi=100)
    x = np.arange(len(points))
    for k, (name, colour) in enumerate((("the teacher (lookahead)", "#0072B2"),
                                        ("hungarian_online", "#D55E00"))):
        fitted = [p["fitted"][k] if p["fitted"] else np.nan for p in points]
        calibrated = [p["calibrated"][k] for p in points]
        ax1.plot(x, fitted, marker="o", ls=":", color=colour, alpha=0.6,
                 label=f"learned / {name}, as fitted")
        ax1.plot(x, calibrated, marker="s", color=colour,
                 label=f"learned / {name}, best wait bias")
    for i, p in enumerate(points):
        if p["best"]:
            ax1.annotate(f"shipped (wait bias {p['bias']:g})", (i, p["calibrated"][0]),
                         textcoords="offset points", xytext=(-6, 12), ha="left", fontsize=8)
    ax1.axhline(1.0, color="grey", lw=0.8, ls="--")
    ax1.axhline(1.05, color="red", lw=0.8, ls=":", label="teacher + 5%")
    ax1.set_xticks(x, [p["stage"] for p in points])
    if len(points) > 6:  # a long PPO stage: slanted labels do not run into each other
        ax1.tick_params(axis="x", labelrotation=30, labelsize=8)
        for label in ax1.get_xticklabels():
            label.set_horizontalalignment("right")
    ax1.set_xlim(-0.5, max(len(points) - 0.5, 0.5))
    ax1.set_ylabel("mean completion time ratio (kinematic)")
    ax1.set_title("validation after each stage (held-out generated worlds)")
    ax1.legend(fontsize=7)
    for m in sorted({int(r["robots"]) for r in episodes}):
        rows = [r for r in episodes if int(r["robots"]) == m]
        xs = np.array([float(r["timesteps"]) for r in rows])
        ys = np.array([float(r["completion_time"]) for r in rows])
        ax2.plot(xs, _running_mean(ys, window), label=f"{m} robots")
    if episodes:
        ax2.legend(fontsize=8)
        ax2.set_xlim(*xlimits(np.array([float(r["timesteps"]) for r in episodes])))
    else:
        ax2.text(0.5, 0.5, "no PPO episodes", ha="center", transform=ax2.transAxes)
    ax2.set_xlabel("PPO steps (robot decisions)")
    ax2.set_ylabel(f"completion time, s (running mean of {window})")
    ax2.set_title("PPO fine-tuning: training episodes (kinematic, sampled actions)")
    fig.tight_layout()
    fig.savefig(out)
    plt.close(fig)
    return out


def main(argv: Sequence[str] | None = None) -> int:
    """Command line: see the module docstring."""
    p = argparse.ArgumentParser(prog="python -m train.plot", description=__doc__)
    p.add_argument("run_dir")
    p.add_argument("--out", default=None)
    p.add_argument("--window", type=int, default=30)
    args = p.parse_args(argv)
    recipe = any(r.get("stage") for r in read_csv(Path(args.run_dir) / "eval.csv"))
    draw = plot_recipe if recipe else plot_curve
    print(draw(args.run_dir, args.out, args.window))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
