"""Decision time of one allocation round at scale, beside ``linear_sum_assignment``; and the
look-ahead planner's decision time in whole episodes beside greedy's.

``mrta bench allocators [--robots 1000] [--tasks 1000] [--repeats 7] [--seed 0]``
``mrta bench allocators --mode episodes [--seed 0]``

**Rounds** (the default mode):

Robots and tasks are drawn uniformly in the 20 x 20 m arena, every pair eligible. Each repeat
times ``scipy.optimize.linear_sum_assignment`` on the robot-task distance matrix and then every
allocator's array-level core on the same positions (its time includes computing its own
distances), so load on the machine hits all of them alike; the medians are reported. The
offline Hungarian's round is the planner's first Hungarian call and first closure. In a first
round every robot's transition matrix is the same (one matrix product); the table also shows
the spatial queue with per-robot matrices (each robot having inspected a random 10 % of the
tasks: two products), for information.

**Episodes** (``--mode episodes``): whole kinematic episodes of ``greedy`` and then
``lookahead`` (the defaults) in this process, every ``decide`` call timed
(:func:`baselines.bench.lookahead_scale.timed_episode`), at 20 robots on the thesis world
``t24_w00`` (the grid's episode seed) and at 100 robots x 100 tasks on the random world of
``--seed`` in the 20 m arena (:func:`baselines.bench.lookahead_scale.random_world`):
per case both allocators' decisions, mean and largest decision time (wall and CPU:
``process_time``, which leaves out the other processes' turns on a shared host) and
lookahead's ratios to greedy's (``--robots``, ``--tasks`` and ``--repeats`` are the rounds mode's).
"""

from __future__ import annotations

import argparse
import time
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np
from scipy.optimize import linear_sum_assignment

from mrta_env.worlds import path as world_path
from policies.auction import auction_assign
from policies.common.matching import distances
from policies.greedy import greedy_assign
from policies.hungarian import plan_schedule
from policies.hungarian_online import hungarian_online_assign
from policies.random_claims import random_assign
from policies.spatial_queue import spatial_queue_assign

from .lookahead_decisions import grid_seed
from .lookahead_scale import timed_episode

__all__ = ["cores", "episode_cases", "episodes", "main", "measure"]

BASELINE = "linear_sum_assignment"
PER_ROBOT = "spatial_queue (per-robot M)"


def cores(robot_xy: np.ndarray, task_xy: np.ndarray, eligible: np.ndarray, seed: int = 0
          ) -> dict[str, Callable[[], object]]:
    """One zero-argument call per allocator deciding a full round on these arrays."""
    ones = np.ones(len(task_xy), dtype=np.int64)
    rng = np.random.default_rng(seed)
    return {
        "spatial_queue": lambda: spatial_queue_assign(robot_xy, task_xy, eligible),
        "greedy": lambda: greedy_assign(robot_xy, task_xy, eligible),
        "auction": lambda: auction_assign(robot_xy, task_xy, eligible),
        "hungarian": lambda: plan_schedule(robot_xy, task_xy, ones, max_iterations=1),
        "hungarian_online": lambda: hungarian_online_assign(robot_xy, task_xy, eligible),
        "random": lambda: random_assign(eligible, rng),
    }


def measure(robots: int = 1000, tasks: int = 1000, repeats: int = 7, seed: int = 0
            ) -> dict[str, float]:
    """Median seconds per round of the baseline and of each allocator, measured side by side."""
    if robots < 1 or tasks < 1 or repeats < 1:
        raise ValueError("robots, tasks and repeats must be >= 1")
    rng = np.random.default_rng(seed)
    robot_xy = rng.uniform(-10.0, 10.0, (robots, 2))
    task_xy = rng.uniform(-10.0, 10.0, (tasks, 2))
    eligible = np.ones((robots, tasks), dtype=bool)
    cost = distances(robot_xy, task_xy)
    done = rng.random((robots, tasks)) < 0.1
    calls = {BASELINE: lambda: linear_sum_assignment(cost),
             **cores(robot_xy, task_xy, eligible, seed),
             PER_ROBOT: lambda: spatial_queue_assign(robot_xy, task_xy, ~done, ~done)}
    for call in calls.values():  # warm-up: imports, BLAS threads, caches
        call()
    times: dict[str, list[float]] = {name: [] for name in calls}
    for _ in range(repeats):
        for name, call in calls.items():
            t0 = time.perf_counter()
            call()
            times[name].append(time.perf_counter() - t0)
    return {name: float(np.median(ts)) for name, ts in times.items()}


