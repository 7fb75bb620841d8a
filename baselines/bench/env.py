"""``mrta bench env``: the env's physics steps per second beside raw pymunk.

Measured side by side in one run, on one core:

* **env**: a whole episode of the 20-robot, 24-task thesis world (``t24_w00``) through
  ``MRTAParallelEnv.step`` with sensing, radio and the subsumption controller on; a nearest-
  free-task claimer (a few microseconds per decision) feeds it. Physics steps = control ticks
  x substeps.
* **raw pymunk**: the same bodies (walls, one box per robot with its kinematic ground body,
  pivot and gear joints) at the same start poses, each ground body spinning on a fixed arc
  so that the robots move, stepped at the same ``physics_dt``, with the same ray casts: every
  control period, every robot casts its four beams with ``space.segment_query_first`` (the
  env skips beams that provably hit nothing; the raw loop casts them all).

The last line is ``env/raw-pymunk ratio: X``. ``--robots 1000`` (with ``--arena 200``)
measures a large team on a Poisson stream of tasks instead.
"""

from __future__ import annotations

import argparse
import math
import time

import numpy as np
import pymunk

from mrta_env.api.env import MRTAParallelEnv
from mrta_env.config import ConfigError, EnvConfig, make_config
from mrta_env.sim.deployment import default_poses
from mrta_env.sim.geometry import distances
from mrta_env.sim.scenario import build_scenario
from mrta_env.sim.sensors import edge_offsets
from mrta_env.worlds import path as world_path

WORLD = world_path("t24_w00")


def nearest_claims(obs: dict, infos: dict) -> dict[str, int]:
    """Each free robot claims its nearest claimable task not yet claimed in this step."""
    if not infos:
        return {}
    board = next(iter(infos.values()))["board"]
    taken: set[int] = set()
    actions: dict[str, int] = {}
    for agent, o in obs.items():
        mask = o["action_mask"][1:].astype(bool)
        if taken:
            mask[list(taken)] = False
        if mask.any():
            d = distances(infos[agent]["pose"][:2], board.task_xy)[0]
            j = int(np.argmin(np.where(mask, d, np.inf)))
            actions[agent] = j + 1
            taken.add(j)
    return actions


def bench_env(cfg: EnvConfig, seed: int = 0, max_wall: float = 60.0) -> dict[str, float]:
    """Run one episode (or ``max_wall`` seconds of one); physics steps/s and sim speed."""
    env = MRTAParallelEnv(config=cfg)
    obs, infos = env.reset(seed=seed)
    spent = 0.0
    while env.agents and spent < max_wall:
        actions = nearest_claims(obs, infos)
        t0 = time.perf_counter()
        obs, _, _, _, infos = env.step(actions)
        spent += time.perf_counter() - t0
    w = env.world
    steps = w.ticks * cfg.substeps
    return {"steps_per_s": steps / spent, "sim_time": w.time, "wall": spent,
            "realtime": w.time / spent, "queries": w.ir.queries,
            "beams": w.ticks * w.m * w.ir.k}


def build_raw(cfg: EnvConfig) -> tuple[pymunk.Space, list[pymunk.Body]]:
    """The same bodies in a plain pymunk space, written without the library's classes."""
    space = pymunk.Space()
    hw, hh, t = cfg.arena.width / 2, cfg.arena.height / 2, cfg.arena.wall_thickness
    for (cx, cy), (w, h) in (((0, -hh - t / 2), (2 * hw + 2 * t, t)),
                             ((0, hh + t / 2), (2 * hw + 2 * t, t)),
                             ((-hw - t / 2, 0), (t, 2 * hh + 2 * t)),
                             ((hw + t / 2, 0), (t, 2 * hh + 2 * t))):
        x0, x1, y0, y1 = cx - w / 2, cx + w / 2, cy - h / 2, cy + h / 2
        space.add(pymunk.Poly(space.static_body, [(x0, y0), (x1, y0), (x1, y1), (x0, y1)]))
    r = cfg.robot
    force = r.lateral_friction * r.mass * 9.81
    bodies = []
    for x, y, heading in default_poses(cfg.num_robots, cfg.arena, r):
        body = pymunk.Body(r.mass, pymunk.moment_for_box(r.mass, (r.length, r.width)))
        body.position, body.angle = (x, y), heading
        space.add(body, pymunk.Poly.create_box(body, (r.length, r.width)))
        radius, w = 2.0, 0.2  # an arc of 2 m radius at 0.4 m/s
        ground = pymunk.Body(body_type=pymunk.Body.KINEMATIC)
        ground.position = (x - radius * math.sin(heading), y + radius * math.cos(heading))
        ground.angle, ground.angular_velocity = heading, w
        pivot = pymunk.PivotJoint(ground, body, (0.0, -radius), (0.0, 0.0))
        gear = pymunk.GearJoint(ground, body, 0.0, 1.0)
        pivot.max_bias = gear.max_bias = 0.0
        pivot.max_force, gear.max_force = force, force * r.length / 4
        space.add(ground, pivot, gear)
        bodies.append(body)
    return space, bodies


