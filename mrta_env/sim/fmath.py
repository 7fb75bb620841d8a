"""Sine, cosine and two-argument arctangent with the C library's bits on every x86-64 host.

numpy computes ``np.sin``, ``np.cos`` and ``np.arctan2`` of float64 arrays with Intel's SVML
(AVX-512 code) on CPUs that have AVX-512 and with the C library's functions (what Python's
:mod:`math` and pymunk's own C code call) elsewhere. The two differ in the last bit of many
results, and the physics model's contacts grow such differences into other trajectories.
With the same code (an earlier commit, before ``controller.avoid_goal_turn``), seed and
config, the 20-robot, 24-task episode of ``mrta bench motion`` lasted 154.3 s simulated on
the host of an earlier session and 132.4 s on one without AVX-512 (an AMD EPYC whose
``np.show_runtime()`` finds ``X86_V3``, not ``X86_V4``); the earlier host's CPU was not
recorded, and SVML is the one host-dependent step of the simulation's own arithmetic that
we know of.

So the simulation calls these instead. At import a probe of :data:`PROBE_SIZE` arguments
compares numpy's results with the C library's: where they agree bit for bit (hosts without
AVX-512, where numpy calls the C library itself) numpy computes them (:data:`ROUTE` =
``"numpy"``, no cost); otherwise every element goes through :mod:`math` (``"libm"``, about 3
us more per call for 20 robots). Either way the results are the C library's.

What stays host-dependent lies outside the simulation's arithmetic: the C library itself (a
different libm, or a CPU without FMA, may round a few results differently; pymunk depends on
it too) and BLAS matrix products, whose summation order follows the CPU's kernel (the spatial
queue's scores; see :mod:`policies.spatial_queue`).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any

import numpy as np

__all__ = ["PROBE_SIZE", "ROUTE", "arctan2", "cos", "numpy_matches_libm", "sin"]

PROBE_SIZE = 4096  # arguments of the import-time probe (rad; and y, x pairs for arctan2)


def _through_libm(fn: Callable[[float], float]) -> Callable[[Any], Any]:
    def each(x: Any) -> Any:
        if type(x) is np.ndarray:
            if x.ndim == 1:
                return np.array(list(map(fn, x.tolist())), dtype=float)
            return np.array(list(map(fn, x.ravel().tolist())), dtype=float).reshape(x.shape)
        if np.ndim(x) == 0:
            return fn(x)
        return each(np.asarray(x, dtype=float))
    return each


def _atan2_through_libm(y: Any, x: Any) -> Any:
    if np.ndim(y) == 0 and np.ndim(x) == 0:
        return math.atan2(y, x)
    yb, xb = np.broadcast_arrays(np.asarray(y, dtype=float), np.asarray(x, dtype=float))
    return np.array(list(map(math.atan2, yb.ravel().tolist(), xb.ravel().tolist())),
                    dtype=float).reshape(yb.shape)


# the libm route, element by element through math (what the probe compares numpy with)
LIBM = {"sin": _through_libm(math.sin), "cos": _through_libm(math.cos),
        "arctan2": _atan2_through_libm}


def numpy_matches_libm(n: int = PROBE_SIZE, seed: int = 20131) -> bool:
    """Whether ``np.sin``, ``np.cos`` and ``np.arctan2`` give the C library's bits on ``n``
    random arguments (angles up to 4 pi, both signs, and small ones; vectors of every
    direction)."""
    rng = np.random.default_rng(seed)
    x = np.concatenate([rng.uniform(-4 * np.pi, 4 * np.pi, n - n // 4),
                        rng.uniform(-1e-3, 1e-3, n // 4)])
    y = rng.standard_normal(n)
    return (np.array_equal(np.sin(x), LIBM["sin"](x))
            and np.array_equal(np.cos(x), LIBM["cos"](x))
            and np.array_equal(np.arctan2(y, x), LIBM["arctan2"](y, x)))


ROUTE = "numpy" if numpy_matches_libm() else "libm"
sin, cos, arctan2 = ((np.sin, np.cos, np.arctan2) if ROUTE == "numpy"
                     else (LIBM["sin"], LIBM["cos"], LIBM["arctan2"]))
