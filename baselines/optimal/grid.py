"""The thesis grid: every shipped world x 5, 10, 15, 20 robots, solved into a tidy CSV.

Start poses are the default deployment, the speed is the robots' top wheel speed (0.5 m/s),
dwell 0, and ``hold`` the task rule (``"inspection"``, default, or ``"claim"``, the
simulator's; see :mod:`baselines.optimal.instance`). Rows are appended as instances finish,
so an interrupted run resumes where it stopped; the finished file is sorted by (robots,
tasks, world) and a JSON file beside it records the configuration and versions. A grid's
rows are solved again with larger limits, or raised to the cheap bounds, by
:mod:`baselines.optimal.refine`.
"""

from __future__ import annotations

import csv
import json
import multiprocessing
import os
import platform
import re
from collections.abc import Callable, Iterable, Sequence
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from mrta_env.worlds import SHIPPED_DIR

from .instance import HOLDS, Instance

WORLDS_DIR = SHIPPED_DIR  # the shipped thesis worlds
THESIS_ROBOTS = (5, 10, 15, 20)
GRID_COLUMNS = ("robots", "tasks", "world", "world_file", "status", "makespan_s",
                "lower_bound_s", "gap", "time_limit_s", "work_limit", "stopped_by", "dwell_s",
                "solver", "wall_time_s", "hold")
LEGACY_GRID_COLUMNS = GRID_COLUMNS[:-1]
"""The columns of grids written before ``hold`` existed (``optimal_thesis.csv``): a row
without ``hold`` is read as ``hold="inspection"``."""
_WORLD = re.compile(r"^t(\d+)_w(\d+)\.csv$")


def _environment() -> tuple[Callable[[Path], tuple[np.ndarray, np.ndarray]],
                            Callable[[int], np.ndarray], float]:
    """The only imports of ``mrta_env``: a task-file reader returning ``(xy m, inspections)``,
    the default start positions (m) of ``m`` robots, and the robots' top speed (m/s)."""
    from mrta_env.config import ArenaConfig, RobotConfig
    from mrta_env.sim.deployment import default_poses
    from mrta_env.sim.taskfile import read_task_file

    def read(path: Path) -> tuple[np.ndarray, np.ndarray]:
        tasks = read_task_file(path)
        return (np.array([(t.x, t.y) for t in tasks], dtype=float).reshape(-1, 2),
                np.array([t.inspections for t in tasks], dtype=int))

    def starts(m: int) -> np.ndarray:
        return np.array([p[:2] for p in default_poses(m, ArenaConfig(), RobotConfig())])

    return read, starts, float(RobotConfig().max_wheel_speed)


@dataclass(frozen=True)
class GridPoint:
    """One instance of the grid: a team size and a world file."""

    robots: int
    tasks: int
    world: int
    path: Path


def thesis_instances(worlds_dir: str | os.PathLike[str] | None = None,
                     robots: Iterable[int] = THESIS_ROBOTS,
                     tasks: Iterable[int] | None = None) -> list[GridPoint]:
    """Every ``tNN_wKK.csv`` world of ``worlds_dir`` (default: the shipped 40) x ``robots``,
    ordered by (robots, tasks, world); ``tasks``: keep only these task counts (each must
    occur among the worlds, else ``ValueError``)."""
    folder = Path(worlds_dir) if worlds_dir is not None else WORLDS_DIR
    worlds = []
    for path in sorted(folder.iterdir()):
        match = _WORLD.match(path.name)
        if match:
            worlds.append((int(match.group(1)), int(match.group(2)), path))
    if not worlds:
        raise ValueError(f"no world files named tNN_wKK.csv in {folder}")
    if tasks is not None:
        wanted, present = set(tasks), {n for n, _, _ in worlds}
        missing = sorted(wanted - present)
        if missing or not wanted:
            raise ValueError(f"task counts {missing or '(none)'} not among the worlds' "
                             f"{sorted(present)}")
        worlds = [w for w in worlds if w[0] in wanted]
    return [GridPoint(m, n, w, p) for m in robots for n, w, p in sorted(worlds)]


def load_instance(task_file: str | os.PathLike[str], robots: int, speed: float | None = None,
                  dwell: float = 0.0, hold: str = "inspection") -> Instance:
    """The instance of a task file with ``robots`` robots at the default deployment; ``speed``
    (m/s) defaults to the robots' top wheel speed, ``dwell`` in s, ``hold`` the task rule."""
    read, starts, top_speed = _environment()
    xy, k = read(Path(task_file))
    return Instance.create(xy, k, starts(robots), top_speed if speed is None else speed, dwell,
                           hold)


