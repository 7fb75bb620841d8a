"""Result rows, their CSV schema, and a store that is safe to interrupt.

Every finished run is one small JSON shard ``runs/<key>.json`` (its run row and its robot
rows), written under a temporary name and renamed into place, so a shard is either whole or
absent. ``runs.csv`` (one row per run) and ``robots.csv`` (one row per robot per run) are
rebuilt from the shards, also atomically. Resuming a sweep means skipping the keys that
already have a shard, so every run appears exactly once.

A shard damaged after the fact (truncated, garbage, empty, or JSON that does not follow the
row schema: a missing column, a wrong type, a key that is not its file name) is never
trusted: :meth:`ResultStore.done` checks every shard (:func:`check_shard`), moves a bad one
to ``runs/bad/<name>.<reason>``, says which file and why on stderr, and leaves its run to be
done again.

Rows written before the scenario axes and the coordination metrics existed lack their
columns; they are read as runs at the axes' defaults (physics, ideal, no loss, no failures)
with NaN for the missing metrics (:func:`upgrade_row`), not as damaged.
"""

from __future__ import annotations

import csv
import io
import json
import math
import os
import re
import secrets
import sys
from collections.abc import Iterable, Mapping, Sequence
from pathlib import Path
from typing import Any

from .grid import RunSpec

# the scenario axes of a run (baselines.axes.Setting.columns)
AXIS_COLUMNS = ("motion", "coordination",
                "radio_loss",     # loss probability of each copy of a message
                "radio_latency",  # s
                "radio_range",    # m, inf: unlimited
                "failures",       # robots scheduled to fail (robots 1 .. failures)
                "failure_time")   # s, inf when none fails
ID_COLUMNS = ("key", "allocator", "robots", "tasks", "world", "world_file", "seed") + \
    AXIS_COLUMNS
# the coordination metrics (env.metrics()), team totals
COORDINATION_COLUMNS = (
    "messages_lost",   # copies of messages not delivered (loss or out of range)
    "conflicts",       # claims of a task another robot was heading to or inspecting
    "refusals",        # arrivals at a task found complete or occupied (distributed mode)
    "wasted_travel",   # m driven toward tasks given up, refused or complete on arrival
    "rebids",          # bids repeated in the same bidding round
    "robots_failed",   # robots that failed (any reason) before the episode ended
    "tasks_released",  # releases of a task held by a failed robot
    "tasks_stranded",  # tasks left that can never complete after failures (at the end)
)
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
    *COORDINATION_COLUMNS,
    # the decisions (the allocator's stats(), policies.common.stats); NaN for allocators without it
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
                 "inspections", "collisions", "messages_lost", "conflicts", "refusals",
                 "wasted_travel", "rebids",
                 "failed_at")  # s, inf when the robot did not fail
ROBOT_COLUMNS = ID_COLUMNS + ("agent",) + ROBOT_METRICS
INT_COLUMNS = frozenset({"robots", "tasks", "world", "seed", "tasks_completed", "inspections",
                         "messages_sent", "messages_received", "bytes_sent", "bytes_received",
                         "collisions", "claims", "rounds", "tour_heuristic", "failures",
                         "messages_lost", "conflicts", "refusals", "rebids", "robots_failed",
                         "tasks_released", "tasks_stranded"})
BOOL_COLUMNS = frozenset({"all_tasks_complete", "truncated"})
TEXT_COLUMNS = frozenset({"key", "allocator", "world_file", "agent", "error", "motion",
                          "coordination"})
# columns that rows written before the axes lack, and what such a row means by them
LEGACY_DEFAULTS: dict[str, Any] = {
    "motion": "physics", "coordination": "ideal", "radio_loss": 0.0, "radio_latency": 0.0,
    "radio_range": math.inf, "failures": 0, "failure_time": math.inf,
    **{c: math.nan for c in COORDINATION_COLUMNS},
    **{c: math.nan for c in ("messages_lost", "conflicts", "refusals", "wasted_travel",
                             "rebids")}, "failed_at": math.inf}
# run columns taken as the length of a list in env.metrics(): column -> metrics key
COUNTED = {"robots_failed": "failures", "tasks_released": "tasks_released"}
RUNS_CSV, ROBOTS_CSV, SHARDS = "runs.csv", "robots.csv", "runs"
BAD_SHARDS = "bad"  # under SHARDS: damaged shards moved aside


