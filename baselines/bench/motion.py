"""``mrta bench motion``: the kinematic motion model beside the physics model, in one run.

* **speed-up**: the same episode of the 20-robot, 24-task thesis world (``t24_w00``) in both
  motion models, alternating ``--repeats`` times, driven by the same nearest-free-task claimer
  (a few microseconds per decision, not timed). Reported as the ratio of the physics model's
  wall time per simulated second to the kinematic model's (the physics episode may take
  longer in simulated time: robots detour and slow down, and the allocator's choices follow
  where they are; the ratio of whole episodes, also printed, grows with that and is no
  measure of speed), twice: for the whole ``env.step`` (the simulation plus
  the PettingZoo layer: observations, infos, rewards, the same work in both models) and for
  the world alone (``World.resolve_claims`` and ``World.advance``: the claims, with a
  controller tick in physics and a leg's start in the kinematic model, then physics
  substeps, sensing and control against straight-line legs from event to event; the
  advance without the claims is printed too). Each episode starts after a garbage
  collection, so that none pays for the previous one's garbage. ``--observation own``
  measures the env with the own block only (the scripted allocators read the board, not
  the flat vector).
* **large team**: 1,000 robots in a 200 x 200 m arena with Poisson tasks (500 at the
  start, 500 more at 50 per second) in the kinematic model, ``observation="own"``, 120 s
  simulated: simulated seconds per wall second of ``env.step`` and of the world alone, with
  a decision step every second and with one at every event (a task arrival, an inspection:
  about 5 steps per simulated second here, 600 in 120 s, each building the PettingZoo dicts
  of 1,000 agents, which then costs more than the world).

The last lines are ``kinematic/physics speed-up per simulated second: X (env.step), Y
(world)`` and ``1000 robots, kinematic: Z x (decisions every 1 s), W x (a decision at every
event) real time (env.step)``.
"""

from __future__ import annotations

import argparse
import gc
import time
from typing import Any

from mrta_env.api.env import MRTAParallelEnv
from mrta_env.config import ConfigError, EnvConfig, make_config
from mrta_env.sim.scenario import build_scenario
from mrta_env.worlds import path as world_path

from .env import nearest_claims


def timed_episode(cfg: EnvConfig, seed: int = 0, max_wall: float = 120.0) -> dict[str, Any]:
    """One episode: wall seconds in ``env.step``, in the world (its ``resolve_claims`` and
    ``advance``) and in its ``advance`` alone, simulated seconds, env steps, completion
    time."""
    gc.collect()  # the previous episode's garbage is not this one's to collect
    env = MRTAParallelEnv(config=cfg)
    obs, infos = env.reset(seed=seed)
    world = env.world
    spent = {"claims": 0.0, "advance": 0.0}

    def timed(method: Any, key: str) -> Any:
        def run(*args: Any, **kwargs: Any) -> Any:
            t0 = time.perf_counter()
            out = method(*args, **kwargs)
            spent[key] += time.perf_counter() - t0
            return out
        return run

    # the world's share of a step: its claims (a leg's start; the physics controller's tick
    # at the claim) and its advance to the next decision
    world.resolve_claims = timed(world.resolve_claims, "claims")  # type: ignore[method-assign]
    world.advance = timed(world.advance, "advance")  # type: ignore[method-assign]
    step, steps = 0.0, 0
    while env.agents and step < max_wall:
        actions = nearest_claims(obs, infos)
        t0 = time.perf_counter()
        obs, _, _, _, infos = env.step(actions)
        step += time.perf_counter() - t0
        steps += 1
    return {"step": step, "world": spent["claims"] + spent["advance"],
            "advance": spent["advance"], "sim_time": world.time, "steps": steps,
            "completion_time": env.metrics()["completion_time"]}