def solve_point(point: GridPoint, time_limit_s: float, solver: str = "auto",
                dwell: float = 0.0, work_limit: float | None = None,
                hold: str = "inspection", linearization: int | None = None,
                clusters: tuple[int, ...] = (), known_makespan: float | None = None
                ) -> dict[str, object]:
    """Solve one grid point; the CSV row as a dict (``clusters``, ``known_makespan``: see
    :func:`~baselines.optimal.solve`)."""
    from .solve import solve

    inst = load_instance(point.path, point.robots, dwell=dwell, hold=hold)
    res = solve(inst.task_xy, inst.inspections, inst.start_xy, inst.speed, dwell=dwell,
                time_limit_s=time_limit_s, solver=solver, work_limit=work_limit, hold=hold,
                linearization=linearization, clusters=clusters,
                known_makespan=known_makespan if clusters else None)
    return {"robots": point.robots, "tasks": point.tasks, "world": point.world,
            "world_file": point.path.name, "status": res.status,
            "makespan_s": round(res.makespan, 6), "lower_bound_s": round(res.lower_bound, 6),
            "gap": round(res.gap, 6), "time_limit_s": time_limit_s,
            "work_limit": "" if work_limit is None else work_limit,
            "stopped_by": res.stopped_by or "", "dwell_s": dwell,
            "solver": res.solver, "wall_time_s": round(res.wall_time_s, 3), "hold": hold}


def _read_rows(path: Path) -> list[dict[str, str]]:
    if not path.exists():
        return []
    with path.open(newline="", encoding="utf-8") as fh:
        return list(csv.DictReader(fh))


def _write_rows(path: Path, rows: list[dict[str, object]],
                columns: Sequence[str] = GRID_COLUMNS) -> None:
    with path.open("w", newline="", encoding="utf-8") as fh:
        writer = csv.DictWriter(fh, fieldnames=columns)  # a missing hold stays empty
        writer.writeheader()
        writer.writerows(rows)


def _config(path: Path, run: dict[str, object], jobs: int) -> None:
    import scipy

    from .solve import default_solver

    versions = {"numpy": np.__version__, "scipy": scipy.__version__}
    try:
        import ortools

        versions["ortools"] = ortools.__version__
    except ImportError:
        pass
    solver = run["solver"]
    config = {"grid": "thesis", **run, "solver": default_solver() if solver == "auto" else solver,
              "threads_per_solve": 1, "jobs": jobs, "start_poses": "default deployment",
              "speed_m_s": _environment()[2], "versions": versions,
              "python": platform.python_version(), "machine": platform.machine(),
              "cpus": os.cpu_count(), "load_average_at_start": list(os.getloadavg())}
    path.with_suffix(".json").write_text(json.dumps(config, indent=2) + "\n", encoding="utf-8")


def _check_resumable(out: Path, rows: list[dict[str, str]], run: dict[str, object]) -> None:
    for row in rows:
        hold = _row_hold(row)
        if hold != run["hold"]:
            raise ValueError(f"{out} holds results for hold={hold!r}, this run is "
                             f"hold={run['hold']!r}; use a new file")
        work = float(row["work_limit"]) if row.get("work_limit") else None
        if (float(row["time_limit_s"]), work, float(row["dwell_s"])) != (
                run["time_limit_s"], run["work_limit"], run["dwell"]):
            raise ValueError(f"{out} holds results for another time limit, work limit or "
                             f"dwell ({row['time_limit_s']} s, {row.get('work_limit')}, "
                             f"{row['dwell_s']} s); use a new file")


def _row_hold(row: dict[str, object]) -> str:
    """A row's task rule; rows of grids written before the column existed: the old rule."""
    return str(row.get("hold") or "inspection")


def _solve_all(calls: list[tuple[Any, tuple]], jobs: int,
               record: Callable[[Any, dict[str, object]], None]) -> None:
    """Run :func:`solve_point` on each ``(key, args)`` of ``calls``, in this process or in
    ``jobs`` worker processes, and ``record(key, row)`` each result as it comes."""
    from ..workers import critical, init_worker, stop_workers, worker_count

    jobs = worker_count(jobs, len(calls))  # no more workers than solves or cores
    if jobs <= 1:
        for key, args in calls:
            record(key, solve_point(*args))
        return

    # the evaluation sweep's workers: they end with this process (also when it is killed)
    # and leave SIGINT to it; an interrupt or an error stops the solves in flight
    pool = ProcessPoolExecutor(max_workers=jobs, mp_context=multiprocessing.get_context(
        "spawn"), initializer=init_worker, initargs=(os.getpid(),))
    finished = False
    try:
        with critical():  # submit starts the workers: a signal waits for its end
            futures = {pool.submit(solve_point, *args): key for key, args in calls}
        for fut in as_completed(futures):
            record(futures[fut], fut.result())
        finished = True
    finally:
        if finished:
            pool.shutdown(wait=True)
        else:
            stop_workers(pool)


