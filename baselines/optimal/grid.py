"""The thesis grid: every shipped world x 5, 10, 15, 20 robots, solved into a tidy CSV.

Start poses are the default deployment, the speed is the robots' top wheel speed (0.5 m/s),
dwell 0, and ``hold`` the task rule (``"inspection"``, default, or ``"claim"``, the
simulator's; see :mod:`baselines.optimal.instance`). Rows are appended as instances finish,
so an interrupted run resumes where it stopped; the finished file is sorted by (robots,
tasks, world) and a JSON file beside it records the configuration and versions. A grid's
rows are improved in place: solved again with larger limits where not proven optimal
(:func:`refine_grid`), or raised to the cheap proven bounds without a solver
(:func:`rebound_grid`); a row keeps the better makespan and the larger bound of the two
(:func:`merged_row`), and the JSON beside the CSV records each pass.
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
                  dwell: float = 0.0, hold: str = "inspection",
                  team: dict | None = None) -> Instance:
    """The instance of a task file with ``robots`` robots at the default deployment; ``speed``
    (m/s) defaults to the robots' top wheel speed, ``dwell`` in s, ``hold`` the task rule.
    ``team``: the env's ``team`` section (``speeds``, ``sensors``, ``sensor_types``; None:
    the thesis's team); with it, or with a task file whose tasks require sensor types or
    confidences, the instance is heterogeneous (:func:`team_terms`)."""
    read, starts, top_speed = _environment()
    xy, k = read(Path(task_file))
    terms = team_terms(task_file, robots, team)
    return Instance.create(xy, k, starts(robots), top_speed if speed is None else speed, dwell,
                           hold, **terms)


def team_terms(task_file: str | os.PathLike[str], robots: int, team: dict | None
               ) -> dict[str, np.ndarray]:
    """The heterogeneous terms of :class:`~.instance.Instance` for a task file and a team
    section, as the simulator reads them: ``speeds`` (``team.speeds``), ``gain`` (each
    robot's inspection confidence per task: its sensor of the type the task requires, or
    its best; 0 where it lacks the type) and ``need`` (each task's required total
    confidence); empty for the thesis's team and tasks. The config and the task file are
    checked as the env checks them (ConfigError naming the field)."""
    from mrta_env.config import make_config
    from mrta_env.sim.scenario import build_scenario, confidence_matrix
    from mrta_env.sim.taskfile import read_task_file

    if not team and all(t.sensor is None and t.confidence is None
                        for t in read_task_file(task_file)):
        return {}  # the thesis's team and tasks: Instance.create checks them itself
    cfg = make_config(num_robots=robots, task_file=str(task_file), motion="kinematic",
                      team=team or {})
    scenario = build_scenario(cfg)
    out: dict[str, np.ndarray] = {}
    if cfg.team.speeds is not None:
        out["speeds"] = np.array(cfg.team.speeds, dtype=float)
    if "sensors" in scenario.features:
        tasks = scenario.tasks
        assert isinstance(tasks, tuple)
        conf, names = confidence_matrix(cfg)
        best = conf.max(axis=1)
        of_type = [best if t.sensor is None else conf[:, names.index(t.sensor)] for t in tasks]
        # a type for part of a task: its carriers inspect with it, the others with their best
        out["gain"] = np.column_stack([np.where(col > 0, col, best) if t.sensor_for_some
                                       else col for t, col in zip(tasks, of_type)])
        out["need"] = np.array([t.required_confidence for t in tasks])
        if any(t.sensor_for_some for t in tasks):
            out["part"] = np.array([t.sensor_part if t.sensor_for_some else 0.0
                                    for t in tasks])
            out["carries"] = np.column_stack([col > 0 for col in of_type])
    return out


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
