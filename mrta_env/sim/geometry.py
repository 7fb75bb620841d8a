"""Plane geometry shared by every layer: pairwise distances and angle wrapping (metres,
radians). Pure numpy/scipy; the one distance function of the library."""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from scipy.spatial.distance import cdist

__all__ = ["distances", "obstacle_vertices", "wrap_angle"]


def distances(a_xy: np.ndarray, b_xy: np.ndarray) -> np.ndarray:
    """(len(a), len(b)) Euclidean distances (m) between two point sets, each (k, 2) m."""
    a = np.asarray(a_xy, dtype=float).reshape(-1, 2)
    b = np.asarray(b_xy, dtype=float).reshape(-1, 2)
    if len(a) == 0 or len(b) == 0:
        return np.zeros((len(a), len(b)))
    return cdist(a, b)


def obstacle_vertices(ob: Any) -> list[tuple[float, float]]:
    """The four corners (m) of a rectangular obstacle (an :class:`mrta_env.config.Obstacle`:
    centre ``x``, ``y``, size ``width`` x ``height``, rotated by ``angle`` rad), counter-
    clockwise from its lower-left corner in its own frame."""
    c, s = math.cos(ob.angle), math.sin(ob.angle)
    verts = []
    for dx, dy in ((-1, -1), (1, -1), (1, 1), (-1, 1)):
        lx, ly = dx * ob.width / 2, dy * ob.height / 2
        verts.append((ob.x + c * lx - s * ly, ob.y + s * lx + c * ly))
    return verts


def wrap_angle(a: np.ndarray) -> np.ndarray:
    """Wrap angles (rad) into [-pi, pi)."""
    return (a + np.pi) % (2 * np.pi) - np.pi
