"""``mrta bench coordination``: the distributed coordination mode beside the ideal one, in
one run.

The same episode (the 20-robot, 24-task thesis world ``t24_w00``, seed 0, loss 0) of each
allocator in both coordination modes, alternating ``--repeats`` times; wall time of the whole
:func:`policies.rollout` (the allocator's decisions included: in the distributed mode one
protocol instance per robot, woken by its messages, against one team-wide decision).
Reported per allocator as the ratio distributed / ideal of the median wall times. The last
line is ``distributed/ideal wall time: NAME X, ...``.
"""

from __future__ import annotations

import argparse
import time
import warnings
from typing import Any

from mrta_env.config import motion_names
from mrta_env.worlds import path as world_path
from policies import make_allocator, make_env, rollout, specs

ONLINE = ("spatial_queue", "greedy", "auction", "hungarian_online")


def timed(name: str, coordination: str, motion: str, seed: int = 0) -> dict[str, Any]:
    """Wall seconds (s) of one rollout of ``name`` and its completion time (s)."""
    alloc = make_allocator(name)
    env = make_env(alloc, num_robots=20, task_file=str(world_path("t24_w00")),
                   coordination=coordination, motion=motion)
    t0 = time.perf_counter()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        metrics = rollout(env, alloc, seed=seed)
    return {"wall": time.perf_counter() - t0, "completion_time": metrics["completion_time"],
            "complete": metrics["all_tasks_complete"]}


def compare(names: tuple[str, ...], repeats: int, motion: str) -> list[str]:
    """Alternate ideal and distributed rollouts of every allocator; median ratios."""
    lines = [f"world: 20 robots, 24 tasks (t24_w00), motion {motion}, loss 0; {repeats} "
             "alternating runs per allocator, medians"]
    ratios = []
    for name in names:
        runs: dict[str, list[dict[str, Any]]] = {"ideal": [], "distributed": []}
        for _ in range(repeats):
            for mode in runs:
                runs[mode].append(timed(name, mode, motion))
        med = {mode: sorted(r["wall"] for r in rs)[len(rs) // 2] for mode, rs in runs.items()}
        done = {mode: rs[0]["completion_time"] for mode, rs in runs.items()}
        ratio = med["distributed"] / med["ideal"]
        ratios.append(f"{name} {ratio:.2f}")
        lines.append(f"{name}: ideal {med['ideal']:.2f} s (completion {done['ideal']:.1f} s), "
                     f"distributed {med['distributed']:.2f} s (completion "
                     f"{done['distributed']:.1f} s): ratio {ratio:.2f}")
    lines.append("distributed/ideal wall time: " + ", ".join(ratios))
    return lines


def main(argv: list[str] | None = None) -> int:
    from ..cli_types import int_at_most
    from ..grid import parse_name_list

    def protocols(text: str) -> tuple[str, ...]:
        known = [s.name for s in specs() if s.distributed]
        try:
            return parse_name_list(text, known)
        except ValueError as exc:
            raise argparse.ArgumentTypeError(str(exc)) from None

    parser = argparse.ArgumentParser(prog="mrta bench coordination",
                                     description=__doc__.split("\n")[0])
    parser.add_argument("--policies", type=protocols, default=ONLINE,
                        help="allocators with a distributed protocol, comma-separated "
                        f"(default {','.join(ONLINE)})")
    parser.add_argument("--repeats", type=int_at_most(100), default=3,
                        help="alternating ideal/distributed runs per allocator (default 3, at "
                        "most 100)")
    parser.add_argument("--motion", choices=motion_names(), default="physics",
                        help="motion model of both modes (default physics)")
    args = parser.parse_args(argv)
    for line in compare(tuple(args.policies), args.repeats, args.motion):
        print(line, flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
