"""The distributed mode's targets (issue 9), measured in the kinematic model, seed 0.

``python bench/distributed_targets.py failure --loss 0.2`` : every online allocator on all 40
shipped worlds with 5 and 10 robots, radio loss ``--loss``, robot 1 failing at 30 s: how many
runs complete every task, among the worlds the failure leaves feasible (a task needing more
inspections than robots left that have not inspected it makes a world infeasible: counted
apart), and how many are truncated.

``python bench/distributed_targets.py loss0 --csv out.csv`` : the thesis grid (robots
5/10/15/20 x tasks 6/12/18/24 x 10 worlds) in both coordination modes at loss 0: mean
completion time per allocator, distributed against ideal.

Both take minutes on one core.
"""

from __future__ import annotations

import argparse
import csv
import warnings

import mrta_env
import policies

ONLINE = ("spatial_queue", "greedy", "auction", "hungarian_online", "cbba")


def episode(name: str, robots: int, world: str, **env: object) -> dict:
    """One kinematic episode of allocator ``name`` (metrics)."""
    alloc = policies.make_allocator(name)
    e = policies.make_env(alloc, num_robots=robots, task_file=mrta_env.worlds.path(world),
                          motion="kinematic", **env)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return policies.rollout(e, alloc, seed=0)


def failure(names: list[str], loss: float) -> None:
    for name in names:
        for robots in (5, 10):
            done = feasible = truncated = 0
            for world in mrta_env.worlds.names():
                m = episode(name, robots, world, coordination="distributed",
                            radio={"loss": loss}, faults={"schedule": [(30.0, 1)]})
                truncated += m["truncated"]
                if not m["tasks_stranded"]:
                    feasible += 1
                    done += m["all_tasks_complete"]
            print(f"{name:17s} robots {robots:2d} loss {loss}: complete {done}/{feasible} "
                  f"feasible worlds ({40 - feasible} infeasible after the failure), "
                  f"truncated {truncated}", flush=True)


def loss0(names: list[str], path: str | None) -> None:
    rows = []
    for name in names:
        for robots in (5, 10, 15, 20):
            for tasks in (6, 12, 18, 24):
                for w in range(10):
                    world = f"t{tasks:02d}_w{w:02d}"
                    ideal = episode(name, robots, world)["completion_time"]
                    m = episode(name, robots, world, coordination="distributed")
                    rows.append([name, robots, tasks, w, ideal, m["completion_time"],
                                 m["all_tasks_complete"], m["conflicts"]])
        mine = [r for r in rows if r[0] == name]
        i, d = sum(r[4] for r in mine), sum(r[5] for r in mine)
        print(f"{name:17s} ideal {i / len(mine):.1f} s, distributed {d / len(mine):.1f} s: "
              f"{100 * (d / i - 1):+.1f}%, complete {sum(r[6] for r in mine)}/{len(mine)}",
              flush=True)
    if path:
        with open(path, "w", newline="") as f:
            out = csv.writer(f)
            out.writerow(["policy", "robots", "tasks", "world", "ideal", "distributed",
                          "dist_complete", "conflicts"])
            out.writerows(rows)


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("what", choices=("failure", "loss0"))
    p.add_argument("--loss", type=float, default=0.2, help="radio loss (failure runs)")
    p.add_argument("--policies", default=",".join(ONLINE))
    p.add_argument("--csv", default=None, help="loss0: write the per-run rows here")
    a = p.parse_args(argv)
    names = a.policies.split(",")
    if a.what == "failure":
        failure(names, a.loss)
    else:
        loss0(names, a.csv)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
