"""The distributed mode's targets (issue 9), measured in the kinematic model, seed 0.

``python bench/distributed_targets.py failure --loss 0.2`` : every online allocator on all 40
shipped worlds with 5 and 10 robots, radio loss ``--loss``, robot 1 failing at 30 s: how many
runs complete every task, among the worlds the failure leaves feasible (a task needing more
inspections than robots left that have not inspected it makes a world infeasible: counted
apart), and how many are truncated.

``python bench/distributed_targets.py loss0 --csv out.csv`` : the thesis grid (robots
5/10/15/20 x tasks 6/12/18/24 x 10 worlds) in both coordination modes at loss 0: mean
completion time per allocator, distributed against ideal.

``python bench/distributed_targets.py planner --csv out.csv --jobs 2`` : the distributed
planner's targets (issue 32), kinematic, on the 40 shipped worlds with 10 and 20 robots
(``--robots``, ``--worlds``): ideal lookahead, ``dplan`` at loss 0 (mean within 5% of ideal
lookahead's), and at loss 0.2 with robot 1 failing at 30 s ``dplan``, ``cbba`` and the four
thesis allocators in the distributed mode (every task complete; mean at least 10% below the
best thesis allocator's). CPU time per run is printed beside the numbers.

The first two take minutes on one core; ``planner`` about an hour of CPU.
"""

from __future__ import annotations

import argparse
import csv
import time
import warnings
from concurrent.futures import ProcessPoolExecutor

import mrta_env
import policies

ONLINE = ("spatial_queue", "greedy", "auction", "hungarian_online", "cbba")
THESIS = ("spatial_queue", "greedy", "auction", "hungarian")
PLANNER_TOLERANCE = 0.05  # dplan at loss 0: mean at most 5% above ideal lookahead's
PLANNER_GAIN = 0.10  # dplan at loss 0.2 with a failure: at least 10% below the best thesis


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


def _planner_run(job: tuple[str, str, int, str]) -> list:
    """One run of the planner bench: (condition, allocator, robots, world) -> its row."""
    condition, name, robots, world = job
    env: dict = {}
    if condition != "ideal":
        env["coordination"] = "distributed"
    if condition == "loss0.2-fail":
        env.update(radio={"loss": 0.2}, faults={"schedule": [(30.0, 1)]})
    start = time.process_time()
    m = episode(name, robots, world, **env)
    return [condition, name, robots, world, m["completion_time"],
            bool(m["all_tasks_complete"]), int(m["tasks_stranded"]), bool(m["truncated"]),
            int(m["conflicts"]), time.process_time() - start]


def planner(robot_counts: list[int], worlds: list[str], path: str | None, jobs: int,
            only: set[str] | None = None) -> None:
    """The distributed planner's targets (see the module docstring); ``jobs`` processes;
    ``only``: run only these allocators' rows (merge CSVs with ``--summary``)."""
    work = [(c, n, r, w) for w in worlds for r in robot_counts
            for c, n in [("ideal", "lookahead"), ("loss0", "dplan"), ("loss0.2-fail", "dplan"),
                         ("loss0.2-fail", "cbba"), *(("loss0.2-fail", t) for t in THESIS)]
            if only is None or n in only]
    wall = time.perf_counter()
    rows: list[list] = []
    out = None
    if path:  # rows are written as they come: an interrupted bench keeps what it ran
        f = open(path, "w", newline="")  # noqa: SIM115
        out = csv.writer(f)
        out.writerow(HEADER)
    with ProcessPoolExecutor(jobs) as pool:
        for row in (pool.map(_planner_run, work) if jobs > 1 else map(_planner_run, work)):
            rows.append(row)
            if out is not None:
                out.writerow(row)
                f.flush()
    if path:
        f.close()
    print(f"{len(rows)} runs, {sum(r[9] for r in rows):.0f} s CPU, "
          f"{time.perf_counter() - wall:.0f} s wall, {jobs} process(es)")
    if only is None:
        summarize(rows)


PLANNER_RUNS = 2 + 2 + len(THESIS)  # runs per world and team size


def read_rows(paths: str) -> list[list]:
    """The rows of planner bench CSVs (comma-separated paths; a later file's row replaces
    an earlier one of the same condition, allocator, team and world), of the (world, team)
    cells they ran whole."""
    merged: dict[tuple, list] = {}
    for path in paths.split(","):
        with open(path, newline="") as f:
            for r in list(csv.reader(f))[1:]:
                row = [r[0], r[1], int(r[2]), r[3], float(r[4]), r[5] == "True", int(r[6]),
                       r[7] == "True", int(r[8]), float(r[9])]
                merged[tuple(row[:4])] = row
    rows = list(merged.values())
    count: dict[tuple, int] = {}
    for r in rows:
        count[(r[2], r[3])] = count.get((r[2], r[3]), 0) + 1
    return [r for r in rows if count[(r[2], r[3])] == PLANNER_RUNS]


HEADER = ["condition", "policy", "robots", "world", "completion_time", "all_tasks_complete",
          "tasks_stranded", "truncated", "conflicts", "cpu_s"]


