"""Evaluate allocators on a grid of team sizes and worlds; tables of mean completion time.

``python -m train.evaluate --policies learned,spatial_queue,auction,greedy,hungarian_online
--per-point 5 --markdown train/RESULTS.md`` runs every allocator on the first ``per-point``
shipped worlds of each task tier for every team size, one episode each (seed 0), and writes
one row per run (CSV) and a Markdown table of the means per grid point.
"""

from __future__ import annotations

import argparse
import csv
import time
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

import numpy as np

import mrta_env
import policies
from mrta_env.placement import sample_tasks

__all__ = ["Case", "evaluate", "file_cases", "generated_cases", "main", "markdown_table"]

SCRIPTED = ("spatial_queue", "auction", "greedy", "hungarian_online")


@dataclass(frozen=True)
class Case:
    """One grid point episode: ``robots``, ``tasks``, a world label and the env kwargs."""

    robots: int
    tasks: int
    world: str
    env_kwargs: dict[str, Any]


def file_cases(robots: Iterable[int], tasks: Iterable[int], per_point: int,
               worlds_dir: str | Path | None = None) -> list[Case]:
    """The first ``per_point`` world files of each task tier (default: the shipped worlds)
    for every team size."""
    from baselines.worlds import find_worlds

    found = find_worlds(worlds_dir, tasks)
    return [Case(m, n, p.stem, {"num_robots": m, "task_file": str(p)})
            for m in robots for n in found for p in found[n][:per_point]]


def generated_cases(robots: Iterable[int], tasks: Iterable[int], per_point: int, seed: int
                    ) -> list[Case]:
    """``per_point`` worlds per task count drawn by the thesis's rules from ``seed`` (the
    same worlds for every team size; inspections capped at the team size)."""
    rng = np.random.default_rng(seed)
    worlds = {n: [sample_tasks(rng, int(n)) for _ in range(per_point)] for n in tasks}
    return [Case(m, n, f"gen{seed}_t{n:02d}_{k}", {"num_robots": m, "tasks": [
        replace(t, inspections=min(t.inspections, m)) for t in w]})
        for m in robots for n, ws in worlds.items() for k, w in enumerate(ws)]


def evaluate(factories: dict[str, Callable[[], Any]], cases: Sequence[Case], seed: int = 0,
             env_kwargs: dict[str, Any] | None = None, log: Callable[[str], None] | None = None
             ) -> list[dict[str, Any]]:
    """One episode per allocator per case; rows of allocator, robots, tasks, world,
    completion time (s), whether every task completed, and the wall time (s)."""
    rows = []
    for case in cases:
        for name, factory in factories.items():
            env = mrta_env.parallel_env(**{**(env_kwargs or {}), **case.env_kwargs})
            t0 = time.perf_counter()
            met = policies.rollout(env, factory(), seed=seed)
            rows.append({"allocator": name, "robots": case.robots, "tasks": case.tasks,
                         "world": case.world, "completion_time": met["completion_time"],
                         "all_tasks_complete": met["all_tasks_complete"],
                         "wall_s": round(time.perf_counter() - t0, 3)})
            env.close()
            if log:
                log(f"{name:16s} {case.robots:2d} robots {case.world}: "
                    f"{met['completion_time']:.1f} s")
    return rows


def means(rows: Iterable[dict[str, Any]]) -> dict[tuple[int, int], dict[str, float]]:
    """Mean completion time per grid point ``(robots, tasks)`` per allocator."""
    acc: dict[tuple[int, int], dict[str, list[float]]] = {}
    for r in rows:
        acc.setdefault((r["robots"], r["tasks"]), {}).setdefault(r["allocator"], []).append(
            float(r["completion_time"]))
    return {k: {a: float(np.mean(v)) for a, v in d.items()} for k, d in sorted(acc.items())}


def markdown_table(rows: Sequence[dict[str, Any]], learned: str = "learned") -> str:
    """Means per grid point, the best scripted allocator, the learned one's ratio to it and
    to greedy, and whether the target (within 10% of the best, better than greedy) holds."""
    table = means(rows)
    names = list(dict.fromkeys(r["allocator"] for r in rows))
    head = ["robots", "tasks", "worlds", *names]
    has_learned = learned in names
    if has_learned:
        head += ["best scripted", "learned / best", "learned / greedy", "target"]
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for (m, n), vals in table.items():
        worlds = len({r["world"] for r in rows if r["robots"] == m and r["tasks"] == n})
        cells = [str(m), str(n), str(worlds)] + [f"{vals[a]:.1f}" if a in vals else "-"
                                                 for a in names]
        scripted = {a: v for a, v in vals.items() if a != learned}
        if has_learned and scripted and learned in vals:
            best = min(scripted, key=scripted.get)
            ratio = vals[learned] / scripted[best]
            vs_greedy = vals[learned] / vals["greedy"] if "greedy" in vals else float("nan")
            ok = ratio <= 1.10 and vs_greedy < 1.0
            cells += [f"{best} {scripted[best]:.1f}", f"{ratio:.3f}", f"{vs_greedy:.3f}",
                      "yes" if ok else "no"]
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


def write_rows(path: str | Path, rows: Sequence[dict[str, Any]]) -> None:
    """Write the rows as CSV."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    with path.open("w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)


def _ints(text: str) -> list[int]:
    return [int(t) for t in text.split(",") if t]


def main(argv: Sequence[str] | None = None) -> int:
    """Command line: see the module docstring."""
    p = argparse.ArgumentParser(prog="python -m train.evaluate", description=__doc__)
    p.add_argument("--policies", default="learned," + ",".join(SCRIPTED))
    p.add_argument("--robots", type=_ints, default=[5, 10, 15, 20])
    p.add_argument("--tasks", type=_ints, default=[6, 12, 18, 24])
    p.add_argument("--per-point", type=int, default=5, help="worlds per grid point")
    p.add_argument("--worlds-dir", default=None, help="default: the shipped worlds")
    p.add_argument("--model", default=None, help="model zip for 'learned' (default: shipped)")
    p.add_argument("--seed", type=int, default=0, help="episode seed")
    p.add_argument("--csv", default="runs/eval/rows.csv")
    p.add_argument("--markdown", default=None, help="write the table to this file")
    args = p.parse_args(argv)
    factories: dict[str, Callable[[], Any]] = {}
    for name in args.policies.split(","):
        if name == "learned":
            model = policies.make_allocator("learned", path=args.model)
            factories[name] = lambda model=model: model
        else:
            factories[name] = lambda name=name: policies.make_allocator(name)
    cases = file_cases(args.robots, args.tasks, args.per_point, args.worlds_dir)
    rows = evaluate(factories, cases, args.seed, log=print)
    write_rows(args.csv, rows)
    table = markdown_table(rows)
    print(table)
    if args.markdown:
        Path(args.markdown).write_text(table)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
