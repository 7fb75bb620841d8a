"""Task files: CSV with the header ``x,y,inspections`` and the optional columns
``arrival_time,deadline,priority`` (metres, seconds).

Rows are tasks in id order (task id = data row index, starting at 0). Blank lines and lines
starting with ``#`` are skipped. Every error names the file and the line.
"""

from __future__ import annotations

import csv
import math
import os
from collections.abc import Iterable
from pathlib import Path

from ..config import ConfigError, TaskSpec

REQUIRED_COLUMNS = ("x", "y", "inspections")
OPTIONAL_COLUMNS = ("arrival_time", "deadline", "priority")


class TaskFileError(ValueError):
    """A task file cannot be read; the message names the file and the line."""


def _number(text: str, column: str, where: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise TaskFileError(f"{where}: column {column!r} must be a number, got {text!r}") from None
    if not math.isfinite(value):
        raise TaskFileError(f"{where}: column {column!r} must be finite, got {text!r}")
    return value


def _integer(text: str, column: str, where: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise TaskFileError(
            f"{where}: column {column!r} must be an integer, got {text!r}"
        ) from None
    return value


def read_task_file(path: str | os.PathLike[str]) -> list[TaskSpec]:
    """Read a task file; raises :class:`TaskFileError` naming ``file:line`` on any problem."""
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8")
    except OSError as exc:
        raise TaskFileError(f"{path}: cannot read task file: {exc.strerror or exc}") from exc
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
                            f"expected 'x,y,inspections[,arrival_time,deadline,priority]'")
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
        if row.get("priority", "") != "":
            kwargs["priority"] = _number(row["priority"], "priority", where)
        try:
            tasks.append(TaskSpec(**kwargs))
        except ConfigError as exc:
            raise TaskFileError(f"{where}: {exc}") from None
    if not tasks:
        raise TaskFileError(f"{path}: no tasks after the header")
    return tasks


def write_task_file(path: str | os.PathLike[str], tasks: Iterable[TaskSpec]) -> None:
    """Write tasks as CSV; optional columns are written only when some task uses them.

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
    lines = [",".join(header)]
    for t in tasks:
        cells = [f"{t.x:g}", f"{t.y:g}", str(t.inspections)]
        if "arrival_time" in header:
            cells.append(f"{t.arrival_time:g}")
        if "deadline" in header:
            cells.append("" if t.deadline is None else f"{t.deadline:g}")
        if "priority" in header:
            cells.append(f"{t.priority:g}")
        lines.append(",".join(cells))
    path = Path(path)
    tmp = path.with_name(path.name + ".tmp")
    tmp.write_text("\n".join(lines) + "\n", encoding="utf-8")
    os.replace(tmp, path)