def id_fields(spec: RunSpec) -> dict[str, Any]:
    """The identity columns of a run, its scenario axes included."""
    return {"key": spec.key, "allocator": spec.allocator, "robots": spec.robots,
            "tasks": spec.tasks, "world": spec.world,
            "world_file": Path(spec.world_file).name, "seed": spec.seed,
            **spec.setting.columns()}


def make_rows(spec: RunSpec, metrics: Mapping[str, Any] | None, wall_time: float,
              error: str = "", cpu_time: float = math.nan
              ) -> tuple[dict[str, Any], list[dict[str, Any]]]:
    """The run row and robot rows of one run from ``env.metrics()`` (None when it failed:
    metric columns are NaN and ``error`` says why)."""
    ids = id_fields(spec)
    run: dict[str, Any] = dict(ids)
    for col in RUN_COLUMNS[len(ID_COLUMNS):]:
        if metrics is None:
            run[col] = math.nan
        elif col in COUNTED:
            run[col] = len(metrics.get(COUNTED[col], ()))
        else:
            run[col] = metrics.get(col, math.nan)
    if metrics is None:
        run["all_tasks_complete"], run["truncated"] = False, False
    run["wall_time"], run["cpu_time"], run["error"] = float(wall_time), float(cpu_time), error
    robots = []
    for rm in (metrics or {}).get("robots", []):
        row = dict(ids)
        row["agent"] = rm["agent"]
        row.update({col: rm.get(col, math.nan) for col in ROBOT_METRICS})
        row["failed_at"] = math.inf if rm.get("failed_at") is None else rm["failed_at"]
        robots.append(row)
    return run, robots


# the temporary files of atomic_write_text: ``.NAME.HEX.tmp``, 8 hex digits
TEMPORARY = re.compile(r"\..+\.[0-9a-f]{8}\.tmp")


def atomic_write_text(path: str | os.PathLike[str], text: str) -> None:
    """Write ``text`` to a temporary file beside ``path`` (``.NAME.HEX.tmp``, see
    :data:`TEMPORARY`), flush it to disk, rename it. A process killed (SIGKILL) between the
    two leaves the temporary file and ``path`` as it was."""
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
    """Rows of a ``runs.csv`` or ``robots.csv`` with their columns typed back (an older
    file's rows through :func:`upgrade_row`)."""
    with open(path, encoding="utf-8", newline="") as fh:
        return [upgrade_row({c: _parse(c, v) for c, v in row.items()})
                for row in csv.DictReader(fh)]


def upgrade_row(row: dict[str, Any]) -> dict[str, Any]:
    """``row`` (a run row, or a robot row: one with ``agent``) with the columns that rows
    written before the scenario axes lack (:data:`LEGACY_DEFAULTS`) filled in, in place:
    the axes at their defaults, NaN metrics. A row that has them is returned as it is."""
    if "key" not in row:
        return row
    columns = ROBOT_COLUMNS if "agent" in row else RUN_COLUMNS
    for col in columns:
        if col not in row and col in LEGACY_DEFAULTS:
            row[col] = LEGACY_DEFAULTS[col]
    return row


class ShardError(ValueError):
    """A shard that cannot be trusted; ``reason`` is a short tag for its file name."""

    def __init__(self, reason: str, message: str) -> None:
        super().__init__(message)
        self.reason = reason


def _column_error(col: str, value: Any) -> str | None:
    """Why ``value`` cannot be column ``col`` of a row (None when it can)."""
    if col in TEXT_COLUMNS:
        ok = isinstance(value, str)
        want = "a string"
    elif col in BOOL_COLUMNS:
        ok = isinstance(value, bool)
        want = "true or false"
    elif col in INT_COLUMNS:  # NaN where the run failed
        ok = (isinstance(value, int) and not isinstance(value, bool)) or \
            (isinstance(value, float) and math.isnan(value))
        want = "an integer"
    else:
        ok = isinstance(value, (int, float)) and not isinstance(value, bool)
        want = "a number"
    return None if ok else f"is {value!r} ({type(value).__name__}), expected {want}"


def _check_row(row: Any, columns: Sequence[str], what: str) -> None:
    if not isinstance(row, dict):
        raise ShardError("schema", f"the {what} is {type(row).__name__}, expected an object")
    missing = [c for c in columns if c not in row]
    if missing:
        raise ShardError("schema", f"the {what} lacks field(s) {', '.join(missing)}")
    for col in columns:
        why = _column_error(col, row[col])
        if why:
            raise ShardError("schema", f"field {col!r} of the {what} {why}")


