"""The allocators of a scenario kind against the optimum (issue 34): each allocator's
completion time on the kind's shipped worlds of one tier (kinematic model, the kind's team)
beside the optimum of :mod:`baselines.optimal` under ``hold="claim"`` (the simulator's
one-holder rule: a lower bound on any allocator's completion time), with per-robot speeds and
sensor terms for a heterogeneous kind.

    python -m baselines.scenario_optimum --kind heterogeneous --robots 5 --tasks 6 --out F.csv

One row per world: the solver's status, the optimum and its proven bound (s), and each
allocator's completion time (s).
"""

from __future__ import annotations

import argparse
import csv
from collections.abc import Sequence
from pathlib import Path
from typing import Any

ALLOCATORS = ("greedy", "auction", "hungarian", "hungarian_online", "spatial_queue", "random")


def optimum_rows(kind: str, robots: int, tasks: int, worlds: int = 10,
                 allocators: Sequence[str] = ALLOCATORS, time_limit_s: float = 120.0,
                 seed: int = 0) -> list[dict[str, Any]]:
    """One row per world of the ``tasks`` tier of ``kind`` (the first ``worlds``): the
    optimum (s, HiGHS for a heterogeneous team, else the default solver; ``time_limit_s``
    per world) and each allocator's completion time (s) with ``robots`` robots."""
    import policies
    from mrta_env.worlds import find_worlds, scenario_dir, scenario_team

    from .optimal import load_instance, solve

    team = scenario_team(kind, robots)
    rows = []
    for path in find_worlds(scenario_dir(kind), [tasks])[tasks][:worlds]:
        inst = load_instance(path, robots, team=team, hold="claim")
        res = solve(inst.task_xy, inst.inspections, inst.start_xy, inst.speed, hold="claim",
                    speeds=inst.speeds, gain=inst.gain, need=inst.need,
                    part=inst.part, carries=inst.carries, time_limit_s=time_limit_s)
        row: dict[str, Any] = {"kind": kind, "robots": robots, "world": path.stem,
                               "status": res.status, "optimum_s": round(res.makespan, 3),
                               "bound_s": round(res.lower_bound, 3)}
        for name in allocators:
            alloc = policies.make_allocator(name)
            env = policies.make_env(alloc, num_robots=robots, task_file=str(path),
                                    motion="kinematic", **({} if team is None else
                                                           {"team": team}))
            m = policies.rollout(env, alloc, seed=seed)
            row[name] = round(m["completion_time"], 3) if m["end_reason"] == "complete" \
                else m["end_reason"]
        rows.append(row)
    return rows


def main(argv: Sequence[str] | None = None) -> int:
    """Write :func:`optimum_rows` as CSV."""
    ap = argparse.ArgumentParser(prog="python -m baselines.scenario_optimum",
                                 description=__doc__.split("\n\n")[0])
    ap.add_argument("--kind", default="heterogeneous")
    ap.add_argument("--robots", type=int, default=5)
    ap.add_argument("--tasks", type=int, default=6)
    ap.add_argument("--worlds", type=int, default=10)
    ap.add_argument("--time-limit", type=float, default=120.0)
    ap.add_argument("--out", type=Path, required=True)
    args = ap.parse_args(argv)
    rows = optimum_rows(args.kind, args.robots, args.tasks, args.worlds,
                        time_limit_s=args.time_limit)
    with open(args.out, "w", newline="", encoding="utf-8") as fh:
        writer = csv.DictWriter(fh, fieldnames=list(rows[0]))
        writer.writeheader()
        writer.writerows(rows)
    print(f"{len(rows)} rows: {args.out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
