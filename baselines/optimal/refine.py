"""Improving a solved grid CSV in place: solve again the rows not proven optimal, with larger
limits (:func:`refine_grid`), or raise every row's bound to the cheap proven bounds without a
solver (:func:`rebound_grid`); a row keeps the better makespan and the larger bound of the two
(:func:`merged_row`), and the JSON beside the CSV records each pass.
"""

from __future__ import annotations

import csv
import json
import os
from collections.abc import Callable, Iterable
from pathlib import Path

from .grid import (
    _WORLD,
    WORLDS_DIR,
    GridPoint,
    _read_rows,
    _row_hold,
    _solve_all,
    _write_rows,
    load_instance,
)


def merged_row(old: dict[str, object], new: dict[str, object]) -> dict[str, object]:
    """The row of a new solve of ``old``'s instance, keeping the better of the two: the lower
    makespan (a schedule of it was found, by one solve or the other) and the larger proven
    bound; ``status`` optimal when either solve proved it or the two meet within the
    tolerance of a CP-SAT proof (travel times rounded down to ms: ``(2 n + 1)`` ms for a row
    of n tasks, 1 ms for a row without ``tasks``), as where one solve's schedule and the
    other's bound close the gap together. The limits, solver and wall time are the new
    solve's."""
    makespan = min(float(old["makespan_s"]), float(new["makespan_s"]))
    bound = max(float(old["lower_bound_s"]), float(new["lower_bound_s"]))
    out = dict(new)
    out["makespan_s"], out["lower_bound_s"] = round(makespan, 6), round(bound, 6)
    out["gap"] = round((makespan - bound) / makespan, 6) if makespan > 0 else 0.0
    from .solve import proof_tolerance_s

    tasks = new.get("tasks", old.get("tasks"))
    tol = proof_tolerance_s(int(tasks)) if tasks not in (None, "") else 1e-3
    if old["status"] == "optimal" or new["status"] == "optimal" or makespan - bound <= tol:
        out["status"], out["stopped_by"] = "optimal", ""
    return out


def _row_points(out: Path, rows: list[dict[str, str]], todo: list[int],
                worlds_dir: str | os.PathLike[str] | None) -> dict[int, GridPoint]:
    """The grid point of each row index of ``todo`` in ``rows`` (read from ``out``), its world
    file in ``worlds_dir`` (default: the shipped worlds); ValueError naming a row that names
    no world file there."""
    points = {}
    for i in todo:
        r = rows[i]
        path = Path(worlds_dir or WORLDS_DIR) / r["world_file"]
        match = _WORLD.match(r["world_file"])
        if match is None or not path.is_file():
            raise ValueError(f"{out}: row {i + 1} names {r['world_file']!r}, not a world "
                             f"file tNN_wKK.csv of {path.parent}")
        points[i] = GridPoint(int(r["robots"]), int(match.group(1)), int(match.group(2)),
                              path)
    return points


def _rows_to_refine(out: Path, rows: list[dict[str, str]], tasks: set[int] | None,
                    robots: set[int] | None) -> list[int]:
    """Indices of the rows of ``out`` not proven optimal, of the task counts ``tasks`` and
    the team sizes ``robots`` (all when None); ``ValueError`` naming a count or size that
    no row holds."""
    for name, chosen, column in (("task counts", tasks, "tasks"),
                                 ("team sizes", robots, "robots")):
        present = {int(r[column]) for r in rows}
        if chosen is not None and (not chosen or chosen - present):
            raise ValueError(f"{name} {sorted(chosen - present) or '(none)'} not among the "
                             f"rows' {sorted(present)} in {out}")
    return [i for i, r in enumerate(rows) if r["status"] != "optimal"
            and (tasks is None or int(r["tasks"]) in tasks)
            and (robots is None or int(r["robots"]) in robots)]


