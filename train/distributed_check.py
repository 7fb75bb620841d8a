"""The learned allocator in the distributed mode against itself in the ideal mode, on the 40
shipped worlds (kinematic, episode seed 0).

    python -m train.distributed_check [--robots 10] [--model PATH] [--csv rows.csv]

Five settings per world: ideal; distributed at radio loss 0; and, with robot 1 failing at
30 s, ideal, distributed at loss 0 and at loss 0.2. It prints per setting the runs that
completed every task (among the worlds the failure leaves feasible: a world whose task needs
more inspections than robots left that have not inspected it is counted apart), the
truncated runs and the mean completion time; and the ratio of the distributed mean at loss
0 to the ideal mean (with and without the failure).
"""

from __future__ import annotations

import argparse
import csv
import warnings
from collections.abc import Sequence
from typing import Any

import numpy as np

import mrta_env
import policies

__all__ = ["SETTINGS", "main", "run_settings"]

FAIL = {"faults": {"schedule": [(30.0, 1)]}}
SETTINGS: dict[str, dict[str, Any]] = {
    "ideal": {},
    "distributed, loss 0": {"coordination": "distributed", "radio": {"loss": 0.0}},
    "ideal, robot 1 fails at 30 s": dict(FAIL),
    "distributed, loss 0, robot 1 fails at 30 s": {"coordination": "distributed",
                                                   "radio": {"loss": 0.0}, **FAIL},
    "distributed, loss 0.2, robot 1 fails at 30 s": {"coordination": "distributed",
                                                     "radio": {"loss": 0.2}, **FAIL},
}


def run_settings(robots: int, model: str | None) -> list[dict[str, Any]]:
    """One row per (world, setting)."""
    rows = []
    for world in mrta_env.worlds.names():
        for name, env_kw in SETTINGS.items():
            opts = {} if model is None else {"path": model}
            alloc = policies.make_allocator("learned", **opts)
            env = policies.make_env(alloc, num_robots=robots,
                                    task_file=mrta_env.worlds.path(world), motion="kinematic",
                                    **env_kw)
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                met = policies.rollout(env, alloc, seed=0)
            rows.append({"world": world, "setting": name,
                         "completion_time": round(float(met["completion_time"]), 2),
                         "all_tasks_complete": bool(met["all_tasks_complete"]),
                         "stranded": int(met["tasks_stranded"]),
                         "truncated": bool(met["truncated"]),
                         "conflicts": int(met.get("conflicts", 0))})
    return rows


def main(argv: Sequence[str] | None = None) -> int:
    """Command line: see the module docstring."""
    p = argparse.ArgumentParser(prog="python -m train.distributed_check", description=__doc__)
    p.add_argument("--robots", type=int, default=10)
    p.add_argument("--model", default=None)
    p.add_argument("--csv", default=None)
    args = p.parse_args(argv)
    rows = run_settings(args.robots, args.model)
    if args.csv:
        with open(args.csv, "w", newline="") as f:
            w = csv.DictWriter(f, fieldnames=list(rows[0]))
            w.writeheader()
            w.writerows(rows)
    means = {}
    print(f"{args.robots} robots, the 40 shipped worlds, kinematic, seed 0")
    print("| setting | complete / feasible | infeasible | truncated | conflicts | mean "
          "completion (s) |")
    print("|---|---|---|---|---|---|")
    for name in SETTINGS:
        sel = [r for r in rows if r["setting"] == name]
        feasible = [r for r in sel if not r["stranded"]]
        means[name] = float(np.mean([r["completion_time"] for r in feasible]))
        print(f"| {name} | {sum(r['all_tasks_complete'] for r in feasible)}/{len(feasible)} | "
              f"{len(sel) - len(feasible)} | {sum(r['truncated'] for r in sel)} | "
              f"{sum(r['conflicts'] for r in sel)} | {means[name]:.1f} |")
    print(f"\ndistributed / ideal at loss 0: "
          f"{means['distributed, loss 0'] / means['ideal']:.3f}; with the failure: "
          f"{means['distributed, loss 0, robot 1 fails at 30 s'] / means['ideal, robot 1 fails at 30 s']:.3f}")  # noqa: E501
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
