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
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from .grid import RunSpec

TEXT, INT, FLOAT, BOOL = "text", "int", "float", "bool"  # the kinds of a column
_NO_LEGACY = object()


@dataclass(frozen=True)
class Column:
    """One column of ``runs.csv`` or ``robots.csv``, as the rows, the shards and the CSV all
    use it: ``name``, ``kind`` (:data:`TEXT`, :data:`INT` (NaN where a run failed),
    :data:`FLOAT` or :data:`BOOL`), ``unit`` and what it means. A metric column's value is
    ``env.metrics()[source]`` (``source`` None: the name), or with ``counted`` the length of
    that list. ``legacy``: the value a row written before the column existed stands for."""

    name: str
    kind: str
    unit: str = ""
    doc: str = ""
    source: str | None = None
    counted: bool = False
    legacy: Any = _NO_LEGACY


def _cols(kind: str, *names: str, unit: str = "", legacy: Any = _NO_LEGACY) -> list[Column]:
    return [Column(n, kind, unit, legacy=legacy) for n in names]


_NAN = math.nan
# the scenario axes of a run (baselines.axes.Setting.columns)
AXIS_SCHEMA = (
    Column("motion", TEXT, legacy="physics"), Column("coordination", TEXT, legacy="ideal"),
    Column("radio_loss", FLOAT, doc="loss probability of each copy of a message", legacy=0.0),
    Column("radio_latency", FLOAT, "s", legacy=0.0),
    Column("radio_range", FLOAT, "m", "inf: unlimited", legacy=math.inf),
    Column("failures", INT, doc="robots scheduled to fail (robots 1 .. failures)", legacy=0),
    Column("failure_time", FLOAT, "s", "inf when none fails", legacy=math.inf))
ID_SCHEMA = (*_cols(TEXT, "key", "allocator"), *_cols(INT, "robots", "tasks", "world"),
             Column("world_file", TEXT), Column("seed", INT), *AXIS_SCHEMA)
# the coordination metrics (env.metrics()), team totals
COORDINATION_SCHEMA = (
    Column("messages_lost", INT, doc="copies of messages not delivered (loss or out of range)",
           legacy=_NAN),
    Column("conflicts", INT, doc="claims of a task another robot was heading to or inspecting",
           legacy=_NAN),
    Column("refusals", INT, doc="arrivals at a task found complete or occupied (distributed)",
           legacy=_NAN),
    Column("wasted_travel", FLOAT, "m", "driven toward tasks given up, refused or complete on "
           "arrival", legacy=_NAN),
    Column("rebids", INT, doc="bids repeated in the same bidding round", legacy=_NAN),
    Column("robots_failed", INT, doc="robots that failed (any reason) before the end",
           source="failure_events", counted=True, legacy=_NAN),
    Column("tasks_released", INT, doc="releases of a task held by a failed robot",
           counted=True, legacy=_NAN),
    Column("tasks_stranded", INT, doc="tasks left that can never complete after failures",
           legacy=_NAN))
RUN_SCHEMA = ID_SCHEMA + (
    Column("completion_time", FLOAT, "s", "largest robot simulation time"),
    Column("all_tasks_complete", BOOL), Column("truncated", BOOL, doc="hit max_time with work "
                                                                       "left"),
    *_cols(INT, "tasks_completed", "inspections"),
    Column("mean_sim_time", FLOAT, "s", "per robot"),
    Column("mean_distance", FLOAT, "m", "per robot"), Column("total_distance", FLOAT, "m"),
    Column("mean_idle_time", FLOAT, "s", "per robot"), Column("total_idle_time", FLOAT, "s"),
    *_cols(INT, "messages_sent", "messages_received", "bytes_sent", "bytes_received"),
    Column("total_energy", FLOAT, "J"), Column("collisions", INT),
    *COORDINATION_SCHEMA,
    # the decisions (the allocator's stats(), policies.common.stats); NaN for allocators without it
    Column("claims", INT, doc="claims made"),
    Column("skip_share", FLOAT, doc="share of claims skipping the claimer's nearest free task"),
    Column("rounds", INT, doc="decision points where some robot had an eligible task"),
    Column("rounds_as_greedy", FLOAT, doc="share of rounds with exactly the greedy claims"),
    Column("claims_as_greedy", FLOAT, doc="share of claims the greedy assignment makes too"),
    # the paths (baselines.measures: straight lines between the points visited)
    Column("last_leg", FLOAT, "m", "mean length of each robot's final leg"),
    Column("endgame_leg", FLOAT, "m", "mean length of the legs ending with 3 or fewer left"),
    Column("endgame_time", FLOAT, "s", "from 3 or fewer tasks left to the last completion"),
    Column("tour_excess", FLOAT, doc="mean over robots with 2+ tasks of actual / best - 1"),
    Column("tour_extra", FLOAT, "m", "per robot, actual path minus the best order's"),
    Column("tour_heuristic", INT, doc="robots whose best order is a bound (more than 12)"),
    Column("wall_time", FLOAT, "s", "real time for the run"),
    Column("cpu_time", FLOAT, "s", "CPU time of the worker process for the run"),
    Column("error", TEXT, doc="exception text, empty when the run finished"))
