"""Task files: CSV with the header ``x,y,inspections`` and the optional columns
``arrival_time,deadline,priority,sensor,confidence,sensor_confidence`` (metres, seconds;
``sensor`` a sensor type name, ``confidence`` the total that completes the task,
``sensor_confidence`` the part of it that must come from ``sensor``: see
:class:`~mrta_env.config.TaskSpec`; an empty cell keeps the default).

Rows are tasks in id order (task id = data row index, starting at 0). Blank lines and lines
starting with ``#`` are skipped. Every error names the file and the line.

The file is UTF-8 text; a leading byte-order mark (as Excel writes) is ignored. Numbers follow
a strict grammar (ASCII digits, an optional sign, decimal point and exponent: ``-1.5``,
``.25``, ``2e3``), so that ``1_0`` (which Python's ``float`` reads as 10) or other digit
scripts are errors rather than surprises; inspections are plain integers. Files written by
:func:`write_task_file` read back to exactly the same numbers.
"""

from __future__ import annotations

import csv
import math
import os
import re
from collections.abc import Iterable
from pathlib import Path

from ..config import ConfigError, TaskSpec

REQUIRED_COLUMNS = ("x", "y", "inspections")
OPTIONAL_COLUMNS = ("arrival_time", "deadline", "priority", "sensor", "confidence",
                    "sensor_confidence")


_NUMBER = re.compile(r"[+-]?(?:[0-9]+\.?[0-9]*|\.[0-9]+)(?:[eE][+-]?[0-9]+)?", re.ASCII)
_INTEGER = re.compile(r"[+-]?[0-9]+", re.ASCII)
_NON_FINITE = frozenset({"nan", "+nan", "-nan", "inf", "+inf", "-inf", "infinity",
                         "+infinity", "-infinity"})


class TaskFileError(ConfigError):
    """A task file cannot be read; the message names the file and the line. A
    :class:`~mrta_env.config.ConfigError` (and so a ``ValueError``)."""


def _number(text: str, column: str, where: str) -> float:
    if text.lower() in _NON_FINITE:
        raise TaskFileError(f"{where}: column {column!r} must be finite, got {text!r}")
    if not _NUMBER.fullmatch(text):
        raise TaskFileError(f"{where}: column {column!r} must be a number such as 1.5 or "
                            f"-2e3, got {text!r}")
    value = float(text)
    if not math.isfinite(value):
        raise TaskFileError(f"{where}: column {column!r} must be finite, got {text!r}")
    return value


def _integer(text: str, column: str, where: str) -> int:
    if not _INTEGER.fullmatch(text):
        raise TaskFileError(f"{where}: column {column!r} must be an integer, got {text!r}")
    return int(text)


def _read_text(path: Path) -> str:
    """The file as text: UTF-8 with an optional byte-order mark; TaskFileError names the
    line of the first byte that is not UTF-8."""
    try:
        data = path.read_bytes()
    except OSError as exc:
        raise TaskFileError(f"{path}: cannot read task file: {exc.strerror or exc}") from exc
    try:
        return data.decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        line = data[:exc.start].count(b"\n") + 1
        column = exc.start - (data.rfind(b"\n", 0, exc.start) + 1) + 1
        raise TaskFileError(f"{path}:{line}: not UTF-8 text (byte 0x{data[exc.start]:02x} at "
                            f"column {column}); save the file as UTF-8") from None


def read_task_file(path: str | os.PathLike[str]) -> list[TaskSpec]:
    """Read a task file; raises :class:`TaskFileError` naming ``file:line`` on any problem."""
    return [spec for _, spec in read_task_rows(path)]


