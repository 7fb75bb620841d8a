"""The look-ahead planner at scale, beside the online Hungarian and greedy, in one run.

``mrta bench lookahead-scale [--cases 50x50@20,100x100@20,100x100@40,1000x1000@200]
[--seeds 0-4] [--policies lookahead,hungarian_online,greedy] [--csv PATH]``

Each case ``ROBOTSxTASKS@ARENA`` is a kinematic episode on a random world: ``TASKS`` tasks at
t = 0 in an ``ARENA`` m square arena, placed by the thesis's rules
(:func:`mrta_env.sim.placement.sample_tasks`: 1 m from the walls, at least 1 m apart (the
thesis's 2 m do not fit 100 tasks in 20 m), 3 to 5 inspections each) from the world's seed;
the robots start in the default deployment (rows along the south wall, 1 m apart) and the
episode's seed is the world's. Every policy runs the same episodes one after the other in
this process (so they share the host's load of the moment), episode by episode, the cases in
the order given (run the 1,000-robot case last: its look-ahead episodes take minutes each).

Per case and policy it prints: the decisions (calls of ``decide``, timed with
``time.perf_counter``: the snapshot, the plan, the claims), their mean and largest time
(ms) and the ratios of both to greedy's in the same episodes, the same in CPU time
(``time.process_time``: on a shared host the wall time also counts the other processes'
turns), the wall time of a whole episode (s: env and allocator, mean and largest, and the
largest CPU time), and the completion time (s, mean over the seeds, and per seed). Then,
per case, whether lookahead's mean completion time is no worse than the best of the
others', and the issue's targets that apply (100 x 100: mean decision at most 50 ms,
largest at most 0.5 s; 1,000 x 1,000: largest decision at most 5 s, episode within 600 s),
in wall and in CPU time. BLAS threads are not used by these allocators' hot paths; the
``OMP_NUM_THREADS`` / ``OPENBLAS_NUM_THREADS`` seen are printed with the results.
"""

from __future__ import annotations

import argparse
import csv
import os
import statistics
import time
from pathlib import Path
from typing import Any

import numpy as np

import policies
from mrta_env.sim.placement import sample_tasks
from policies.variants import split_names

__all__ = ["CASES", "parse_case", "random_world", "timed_episode", "main"]

CASES = ("50x50@20", "100x100@20", "100x100@40", "1000x1000@200")
POLICIES = ("lookahead", "hungarian_online", "greedy")
SEPARATION = 1.0  # m between tasks


def parse_case(text: str) -> tuple[int, int, float]:
    """``"100x100@20"`` -> (robots, tasks, arena side m); ValueError when malformed."""
    try:
        size, arena = text.split("@")
        robots, tasks = (int(v) for v in size.split("x"))
        side = float(arena)
    except ValueError:
        raise ValueError(f"malformed case {text!r}; expected ROBOTSxTASKS@ARENA, e.g. "
                         "100x100@20") from None
    if robots < 1 or tasks < 1 or not 4.0 <= side <= 10_000.0:
        raise ValueError(f"case {text!r}: robots and tasks must be >= 1 and the arena "
                         "4 to 10000 m")
    return robots, tasks, side


def random_world(tasks: int, arena: float, seed: int) -> list[dict[str, float]]:
    """The case's task list (see the module docstring), as the env's ``tasks=``."""
    rng = np.random.default_rng(seed)
    placed = sample_tasks(rng, tasks, (arena / 2, arena / 2), min_separation=SEPARATION)
    return [{"x": t.x, "y": t.y, "inspections": t.inspections} for t in placed]


def timed_episode(policy: str, robots: int, tasks: int | list[dict[str, float]],
                  arena: float, seed: int, task_file: str | None = None) -> dict[str, Any]:
    """One kinematic episode of ``policy`` (``tasks``: a count for :func:`random_world`, or
    the task list; ``task_file``: a world file instead): every ``decide`` call's wall and
    CPU time (s: ``times``, ``cpu``), the episode's wall and CPU time (s), completion time
    (s), and the allocator's work counters where it has them."""
    allocator = policies.make_allocator(policy)
    decide = allocator.decide
    times: list[float] = []
    cpu: list[float] = []

    def timed(*args: Any, **kwargs: Any) -> Any:
        start, used = time.perf_counter(), time.process_time()
        try:
            return decide(*args, **kwargs)
        finally:
            times.append(time.perf_counter() - start)
            cpu.append(time.process_time() - used)

    allocator.decide = timed  # type: ignore[method-assign]
    world: dict[str, Any]
    if task_file is not None:
        world = {"task_file": task_file}
    else:
        listed = random_world(tasks, arena, seed) if isinstance(tasks, int) else tasks
        world = {"tasks": listed, "arena": {"width": arena, "height": arena}}
    env = policies.make_env(allocator, num_robots=robots, motion="kinematic", **world)
    start, used = time.perf_counter(), time.process_time()
    try:
        metrics = policies.rollout(env, allocator, seed=seed)
    finally:
        env.close()
    wall, episode_cpu = time.perf_counter() - start, time.process_time() - used
    work = getattr(allocator, "work_total", None)
    return {"times": times, "cpu": cpu, "wall": wall, "episode_cpu": episode_cpu,
            "completion_time": float(metrics["completion_time"]),
            "all_tasks_complete": bool(metrics["all_tasks_complete"]),
            "work_units": getattr(work, "units", ""), "work_steps": getattr(work, "steps", "")}


