"""Result rows, their CSV schema, and a store that is safe to interrupt.

Every finished run is one small JSON shard ``runs/<key>.json`` (its run row and its robot
rows), written under a temporary name and renamed into place, so a shard is either whole or
absent. ``runs.csv`` (one row per run) and ``robots.csv`` (one row per robot per run) are
rebuilt from the shards, also atomically. Resuming a sweep means skipping the keys that
already have a shard, so every run appears exactly once.
"""

from __future__ import annotations

import csv
import io
import json
import math
import os
import secrets
from collections.abc import Iterable, Mapping, Sequence
from pathlib import Path
from typing import Any

from .grid import RunSpec

ID_COLUMNS = ("key", "allocator", "robots", "tasks", "world", "world_file", "seed")
RUN_COLUMNS = ID_COLUMNS + (
    "completion_time",     # s, largest robot simulation time
    "all_tasks_complete",  # bool
    "truncated",           # bool, hit max_time with work left
    "tasks_completed", "inspections",
    "mean_sim_time",       # s per robot
    "mean_distance",       # m per robot
    "total_distance",      # m
    "mean_idle_time",      # s per robot
    "total_idle_time",     # s
    "messages_sent", "messages_received", "bytes_sent", "bytes_received",
    "total_energy",        # J
    "collisions",
    # the decisions (the allocator's stats(), policies.stats); NaN for allocators without it
    "claims",              # claims made
    "skip_share",          # share of claims skipping the claimer's nearest free task
    "rounds",              # decision points where some robot had an eligible task
    "rounds_as_greedy",    # share of rounds with exactly the greedy assignment's claims
    "claims_as_greedy",    # share of claims the greedy assignment makes too
    # the paths (baselines.measures: straight lines between the points visited)
    "last_leg",            # m, mean length of each robot's final leg
    "endgame_leg",         # m, mean length of the legs ending with 3 or fewer tasks left
    "endgame_time",        # s, from 3 or fewer tasks left to the last completion
    "tour_excess",         # mean over robots with 2+ tasks of actual / best order - 1
    "tour_extra",          # m per robot, actual path minus the best order's
    "tour_heuristic",      # robots whose best order is a bound (more than 12 tasks)
    "wall_time",           # s of real time for the run
    "cpu_time",            # s of CPU time of the worker process for the run
    "error",               # exception text, empty when the run finished
)
ROBOT_METRICS = ("sim_time", "idle_time", "distance", "energy", "battery_left",
                 "messages_sent", "messages_received", "bytes_sent", "bytes_received",
                 "inspections", "collisions")
ROBOT_COLUMNS = ID_COLUMNS + ("agent",) + ROBOT_METRICS
INT_COLUMNS = frozenset({"robots", "tasks", "world", "seed", "tasks_completed", "inspections",
                         "messages_sent", "messages_received", "bytes_sent", "bytes_received",
                         "collisions", "claims", "rounds", "tour_heuristic"})
BOOL_COLUMNS = frozenset({"all_tasks_complete", "truncated"})
TEXT_COLUMNS = frozenset({"key", "allocator", "world_file", "agent", "error"})
RUNS_CSV, ROBOTS_CSV, SHARDS = "runs.csv", "robots.csv", "runs"


def id_fields(spec: RunSpec) -> dict[str, Any]:
    """The identity columns of a run."""
    return {"key": spec.key, "allocator": spec.allocator, "robots": spec.robots,
            "tasks": spec.tasks, "world": spec.world,
            "world_file": Path(spec.world_file).name, "seed": spec.seed}


def make_rows(spec: RunSpec, metrics: Mapping[str, Any] | None, wall_time: float,
              error: str = "", cpu_time: float = math.nan
              ) -> tuple[dict[str, Any], list[dict[str, Any]]]:
    """The run row and robot rows of one run from ``env.metrics()`` (None when it failed:
    metric columns are NaN and ``error`` says why)."""
    ids = id_fields(spec)
    run: dict[str, Any] = dict(ids)
    for col in RUN_COLUMNS[len(ID_COLUMNS):]:
        run[col] = math.nan if metrics is None else metrics.get(col, math.nan)
    if metrics is None:
        run["all_tasks_complete"], run["truncated"] = False, False
    run["wall_time"], run["cpu_time"], run["error"] = float(wall_time), float(cpu_time), error
    robots = []
    for rm in (metrics or {}).get("robots", []):
        row = dict(ids)
        row["agent"] = rm["agent"]
        row.update({col: rm.get(col, math.nan) for col in ROBOT_METRICS})
        robots.append(row)
    return run, robots


