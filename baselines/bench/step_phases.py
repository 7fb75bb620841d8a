"""Where the time of one kinematic ``env.step`` goes, phase by phase, beside the physics model.

``mrta bench step-phases [--episodes 30] [--physics 3] [--observation
full]`` runs the 20-robot, 24-task thesis world ``t24_w00`` under the nearest-free-task
claimer of ``mrta bench motion`` (not timed) in the kinematic model and times, per step: the
world's claims (``World.resolve_claims``) and advance (``World.advance``), the board view
(``World.board_view``), the observation build (``env._publish``: the observation matrix and
the masks), the observation dicts (``env._observations``), the infos (``env._infos``) and
the rest of ``env.step`` (the action checks, rewards, ends, the reward dict). Each phase is
timed by wrapping the method on the instance. ``--physics`` physics episodes of the same
world run in between (spread over the kinematic ones), timed as ``mrta bench motion`` times
them (:func:`mrta_env.bench_motion.timed_episode`), so that the budget a 50x speed-up per
simulated second leaves a kinematic step is measured in the same run. Every episode starts
after a garbage collection, as there. The
first ``--warmup`` episodes of each model are not counted. Every figure is the median over
the counted episodes (a burst of load on a shared host moves a mean more than a median).

The last line is ``50x per simulated second needs N us per kinematic step (physics: M ms of
env.step per simulated second)``.
"""

from __future__ import annotations

import argparse
import gc
import statistics
import time
from collections.abc import Callable
from typing import Any

from mrta_env.api.env import MRTAParallelEnv
from mrta_env.config import EnvConfig, make_config
from mrta_env.worlds import path as world_path

from .env import nearest_claims
from .motion import timed_episode

PHASES = ("claims", "advance", "board view", "observation build", "observation dicts",
          "infos")
WRAPPED = (("world", "resolve_claims", "claims"), ("world", "advance", "advance"),
           ("world", "board_view", "board view"), ("env", "_publish", "observation build"),
           ("env", "_observations", "observation dicts"), ("env", "_infos", "infos"))


class PhaseClock:
    """Seconds spent in wrapped methods, summed per phase name."""

    def __init__(self, phases: tuple[str, ...]) -> None:
        self.spent = dict.fromkeys(phases, 0.0)

    def wrap(self, owner: Any, method_name: str, phase: str) -> None:
        """Replace ``owner.method_name`` (on the instance) by a timed call of it."""
        inner, spent, clock = getattr(owner, method_name), self.spent, time.perf_counter

        def timed_call(*args: Any, **kwargs: Any) -> Any:
            start = clock()
            try:
                return inner(*args, **kwargs)
            finally:
                spent[phase] += clock() - start

        setattr(owner, method_name, timed_call)


def _config(motion: str, observation: str) -> EnvConfig:
    return make_config(num_robots=20, task_file=str(world_path("t24_w00")), motion=motion,
                       observation=observation)


def episode(cfg: EnvConfig | None = None) -> dict[str, float]:
    """One kinematic episode of ``cfg`` (default: t24_w00 with 20 robots, full observations):
    seconds in ``env.step`` and in each phase, the number of steps and the simulated
    seconds."""
    gc.collect()  # the previous episode's garbage is not this one's to collect
    env = MRTAParallelEnv(config=cfg if cfg is not None else _config("kinematic", "full"))
    obs, infos = env.reset(seed=0)
    clock = PhaseClock(PHASES)
    for owner, name, phase in WRAPPED:
        clock.wrap(env.world if owner == "world" else env, name, phase)
    spent, steps = 0.0, 0
    while env.agents:
        actions = nearest_claims(obs, infos)
        t0 = time.perf_counter()
        obs, _, _, _, infos = env.step(actions)
        spent += time.perf_counter() - t0
        steps += 1
    return {**clock.spent, "env.step": spent, "steps": float(steps),
            "simulated": float(env.world.time)}


def measure(episodes: int = 30, physics: int = 3, warmup: int = 1,
            observation: str = "full") -> tuple[list[dict[str, float]], list[dict[str, float]]]:
    """The counted kinematic episodes (:func:`episode`) and physics episodes
    (:func:`~mrta_env.bench_motion.timed_episode`: ``step`` and ``sim_time`` s, ...), the
    physics ones spread evenly among the kinematic ones."""
    kinematic_cfg, physics_cfg = _config("kinematic", observation), _config("physics", observation)
    for _ in range(warmup):
        episode(kinematic_cfg)
        if physics:
            timed_episode(physics_cfg)
    kinematic, physical = [], []
    every = max(episodes // physics, 1) if physics else 0
    for k in range(episodes):
        kinematic.append(episode(kinematic_cfg))
        if physics and k % every == every - 1 and len(physical) < physics:
            physical.append(timed_episode(physics_cfg))
    while len(physical) < physics:
        physical.append(timed_episode(physics_cfg))
    return kinematic, physical


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--episodes", type=int, default=30, help="kinematic episodes counted")
    parser.add_argument("--physics", type=int, default=3, help="physics episodes counted")
    parser.add_argument("--warmup", type=int, default=1,
                        help="episodes of each model run first, not counted")
    parser.add_argument("--observation", choices=("full", "own"), default="full")
    args = parser.parse_args(argv)
    if args.episodes < 1 or args.physics < 1 or args.warmup < 0:
        parser.error("--episodes and --physics must be >= 1 and --warmup >= 0")
    kinematic, physical = measure(args.episodes, args.physics, args.warmup, args.observation)

    def per_step(seconds: Callable[[dict[str, float]], float]) -> float:
        """Median over the kinematic episodes of ``seconds(episode)`` per step, in us."""
        return statistics.median(1e6 * seconds(e) / e["steps"] for e in kinematic)

    rest = per_step(lambda e: e["env.step"] - sum(e[k] for k in PHASES))
    world = per_step(lambda e: e["claims"] + e["advance"])
    first = kinematic[0]
    print(f"kinematic, {args.observation} observations, t24_w00 with 20 robots: "
          f"{args.episodes} episodes of {first['steps']:.0f} steps and "
          f"{first['simulated']:.1f} s simulated; medians per step")
    for key in PHASES:
        print(f"  {key:18s} {per_step(lambda e, key=key: e[key]):8.1f} us")
    print(f"  {'rest of the step':18s} {rest:8.1f} us")
    step = per_step(lambda e: e["env.step"])
    print(f"  {'env.step':18s} {step:8.1f} us; the world (claims and advance) {world:.1f}, "
          f"the PettingZoo layer {step - world:.1f}")
    physics_rate = statistics.median(e["step"] / e["sim_time"] for e in physical)
    need = physics_rate / 50 * first["simulated"] / first["steps"] * 1e6
    print(f"50x per simulated second needs {need:.1f} us per kinematic step (physics: "
          f"{1e3 * physics_rate:.2f} ms of env.step per simulated second, median of "
          f"{len(physical)})")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