def solve_grid(out_csv: str | os.PathLike[str], time_limit_s: float = 60.0, jobs: int = 1,
               solver: str = "auto", points: list[GridPoint] | None = None,
               dwell: float = 0.0, work_limit: float | None = None, hold: str = "inspection",
               progress: Callable[[dict[str, object]], None] | None = None
               ) -> list[dict[str, object]]:
    """Solve every grid point (default: :func:`thesis_instances`) into ``out_csv``.

    ``time_limit_s`` (wall clock) and ``work_limit`` (CP-SAT deterministic work, see
    :func:`~baselines.optimal.solve`) per instance, ``jobs`` worker processes (one solver
    thread each), ``hold`` the task rule. Resumable: rows already in ``out_csv`` for the
    same limits, dwell and hold are kept and not solved again; rows of another configuration
    raise ``ValueError`` (a row without ``hold`` counts as ``"inspection"``). Returns
    all rows, sorted by (robots, tasks, world).
    """
    out = Path(out_csv)
    out.parent.mkdir(parents=True, exist_ok=True)
    points = thesis_instances() if points is None else points
    run: dict[str, object] = {"time_limit_s": float(time_limit_s), "work_limit": work_limit,
                              "dwell": float(dwell), "solver": solver, "hold": hold}
    if hold not in HOLDS:
        raise ValueError(f"hold must be one of {HOLDS}, got {hold!r}")
    old = _read_rows(out)
    _check_resumable(out, old, run)
    for r in old:
        r["hold"] = _row_hold(r)
    rows: list[dict[str, object]] = list(old)
    done = {(int(r["robots"]), str(r["world_file"])) for r in old}
    todo = [p for p in points if (p.robots, p.path.name) not in done]
    _config(out, run, jobs)
    if not out.exists():
        _write_rows(out, [])

    def record(row: dict[str, object]) -> None:
        rows.append(row)
        with out.open("a", newline="", encoding="utf-8") as fh:
            csv.DictWriter(fh, fieldnames=GRID_COLUMNS).writerow(row)
        if progress is not None:
            progress(row)

    _solve_all([(p, (p, time_limit_s, solver, dwell, work_limit, hold)) for p in todo], jobs,
               lambda _, row: record(row))
    rows.sort(key=lambda r: (int(r["robots"]), int(r["tasks"]), int(r["world"])))
    _write_rows(out, rows)
    return rows


def grid_summary(rows: Iterable[dict[str, object]]) -> list[dict[str, object]]:
    """Per (robots, tasks) point: instances, how many optimal, mean makespan (s), mean lower
    bound (s), mean and max gap."""
    groups: dict[tuple[int, int], list[dict[str, object]]] = {}
    for r in rows:
        groups.setdefault((int(r["robots"]), int(r["tasks"])), []).append(r)
    out = []
    for (m, n), rs in sorted(groups.items()):
        gaps = [float(r["gap"]) for r in rs]
        out.append({"robots": m, "tasks": n, "instances": len(rs),
                    "optimal": sum(1 for r in rs if r["status"] == "optimal"),
                    "mean_makespan_s": float(np.mean([float(r["makespan_s"]) for r in rs])),
                    "mean_lower_bound_s": float(np.mean([float(r["lower_bound_s"]) for r in rs])),
                    "mean_gap": float(np.mean(gaps)), "max_gap": float(np.max(gaps))})
    return out


def format_summary(summary: list[dict[str, object]]) -> str:
    """The summary as a Markdown table."""
    lines = ["| robots | tasks | optimal | mean makespan (s) | mean lower bound (s) | mean gap "
             "| max gap |", "|---:|---:|---:|---:|---:|---:|---:|"]
    for s in summary:
        lines.append(f"| {s['robots']} | {s['tasks']} | {s['optimal']}/{s['instances']} | "
                     f"{s['mean_makespan_s']:.2f} | {s['mean_lower_bound_s']:.2f} | "
                     f"{100 * float(s['mean_gap']):.2f} % | {100 * float(s['max_gap']):.2f} % |")
    return "\n".join(lines)
