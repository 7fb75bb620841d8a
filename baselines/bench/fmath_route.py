"""What :mod:`mrta_env.sim.fmath`'s element-by-element route costs the physics env.

``mrta bench fmath-route [--repeats 3]`` runs the physics episode of ``mrta
bench env`` (20 robots, thesis world ``t24_w00``) alternately with numpy's sine, cosine and
arctangent and with the ``libm`` route (every element through :mod:`math`, what the import
probe picks on a CPU whose numpy disagrees with the C library), and prints the physics steps
per second and the simulated length of each episode. Where the probe picked ``numpy`` (a CPU
without AVX-512) both routes give the C library's bits, so the episodes must be the same: the
script exits with status 1 when their simulated lengths differ. The last line is ``libm route
costs X% of the physics env's steps/s (medians)``.
"""

from __future__ import annotations

import argparse
import statistics
from collections.abc import Callable

import numpy as np

from mrta_env.config import make_config
from mrta_env.sim import fmath
from mrta_env.worlds import path as world_path

from .env import bench_env

ROUTES: dict[str, tuple[Callable, Callable, Callable]] = {
    "numpy": (np.sin, np.cos, np.arctan2),
    "libm": (fmath.LIBM["sin"], fmath.LIBM["cos"], fmath.LIBM["arctan2"]),
}


def measure(repeats: int = 3, robots: int = 20) -> dict[str, list[tuple[float, float]]]:
    """``{route: [(steps/s, simulated s), ...]}``, the routes alternating ``repeats`` times;
    fmath's functions are restored afterwards."""
    cfg = make_config(num_robots=robots, task_file=str(world_path("t24_w00")))
    saved = fmath.sin, fmath.cos, fmath.arctan2
    out: dict[str, list[tuple[float, float]]] = {name: [] for name in ROUTES}
    try:
        for _ in range(repeats):
            for name, fns in ROUTES.items():
                fmath.sin, fmath.cos, fmath.arctan2 = fns
                run = bench_env(cfg)
                out[name].append((run["steps_per_s"], run["sim_time"]))
    finally:
        fmath.sin, fmath.cos, fmath.arctan2 = saved
    return out


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--repeats", type=int, default=3, help="episodes per route")
    parser.add_argument("--robots", type=int, default=20, help="team size (default 20)")
    args = parser.parse_args(argv)
    if args.repeats < 1 or args.robots < 1:
        parser.error("--repeats and --robots must be >= 1")
    runs = measure(args.repeats, args.robots)
    print(f"route picked at import: {fmath.ROUTE}")
    for name, rows in runs.items():
        print(f"{name}: " + ", ".join(f"{rate:,.0f} steps/s ({sim:.1f} s simulated)"
                                      for rate, sim in rows))
    rate = {name: statistics.median(r for r, _ in rows) for name, rows in runs.items()}
    print(f"libm route costs {100 * (1 - rate['libm'] / rate['numpy']):.1f}% of the physics "
          "env's steps/s (medians)")
    lengths = {sim for rows in runs.values() for _, sim in rows}
    if fmath.ROUTE == "numpy" and len(lengths) > 1:
        print(f"the routes gave different episodes: {sorted(lengths)} s simulated")
        return 1
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