ROBOT_SCHEMA = ID_SCHEMA + (
    Column("agent", TEXT),
    *_cols(FLOAT, "sim_time", "idle_time", "distance", "energy", "battery_left"),
    *_cols(INT, "messages_sent", "messages_received", "bytes_sent", "bytes_received",
           "inspections", "collisions"),
    *_cols(INT, "messages_lost", "conflicts", "refusals", legacy=_NAN),
    Column("wasted_travel", FLOAT, "m", legacy=_NAN), Column("rebids", INT, legacy=_NAN),
    Column("failed_at", FLOAT, "s", "inf when the robot did not fail", legacy=math.inf))

AXIS_COLUMNS = tuple(c.name for c in AXIS_SCHEMA)
ID_COLUMNS = tuple(c.name for c in ID_SCHEMA)
COORDINATION_COLUMNS = tuple(c.name for c in COORDINATION_SCHEMA)
RUN_COLUMNS = tuple(c.name for c in RUN_SCHEMA)
ROBOT_COLUMNS = tuple(c.name for c in ROBOT_SCHEMA)
ROBOT_METRICS = ROBOT_COLUMNS[len(ID_COLUMNS) + 1:]
# a column's kind, the same in both tables (a name means one thing)
KINDS: dict[str, str] = {c.name: c.kind for c in (*RUN_SCHEMA, *ROBOT_SCHEMA)}
INT_COLUMNS = frozenset(k for k, v in KINDS.items() if v == INT)
BOOL_COLUMNS = frozenset(k for k, v in KINDS.items() if v == BOOL)
TEXT_COLUMNS = frozenset(k for k, v in KINDS.items() if v == TEXT)
# columns that rows written before the axes lack, and what such a row means by them
LEGACY_DEFAULTS: dict[str, Any] = {c.name: c.legacy for c in (*RUN_SCHEMA, *ROBOT_SCHEMA)
                                   if c.legacy is not _NO_LEGACY}