def read_task_rows(path: str | os.PathLike[str]) -> list[tuple[int, TaskSpec]]:
    """Like :func:`read_task_file`, with the line number (from 1) of each task."""
    path = Path(path)
    text = _read_text(path)
    lines = [(i + 1, line) for i, line in enumerate(text.splitlines())
             if line.strip() and not line.lstrip().startswith("#")]
    if not lines:
        raise TaskFileError(f"{path}: empty task file, expected a header 'x,y,inspections'")
    header_no, header_line = lines[0]
    header = [h.strip() for h in next(csv.reader([header_line]))]
    where = f"{path}:{header_no}"
    missing = [c for c in REQUIRED_COLUMNS if c not in header]
    if missing:
        raise TaskFileError(f"{where}: header lacks column(s) {', '.join(missing)}; "
                            "expected 'x,y,inspections[,arrival_time,deadline,priority,"
                            "sensor,confidence,sensor_confidence]'")
    unknown = [c for c in header if c not in REQUIRED_COLUMNS + OPTIONAL_COLUMNS]
    if unknown:
        raise TaskFileError(f"{where}: unknown column(s) {', '.join(map(repr, unknown))}; "
                            f"allowed: {', '.join(REQUIRED_COLUMNS + OPTIONAL_COLUMNS)}")
    if len(set(header)) != len(header):
        raise TaskFileError(f"{where}: duplicate column in header {header_line!r}")
    tasks = []
    for line_no, line in lines[1:]:
        where = f"{path}:{line_no}"
        cells = [c.strip() for c in next(csv.reader([line]))]
        if len(cells) != len(header):
            raise TaskFileError(f"{where}: expected {len(header)} fields "
                                f"({','.join(header)}), got {len(cells)}")
        row = dict(zip(header, cells))
        kwargs: dict = {
            "x": _number(row["x"], "x", where),
            "y": _number(row["y"], "y", where),
            "inspections": _integer(row["inspections"], "inspections", where),
        }
        if row.get("arrival_time", "") != "":
            kwargs["arrival_time"] = _number(row["arrival_time"], "arrival_time", where)
        if row.get("deadline", "") != "":
            kwargs["deadline"] = _number(row["deadline"], "deadline", where)
        for column in ("priority", "confidence", "sensor_confidence"):
            if row.get(column, "") != "":
                kwargs[column] = _number(row[column], column, where)
        if row.get("sensor", "") != "":
            kwargs["sensor"] = row["sensor"]
        try:
            tasks.append((line_no, TaskSpec(**kwargs)))
        except ConfigError as exc:
            raise TaskFileError(f"{where}: {exc}") from None
    if not tasks:
        raise TaskFileError(f"{path}: no tasks after the header")
    return tasks


def _exact(value: float) -> str:
    """The shortest text that reads back as exactly ``value``: ``%g`` when that is exact
    (``3``, ``-2.25``: what earlier versions wrote), else ``repr`` (``1.2345678``)."""
    value = float(value)
    short = f"{value:g}"
    return short if float(short) == value else repr(value)


def write_task_file(path: str | os.PathLike[str], tasks: Iterable[TaskSpec]) -> None:
    """Write tasks as CSV; optional columns are written only when some task uses them.
    Numbers are written exactly (:func:`read_task_file` returns equal tasks).

    The file is written to a temporary name and renamed, so it is never half written.
    """
    tasks = list(tasks)
    scheduled = any(t.arrival_time != 0.0 for t in tasks)
    deadlines = any(t.deadline is not None for t in tasks)
    priorities = any(t.priority != 1.0 for t in tasks)
    header = list(REQUIRED_COLUMNS)
    if scheduled or deadlines or priorities:
        header.append("arrival_time")
    if deadlines or priorities:
        header.append("deadline")
    if priorities:
        header.append("priority")
    # the sensor columns, each only where used
    for column in ("sensor", "confidence", "sensor_confidence"):
        if any(getattr(t, column) is not None for t in tasks):
            header.append(column)
    lines = [",".join(header)]
    for t in tasks:
        cells = [_exact(t.x), _exact(t.y), str(t.inspections)]
        if "arrival_time" in header:
            cells.append(_exact(t.arrival_time))
        if "deadline" in header:
            cells.append("" if t.deadline is None else _exact(t.deadline))
        if "priority" in header:
            cells.append(_exact(t.priority))
        if "sensor" in header:
            cells.append(t.sensor or "")
        if "confidence" in header:
            cells.append("" if t.confidence is None else _exact(t.confidence))
        if "sensor_confidence" in header:
            cells.append("" if t.sensor_confidence is None else _exact(t.sensor_confidence))
        lines.append(",".join(cells))
    path = Path(path)
    tmp = path.with_name(path.name + ".tmp")
    tmp.write_text("\n".join(lines) + "\n", encoding="utf-8")
    os.replace(tmp, path)
