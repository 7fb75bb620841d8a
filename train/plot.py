"""The training curve as a PNG, from a run's ``episodes.csv`` and ``eval.csv``.

    python -m train.plot RUN_DIR [--out curve.png]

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

import numpy as np

__all__ = ["main", "plot_curve", "read_csv"]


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
    ax2.set_xlabel("training steps (robot decisions)")
    ax2.set_ylabel("mean completion time ratio")
    ax2.set_title("validation (held-out generated worlds)")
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
    print(plot_curve(args.run_dir, args.out, args.window))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