def _seeds(text: str) -> list[int]:
    """``"0-4"`` or ``"0,2,7"`` -> seeds."""
    out: list[int] = []
    for part in text.split(","):
        low, sep, high = part.partition("-")
        values = range(int(low), int(high) + 1) if sep else [int(low)]
        out.extend(values)
    if not out or any(s < 0 for s in out) or len(set(out)) != len(out):
        raise ValueError(f"bad seeds {text!r}")
    return out


def _parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(prog="mrta bench lookahead-scale",
                                 description=__doc__.split("\n\n")[0])
    ap.add_argument("--cases", default=",".join(CASES),
                    help=f"ROBOTSxTASKS@ARENA, comma-separated (default {','.join(CASES)})")
    ap.add_argument("--seeds", default="0-4", help="world and episode seeds: 0-4 or 0,3")
    ap.add_argument("--policies", default=",".join(POLICIES),
                    help="allocators or variants; the first is the one judged, greedy (if "
                         "given) the reference of the ratios")
    ap.add_argument("--csv", type=Path,
                    help="also write one row per episode here, each as its episode ends "
                         "(a cut run keeps the rows of the episodes it finished); the "
                         "report's scale section reads it as OUT/scale.csv")
    return ap


def _row(case: str, seed: int, name: str, out: dict[str, Any]) -> dict[str, Any]:
    """One episode's CSV row (times in s)."""
    return {"case": case, "seed": seed, "policy": name, "decisions": len(out["times"]),
            "mean_decision_s": statistics.fmean(out["times"]),
            "max_decision_s": max(out["times"]),
            "mean_decision_cpu_s": statistics.fmean(out["cpu"]),
            "max_decision_cpu_s": max(out["cpu"]), "wall_s": out["wall"],
            "episode_cpu_s": out["episode_cpu"], "completion_time": out["completion_time"],
            "all_tasks_complete": out["all_tasks_complete"],
            "work_units": out["work_units"], "work_steps": out["work_steps"]}


def _summary(name: str, runs: list[dict[str, Any]], ref: list[dict[str, Any]] | None
             ) -> tuple[str, dict[str, float]]:
    """One line of a policy's figures over a case's episodes, and those figures."""
    times = [t for r in runs for t in r["times"]]
    cpu = [t for r in runs for t in r["cpu"]]
    mean, top = statistics.fmean(times), max(times)
    walls = [r["wall"] for r in runs]
    ct = [r["completion_time"] for r in runs]
    fig = {"mean": mean, "max": top, "wall": statistics.fmean(walls),
           "wall_max": max(walls), "ct": statistics.fmean(ct),
           "cpu_mean": statistics.fmean(cpu), "cpu_max": max(cpu),
           "episode_cpu_max": max(r["episode_cpu"] for r in runs)}
    ratio = ""
    if ref is not None:
        ref_t = [t for r in ref for t in r["times"]]
        ref_c = [t for r in ref for t in r["cpu"]]
        ratio = (f" (greedy's x{mean / statistics.fmean(ref_t):.1f} / "
                 f"x{top / max(ref_t):.1f}; CPU x{fig['cpu_mean'] / statistics.fmean(ref_c):.1f}"
                 f" / x{fig['cpu_max'] / max(max(ref_c), 1e-9):.1f})")
    done = "" if all(r["all_tasks_complete"] for r in runs) else " NOT ALL COMPLETE"
    line = (f"  {name:<24s} {len(times):6d} decisions, mean {mean * 1e3:8.2f} ms, max "
            f"{top * 1e3:9.1f} ms{ratio} (CPU: mean {fig['cpu_mean'] * 1e3:.2f} ms, max "
            f"{fig['cpu_max'] * 1e3:.1f} ms); episode wall {fig['wall']:7.1f} s (max "
            f"{fig['wall_max']:.1f}, CPU max {fig['episode_cpu_max']:.1f}); completion "
            f"{fig['ct']:7.1f} s [" + ", ".join(f"{c:.1f}" for c in ct) + f"]{done}")
    return line, fig


