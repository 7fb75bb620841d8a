"""Calibrate the learned set network's wait bias per team size, on validation worlds.

    python -m train.wait_bias --points 50x50,100x100 --biases 2,2.5,3,3.5,4,5 --worlds 5 \\
        [--seed 1] [--keep 20] [--write WEIGHTS]

The recipe (:mod:`train.recipe`) calibrates one wait bias (the constant subtracted from the
wait logit, :attr:`policies.learned.net.SetNet.wait_bias`) on its validation worlds at 5 to 20
robots. A robot's propensity to wait grows with the number of teammates it sees, so that
constant does not transfer to much larger teams (issue 31: at 100 x 100 the robots waited in
98% of their decisions). This runs the model with each of ``--biases`` on ``--worlds`` random
worlds per point (kinematic, :func:`train.scale.worlds_at` with ``--seed``: 1 by default,
the validation worlds; the test worlds of :mod:`train.scale` are seed 0, so they are not
looked at), prints the mean completion time per point and bias, and picks the best bias of
each point (the lowest mean; ties to the lower bias). The schedule is the model's own bias
up to ``--keep`` robots (the team sizes the recipe calibrated it at), then each point's
pick; with ``--write`` it is stored in that weights file's metadata as
``wait_bias_by_team`` (the tensors unchanged, the recorded SHA-256 written again), where
:meth:`~policies.learned.net.SetNet.bias_for` reads it. Deterministic: the same arguments
give the same table.
"""

from __future__ import annotations

import argparse
import json
import sys
import warnings
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

import policies
from policies.learned import DEFAULT_WEIGHTS, load_weights, save_weights
from policies.learned.net import check_bias_schedule
from policies.learned.trust import record_digest, sha256_file, verify_model

from .scale import worlds_at

__all__ = ["calibrate", "main", "schedule", "write_schedule"]


def calibrate(points: Sequence[tuple[int, int]], biases: Sequence[float], worlds: int,
              seed: int = 1, path: str | Path | None = None) -> list[dict[str, Any]]:
    """One row per (point, world, bias): the completion time (s) of the model at ``path``
    (None: the shipped one) decoded with that bias, on ``worlds`` random worlds per point."""
    rows = []
    for robots, tasks in points:
        for w, task_list in enumerate(worlds_at(robots, tasks, worlds, seed)):
            for bias in biases:
                alloc = policies.make_allocator(
                    "learned", wait_bias=float(bias), **({} if path is None
                                                         else {"path": str(path)}))
                env = policies.make_env(alloc, num_robots=robots, tasks=task_list,
                                        motion="kinematic", max_time=1800.0)
                with warnings.catch_warnings():
                    warnings.simplefilter("ignore")
                    met = policies.rollout(env, alloc, seed=0)
                rows.append({"robots": robots, "tasks": tasks, "world": w,
                             "bias": float(bias),
                             "completion_time": round(float(met["completion_time"]), 2),
                             "all_tasks_complete": bool(met["all_tasks_complete"])})
    return rows


def schedule(rows: Sequence[dict[str, Any]], base: float, keep: int
             ) -> tuple[list[list[float]], dict[tuple[int, float], float]]:
    """The ``wait_bias_by_team`` schedule from :func:`calibrate`'s rows: ``[keep, base]``,
    then ``[robots, best bias]`` per team size above ``keep`` (the lowest mean completion
    time over the point's worlds, ties to the lower bias; a bias with an incomplete run
    is not picked); and the means by ``(robots, bias)``."""
    means: dict[tuple[int, float], float] = {}
    complete: dict[tuple[int, float], bool] = {}
    for r in rows:
        key = (int(r["robots"]), float(r["bias"]))
        means.setdefault(key, 0.0)
        complete[key] = complete.get(key, True) and bool(r["all_tasks_complete"])
    for key in means:
        means[key] = float(np.mean([r["completion_time"] for r in rows
                                    if (int(r["robots"]), float(r["bias"])) == key]))
    out = [[int(keep), float(base)]]
    for robots in sorted({k[0] for k in means}):
        if robots <= keep:
            continue
        ok = sorted((means[k], k[1]) for k in means if k[0] == robots and complete[k])
        if not ok:
            raise ValueError(f"no bias completed every world at {robots} robots")
        out.append([robots, ok[0][1]])
    return out, means


def write_schedule(path: str | Path, points: Sequence[Sequence[float]],
                   command: str = "") -> Path:
    """Store ``points`` as ``wait_bias_by_team`` in the weights file at ``path`` (checked
    against its recorded SHA-256 first; the tensors and other metadata kept; the SHA-256
    recorded again). A shipped model's description beside it (``<stem>.json``, written by
    :mod:`train.ship`) gets the new SHA-256, the schedule and ``command``."""
    path = Path(path)
    verify_model(path)
    check_bias_schedule(points, str(path))
    tensors, meta = load_weights(path)
    meta = {**meta, "wait_bias_by_team": json.dumps([list(p) for p in points])}
    save_weights(path, tensors, meta)
    record_digest(path)
    described = path.with_suffix(".json")
    if described.is_file():
        info = json.loads(described.read_text())
        info.update({"sha256": sha256_file(path),
                     "wait_bias_by_team": [list(p) for p in points],
                     "wait_bias_command": command})
        described.write_text(json.dumps(info, indent=2) + "\n")
    return path


def main(argv: Sequence[str] | None = None) -> int:
    """Command line: see the module docstring."""
    p = argparse.ArgumentParser(prog="python -m train.wait_bias", description=__doc__,
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--points", default="50x50,100x100", help="robots x tasks, comma-separated")
    p.add_argument("--biases", default="2,2.5,3,3.5,4,5")
    p.add_argument("--worlds", type=int, default=5)
    p.add_argument("--seed", type=int, default=1, help="world seed (1: validation worlds)")
    p.add_argument("--keep", type=int, default=20,
                   help="team sizes up to which the model's own bias stays")
    p.add_argument("--model", default=None, help="weights file (default: the shipped one)")
    p.add_argument("--write", default=None, help="store the schedule in this weights file")
    args = p.parse_args(argv)
    try:
        points = [tuple(int(v) for v in s.lower().split("x")) for s in args.points.split(",")]
        biases = [float(b) for b in args.biases.split(",")]
    except ValueError:
        p.error(f"--points takes ROBOTSxTASKS,... and --biases numbers: got "
                f"{args.points!r}, {args.biases!r}")
    if any(len(pt) != 2 or min(pt) < 1 for pt in points) or not biases \
            or not all(np.isfinite(biases)) or args.worlds < 1 or args.keep < 1:
        p.error("--points need robots and tasks >= 1, --biases finite numbers, --worlds and "
                "--keep >= 1")
    model = Path(args.model) if args.model else DEFAULT_WEIGHTS
    base = policies.make_allocator("learned", path=str(model)).net.wait_bias
    rows = calibrate(points, biases, args.worlds, args.seed, model)
    sched, means = schedule(rows, base, args.keep)
    print("| robots | " + " | ".join(f"bias {b:g}" for b in biases) + " |")
    print("|---" * (len(biases) + 1) + "|")
    for robots in sorted({k[0] for k in means}):
        print(f"| {robots} | " + " | ".join(f"{means[(robots, b)]:.2f}" for b in biases)
              + " |")
    print(json.dumps({"wait_bias_by_team": sched}))
    if args.write:
        command = "python -m train.wait_bias " + " ".join(argv if argv is not None
                                                           else sys.argv[1:])
        print(f"wrote the schedule into {write_schedule(args.write, sched, command)}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
