"""Issue 10, section 3: does ``lookahead`` beat the thesis's four at every grid point?

For each grid point (robots x tasks) and the thesis grid's worlds (``t{tasks}_w00`` ..
``w09``, the first ten of each tier, with the grid's episode seeds) it runs spatial_queue,
greedy, auction, hungarian and lookahead in the chosen motion model and prints, per point:
the best of the four (mean completion time, which one), lookahead's mean, the improvement,
lookahead's gap to the section 4 optimum (``baselines/data/optimal_thesis.csv``: the
makespan of the best schedule found, optimal or not, and its proven lower bound; dwell 0,
0.5 m/s, the default start poses, the same model as ``motion="kinematic"``) and to the
**hold bound**, and whether the target is met (>= 10% below the best of the four, or
within 3% of the optimum / lower bound).

The hold bound is a proven lower bound under the env's rules, which section 4's model
leaves out: a task has one holder at a time, so its k inspections are sequential, and the
robot of each later inspection claims it only after the previous inspection, from where it
stands (its start pose or a task it inspected; at most k_Y robots ever stand at task Y).
So task X's last inspection is at least ``(d(nearest start, X) + the k_X - 1 smallest of
{d(Y, X) repeated k_Y times, Y != X} and {d(s, X), every start s}) / speed``; the bound
is the largest over the tasks, and per instance the larger of it and section 4's bound.

    PYTHONPATH=. python bench/lookahead_targets.py                     # kinematic, all 16
    PYTHONPATH=. python bench/lookahead_targets.py --motion physics --points 5x6,20x24
    PYTHONPATH=. python bench/lookahead_targets.py --worlds 3 --policies lookahead,greedy

Run it with ``nice``, one at a time (each episode is one process-free rollout).
"""

from __future__ import annotations

import argparse
import csv
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))

import mrta_env  # noqa: E402
import policies  # noqa: E402
from baselines.grid import ROBOTS, TASKS, episode_seed  # noqa: E402
from mrta_env.config import ArenaConfig, RobotConfig  # noqa: E402
from mrta_env.sim.deployment import default_poses  # noqa: E402
from mrta_env.sim.taskfile import read_task_file  # noqa: E402
from policies.variants import split_names  # noqa: E402

FOUR = ("spatial_queue", "greedy", "auction", "hungarian")
OPTIMA = ROOT / "baselines" / "data" / "optimal_thesis.csv"


def hold_bound(task_file: Path, robots: int, speed: float = 0.5) -> float:
    """The hold bound (s) of one instance (see the module docstring)."""
    tasks = read_task_file(task_file)
    xy = np.array([(t.x, t.y) for t in tasks])
    k = np.array([t.inspections for t in tasks])
    starts = np.array([p[:2] for p in default_poses(robots, ArenaConfig(), RobotConfig())])
    best = 0.0
    for j in range(len(xy)):
        from_starts = np.sort(np.hypot(*(starts - xy[j]).T))
        slots = list(from_starts)
        for y in range(len(xy)):
            if y != j:
                slots += [float(np.hypot(*(xy[y] - xy[j])))] * int(k[y])
        slots.sort()
        best = max(best, from_starts[0] + sum(slots[: k[j] - 1]))
    return best / speed


def optima() -> dict[tuple[int, int, int], tuple[float, float]]:
    """(robots, tasks, world) -> (makespan_s, lower_bound_s) of section 4."""
    out = {}
    with OPTIMA.open() as fh:
        for row in csv.DictReader(fh):
            out[int(row["robots"]), int(row["tasks"]), int(row["world"])] = (
                float(row["makespan_s"]), float(row["lower_bound_s"]))
    return out


