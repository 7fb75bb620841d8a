"""How fast the learner collects its own data: robot decisions per second in the kinematic
vector env (:class:`train.set_env.SetVecEnv`), the network acting (numpy, its most likely
valid action), no teacher.

    python -m train.throughput [--model PATH] [--seconds 20] [--workers 2] [--copies 1]

Each worker process steps one :class:`~train.set_env.SetVecEnv` of the training team sizes
(5, 10, 15, 20, ``--copies`` copies each) for ``--seconds`` of wall time: at every vector
step the network scores every robot of every copy at once and each robot takes its most
likely valid action. It counts *robot decisions* (sub-env steps, every robot of every copy
at every step, as SB3 counts them) and *choices* (the decisions of robots that had more than
one valid action). The total over the workers is the rate on this many cores.
"""

from __future__ import annotations

import argparse
import multiprocessing
import os
import time
from collections.abc import Sequence
from typing import Any

import numpy as np

from policies.learned import DEFAULT_WEIGHTS, load_net
from policies.learned.sets import SetObservation

from .set_env import Pads, SetVecEnv
from .vec_env import make_samplers

__all__ = ["main", "measure"]

ROBOTS, TASKS = (5, 10, 15, 20), (6, 12, 18, 24)


def measure(job: tuple[str, float, int, int]) -> dict[str, float]:
    """One worker: ``(model path, seconds, copies, seed)`` -> counts and seconds."""
    path, seconds, copies, seed = job
    net, _ = load_net(path)
    pads = Pads.of(ROBOTS, TASKS)
    venv = SetVecEnv(make_samplers(ROBOTS, TASKS, None, copies), pads, queue=net.queue)
    venv.seed(seed)
    obs = venv.reset()
    steps = choices = episodes = 0
    t0, c0 = time.perf_counter(), time.process_time()
    while time.perf_counter() - t0 < seconds:
        masks = venv.action_masks()
        sets = SetObservation(own=obs["own"], tasks=obs["tasks"],
                              task_valid=obs["task_valid"] > 0.5, mates=obs["mates"],
                              mate_valid=obs["mate_valid"] > 0.5, mask=masks)
        actions = np.argmax(net.logits(sets), axis=1)
        venv.step_async(actions)
        obs, _, _, infos = venv.step_wait()
        steps += venv.num_envs
        choices += int((masks.sum(axis=1) > 1).sum())
        episodes += sum("metrics" in i for i in infos)
    wall, cpu = time.perf_counter() - t0, time.process_time() - c0
    venv.close()
    return {"robot_decisions": steps, "choices": choices, "episodes": episodes, "wall_s": wall,
            "cpu_s": cpu}


def main(argv: Sequence[str] | None = None) -> int:
    """Command line: see the module docstring."""
    p = argparse.ArgumentParser(prog="python -m train.throughput", description=__doc__)
    p.add_argument("--model", default=str(DEFAULT_WEIGHTS))
    p.add_argument("--seconds", type=float, default=20.0)
    p.add_argument("--workers", type=int, default=2)
    p.add_argument("--copies", type=int, default=1)
    args = p.parse_args(argv)
    jobs = [(args.model, args.seconds, args.copies, k) for k in range(args.workers)]
    if args.workers <= 1:
        out: list[dict[str, Any]] = [measure(jobs[0])]
    else:
        with multiprocessing.get_context("fork").Pool(args.workers) as pool:
            out = pool.map(measure, jobs)
    wall = max(o["wall_s"] for o in out)
    total = sum(o["robot_decisions"] for o in out)
    chosen = sum(o["choices"] for o in out)
    print(f"{args.workers} worker(s), {args.seconds:g} s each: {total / wall:,.0f} robot "
          f"decisions/s ({chosen / wall:,.0f} of them choices between several actions), "
          f"{sum(o['episodes'] for o in out)} episodes")
    cpu = sum(o["cpu_s"] for o in out)
    print(f"CPU time {cpu:.1f} s over the workers: {total / cpu:,.0f} robot decisions per CPU "
          f"second ({args.workers} x that = {args.workers * total / cpu:,.0f}/s on "
          f"{args.workers} idle cores); load average {os.getloadavg()[0]:.2f} on "
          f"{os.cpu_count()} CPUs")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
