"""mrta_env.sim.fmath: the C library's sine, cosine and arctangent whatever numpy's SIMD code
does, and a physics episode that does not depend on numpy's AVX-512 code."""

from __future__ import annotations

import math
import os
import subprocess
import sys

import numpy as np
import pytest

from mrta_env.sim import fmath

MATH = {"sin": math.sin, "cos": math.cos}


def _elementwise(fn, x: np.ndarray) -> np.ndarray:
    return np.array([fn(v) for v in x.ravel().tolist()]).reshape(x.shape)


@pytest.mark.parametrize("route", ["chosen", "libm"])
@pytest.mark.parametrize("name", ["sin", "cos"])
def test_sin_cos_give_the_c_librarys_bits(route, name):
    fn = getattr(fmath, name) if route == "chosen" else fmath.LIBM[name]
    rng = np.random.default_rng(3)
    for shape in [(20,), (20, 4), (0,), (3, 0, 2)]:
        x = rng.uniform(-30.0, 30.0, shape)
        got = fn(x)
        assert got.shape == x.shape and got.dtype == np.float64
        np.testing.assert_array_equal(got, _elementwise(MATH[name], x))
    assert float(fn(0.25)) == MATH[name](0.25)
    np.testing.assert_array_equal(fn([0.5, -2.0]), [MATH[name](0.5), MATH[name](-2.0)])


@pytest.mark.parametrize("route", ["chosen", "libm"])
def test_arctan2_gives_the_c_librarys_bits_and_broadcasts(route):
    fn = fmath.arctan2 if route == "chosen" else fmath.LIBM["arctan2"]
    rng = np.random.default_rng(4)
    y, x = rng.standard_normal((20, 4)), rng.standard_normal(4)
    want = np.array([[math.atan2(a, b) for a, b in zip(row, x)] for row in y])
    np.testing.assert_array_equal(fn(y, x), want)
    edges = [(0.0, 1.0), (0.0, -1.0), (-0.0, -1.0), (1.0, 0.0), (-1.0, 0.0), (0.0, 0.0),
             (0.0, -0.0), (-0.0, -0.0)]
    got = fn(np.array([e[0] for e in edges]), np.array([e[1] for e in edges]))
    want = np.array([math.atan2(a, b) for a, b in edges])
    assert got.tobytes() == want.tobytes()  # signed zeros and pi's sign included
    assert float(fn(1.0, 2.0)) == math.atan2(1.0, 2.0)


def test_the_probe_sees_a_numpy_that_differs_from_the_c_library(monkeypatch):
    assert ("numpy" if fmath.numpy_matches_libm() else "libm") == fmath.ROUTE
    real = np.sin
    # one ulp up on every result: what an SVML-like difference looks like to the probe
    monkeypatch.setattr(np, "sin", lambda x: np.nextafter(real(x), np.inf))
    assert not fmath.numpy_matches_libm()


EPISODE = """
import hashlib
import numpy as np
import mrta_env
from baselines.bench.env import nearest_claims
from mrta_env.sim import fmath
env = mrta_env.parallel_env(num_robots=5, task_file=mrta_env.worlds.path("t06_w00"),
                            max_time=25.0)
obs, infos = env.reset(seed=2)
h = hashlib.sha256()
while env.agents:
    obs, _, _, _, infos = env.step(nearest_claims(obs, infos))
    w = env.world
    h.update(np.ascontiguousarray(w.true_pose()[0]).tobytes())
    h.update(np.asarray(w.gps).tobytes())
    for a in sorted(obs):
        h.update(obs[a]["observation"].tobytes())
print(fmath.ROUTE, h.hexdigest())
"""


def _episode_hash(extra_env: dict[str, str]) -> str:
    env = {**os.environ, **extra_env}
    out = subprocess.run([sys.executable, "-c", EPISODE], env=env, capture_output=True,
                         text=True, timeout=300, check=True)
    return out.stdout.split()[-1]


def test_a_physics_episode_does_not_depend_on_numpys_avx512_code():
    """The same episode with numpy's AVX-512 targets switched off (they hold numpy's SVML
    sine, cosine and arctangent): the same bits. On a CPU without AVX-512 both runs take the
    same code anyway; on one with it, this is the check that the simulation does not use
    SVML's results."""
    off = {"NPY_DISABLE_CPU_FEATURES": "X86_V4 AVX512_ICL AVX512_SPR"}
    assert _episode_hash({}) == _episode_hash(off)