RUNS_CSV, ROBOTS_CSV, SHARDS = "runs.csv", "robots.csv", "runs"
BAD_SHARDS = "bad"  # under SHARDS: damaged shards moved aside
_RUN_METRICS = RUN_SCHEMA[len(ID_SCHEMA):]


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
    metric columns are NaN and ``error`` says why), by :data:`RUN_SCHEMA` and
    :data:`ROBOT_SCHEMA`."""
    ids = id_fields(spec)
    run: dict[str, Any] = dict(ids)
    for col in _RUN_METRICS:
        source = col.source or col.name
        if metrics is None:
            run[col.name] = math.nan
        elif col.counted:
            run[col.name] = len(metrics.get(source, ()))
        else:
            run[col.name] = metrics.get(source, math.nan)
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


def atomic_write_text(path: str | os.PathLike[str], text: str, durable: bool = True) -> None:
    """Write ``text`` to a temporary file beside ``path`` (``.NAME.HEX.tmp``, see
    :data:`TEMPORARY`), flush it to disk (``durable``: with ``fsync``), rename it. A process
    killed (SIGKILL) between the two leaves the temporary file and ``path`` as it was; the
    rename is atomic with or without ``fsync``, which guards against a crash of the machine
    itself (without it such a crash may leave ``path`` damaged)."""
    path = Path(path)
    tmp = path.with_name(f".{path.name}.{secrets.token_hex(4)}.tmp")
    try:
        with open(tmp, "w", encoding="utf-8", newline="") as fh:
            fh.write(text)
            fh.flush()
            if durable:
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
    kind = KINDS.get(col, FLOAT)
    if kind == TEXT:
        return text
    if kind == BOOL:
        return text == "True"
    if kind == INT and text not in ("", "nan"):
        return int(float(text))
    return float(text) if text != "" else math.nan


def as_read(rows: Iterable[Mapping[str, Any]], columns: Sequence[str]
            ) -> list[dict[str, Any]]:
    """``rows`` as :func:`read_csv` gives them back from the CSV that :func:`to_csv` writes of
    them (floats to 10 significant digits, the columns typed), without the file."""
    return [{c: _parse(c, _text(row.get(c, ""))) for c in columns} for row in rows]


def _text(value: Any) -> str:
    """The text the csv module writes for a cell (None: empty)."""
    return "" if value is None else str(_cell(value))


def read_csv(path: str | os.PathLike[str]) -> list[dict[str, Any]]:
    """Rows of a ``runs.csv`` or ``robots.csv`` with their columns typed back (an older
    file's rows through :func:`upgrade_row`)."""
    with open(path, encoding="utf-8", newline="") as fh:
        return [upgrade_row({c: _parse(c, v) for c, v in row.items()})
                for row in csv.DictReader(fh)]


def read_runs_table(path: str | os.PathLike[str]) -> list[dict[str, Any]]:
    """The rows of a ``runs.csv``, as :func:`read_csv` gives them, after checking the file:
    ValueError naming the file when its header lacks a column of :data:`RUN_COLUMNS` (other
    than those that older files lack, :data:`LEGACY_DEFAULTS`), or naming its line when a
    row has too few or too many cells or a cell of the wrong type."""
    try:
        return _read_runs_table(path)
    except csv.Error as exc:
        raise ValueError(f"{path} is not a CSV file: {exc}") from None


def _read_runs_table(path: str | os.PathLike[str]) -> list[dict[str, Any]]:
    with open(path, encoding="utf-8", newline="") as fh:
        reader = csv.DictReader(fh)
        header = reader.fieldnames or []
        missing = [c for c in RUN_COLUMNS if c not in header and c not in LEGACY_DEFAULTS]
        if missing:
            raise ValueError(f"{path} is not a runs table: its header lacks "
                             f"{', '.join(missing)}")
        rows = []
        for row in reader:
            if None in row or None in row.values():
                raise ValueError(f"{path}:{reader.line_num}: {len(header)} columns expected, "
                                 "the row has another number of cells")
            try:
                rows.append(upgrade_row({c: _parse(c, v) for c, v in row.items()}))
            except ValueError as exc:
                raise ValueError(f"{path}:{reader.line_num}: {exc}") from None
    return rows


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
    kind = KINDS.get(col, FLOAT)
    if kind == TEXT:
        ok = isinstance(value, str)
        want = "a string"
    elif kind == BOOL:
        ok = isinstance(value, bool)
        want = "true or false"
    elif kind == INT:  # NaN where the run failed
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
    """The shards and CSV files of one output folder. The store keeps the rows it checked
    (:meth:`done`) and those it saved (:meth:`save`), so that a sweep reads and checks each
    shard once and writes its tables from those rows; :attr:`runs_written` holds the run rows
    of the last :meth:`write_tables` as the CSV gives them back (:func:`as_read`)."""

    def __init__(self, out_dir: str | os.PathLike[str]) -> None:
        self.out = Path(out_dir)
        self.shards = self.out / SHARDS
        self.shards.mkdir(parents=True, exist_ok=True)
        self._rows: dict[str, dict[str, Any]] = {}  # key -> shard content, checked or saved
        self.runs_written: list[dict[str, Any]] = []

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
        found = self._sound()
        self._rows.update(found)
        return set(found)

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
        """Write one run's shard atomically, without ``fsync`` (a few ms a run): a killed
        sweep keeps every shard written (the rename is atomic); a crash of the machine may
        leave a damaged one, which the next sweep moves aside and runs again."""
        blob = json.dumps({"run": run, "robots": list(robots)}, allow_nan=True)
        atomic_write_text(self.shards / f"{run['key']}.json", blob, durable=False)
        self._rows[run["key"]] = {"run": dict(run), "robots": [dict(r) for r in robots]}

    def load(self, keys: Iterable[str] | None = None
             ) -> tuple[list[dict[str, Any]], list[dict[str, Any]]]:
        """Run rows and robot rows of the sound shards (of ``keys`` only, when given: those
        this store checked or saved already are not read again)."""
        if keys is None:
            found = self._sound()
        else:
            wanted = set(keys)
            found = {k: self._rows[k] for k in wanted if k in self._rows}
            found.update(self._sound(wanted - set(found)))
        runs, robots = [], []
        for _, data in sorted(found.items()):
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
        self.runs_written = as_read(runs, RUN_COLUMNS)
        return runs_path, robots_path


def sorted_keys(runs: Iterable[Mapping[str, Any]]) -> list[str]:
    """Run keys in table order: allocator, robots, tasks, the axes, world."""
    def order(r: Mapping[str, Any]) -> tuple[Any, ...]:
        axes = tuple(r.get(c, LEGACY_DEFAULTS[c]) for c in AXIS_COLUMNS[:-1])
        return (r["allocator"], r["robots"], r["tasks"], *axes, r["world"], r["key"])

    rows = sorted(runs, key=order)
    return [r["key"] for r in rows]