def bench_raw(cfg: EnvConfig, steps: int) -> float:
    """Physics steps/s of raw pymunk with the same bodies and ray casts."""
    space, bodies = build_raw(cfg)
    angles = np.asarray(cfg.sensors.ir_angles)
    offsets = edge_offsets(angles, cfg.robot.length / 2, cfg.robot.width / 2).tolist()
    rng = cfg.sensors.ir_range
    filt = pymunk.ShapeFilter()
    sub, dt = cfg.substeps, cfg.physics_dt
    t0 = time.perf_counter()
    for k in range(steps):
        space.step(dt)
        if k % sub == sub - 1:
            for body in bodies:
                p, a = body.position, body.angle
                c, s = math.cos(a), math.sin(a)
                for (ox, oy), beam in zip(offsets, angles.tolist()):
                    sx, sy = p.x + c * ox - s * oy, p.y + s * ox + c * oy
                    end = (sx + rng * math.cos(a + beam), sy + rng * math.sin(a + beam))
                    space.segment_query_first((sx, sy), end, 0.0, filt)
    return steps / (time.perf_counter() - t0)


def bench_config(robots: int, arena: float) -> tuple[EnvConfig, str]:
    """The config of :func:`run` (``arena``: its side in m) and how the report names it; a
    :class:`~mrta_env.ConfigError` for a team or arena the env cannot hold."""
    if robots == 20 and arena == 20.0:
        return (make_config(num_robots=20, task_file=str(WORLD)),
                "20 robots, 24 tasks (thesis world t24_w00)")
    cfg = make_config(num_robots=robots, arena={"width": arena, "height": arena},
                      arrivals={"mode": "poisson", "rate": robots / 20.0,
                                "max_tasks": robots, "initial": robots // 2},
                      max_time=60.0, observation="own" if robots > 100 else "full")
    return cfg, (f"{robots} robots, {arena:g} x {arena:g} m arena, Poisson tasks, "
                 f"{cfg.observation} observations")


def run(robots: int, arena: float, seed: int, max_wall: float, repeats: int = 3
        ) -> list[str]:
    """Alternate env episodes and raw runs ``repeats`` times (the machine may be shared and
    noisy) and report the median of the per-pair ratios."""
    cfg, what = bench_config(robots, arena)
    envs, raws = [], []
    for _ in range(repeats):
        env = bench_env(cfg, seed, max_wall)
        steps = int(min(max(env["steps_per_s"] * min(env["wall"], 5.0), 600), 200_000))
        envs.append(env)
        raws.append(bench_raw(cfg, steps))
    ratios = sorted(e["steps_per_s"] / r for e, r in zip(envs, raws))
    env = sorted(envs, key=lambda e: e["steps_per_s"])[len(envs) // 2]
    raw = sorted(raws)[len(raws) // 2]
    return [
        f"world: {what}; physics dt {cfg.physics_dt:.4f} s, control period "
        f"{cfg.control_period} s ({cfg.substeps} physics steps per tick); "
        f"{repeats} alternating runs, medians",
        f"env: {env['steps_per_s']:,.0f} physics steps/s; {env['sim_time']:.1f} s simulated "
        f"in {env['wall']:.2f} s wall = {env['realtime']:.0f}x real time; "
        f"{env['queries']:,} of {env['beams']:,} IR beams needed a pymunk query",
        f"raw pymunk (same bodies, joints and ray casts, every beam cast): "
        f"{raw:,.0f} physics steps/s",
        "per-run ratios: " + ", ".join(f"{r:.2f}" for r in ratios),
        f"env/raw-pymunk ratio: {ratios[len(ratios) // 2]:.2f}",
    ]


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="mrta bench env", description=__doc__.split("\n")[0])
    parser.add_argument("--robots", type=int, default=20, help="team size (default 20)")
    parser.add_argument("--arena", type=float, default=None,
                        help="arena side in metres (default 20, or 200 for 1000 robots)")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--max-wall", type=float, default=60.0,
                        help="stop the env episode after this many wall seconds")
    parser.add_argument("--repeats", type=int, default=3,
                        help="alternating env/raw runs; the median ratio is reported")
    args = parser.parse_args(argv)
    if args.robots < 1:
        parser.error("--robots must be >= 1")
    arena = args.arena if args.arena is not None else (200.0 if args.robots >= 500 else 20.0)
    if args.repeats < 1:
        parser.error("--repeats must be >= 1")
    if args.seed < 0:
        parser.error(f"--seed must be >= 0, got {args.seed}")
    if not (math.isfinite(args.max_wall) and args.max_wall > 0):
        parser.error(f"--max-wall must be a finite number of seconds > 0, got {args.max_wall}")
    try:  # the team and arena, checked as the env would at construction, before any run
        build_scenario(bench_config(args.robots, arena)[0])
    except ConfigError as exc:
        parser.error(f"--robots {args.robots}, --arena {arena:g}: {exc}")
    for line in run(args.robots, arena, args.seed, args.max_wall, args.repeats):
        print(line, flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