def speed_up(repeats: int = 3, seed: int = 0, observation: str = "full") -> list[str]:
    """Alternate physics and kinematic episodes of t24_w00 with 20 robots; medians."""
    base = {"num_robots": 20, "task_file": str(world_path("t24_w00")),
            "observation": observation}
    runs: dict[str, list[dict[str, Any]]] = {"physics": [], "kinematic": []}
    for _ in range(repeats):
        for motion in runs:
            runs[motion].append(timed_episode(make_config(**base, motion=motion), seed))

    def median(motion: str, key: str) -> float:
        values = sorted(r[key] for r in runs[motion])
        return values[len(values) // 2]

    pairs = list(zip(runs["physics"], runs["kinematic"]))

    def ratios(key: str, per_second: bool) -> list[float]:
        """Physics wall time over kinematic wall time per run (per simulated second: the
        two episodes need not last equally long in simulated time)."""
        return sorted((p[key] / p["sim_time"]) / (k[key] / k["sim_time"]) if per_second
                      else p[key] / k[key] for p, k in pairs)

    ratio_step, ratio_world = ratios("step", True), ratios("world", True)
    whole_step, whole_world = ratios("step", False), ratios("world", False)
    mid = len(ratio_step) // 2
    lines = [f"world: 20 robots, 24 tasks (t24_w00), {observation} observations; "
             f"{repeats} alternating runs, medians"]
    for motion in runs:
        lines.append(f"{motion}: env.step {median(motion, 'step'):.4f} s, world "
                     f"{median(motion, 'world'):.4f} s for {median(motion, 'sim_time'):.1f} "
                     f"s simulated (completion {median(motion, 'completion_time'):.1f} s)")
    lines.append("per-run speed-ups per simulated second: "
                 + ", ".join(f"{r:.1f}" for r in ratio_step) + " (env.step); "
                 + ", ".join(f"{r:.1f}" for r in ratio_world) + " (world)")
    lines.append(f"the world's advance alone (without its claims), per simulated second: "
                 f"{ratios('advance', True)[mid]:.1f}")
    lines.append(f"whole episodes (they differ in simulated length): {whole_step[mid]:.1f} "
                 f"(env.step), {whole_world[mid]:.1f} (world)")
    lines.append(f"kinematic/physics speed-up per simulated second: {ratio_step[mid]:.1f} "
                 f"(env.step), {ratio_world[mid]:.1f} (world)")
    return lines


def large_team_config(robots: int, arena: float = 200.0, sim_seconds: float = 120.0,
                      **extra: Any) -> EnvConfig:
    """The config of one episode of :func:`large_team` (``extra``: its decision mode)."""
    return make_config(num_robots=robots, arena={"width": arena, "height": arena},
                       arrivals={"mode": "poisson", "rate": robots / 20.0,
                                 "max_tasks": robots, "initial": robots // 2},
                       max_time=sim_seconds, observation="own", motion="kinematic", **extra)


def large_team(robots: int = 1000, arena: float = 200.0, sim_seconds: float = 120.0,
               seed: int = 0) -> list[str]:
    """Simulated seconds per wall second of a large kinematic team on Poisson tasks, with a
    decision step every second (``decision_mode="fixed"``, ``fixed_period=1``) and with one
    at every event (``decision_mode="event"``, the default: with 1,000 robots a step every
    few simulated milliseconds, each building 1,000 agents' dicts)."""
    lines, rates = [], []
    for label, extra in (("decisions every 1 s", {"decision_mode": "fixed",
                                                    "fixed_period": 1.0}),
                         ("a decision at every event", {"decision_mode": "event"})):
        cfg = large_team_config(robots, arena, sim_seconds, **extra)
        run = timed_episode(cfg, seed, max_wall=600.0)
        step_rate = run["sim_time"] / max(run["step"], 1e-9)
        world_rate = run["sim_time"] / max(run["world"], 1e-9)
        rates.append(f"{step_rate:.0f}x ({label})")
        lines.append(f"{robots} robots, {arena:g} x {arena:g} m, Poisson tasks, own "
                     f"observations, {label}: {run['sim_time']:.1f} s simulated in "
                     f"{run['step']:.2f} s of env.step in {run['steps']} steps (world alone "
                     f"{run['world']:.2f} s: {world_rate:.0f}x real time)")
    lines.append(f"{robots} robots, kinematic: " + ", ".join(rates) + " real time (env.step)")
    return lines


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="mrta bench motion",
                                     description=__doc__.split("\n")[0])
    parser.add_argument("--repeats", type=int, default=3,
                        help="alternating physics/kinematic episodes (default 3)")
    parser.add_argument("--seed", type=int, default=0, help="episode seed (default 0)")
    parser.add_argument("--observation", choices=("full", "own"), default="full",
                        help="observation mode of both envs (default full)")
    parser.add_argument("--robots", type=int, default=1000,
                        help="team size of the large-team line (default 1000; 0 skips it)")
    args = parser.parse_args(argv)
    if args.repeats < 1 or args.robots < 0 or args.seed < 0:
        parser.error("--repeats must be >= 1, --robots >= 0 and --seed >= 0")
    if args.robots:
        try:  # the large team, checked as the env would at construction, before any run
            build_scenario(large_team_config(args.robots))
        except ConfigError as exc:
            parser.error(f"--robots {args.robots}: {exc}")
    for line in speed_up(args.repeats, args.seed, args.observation):
        print(line, flush=True)
    if args.robots:
        for line in large_team(args.robots):
            print(line, flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