MAX_SIZE = 5000  # robots or tasks: a 5000 x 5000 round already takes seconds
EPISODE_POLICIES = ("greedy", "lookahead")


def episode_cases(seed: int = 0) -> list[tuple[str, dict[str, Any]]]:
    """The episodes mode's cases: (label, :func:`~baselines.bench.lookahead_scale.
    timed_episode` arguments other than the policy)."""
    return [("20 robots x t24_w00", dict(robots=20, tasks=0, arena=20.0,
                                          seed=grid_seed(20, "t24_w00"),
                                          task_file=str(world_path("t24_w00")))),
            ("100 robots x 100 tasks, 20 m arena", dict(robots=100, tasks=100, arena=20.0,
                                                        seed=seed))]


def episodes(seed: int = 0, cases: list[tuple[str, dict[str, Any]]] | None = None
             ) -> list[str]:
    """The episodes mode (see the module docstring): its report lines (``cases``: default
    :func:`episode_cases`)."""
    cases = episode_cases(seed) if cases is None else cases
    lines = []
    for label, case in cases:
        out = {name: timed_episode(name, **case) for name in EPISODE_POLICIES}
        lines.append(f"{label} (kinematic, seed {case['seed']}):")
        for name, run in out.items():
            ms, cpu = [t * 1e3 for t in run["times"]], [t * 1e3 for t in run["cpu"]]
            lines.append(f"  {name:<10s} {len(ms):5d} decisions, mean {np.mean(ms):8.3f} ms, "
                         f"max {max(ms):8.1f} ms (CPU: mean {np.mean(cpu):.3f} ms, max "
                         f"{max(cpu):.1f} ms); completion {run['completion_time']:.1f} s")
        la, gr = out["lookahead"], out["greedy"]
        lines.append(f"lookahead/greedy decision time ratio ({label}): mean "
                     f"{np.mean(la['times']) / np.mean(gr['times']):.0f}, max "
                     f"{max(la['times']) / max(gr['times']):.0f} (CPU: mean "
                     f"{np.mean(la['cpu']) / np.mean(gr['cpu']):.0f}, max "
                     f"{max(la['cpu']) / max(max(gr['cpu']), 1e-9):.0f})")
    return lines


def main(argv: Sequence[str] | None = None) -> int:
    """Print each allocator's round time and its ratio to ``linear_sum_assignment`` (or,
    with ``--mode episodes``, lookahead's decision times beside greedy's)."""
    from ..cli_types import int_at_most, seed

    parser = argparse.ArgumentParser(prog="mrta bench allocators", description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--robots", type=int_at_most(MAX_SIZE), default=1000,
                        help=f"robots (default 1000, at most {MAX_SIZE})")
    parser.add_argument("--tasks", type=int_at_most(MAX_SIZE), default=1000,
                        help=f"tasks (default 1000, at most {MAX_SIZE})")
    parser.add_argument("--repeats", type=int_at_most(1000), default=7,
                        help="rounds timed per allocator (default 7, at most 1000)")
    parser.add_argument("--seed", type=seed, default=0, help="seed of the positions")
    parser.add_argument("--mode", choices=("rounds", "episodes"), default="rounds",
                        help="one allocation round per allocator (default), or whole "
                             "episodes of lookahead beside greedy")
    args = parser.parse_args(argv)
    if args.mode == "episodes":
        for line in episodes(args.seed):
            print(line, flush=True)
        return 0
    med = measure(args.robots, args.tasks, args.repeats, args.seed)
    base = med[BASELINE]
    print(f"one allocation round, {args.robots} robots x {args.tasks} tasks, median of "
          f"{args.repeats} repeats")
    for name, sec in med.items():
        print(f"  {name:<28s} {sec * 1e3:9.2f} ms")
    for name, sec in med.items():
        if name not in (BASELINE, PER_ROBOT):
            print(f"{name}/{BASELINE} ratio: {sec / base:.2f}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
