"""The learned allocator far beyond its training counts: large teams and boards in the
kinematic model, beside ``hungarian_online`` (and others), with decision times.

    python -m train.scale [--points 50x50,100x100] [--worlds 5] [--seed 0]
                          [--policies learned,hungarian_online,greedy] [--csv rows.csv]

For each point (robots x tasks) it draws ``--worlds`` random worlds from ``--seed``: tasks
placed by the thesis's rules in the 20 x 20 m arena, 3 to 5 inspections each, but 1 m apart
(not 2: 2 m fits at most about 60 tasks), all at t = 0; robots at the default deployment.
Each allocator runs every world once (episode seed 0, ``max_time`` 1800 s) and the table
gives, per point, the mean completion time, the number of episodes that completed every
task, and the mean time per decision (ms, ``time.perf_counter`` around each ``decide``).
"""

from __future__ import annotations

import argparse
import csv
import time
import warnings
from collections.abc import Sequence
from typing import Any

import numpy as np

import policies
from mrta_env.sim.placement import sample_tasks

__all__ = ["main", "scale_runs", "worlds_at"]


def worlds_at(robots: int, tasks: int, count: int, seed: int) -> list[list[Any]]:
    """``count`` random task lists of ``tasks`` tasks (inspections 3..5, capped at
    ``robots``), 1 m apart, drawn from ``seed`` and the point."""
    rng = np.random.default_rng([seed, robots, tasks])
    hi = min(5, robots)
    return [sample_tasks(rng, tasks, min_separation=1.0, inspections_range=(min(3, hi), hi))
            for _ in range(count)]


class _Timed:
    """An allocator whose ``decide`` calls are timed (s)."""

    def __init__(self, inner: Any) -> None:
        self.inner, self.times = inner, []

    def reset(self, team: Any, seed: int | None = None) -> None:
        self.inner.reset(team, seed)

    def reset_options(self) -> dict[str, Any]:
        return policies.reset_options(self.inner)

    def decide(self, observations: Any, infos: Any) -> Any:
        t = time.perf_counter()
        try:
            return self.inner.decide(observations, infos)
        finally:
            self.times.append(time.perf_counter() - t)


def scale_runs(points: Sequence[tuple[int, int]], names: Sequence[str], worlds: int,
               seed: int) -> list[dict[str, Any]]:
    """One row per (point, world, allocator): completion time (s), all complete, mean and
    largest decision time (ms), decisions."""
    rows = []
    for robots, tasks in points:
        for w, task_list in enumerate(worlds_at(robots, tasks, worlds, seed)):
            for name in names:
                alloc = _Timed(policies.make_allocator(name))
                env = policies.make_env(alloc.inner, num_robots=robots, tasks=task_list,
                                        motion="kinematic", max_time=1800.0)
                with warnings.catch_warnings():
                    warnings.simplefilter("ignore")
                    met = policies.rollout(env, alloc, seed=0)
                ms = np.array(alloc.times) * 1e3
                rows.append({"robots": robots, "tasks": tasks, "world": w, "allocator": name,
                             "completion_time": round(float(met["completion_time"]), 2),
                             "all_tasks_complete": bool(met["all_tasks_complete"]),
                             "decisions": len(ms), "decision_ms_mean": round(ms.mean(), 3),
                             "decision_ms_max": round(ms.max(), 3)})
                print(rows[-1], flush=True)
    return rows


def main(argv: Sequence[str] | None = None) -> int:
    """Command line: see the module docstring."""
    p = argparse.ArgumentParser(prog="python -m train.scale", description=__doc__)
    p.add_argument("--points", default="50x50,100x100")
    p.add_argument("--worlds", type=int, default=5)
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--policies", default="learned,hungarian_online,greedy")
    p.add_argument("--csv", default=None)
    args = p.parse_args(argv)
    points = [tuple(int(x) for x in pt.split("x")) for pt in args.points.split(",")]
    names = [n.strip() for n in args.policies.split(",")]
    rows = scale_runs(points, names, args.worlds, args.seed)  # type: ignore[arg-type]
    if args.csv:
        with open(args.csv, "w", newline="") as f:
            w = csv.DictWriter(f, fieldnames=list(rows[0]))
            w.writeheader()
            w.writerows(rows)
    print("| robots | tasks | allocator | mean completion (s) | complete | mean decision (ms) |")
    print("|---|---|---|---|---|---|")
    for robots, tasks in points:
        for name in names:
            sel = [r for r in rows if (r["robots"], r["tasks"], r["allocator"]) ==
                   (robots, tasks, name)]
            print(f"| {robots} | {tasks} | {name} | "
                  f"{np.mean([r['completion_time'] for r in sel]):.1f} | "
                  f"{sum(r['all_tasks_complete'] for r in sel)}/{len(sel)} | "
                  f"{np.mean([r['decision_ms_mean'] for r in sel]):.2f} |")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
