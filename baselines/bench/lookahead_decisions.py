"""How long the look-ahead allocator takes per decision, on one thesis world.

``mrta bench lookahead-decisions [--robots 20] [--world t24_w00]
[--motion kinematic] [--seed 0] [--policy lookahead] [--policy "lookahead[targeted=0]"]``
runs one episode per ``--policy`` (default: ``lookahead``, the defaults) with the grid's
episode seed for that world (as ``mrta evaluate --grid thesis`` runs it), times every call of
the allocator's decision (``_decide``: reading the plan state, building or keeping the plan,
the annealing, the claims) with ``time.perf_counter`` and prints, per policy: the decisions,
their mean, median and largest time (ms; the largest is nearly always the first, which builds
the plan), the episode's completion time (s) and the CPU seconds of the whole episode. The
policies run one after the other in this process, so their figures share the host's load of
the moment: compare them within one run.
"""

from __future__ import annotations

import argparse
import statistics
import time
from typing import Any

import policies
from baselines.grid import GridSpec, episode_seed
from mrta_env.config import motion_names
from mrta_env.worlds import path as world_path


def timed_episode(policy: str, robots: int, world: str, motion: str, seed: int
                  ) -> dict[str, Any]:
    """One episode of ``policy``: the decision times (s), the completion time (s) and the
    episode's CPU time (s)."""
    allocator = policies.make_allocator(policy)
    inner = allocator._decide
    times: list[float] = []

    def timed(snap: Any) -> Any:
        start = time.perf_counter()
        try:
            return inner(snap)
        finally:
            times.append(time.perf_counter() - start)

    allocator._decide = timed  # type: ignore[method-assign]
    env = policies.make_env(allocator, num_robots=robots, task_file=str(world_path(world)),
                            motion=motion)
    cpu = time.process_time()
    try:
        metrics = policies.rollout(env, allocator, seed=seed)
    finally:
        env.close()
    return {"times": times, "completion_time": float(metrics["completion_time"]),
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
    print(f"{args.robots} robots, {args.world}, {args.motion}, seed {seed}")
    for policy in args.policy or ["lookahead"]:
        out = timed_episode(policy, args.robots, args.world, args.motion, seed)
        ms = [t * 1e3 for t in out["times"]]
        print(f"{policy}: {len(ms)} decisions, mean {statistics.fmean(ms):.2f} ms, median "
              f"{statistics.median(ms):.2f} ms, max {max(ms):.1f} ms; completion "
              f"{out['completion_time']:.1f} s; episode CPU {out['cpu']:.2f} s")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