def _targets(robots: int, tasks: int, judged: dict[str, float]) -> list[str]:
    """The issue's decision-time and wall-time targets that apply to this case."""
    out = []
    def met(value: float, limit: float) -> str:
        return "met" if value <= limit else "NOT met"

    out = []
    if (robots, tasks) == (100, 100):
        out.append(f"  target mean decision <= 50 ms: {judged['mean'] * 1e3:.1f} ms wall "
                   f"({met(judged['mean'], 0.05)}), {judged['cpu_mean'] * 1e3:.1f} ms CPU "
                   f"({met(judged['cpu_mean'], 0.05)}); max <= 0.5 s: {judged['max']:.2f} s "
                   f"wall ({met(judged['max'], 0.5)}), {judged['cpu_max']:.2f} s CPU "
                   f"({met(judged['cpu_max'], 0.5)})")
    if (robots, tasks) == (1000, 1000):
        out.append(f"  target max decision <= 5 s: {judged['max']:.2f} s wall "
                   f"({met(judged['max'], 5)}), {judged['cpu_max']:.2f} s CPU "
                   f"({met(judged['cpu_max'], 5)}); episode <= 600 s: "
                   f"{judged['wall_max']:.0f} s wall ({met(judged['wall_max'], 600)}), "
                   f"{judged['episode_cpu_max']:.0f} s CPU "
                   f"({met(judged['episode_cpu_max'], 600)})")
    return out


def main(argv: list[str] | None = None) -> int:
    ap = _parser()
    args = ap.parse_args(argv)
    try:
        cases = [parse_case(c) for c in args.cases.split(",")]
        seeds = _seeds(args.seeds)
        names = split_names(args.policies)
        for name in names:
            policies.make_allocator(name)
    except ValueError as exc:
        ap.error(str(exc))
    threads = {k: os.environ.get(k, "unset") for k in ("OMP_NUM_THREADS",
                                                       "OPENBLAS_NUM_THREADS")}
    print(f"kinematic, random worlds, seeds {seeds}; one process, episodes one after the "
          f"other; threads: " + ", ".join(f"{k}={v}" for k, v in threads.items()),
          flush=True)
    writer = None
    handle = args.csv.open("w", newline="") if args.csv else None
    for robots, tasks, arena in cases:
        runs: dict[str, list[dict[str, Any]]] = {n: [] for n in names}
        for seed in seeds:
            world = random_world(tasks, arena, seed)
            for name in names:
                out = timed_episode(name, robots, world, arena, seed)
                runs[name].append(out)
                row = _row(f"{robots}x{tasks}@{arena:g}", seed, name, out)
                print(f"  episode {row['case']} seed {seed} {name}: {row['decisions']} "
                      f"decisions, max {row['max_decision_s']:.2f} s, wall "
                      f"{row['wall_s']:.1f} s, completion {row['completion_time']:.1f} s",
                      flush=True)
                if handle is not None:  # each row as its episode ends: a cut run keeps them
                    if writer is None:
                        writer = csv.DictWriter(handle, fieldnames=list(row))
                        writer.writeheader()
                    writer.writerow(row)
                    handle.flush()
        print(f"{robots} robots x {tasks} tasks, {arena:g} m arena:")
        ref = runs.get("greedy")
        figs = {}
        for name in names:
            line, figs[name] = _summary(name, runs[name], ref if name != "greedy" else None)
            print(line)
        judged, others = names[0], names[1:]
        if others:
            best = min(others, key=lambda n: figs[n]["ct"])
            ok = figs[judged]["ct"] <= figs[best]["ct"]
            wins = sum(runs[judged][i]["completion_time"]
                       <= min(runs[n][i]["completion_time"] for n in others)
                       for i in range(len(seeds)))
            gap = 100 * (figs[judged]["ct"] / figs[best]["ct"] - 1)
            print(f"  {judged} completion {figs[judged]['ct']:.1f} s vs best other "
                  f"{figs[best]['ct']:.1f} s ({best}): {gap:+.1f}% "
                  f"({'no worse' if ok else 'WORSE'}); no worse on {wins} of {len(seeds)} "
                  "worlds")
        for line in _targets(robots, tasks, figs[judged]):
            print(line)
        print(flush=True)
    if handle is not None:
        handle.close()
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