def refine_grid(out_csv: str | os.PathLike[str], time_limit_s: float, jobs: int = 1,
                solver: str = "auto", work_limit: float | None = None,
                tasks: Iterable[int] | None = None,
                progress: Callable[[dict[str, object]], None] | None = None,
                worlds_dir: str | os.PathLike[str] | None = None,
                linearization: int | None = None, clusters: tuple[int, ...] = (),
                robots: Iterable[int] | None = None) -> list[dict[str, object]]:
    """Solve again, with the given (larger) limits, every row of ``out_csv`` that is not
    proven optimal (only those of ``tasks`` and of the team sizes ``robots`` when given;
    ``ValueError`` when one of them is in no row), keeping each row's dwell and hold;
    the worlds are read from ``worlds_dir`` (default: the shipped ones); ``linearization``
    and ``clusters`` (the subset sizes of the cluster bound, claim rows only) as in
    :func:`~baselines.optimal.solve` (recorded in the JSON); the cluster bounds search below
    the row's makespan when it beats the new solve's (``known_makespan``).
    A new solve replaces its row as soon as it ends, merged with the old one
    (:func:`merged_row`: the better makespan and the larger bound of the two); its limits
    are recorded in the row (the CSV then holds rows of several limits) and the JSON beside
    it lists each refinement with the rows it was to solve and those done (an interrupted
    one says so). Raises ``ValueError`` when the file has no rows."""
    out = Path(out_csv)
    rows = _read_rows(out)
    if not rows:
        raise ValueError(f"{out} has no rows to refine")
    wanted = None if tasks is None else set(tasks)
    teams = None if robots is None else set(robots)
    todo = _rows_to_refine(out, rows, wanted, teams)
    points = _row_points(out, rows, todo, worlds_dir)

    meta_path = out.with_suffix(".json")
    meta = (json.loads(meta_path.read_text(encoding="utf-8")) if meta_path.is_file()
            else {})
    entry = {"time_limit_s": float(time_limit_s), "work_limit": work_limit,
             "tasks": None if wanted is None else sorted(wanted),
             **({"robots": sorted(teams)} if teams is not None else {}), "rows": len(todo),
             "linearization": linearization, "done": 0,
             **({"clusters": list(clusters), "cluster_upper": "the row's makespan"}
                if clusters else {}),
             "load_average_at_start": list(os.getloadavg())}
    meta.setdefault("refinements", []).append(entry)

    def save_meta() -> None:
        meta_path.write_text(json.dumps(meta, indent=2) + "\n", encoding="utf-8")

    save_meta()

    def record(i: int, new: dict[str, object]) -> None:
        rows[i] = merged_row(rows[i], new)
        _write_rows(out, rows)  # after every instance: an interrupted refinement keeps it
        entry["done"] = int(entry["done"]) + 1
        save_meta()
        if progress is not None:
            progress(new)

    _solve_all([(i, (points[i], time_limit_s, solver, float(rows[i]["dwell_s"]), work_limit,
                     _row_hold(rows[i]), linearization, tuple(clusters),
                     float(rows[i]["makespan_s"]))) for i in todo], jobs,
               record)
    return rows


def rebound_grid(out_csv: str | os.PathLike[str],
                 worlds_dir: str | os.PathLike[str] | None = None
                 ) -> tuple[list[dict[str, object]], int, int]:
    """Raise every row's proven bound of ``out_csv`` to the cheap bounds of this version
    (:func:`~baselines.optimal.bounds.lower_bound_of`, for the row's dwell and hold), without
    a solver: a row whose cheap bound beats its own is merged with it (:func:`merged_row`:
    the makespan kept, optimal when the two now meet within the proof tolerance). The file
    keeps its columns (a grid written before the ``hold`` column stays without it); the
    JSON beside it records the pass under ``"rebounds"``. Returns the rows, the number
    raised and the number newly proven. Raises ``ValueError`` when the file has no rows, a
    row names no world file of ``worlds_dir`` (default: the shipped worlds) or a row's
    makespan lies below the proven bound (the row is of another instance)."""
    from .bounds import lower_bound_of

    out = Path(out_csv)
    table = _read_rows(out)
    if not table:
        raise ValueError(f"{out} has no rows to rebound")
    with out.open(newline="", encoding="utf-8") as fh:
        columns = next(csv.reader(fh))
    points = _row_points(out, table, list(range(len(table))), worlds_dir)
    rows: list[dict[str, object]] = list(table)
    raised = proven = 0
    for i, row in enumerate(rows):
        hold = _row_hold(row)
        inst = load_instance(points[i].path, int(row["robots"]), dwell=float(row["dwell_s"]),
                             hold=hold)
        cheap = lower_bound_of(inst)
        if cheap > float(row["makespan_s"]) + 1e-6:
            raise ValueError(f"{out}: row {i + 1} ({row['robots']} robots, "
                             f"{row['world_file']}) has a makespan of {row['makespan_s']} s, "
                             f"below the proven bound {cheap:.6f} s: not this instance")
        if cheap <= float(row["lower_bound_s"]) + 1e-6:
            continue
        merged = merged_row(row, {**row, "lower_bound_s": cheap})
        raised += 1
        proven += merged["status"] == "optimal" and row["status"] != "optimal"
        rows[i] = {c: merged.get(c, "") for c in columns}
    _write_rows(out, rows, columns)
    meta_path = out.with_suffix(".json")
    meta = (json.loads(meta_path.read_text(encoding="utf-8")) if meta_path.is_file()
            else {})
    meta.setdefault("rebounds", []).append(
        {"bounds": "baselines.optimal.bounds.lower_bound_of", "rows": len(rows),
         "raised": raised, "proven": proven})
    meta_path.write_text(json.dumps(meta, indent=2) + "\n", encoding="utf-8")
    return rows, raised, proven