def episode(name: str, robots: int, tasks: int, world: int, motion: str
            ) -> tuple[float, float, float]:
    """(completion time s, wall s, max wall s of one decision) of one grid episode."""
    allocator = policies.make_allocator(name)
    env = policies.make_env(allocator, num_robots=robots, motion=motion,
                            task_file=str(mrta_env.worlds.path(f"t{tasks:02d}_w{world:02d}")))
    decide, worst = allocator.decide, [0.0]

    def timed(*args, **kwargs):
        t0 = time.perf_counter()
        out = decide(*args, **kwargs)
        worst[0] = max(worst[0], time.perf_counter() - t0)
        return out

    allocator.decide = timed  # type: ignore[method-assign]
    t0 = time.perf_counter()
    metrics = policies.rollout(env, allocator, seed=episode_seed(0, robots, tasks, world))
    env.close()
    return float(metrics["completion_time"]), time.perf_counter() - t0, worst[0]


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--motion", default="kinematic", choices=("kinematic", "physics"))
    ap.add_argument("--points", default=",".join(f"{m}x{n}" for m in ROBOTS for n in TASKS),
                    help="grid points ROBOTSxTASKS, comma-separated (default: all 16)")
    ap.add_argument("--worlds", type=int, default=10, help="worlds per point (default 10)")
    ap.add_argument("--policies", default=",".join((*FOUR, "lookahead")),
                    help="allocators (the best of those other than lookahead is the bar)")
    ap.add_argument("--csv", type=Path, help="also write every episode to this CSV")
    args = ap.parse_args(argv)
    names = split_names(args.policies)
    if "lookahead" not in names:
        ap.error("--policies must include lookahead")
    others = [n for n in names if n != "lookahead"]
    points = [tuple(int(v) for v in p.split("x")) for p in args.points.split(",")]
    opt = optima()
    rows = []
    print(f"motion={args.motion}, worlds per point={args.worlds}; completion time means in s")
    head = (f"{'point':>6} {'best of four':>22} {'lookahead':>9} {'impr %':>7} "
            f"{'gap opt %':>9} {'gap LB %':>8} {'gap hold %':>10} {'target':>6} "
            f"{'ms/dec max':>10}")
    print(head)
    for m, n in points:
        means, worst = {}, 0.0
        for name in names:
            vals = []
            for w in range(args.worlds):
                ct, wall, dec = episode(name, m, n, w, args.motion)
                vals.append(ct)
                rows.append({"motion": args.motion, "robots": m, "tasks": n, "world": w,
                             "allocator": name, "completion_time": ct, "wall_s": wall,
                             "max_decision_s": dec})
                if name == "lookahead":
                    worst = max(worst, dec)
            means[name] = float(np.mean(vals))
        best = min(others, key=lambda k: means[k]) if others else None
        la = means["lookahead"]
        o = float(np.mean([opt[m, n, w][0] for w in range(args.worlds)]))
        lbs = [opt[m, n, w][1] for w in range(args.worlds)]
        holds = [hold_bound(mrta_env.worlds.path(f"t{n:02d}_w{w:02d}"), m)
                 for w in range(args.worlds)]
        lb = float(np.mean(lbs))
        best_lb = float(np.mean(np.maximum(lbs, holds)))
        impr = 100 * (1 - la / means[best]) if best else float("nan")
        gap_o, gap_l, gap_h = (100 * (la / v - 1) for v in (o, lb, best_lb))
        met = (impr >= 10) or (args.motion == "kinematic" and min(gap_o, gap_l) <= 3)
        bar = f"{means[best]:.1f} ({best})" if best else "-"
        print(f"{m:>3}x{n:<2} {bar:>22} {la:>9.1f} {impr:>7.1f} {gap_o:>9.1f} {gap_l:>8.1f} "
              f"{gap_h:>10.1f} {'yes' if met else 'NO':>6} {1000 * worst:>10.0f}", flush=True)
    if args.csv:
        with args.csv.open("w", newline="") as fh:
            writer = csv.DictWriter(fh, fieldnames=list(rows[0]))
            writer.writeheader()
            writer.writerows(rows)
    print("gap opt: to section 4's best makespan; gap LB: to its proven lower bound; gap hold:"
          " to the larger of that and the hold bound (the env's one-holder rule)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
