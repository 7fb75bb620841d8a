"""How long the look-ahead allocator takes per decision, on one thesis world.

``mrta bench lookahead-decisions [--robots 20] [--world t24_w00]
[--motion kinematic] [--seed 0] [--policy lookahead] [--policy learned]``
runs one episode per ``--policy`` (default: ``lookahead``, the defaults) with the grid's
episode seed for that world (as ``mrta evaluate --grid thesis`` runs it), times every call of
the allocator's decision (``_decide``: for lookahead reading the plan state, building or
keeping the plan, the annealing, the claims; for ``learned`` the set observations, the
network and the claim chain) with ``time.perf_counter`` (wall) and ``time.process_time``
(this process's CPU, every thread) and prints, per policy: the decisions, their mean, median
and largest wall time (ms; lookahead's largest is nearly always the first, which builds the
plan), the mean CPU time (ms), the episode's completion time (s) and the CPU seconds of the
whole episode; then each later policy's mean decision time as a fraction of the first's
(wall and CPU). The BLAS thread variables are printed (run with ``OMP_NUM_THREADS=1
OPENBLAS_NUM_THREADS=1`` for one core). The policies run one after the other in this
process, so their figures share the host's load of the moment: compare them within one run.
"""

from __future__ import annotations

import argparse
import os
import statistics
import time
from typing import Any

import policies
from baselines.grid import GridSpec, episode_seed
from mrta_env.config import motion_names
from mrta_env.worlds import path as world_path


def timed_episode(policy: str, robots: int, world: str, motion: str, seed: int
                  ) -> dict[str, Any]:
    """One episode of ``policy``: the decision times (s, wall and CPU), the completion time
    (s) and the episode's CPU time (s)."""
    allocator = policies.make_allocator(policy)
    inner = allocator._decide
    times: list[float] = []
    cpus: list[float] = []

    def timed(snap: Any) -> Any:
        start, cpu0 = time.perf_counter(), time.process_time()
        try:
            return inner(snap)
        finally:
            times.append(time.perf_counter() - start)
            cpus.append(time.process_time() - cpu0)

    allocator._decide = timed  # type: ignore[method-assign]
    env = policies.make_env(allocator, num_robots=robots, task_file=str(world_path(world)),
                            motion=motion)
    cpu = time.process_time()
    try:
        metrics = policies.rollout(env, allocator, seed=seed)
    finally:
        env.close()
    return {"times": times, "cpus": cpus, "completion_time": float(metrics["completion_time"]),
            "cpu": time.process_time() - cpu}


def grid_seed(robots: int, world: str) -> int:
    """The grid's episode seed of ``world`` (``tNN_wKK``) with ``robots`` robots, under the
    default grid seed (``mrta evaluate --seed``)."""
    tasks, index = (int(part[1:]) for part in world.split("_"))
    return episode_seed(GridSpec.seed, robots, tasks, index)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--robots", type=int, default=20)
    parser.add_argument("--world", default="t24_w00")
    parser.add_argument("--motion", choices=motion_names(), default="kinematic")
    parser.add_argument("--seed", type=int, default=None,
                        help="episode seed (default: the thesis grid's for this world)")
    parser.add_argument("--policy", action="append", default=None,
                        help="allocator name or variant; repeat to compare (default: lookahead)")
    args = parser.parse_args(argv)
    seed = grid_seed(args.robots, args.world) if args.seed is None else args.seed
    threads = ", ".join(f"{k}={os.environ.get(k, 'unset')}"
                        for k in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS"))
    print(f"{args.robots} robots, {args.world}, {args.motion}, seed {seed}; {threads}; "
          f"load average {os.getloadavg()[0]:.2f} on {os.cpu_count()} CPUs")
    means: list[tuple[str, float, float]] = []
    for policy in args.policy or ["lookahead"]:
        out = timed_episode(policy, args.robots, args.world, args.motion, seed)
        ms = [t * 1e3 for t in out["times"]]
        cpu = statistics.fmean(out["cpus"]) * 1e3
        means.append((policy, statistics.fmean(ms), cpu))
        print(f"{policy}: {len(ms)} decisions, mean {statistics.fmean(ms):.2f} ms (CPU "
              f"{cpu:.2f} ms), median {statistics.median(ms):.2f} ms, max {max(ms):.1f} ms; "
              f"completion {out['completion_time']:.1f} s; episode CPU {out['cpu']:.2f} s")
    first, wall0, cpu0 = means[0]
    for policy, wall, cpu in means[1:]:
        print(f"{first} / {policy}, mean decision time: {wall0 / wall:.1f}x wall, "
              f"{cpu0 / max(cpu, 1e-9):.1f}x CPU")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
