"""Issue 10, section 3: does ``lookahead`` beat the thesis's four at every grid point?

For each grid point (robots x tasks) and the thesis grid's worlds (``t{tasks}_w00`` ..
``w09``, the first ten of each tier, with the grid's episode seeds) it takes the mean
completion time of spatial_queue, greedy, auction, hungarian and lookahead in the chosen
motion model, either from a thesis grid's ``runs.csv`` (``--runs``: ideal mode, no
failures) or by running the episodes, and prints per point: the best of the four (mean,
which one), lookahead's mean, the improvement, and lookahead's gap to two optima in the
kinematic model (mean over worlds of the gap to each world's optimum where proven, else to
its proven lower bound):

* **section 4** (``baselines/data/optimal_thesis.csv``, ``hold="inspection"``, dwell 0,
  0.5 m/s, default start poses): only inspections take turns at a task, so with dwell 0
  several robots may drive to one task at once, which the env forbids;
* **env rule** (``baselines/data/optimal_thesis_hold.csv``, ``hold="claim"``): a task has one
  holder from its claim to the end of its inspection and a free robot waits where it stands,
  the ideal mode's rule, so no allocator's kinematic run can finish below it. Where that
  CSV lacks an instance, the cheap proven bound :func:`baselines.optimal.lower_bound`
  (``hold="claim"``: the largest of the hold chains, the entering legs and the others)
  stands in.

A point meets the target when lookahead is >= 10% below the best of the four; else the table
says whether lookahead is within 3% of either optimum (or bound) in the kinematic model, as
the issue measures it: with ``--motion physics --runs`` from the kinematic rows of the same
file (a thesis grid run with ``--motion physics,kinematic`` has both).

    mrta bench lookahead-targets --runs out/eval-thesis/runs.csv
    mrta bench lookahead-targets --runs out/eval-thesis/runs.csv --motion physics
    mrta bench lookahead-targets --points 5x6,20x24 --worlds 3   # runs episodes

Without ``--runs`` each episode is run here (one process; run it with ``nice``).
"""

from __future__ import annotations

import argparse
import csv
import math
import time
from pathlib import Path

import numpy as np

import mrta_env
import policies
from baselines.grid import ROBOTS, TASKS, episode_seed
from baselines.optimal import load_instance, lower_bound
from mrta_env.config import motion_names
from policies.variants import split_names

FOUR = ("spatial_queue", "greedy", "auction", "hungarian")
DATA = Path(__file__).resolve().parents[1] / "data"  # baselines/data
OPTIMA = DATA / "optimal_thesis.csv"
HOLD_OPTIMA = DATA / "optimal_thesis_hold.csv"


def optima(path: Path) -> dict[tuple[int, int, int], tuple[float, float, bool]]:
    """(robots, tasks, world) -> (best makespan s, proven lower bound s, proven optimal)."""
    out = {}
    if not path.is_file():
        return out
    with path.open() as fh:
        for row in csv.DictReader(fh):
            out[int(row["robots"]), int(row["tasks"]), int(row["world"])] = (
                float(row["makespan_s"]), float(row["lower_bound_s"]),
                row["status"] == "optimal")
    return out


def hold_bound(robots: int, tasks: int, world: int) -> float:
    """The proven lower bound (s) of the env's one-holder rule, without a solver (the cheap
    bounds of :func:`baselines.optimal.lower_bound`)."""
    inst = load_instance(mrta_env.worlds.path(f"t{tasks:02d}_w{world:02d}"), robots,
                         hold="claim")
    return lower_bound(inst.task_xy, inst.inspections, inst.start_xy, inst.speed,
                       hold="claim")


def gap(ct: float, ref: tuple[float, float, bool]) -> tuple[float, str]:
    """Per cent of ``ct`` over the optimum (if proven) or the lower bound, and which."""
    best, low, proven = ref
    against = best if proven else low
    return 100 * (ct / against - 1), ("opt" if proven else "LB")


def from_runs(path: Path, motion: str) -> dict[tuple[str, int, int, int], float]:
    """(allocator, robots, tasks, world) -> completion time s of a grid's ideal runs."""
    out = {}
    with path.open() as fh:
        for row in csv.DictReader(fh):
            if (row["motion"] == motion and row["coordination"] == "ideal"
                    and int(row["failures"]) == 0 and not row.get("error")):
                out[row["allocator"], int(row["robots"]), int(row["tasks"]),
                    int(row["world"])] = float(row["completion_time"])
    return out


def optimum_gaps(times: list[float], m: int, n: int, section4: dict, held: dict
                 ) -> list[tuple[float, str]]:
    """Mean gap (%) of lookahead's completion ``times`` (one per world) to section 4's
    optimum and to the env rule's, with which references they were (opt, LB): NaN and "-"
    where section 4's table lacks a world (the env rule's falls back to its hold bound)."""
    cells = []
    for table in (section4, held):
        gaps, kinds = [], set()
        for w, ct in enumerate(times):
            ref = table.get((m, n, w))
            if ref is None and table is held:
                ref = (math.inf, hold_bound(m, n, w), False)
            if ref is None:
                gaps = []
                break
            g, kind = gap(ct, ref)
            gaps.append(g)
            kinds.add(kind)
        cells.append((float(np.mean(gaps)), "/".join(sorted(kinds))) if gaps
                     else (math.nan, "-"))
    return cells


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


