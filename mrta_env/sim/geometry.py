"""Plane geometry shared by every layer: pairwise distances and angle wrapping (metres,
radians). Pure numpy/scipy; the one distance function of the library."""

from __future__ import annotations

import numpy as np
from scipy.spatial.distance import cdist

__all__ = ["distances", "wrap_angle"]


def distances(a_xy: np.ndarray, b_xy: np.ndarray) -> np.ndarray:
    """(len(a), len(b)) Euclidean distances (m) between two point sets, each (k, 2) m."""
    a = np.asarray(a_xy, dtype=float).reshape(-1, 2)
    b = np.asarray(b_xy, dtype=float).reshape(-1, 2)
    if len(a) == 0 or len(b) == 0:
        return np.zeros((len(a), len(b)))
    return cdist(a, b)


def wrap_angle(a: np.ndarray) -> np.ndarray:
    """Wrap angles (rad) into [-pi, pi)."""
    return (a + np.pi) % (2 * np.pi) - np.pi
