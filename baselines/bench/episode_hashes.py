"""Hash whole episodes, to check that a change (a speed-up, a refactor) leaves them bit for bit
the same.

Each case is one episode from a fixed seed, driven by the nearest-free-task claimer (or, for
the features mode with numeric infos, by the first claimable slot). The hash covers every
step's observations, rewards, terminations, truncations and infos (the board view's arrays
included), then the episode's metrics, inspection log and event log; the allocator cases
hash the metrics of one episode of that allocator. The cases span the kinematic model in
every radio, noise, fault, decision, observation and agent-set mode, 200 robots on Poisson
tasks, two physics episodes and four allocators.

    mrta bench episode-hashes --out before.txt      # on the old code
    mrta bench episode-hashes --compare before.txt  # on the new: exit 1 if
                                                                      # any hash moved
    mrta bench episode-hashes k20x24 p5x12          # some cases only

A change to the physics controller moves the physics cases (and no kinematic one: that model
has no controller); a pure speed-up should move none. About 10 s on one core.
"""

from __future__ import annotations

import argparse
import hashlib
import sys
from collections.abc import Callable
from typing import Any

import numpy as np

from mrta_env.api.env import MRTAParallelEnv
from mrta_env.config import make_config
from mrta_env.worlds import path as world_path

from .env import nearest_claims

T24, T12 = str(world_path("t24_w00")), str(world_path("t12_w03"))
KIN = {"motion": "kinematic"}
ENV_CASES: dict[str, dict[str, Any]] = {
    "k20x24": dict(num_robots=20, task_file=T24, **KIN),
    "k20x24own": dict(num_robots=20, task_file=T24, observation="own", **KIN),
    "k5x12turn": dict(num_robots=5, task_file=T12, kinematic={"turn_in_place": True}, **KIN),
    "k10noise": dict(num_robots=10, task_file=T24, sensors={"gps_noise": 0.05,
                                                            "gps_heading_noise": 0.01}, **KIN),
    "k10lossy": dict(num_robots=10, task_file=T24, radio={"loss": 0.2, "latency": 0.3}, **KIN),
    "k10range": dict(num_robots=10, task_file=T24, radio={"range": 8.0}, **KIN),
    "k10dist": dict(num_robots=10, task_file=T24, coordination="distributed",
                    radio={"loss": 0.1, "latency": 0.2}, **KIN),
    "k10faults": dict(num_robots=10, task_file=T24, faults={"rate": 0.01, "battery_stop": True},
                      robot={"battery_capacity": 2000.0}, **KIN),
    "k10fixed": dict(num_robots=10, task_file=T24, decision_mode="fixed", fixed_period=0.7,
                     **KIN),
    "k10feat": dict(num_robots=10, task_file=T24, observation="features", infos="numeric",
                    **KIN),
    "k10const": dict(num_robots=10, task_file=T24, agent_set="constant",
                     retired_robots="stay", **KIN),
    "k200pois": dict(num_robots=200, arena={"width": 80.0, "height": 80.0},
                     arrivals={"mode": "poisson", "rate": 10.0, "max_tasks": 200,
                               "initial": 100}, max_time=40.0, observation="own", **KIN),
    "p5x12": dict(num_robots=5, task_file=T12, motion="physics"),
    "p10dist": dict(num_robots=10, task_file=T12, motion="physics", coordination="distributed"),
}
ALLOCATOR_CASES = ("lookahead", "spatial_queue", "auction", "hungarian_online")


def _update(h: Any, x: Any) -> None:
    """Feed ``x`` (arrays, mappings in key order, sequences, board views, scalars) to ``h``."""
    if isinstance(x, np.ndarray):
        h.update(str(x.dtype).encode())
        h.update(np.ascontiguousarray(x).tobytes())
    elif isinstance(x, dict):
        for k in sorted(x, key=str):
            h.update(str(k).encode())
            _update(h, x[k])
    elif isinstance(x, (list, tuple)):
        for v in x:
            _update(h, v)
    elif hasattr(x, "task_xy") and hasattr(x, "poses"):  # a BoardView
        for k in ("task_xy", "poses", "status", "task", "time"):
            _update(h, getattr(x, k))
    else:
        h.update(repr(x).encode())


def _first_slots(obs: dict) -> dict[str, int]:
    """Each agent claims its first claimable action not taken in this step."""
    actions: dict[str, int] = {}
    taken: set[int] = set()
    for agent, o in obs.items():
        free = [int(j) for j in np.flatnonzero(o["action_mask"]) if j > 0 and j not in taken]
        if free:
            actions[agent] = free[0]
            taken.add(free[0])
    return actions


def env_hash(seed: int = 3, **config: Any) -> str:
    """16 hex digits over one whole episode of ``config`` from ``reset(seed)``."""
    cfg = make_config(**config)
    env = MRTAParallelEnv(config=cfg)
    h = hashlib.sha256()
    obs, infos = env.reset(seed=seed)
    _update(h, (obs, infos))
    claim: Callable[[dict, dict], dict] = (
        (lambda o, _: _first_slots(o)) if cfg.infos == "numeric" else nearest_claims)
    while env.agents:
        obs, rewards, terms, truncs, infos = env.step(claim(obs, infos))
        _update(h, (obs, rewards, terms, truncs, infos))
    _update(h, (env.metrics(), env.inspections, [repr(e) for e in env.world.events]))
    return h.hexdigest()[:16]


def allocator_hash(name: str, seed: int = 5) -> str:
    """16 hex digits over the metrics of one kinematic episode of allocator ``name`` (10
    robots, ``t24_w00``)."""
    from baselines.episode import run_episode

    h = hashlib.sha256()
    _update(h, run_episode(name, 10, T24, seed=seed, motion="kinematic").metrics)
    return h.hexdigest()[:16]


def hashes(only: list[str] | None = None) -> dict[str, str]:
    """``{case: hash}`` for every case (or those named in ``only``)."""
    names = list(ENV_CASES) + [f"{a}-kinematic" for a in ALLOCATOR_CASES]
    unknown = sorted(set(only or ()) - set(names))
    if unknown:
        raise ValueError(f"unknown case(s) {unknown}; the cases are {', '.join(names)}")
    out = {}
    for name in names:
        if only and name not in only:
            continue
        if name in ENV_CASES:
            out[name] = env_hash(**ENV_CASES[name])
        else:
            out[name] = allocator_hash(name.removesuffix("-kinematic"))
    return out


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("cases", nargs="*", help="case names (default: all)")
    parser.add_argument("--out", help="write 'case hash' lines to this file")
    parser.add_argument("--compare", help="a file written by --out: exit 1 if a hash moved")
    args = parser.parse_args(argv)
    try:
        found = hashes(args.cases)
    except ValueError as exc:
        parser.error(str(exc))
    for name, digest in found.items():
        print(name, digest, flush=True)
    if args.out:
        with open(args.out, "w", encoding="utf-8") as f:
            f.writelines(f"{n} {d}\n" for n, d in found.items())
    if args.compare:
        with open(args.compare, encoding="utf-8") as f:
            before = dict(line.split() for line in f if line.strip())
        moved = [n for n, d in found.items() if n in before and before[n] != d]
        print(f"{len(moved)} of {len(found)} hashes moved" + (f": {', '.join(moved)}"
                                                               if moved else ""))
        return 1 if moved else 0
    return 0


if __name__ == "__main__":
    sys.exit(main())
