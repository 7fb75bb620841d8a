"""Validation during training: the current policy and the reference allocators on held-out
generated worlds, through the evaluation runner of :mod:`baselines` (one episode path for
the whole library).

Validation worlds are drawn by the thesis's rules from :data:`VALIDATION_SEED` (the shipped
worlds use 2013), the same worlds for every team size, inspections capped at the team size.
"""

from __future__ import annotations

import json
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

import numpy as np

from baselines.grid import RunSpec, code_fingerprint, task_list_runs
from baselines.runner import run_one
from mrta_env.sim.placement import sample_tasks

__all__ = ["VALIDATION_SEED", "ValidationWorlds", "completion_means", "reference_means",
           "validation_worlds"]

VALIDATION_SEED = 777


@dataclass(frozen=True)
class ValidationWorlds:
    """Generated worlds per team size: ``worlds[robots]`` maps a label to a task list."""

    worlds: Mapping[int, Mapping[str, Sequence[Any]]]

    def runs(self, allocator: str, env: Mapping[str, Any], options: Mapping[str, Any] | None
             = None, code: str = "") -> list[RunSpec]:
        """One run of ``allocator`` per team size and world (seed 0)."""
        return [run for m, ws in self.worlds.items()
                for run in task_list_runs(allocator, m, ws, 0, env, options, code)]

    def digest(self) -> str:
        """Identifies the worlds (for caching reference results)."""
        import hashlib

        return hashlib.sha1(repr(sorted((m, sorted(ws.items())) for m, ws in
                                        self.worlds.items())).encode()).hexdigest()[:12]


def validation_worlds(robots: Iterable[int], tasks: Iterable[int], per_point: int,
                      seed: int = VALIDATION_SEED) -> ValidationWorlds:
    """``per_point`` worlds per task count drawn from ``seed``, for every team size."""
    rng = np.random.default_rng(seed)
    drawn = {n: [sample_tasks(rng, int(n)) for _ in range(per_point)] for n in tasks}
    return ValidationWorlds({int(m): {
        f"gen{seed}_t{n:02d}_{k}": [replace(t, inspections=min(t.inspections, int(m)))
                                   for t in w]
        for n, ws in drawn.items() for k, w in enumerate(ws)} for m in robots})


def completion_means(runs: Sequence[RunSpec], with_completion: bool = False) -> Any:
    """Run every episode (serially, in this process) and return the mean completion time
    (s) per grid point ``(robots, tasks)``; a run that fails raises. With
    ``with_completion``, also the share of the episodes that completed every task."""
    acc: dict[tuple[int, int], list[float]] = {}
    complete = []
    for spec in runs:
        row, _ = run_one(spec)
        if row["error"]:
            raise RuntimeError(f"validation run {spec.key} failed: {row['error']}")
        acc.setdefault((spec.robots, spec.tasks), []).append(float(row["completion_time"]))
        complete.append(bool(row["all_tasks_complete"]))
    means = {k: float(np.mean(v)) for k, v in sorted(acc.items())}
    return (means, float(np.mean(complete)) if complete else 0.0) if with_completion else means


def reference_means(worlds: ValidationWorlds, names: Sequence[str], env: Mapping[str, Any],
                    cache: Path | None = None) -> dict[str, dict[tuple[int, int], float]]:
    """Per grid point mean completion times of the reference allocators ``names`` on
    ``worlds``. With ``cache`` (a JSON file), results are reused only when the worlds, the
    env settings and the code fingerprint are the same as when they were written."""
    key = {"worlds": worlds.digest(), "env": repr(sorted(env.items())),
           "code": code_fingerprint(), "names": list(names)}
    if cache is not None and cache.is_file():
        stored = json.loads(cache.read_text())
        if stored.get("key") == key:
            return {a: {tuple(int(x) for x in k.split("x")): v for k, v in d.items()}
                    for a, d in stored["means"].items()}
    means = {a: completion_means(worlds.runs(a, env)) for a in names}
    if cache is not None:
        cache.write_text(json.dumps({"key": key, "means": {
            a: {f"{m}x{n}": v for (m, n), v in d.items()} for a, d in means.items()}},
            indent=2))
    return means