def write_rows(rows: list[list], path: str) -> None:
    """Write planner bench rows to ``path`` (CSV, :data:`HEADER`), in the bench's order: by
    world (tiers interleaved), team size, condition and allocator."""
    worlds = {w: i for i, w in enumerate(sorted(mrta_env.worlds.names(),
                                                key=lambda w: (w.split("_")[1], w)))}
    runs = {k: i for i, k in enumerate(
        [("ideal", "lookahead"), ("loss0", "dplan"), ("loss0.2-fail", "dplan"),
         ("loss0.2-fail", "cbba"), *(("loss0.2-fail", t) for t in THESIS)])}
    rows = sorted(rows, key=lambda r: (worlds.get(r[3], len(worlds)), r[3], r[2],
                                       runs.get((r[0], r[1]), len(runs))))
    with open(path, "w", newline="") as f:
        out = csv.writer(f)
        out.writerow(HEADER)
        out.writerows(rows)


def summarize(rows: list[list]) -> None:
    """Print the planner targets of the bench's rows (see the module docstring)."""
    for robots in sorted({r[2] for r in rows}):
        worlds = sorted({r[3] for r in rows if r[2] == robots})
        cell = {(r[0], r[1]): [x for x in rows if (x[0], x[1], x[2]) == (r[0], r[1], robots)]
                for r in rows}

        def mean(c: str, n: str, cell: dict = cell) -> float:
            got = cell[(c, n)]
            return sum(x[4] for x in got) / len(got)

        ideal, loss0 = mean("ideal", "lookahead"), mean("loss0", "dplan")
        print(f"robots {robots}, {len(worlds)} worlds, kinematic, seed 0")
        print(f"  loss 0: ideal lookahead {ideal:.2f} s, dplan {loss0:.2f} s "
              f"({100 * (loss0 / ideal - 1):+.1f}%; target <= +{100 * PLANNER_TOLERANCE:.0f}%:"
              f" {'met' if loss0 <= ideal * (1 + PLANNER_TOLERANCE) else 'NOT met'})")
        thesis = {t: mean("loss0.2-fail", t) for t in THESIS}
        best = min(thesis, key=thesis.get)
        for n in ("dplan", "cbba", *THESIS):
            got = cell[("loss0.2-fail", n)]
            done = sum(x[5] for x in got)
            feasible = sum(x[6] == 0 for x in got)
            print(f"  loss 0.2, robot 1 fails at 30 s: {n:14s} {mean('loss0.2-fail', n):7.2f} s,"
                  f" complete {done}/{len(got)} ({feasible} feasible), truncated "
                  f"{sum(x[7] for x in got)}, conflicts {sum(x[8] for x in got) / len(got):.1f}"
                  f"/run, CPU {sum(x[9] for x in got) / len(got):.1f} s/run")
        dp = mean("loss0.2-fail", "dplan")
        allc = all(x[5] for x in cell[("loss0.2-fail", "dplan")])
        print(f"  dplan vs the best thesis allocator ({best}, {thesis[best]:.2f} s): "
              f"{100 * (dp / thesis[best] - 1):+.1f}%; target <= -{100 * PLANNER_GAIN:.0f}% "
              f"and every task complete: "
              f"{'met' if allc and dp <= thesis[best] * (1 - PLANNER_GAIN) else 'NOT met'}")


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("what", choices=("failure", "loss0", "planner"))
    p.add_argument("--loss", type=float, default=0.2, help="radio loss (failure runs)")
    p.add_argument("--policies", default=",".join(ONLINE))
    p.add_argument("--csv", default=None, help="loss0, planner: write the per-run rows here")
    p.add_argument("--robots", default="10,20", help="planner: team sizes")
    p.add_argument("--worlds", default=None, help="planner: world names (default: all 40)")
    p.add_argument("--jobs", type=int, default=1, help="planner: processes")
    p.add_argument("--summary", default=None, help="planner: print the targets of these "
                   "CSVs (comma-separated, later rows replace earlier ones; the cells they ran "
                   "whole) instead of running")
    p.add_argument("--only", default=None, help="planner: run only these allocators' rows")
    p.add_argument("--out", default=None, help="planner with --summary: also write the "
                   "merged rows here (CSV, in the bench's order)")
    a = p.parse_args(argv)
    names = a.policies.split(",")
    if a.what == "planner" and a.summary:
        rows = read_rows(a.summary)
        summarize(rows)
        if a.out:
            write_rows(rows, a.out)
    elif a.what == "planner":
        # tiers interleaved (t06_w00, t12_w00, ..., t06_w01, ...): a bench cut short has
        # run a balanced share of them
        worlds = a.worlds.split(",") if a.worlds else sorted(
            mrta_env.worlds.names(), key=lambda w: (w.split("_")[1], w))
        planner([int(r) for r in a.robots.split(",")], worlds, a.csv, max(1, a.jobs),
                set(a.only.split(",")) if a.only else None)
    elif a.what == "failure":
        failure(names, a.loss)
    else:
        loss0(names, a.csv)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
