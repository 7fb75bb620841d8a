"""What the tests of :mod:`baselines.optimal` share: which solvers run here, the shipped
CSV, the Euclidean distance of the hand-written references, a random tiny instance, the
solvers' tolerance and a world file writer."""

from __future__ import annotations

import csv
import math
from pathlib import Path

import numpy as np
import pytest

from baselines.optimal import cpsat as cpsat_module

HAS_ORTOOLS = cpsat_module.available()
SOLVERS = [pytest.param("cpsat", marks=pytest.mark.skipif(not HAS_ORTOOLS,
                                                          reason="ortools absent")), "highs"]
SHIPPED_CSV = Path(__file__).resolve().parents[2] / "baselines" / "data" / "optimal_thesis.csv"


def dist(a, b) -> float:
    """Metres between two points."""
    return math.hypot(a[0] - b[0], a[1] - b[1])


def tiny(seed: int, m: int, n: int, dwell: float = 0.0):
    """A random instance small enough to enumerate: ``n`` tasks needing 1 to ``m``
    inspections, ``m`` robots, speed 0.5 or 1 m/s; (task_xy, inspections, start_xy, speed,
    dwell)."""
    rng = np.random.default_rng(seed)
    xy = np.round(rng.uniform(-5, 5, (n, 2)), 2)
    starts = np.round(rng.uniform(-5, 5, (m, 2)), 2)
    k = rng.integers(1, m + 1, n)
    return xy, k, starts, float(rng.choice([0.5, 1.0])), dwell


def tolerance(solver: str, n: int) -> float:
    """How far (s) a proven makespan of ``n`` tasks may lie from the optimum: (2 n + 1) ms
    for CP-SAT, which solves on a rounded clock, 1e-5 s for HiGHS."""
    return (2 * n + 1) / 1000 + 1e-9 if solver == "cpsat" else 1e-5


def world(folder: Path, name: str, tasks: list[tuple[float, float, int]]) -> Path:
    """A world file ``folder/name`` of ``(x, y, inspections)`` rows, written with csv."""
    folder.mkdir(parents=True, exist_ok=True)
    path = folder / name
    with path.open("w", newline="") as fh:
        writer = csv.writer(fh)
        writer.writerow(["x", "y", "inspections"])
        writer.writerows(tasks)
    return path