def check_shard(path: Path) -> dict[str, Any]:
    """The content of shard ``path`` (``{"run": row, "robots": [rows]}``) after checking it
    against the row schema; :class:`ShardError` says what is wrong."""
    try:
        data = path.read_bytes()
    except OSError as exc:
        raise ShardError("unreadable", f"cannot be read ({exc.strerror or exc})") from None
    if not data.strip():
        raise ShardError("empty", "is empty")
    try:
        blob = json.loads(data.decode("utf-8"))
    except (UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise ShardError("not-json", f"is not valid JSON (truncated or overwritten?): "
                         f"{exc}") from None
    if not isinstance(blob, dict) or set(blob) != {"run", "robots"}:
        raise ShardError("schema", "is not a shard: expected an object with 'run' and "
                         "'robots'")
    if isinstance(blob["run"], dict):
        upgrade_row(blob["run"])
    _check_row(blob["run"], RUN_COLUMNS, "run row")
    if blob["run"]["key"] != path.stem:
        raise ShardError("key", f"holds run {blob['run']['key']!r}, not the run its file "
                         "name says")
    if not isinstance(blob["robots"], list):
        raise ShardError("schema", "field 'robots' is not a list of robot rows")
    for k, row in enumerate(blob["robots"]):
        if isinstance(row, dict):
            upgrade_row(row)
        _check_row(row, ROBOT_COLUMNS, f"robot row {k}")
        if row["key"] != path.stem:
            raise ShardError("key", f"robot row {k} belongs to run {row['key']!r}")
    return blob


class ResultStore:
    """The shards and CSV files of one output folder."""

    def __init__(self, out_dir: str | os.PathLike[str]) -> None:
        self.out = Path(out_dir)
        self.shards = self.out / SHARDS
        self.shards.mkdir(parents=True, exist_ok=True)

    def remove_stale_temporaries(self) -> list[Path]:
        """Delete the temporary files of :func:`atomic_write_text` left beside the tables and
        the shards by a writer killed mid-write; returns them. Call it only while holding the
        folder's lock (:mod:`baselines.lock`), so that no live writer owns one. Other files,
        and the damaged shards moved aside, are left alone."""
        stale = [p for folder in (self.out, self.shards) for p in sorted(folder.iterdir())
                 if p.is_file() and TEMPORARY.fullmatch(p.name)]
        for path in stale:
            path.unlink()
        return stale

    def done(self) -> set[str]:
        """Keys of the runs that have a sound shard (finished, possibly with an error); a
        damaged shard is moved aside (:meth:`quarantine`) and its run counts as not done."""
        return set(self._sound())

    def _sound(self, keys: Iterable[str] | None = None) -> dict[str, dict[str, Any]]:
        wanted = None if keys is None else set(keys)
        found = {}
        for path in sorted(self.shards.glob("*.json")):
            if wanted is not None and path.stem not in wanted:
                continue
            try:
                found[path.stem] = check_shard(path)
            except ShardError as exc:
                self.quarantine(path, exc)
        return found

    def quarantine(self, path: Path, why: ShardError) -> Path:
        """Move a damaged shard to ``runs/bad/<name>.<reason>`` and say so on stderr."""
        bad = self.shards / BAD_SHARDS
        bad.mkdir(exist_ok=True)
        dest = bad / f"{path.name}.{why.reason}"
        n = 1
        while dest.exists():
            dest, n = bad / f"{path.name}.{why.reason}.{n}", n + 1
        os.replace(path, dest)
        print(f"mrta: damaged shard {path}: {why}; moved to {dest}, its run will be done "
              "again", file=sys.stderr)
        return dest

    def save(self, run: Mapping[str, Any], robots: Sequence[Mapping[str, Any]]) -> None:
        """Write one run's shard atomically."""
        blob = json.dumps({"run": run, "robots": list(robots)}, allow_nan=True)
        atomic_write_text(self.shards / f"{run['key']}.json", blob)

    def load(self, keys: Iterable[str] | None = None
             ) -> tuple[list[dict[str, Any]], list[dict[str, Any]]]:
        """Run rows and robot rows of the sound shards (of ``keys`` only, when given)."""
        runs, robots = [], []
        for _, data in sorted(self._sound(keys).items()):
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
    """Run keys in table order: allocator, robots, tasks, the axes, world."""
    def order(r: Mapping[str, Any]) -> tuple[Any, ...]:
        axes = tuple(r.get(c, LEGACY_DEFAULTS[c]) for c in AXIS_COLUMNS[:-1])
        return (r["allocator"], r["robots"], r["tasks"], *axes, r["world"], r["key"])

    rows = sorted(runs, key=order)
    return [r["key"] for r in rows]