def _parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--motion", default="kinematic", choices=motion_names())
    ap.add_argument("--points", default=",".join(f"{m}x{n}" for m in ROBOTS for n in TASKS),
                    help="grid points ROBOTSxTASKS, comma-separated (default: all 16)")
    ap.add_argument("--worlds", type=int, default=10, help="worlds per point (default 10)")
    ap.add_argument("--policies", default=",".join((*FOUR, "lookahead")),
                    help="allocators (the best of those other than lookahead is the bar)")
    ap.add_argument("--runs", type=Path, help="a thesis grid's runs.csv to read instead of "
                    "running the episodes")
    ap.add_argument("--csv", type=Path, help="also write every episode to this CSV")
    return ap


def fallback_gaps(cells: list[tuple[float, str]], motion: str,
                  kin: dict[tuple[str, int, int, int], float] | None, m: int, n: int,
                  worlds: int, section4: dict, held: dict) -> list[tuple[float, str]] | None:
    """The gaps the 3% rule is judged on: in the kinematic model the table's own ``cells``;
    in physics those of the kinematic rows ``kin`` of the same runs (None without them)."""
    if motion == "kinematic":
        return cells
    if kin is None or not all(("lookahead", m, n, w) in kin for w in range(worlds)):
        return None
    return optimum_gaps([kin["lookahead", m, n, w] for w in range(worlds)], m, n, section4,
                        held)


def _completion_times(ap: argparse.ArgumentParser, args: argparse.Namespace,
                      grid: dict | None, rows: list[dict], name: str, m: int,
                      n: int) -> list[float]:
    """Allocator ``name``'s completion times (s) on worlds 0 .. args.worlds - 1 at ``m``
    robots x ``n`` tasks: read from ``grid`` (the --runs file) when given, else run (each
    run appended to ``rows``)."""
    vals = []
    for w in range(args.worlds):
        if grid is not None:
            if (name, m, n, w) not in grid:
                ap.error(f"--runs lacks {name} at {m} robots x {n} tasks, world {w}")
            ct = grid[name, m, n, w]
        else:
            ct, wall, dec = episode(name, m, n, w, args.motion)
            rows.append({"motion": args.motion, "robots": m, "tasks": n, "world": w,
                         "allocator": name, "completion_time": ct, "wall_s": wall,
                         "max_decision_s": dec})
        vals.append(ct)
    return vals


def _write_csv(path: Path, rows: list[dict]) -> None:
    """``rows`` (one dict per run, the same keys) as a CSV file at ``path``."""
    with path.open("w", newline="") as fh:
        writer = csv.DictWriter(fh, fieldnames=list(rows[0]))
        writer.writeheader()
        writer.writerows(rows)


def main(argv: list[str] | None = None) -> int:
    ap = _parser()
    args = ap.parse_args(argv)
    names = split_names(args.policies)
    if "lookahead" not in names:
        ap.error("--policies must include lookahead")
    if args.runs is not None and not args.runs.is_file():
        ap.error(f"--runs {args.runs}: no such file")
    others = [n for n in names if n != "lookahead"]
    points = [tuple(int(v) for v in p.split("x")) for p in args.points.split(",")]
    section4, held = optima(OPTIMA), optima(HOLD_OPTIMA)
    grid = from_runs(args.runs, args.motion) if args.runs is not None else None
    # the 3% rule is measured in the kinematic model: in physics, from the same file's rows
    kin = from_runs(args.runs, "kinematic") if grid is not None and args.motion == "physics" \
        else None
    rows = []
    print(f"motion={args.motion}, worlds per point={args.worlds}; completion time means in s")
    print(f"{'point':>6} {'best of four':>20} {'lookahead':>9} {'below %':>7} "
          f"{'gap s4 %':>12} {'gap env rule %':>16} {'10%':>4} {'3% s4':>5} {'3% env':>6}")
    met = {"10": 0, "s4": 0, "env": 0}
    for m, n in points:
        values = {name: _completion_times(ap, args, grid, rows, name, m, n) for name in names}
        means = {k: float(np.mean(v)) for k, v in values.items()}
        best = min(others, key=lambda k: means[k]) if others else None
        la = means["lookahead"]
        impr = 100 * (1 - la / means[best]) if best else float("nan")
        cells = optimum_gaps(values["lookahead"], m, n, section4, held)
        fallback = fallback_gaps(cells, args.motion, kin, m, n, args.worlds, section4, held)
        ok10 = impr >= 10
        ok_s4 = fallback is not None and fallback[0][0] <= 3
        ok_env = fallback is not None and fallback[1][0] <= 3
        met["10"] += ok10
        met["s4"] += ok10 or ok_s4
        met["env"] += ok10 or ok_env
        bar = f"{means[best]:.1f} ({best[:12]})" if best else "-"
        yes = lambda b: "yes" if b else "no"  # noqa: E731
        print(f"{m:>3}x{n:<2} {bar:>20} {la:>9.1f} {impr:>7.1f} "
              f"{cells[0][0]:>6.1f} ({cells[0][1]:>3}) {cells[1][0]:>8.1f} ({cells[1][1]:>5}) "
              f"{yes(ok10):>4} {yes(ok_s4):>5} {yes(ok_env):>6}", flush=True)
    if args.csv and rows:
        _write_csv(args.csv, rows)
    print(f"points >= 10% below the best of the four: {met['10']} of {len(points)}; with the "
          f"3% rule against section 4: {met['s4']}; against the env rule: {met['env']}")
    print("gap s4 / env rule: mean over worlds of lookahead's gap to each world's optimum "
          "(opt) where proven, else to its proven lower bound (LB), in the table's motion "
          "model; the 3% rule is judged in the kinematic model (with --motion physics: on "
          "the kinematic rows of --runs, where it has them)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