def atomic_write_text(path: str | os.PathLike[str], text: str) -> None:
    """Write ``text`` to a temporary file beside ``path``, flush it to disk, rename it."""
    path = Path(path)
    tmp = path.with_name(f".{path.name}.{secrets.token_hex(4)}.tmp")
    try:
        with open(tmp, "w", encoding="utf-8", newline="") as fh:
            fh.write(text)
            fh.flush()
            os.fsync(fh.fileno())
        os.replace(tmp, path)
    finally:
        if tmp.exists():
            tmp.unlink()


def to_csv(rows: Iterable[Mapping[str, Any]], columns: Sequence[str]) -> str:
    """Rows as CSV text with a header; floats to 10 significant digits."""
    buf = io.StringIO()
    writer = csv.DictWriter(buf, fieldnames=list(columns), lineterminator="\n",
                            extrasaction="raise")
    writer.writeheader()
    for row in rows:
        writer.writerow({c: _cell(row.get(c, "")) for c in columns})
    return buf.getvalue()


def _cell(value: Any) -> Any:
    if isinstance(value, float):
        return "nan" if math.isnan(value) else format(value, ".10g")
    return value


def _parse(col: str, text: str) -> Any:
    if col in TEXT_COLUMNS:
        return text
    if col in BOOL_COLUMNS:
        return text == "True"
    if col in INT_COLUMNS and text not in ("", "nan"):
        return int(float(text))
    return float(text) if text != "" else math.nan


def read_csv(path: str | os.PathLike[str]) -> list[dict[str, Any]]:
    """Rows of a ``runs.csv`` or ``robots.csv`` with their columns typed back."""
    with open(path, encoding="utf-8", newline="") as fh:
        return [{c: _parse(c, v) for c, v in row.items()} for row in csv.DictReader(fh)]


class ResultStore:
    """The shards and CSV files of one output folder."""

    def __init__(self, out_dir: str | os.PathLike[str]) -> None:
        self.out = Path(out_dir)
        self.shards = self.out / SHARDS
        self.shards.mkdir(parents=True, exist_ok=True)

    def done(self) -> set[str]:
        """Keys of the runs that have a shard (finished, possibly with an error)."""
        return {p.stem for p in self.shards.glob("*.json")}

    def save(self, run: Mapping[str, Any], robots: Sequence[Mapping[str, Any]]) -> None:
        """Write one run's shard atomically."""
        blob = json.dumps({"run": run, "robots": list(robots)}, allow_nan=True)
        atomic_write_text(self.shards / f"{run['key']}.json", blob)

    def load(self, keys: Iterable[str] | None = None
             ) -> tuple[list[dict[str, Any]], list[dict[str, Any]]]:
        """Run rows and robot rows of the shards (of ``keys`` only, when given), by key."""
        wanted = None if keys is None else set(keys)
        runs, robots = [], []
        for path in sorted(self.shards.glob("*.json")):
            if wanted is not None and path.stem not in wanted:
                continue
            data = json.loads(path.read_text(encoding="utf-8"))
            runs.append(data["run"])
            robots.extend(data["robots"])
        return runs, robots

    def write_tables(self, keys: Iterable[str] | None = None) -> tuple[Path, Path]:
        """Rebuild ``runs.csv`` and ``robots.csv`` from the shards; returns their paths."""
        runs, robots = self.load(keys)
        order = {k: i for i, k in enumerate(sorted_keys(runs))}
        runs.sort(key=lambda r: order[r["key"]])
        robots.sort(key=lambda r: (order[r["key"]], int(r["agent"].rsplit("_", 1)[-1])))
        runs_path, robots_path = self.out / RUNS_CSV, self.out / ROBOTS_CSV
        atomic_write_text(runs_path, to_csv(runs, RUN_COLUMNS))
        atomic_write_text(robots_path, to_csv(robots, ROBOT_COLUMNS))
        return runs_path, robots_path


def sorted_keys(runs: Iterable[Mapping[str, Any]]) -> list[str]:
    """Run keys in table order: allocator, robots, tasks, world."""
    rows = sorted(runs, key=lambda r: (r["allocator"], r["robots"], r["tasks"], r["world"],
                                       r["key"]))
    return [r["key"] for r in rows]
