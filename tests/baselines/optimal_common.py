"""What the tests of :mod:`baselines.optimal` share: which solvers run here, the shipped
CSV, the Euclidean distance of the hand-written references."""

from __future__ import annotations

import math
from pathlib import Path

import pytest

from baselines.optimal import cpsat as cpsat_module

HAS_ORTOOLS = cpsat_module.available()
SOLVERS = [pytest.param("cpsat", marks=pytest.mark.skipif(not HAS_ORTOOLS,
                                                          reason="ortools absent")), "highs"]
SHIPPED_CSV = Path(__file__).resolve().parents[2] / "baselines" / "data" / "optimal_thesis.csv"


def dist(a, b) -> float:
    """Metres between two points."""
    return math.hypot(a[0] - b[0], a[1] - b[1])
