"""``mrta optimal``: the optimal makespan of one instance, or of the whole thesis grid.

    mrta optimal --task-file F --robots N [--speed V] [--dwell D] [--time-limit S] [--json]
                 [--hold {inspection,claim}] [--linearization L] [--cluster 2[,3]]
                 [--team JSON]
    mrta optimal --grid thesis --out CSV [--time-limit S] [--work-limit W] [--jobs J]
                 [--hold {inspection,claim}] [--tasks 6,12] [--robots 5,10,15,20]
                 [--refine [--linearization L] [--cluster 2[,3]] | --rebound]

Start poses are the default deployment. Wire it in with ``add_optimal(subparsers)``.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from .cli_types import (
    finite_non_negative_float,
    finite_positive_float,
    name_flag,
    output_file,
    positive_int,
    task_file,
)


def _one(args: argparse.Namespace) -> int:
    from .optimal import load_instance, solve

    robots = args.robots[0]
    inst = load_instance(args.task_file, robots, speed=args.speed, dwell=args.dwell,
                         hold=args.hold, team=args.team)
    speed = inst.speed
    res = solve(inst.task_xy, inst.inspections, inst.start_xy, speed, dwell=args.dwell,
                time_limit_s=args.time_limit, solver=args.solver, work_limit=args.work_limit,
                hold=args.hold, linearization=args.linearization,
                clusters=args.cluster or (), speeds=inst.speeds, gain=inst.gain,
                need=inst.need, part=inst.part, carries=inst.carries)
    if args.json:
        print(json.dumps({"task_file": args.task_file, "robots": robots, "speed_m_s": speed,
                          "dwell_s": args.dwell, "hold": args.hold,
                          "time_limit_s": args.time_limit,
                          "work_limit": args.work_limit, "status": res.status,
                          "stopped_by": res.stopped_by, "makespan_s": res.makespan,
                          "lower_bound_s": res.lower_bound, "gap": res.gap,
                          "solver": res.solver, "wall_time_s": res.wall_time_s,
                          "schedule": [[list(v) for v in visits] for visits in res.schedule]},
                         indent=2))
        return 0
    print(f"{args.task_file}, {robots} robots, {speed} m/s, dwell {args.dwell} s, "
          f"hold {args.hold}")
    print(f"status {res.status} ({res.solver}, {res.wall_time_s:.1f} s of "
          f"{args.time_limit:g} s)")
    print(f"makespan {res.makespan:.3f} s, lower bound {res.lower_bound:.3f} s, "
          f"gap {100 * res.gap:.2f} %")
    for i, visits in enumerate(res.schedule):
        stops = ", ".join(f"{j}@{t:.2f}" for j, t in visits) or "-"
        print(f"  robot {i}: {stops}")
    return 0


def _grid(args: argparse.Namespace) -> int:
    from .optimal import solve_grid, thesis_instances
    from .optimal.grid import format_summary, grid_summary, rebound_grid, refine_grid

    try:
        points = thesis_instances(tasks=args.tasks)
    except ValueError as exc:
        if args.tasks is None:
            raise
        raise ValueError(f"--tasks: {exc}") from None
    if args.robots is not None:
        unknown = sorted(set(args.robots) - {p.robots for p in points})
        if unknown:
            raise ValueError(f"--robots: team sizes {unknown} are not the thesis grid's "
                             f"{sorted({p.robots for p in points})}")
        points = [p for p in points if p.robots in args.robots]

    def show(row: dict[str, object]) -> None:
        print(f"{row['robots']:>2} robots {row['world_file']}: {row['status']:<8} "
              f"makespan {float(row['makespan_s']):8.3f} s  bound "
              f"{float(row['lower_bound_s']):8.3f} s  ({float(row['wall_time_s']):.1f} s)",
              flush=True)

    if args.rebound:
        rows, raised, proven = rebound_grid(args.out)
        print(f"{raised} row(s) of {args.out} raised to the cheap bounds, {proven} of them "
              "now proven optimal")
    elif args.refine:
        rows = refine_grid(args.out, time_limit_s=args.time_limit, jobs=args.jobs,
                           solver=args.solver, work_limit=args.work_limit, tasks=args.tasks,
                           progress=show, linearization=args.linearization,
                           clusters=args.cluster or (), robots=args.robots)
    else:
        rows = solve_grid(args.out, time_limit_s=args.time_limit, jobs=args.jobs,
                          solver=args.solver, points=points, dwell=args.dwell,
                          work_limit=args.work_limit, hold=args.hold, progress=show)
    optimal = sum(1 for r in rows if r["status"] == "optimal")
    print(format_summary(grid_summary(rows)))
    print(f"{len(rows)} instances in {args.out}, {optimal} solved to optimality")
    return 0


def _team(text: str) -> dict:
    """``--team``: a JSON object (the env's ``team`` section)."""
    try:
        value = json.loads(text)
    except json.JSONDecodeError as exc:
        raise argparse.ArgumentTypeError(f"not JSON: {exc}") from None
    if not isinstance(value, dict):
        raise argparse.ArgumentTypeError(f"must be a JSON object, got {text!r}")
    return value


def _task_counts(text: str) -> tuple[int, ...]:
    """Positive integers separated by commas (task counts, team sizes, subset sizes)."""
    try:
        given = [int(v) for v in text.split(",")]
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected counts like 6,12, got {text!r}"
                                         ) from None
    if not given or min(given) < 1:
        raise argparse.ArgumentTypeError(f"expected positive counts, got {text!r}")
    if len(set(given)) != len(given):
        raise argparse.ArgumentTypeError(f"a count given more than once in {text!r}")
    return tuple(sorted(given))


def _not_a_grid_csv(path: Path) -> str | None:
    """Why an existing ``path`` cannot be the grid CSV of ``mrta optimal --grid`` (None when
    it can be, or is absent or empty): its header must be the grid's columns."""
    import csv

    from .optimal.grid import GRID_COLUMNS, LEGACY_GRID_COLUMNS

    if not path.is_file() or path.stat().st_size == 0:
        return None
    try:
        with path.open(newline="", encoding="utf-8") as fh:
            header = tuple(next(csv.reader(fh), ()))
    except (OSError, UnicodeDecodeError, csv.Error) as exc:
        return f"cannot be read as a grid CSV ({exc})"
    if header not in (GRID_COLUMNS, LEGACY_GRID_COLUMNS):
        return (f"is not a grid CSV of mrta optimal (its header is not "
                f"{','.join(GRID_COLUMNS)}); give a new file or an earlier grid's")
    return None


def _optimal(args: argparse.Namespace) -> int:
    if (args.grid is None) == (args.task_file is None):
        print("mrta optimal: give either --task-file with --robots, or --grid thesis",
              file=sys.stderr)
        return 2
    if args.grid is None:
        if args.robots is None or len(args.robots) != 1:
            print("mrta optimal: --task-file needs one team size, --robots N", file=sys.stderr)
            return 2
        if args.tasks is not None or args.refine or args.rebound:
            print("mrta optimal: --tasks, --refine and --rebound are for --grid thesis",
                  file=sys.stderr)
            return 2
        handler = _one
    else:
        if args.out is None:
            print("mrta optimal: --grid needs --out CSV", file=sys.stderr)
            return 2
        if args.team is not None:
            print("mrta optimal: --team is for one instance (--task-file)", file=sys.stderr)
            return 2
        if args.rebound and (args.refine or args.tasks is not None
                             or args.robots is not None):
            print("mrta optimal: --rebound takes every row of --out, without --refine, "
                  "--tasks or --robots", file=sys.stderr)
            return 2
        if (args.linearization is not None or args.cluster) and not args.refine:
            print("mrta optimal: --linearization and --cluster are for one instance or "
                  "--refine", file=sys.stderr)
            return 2
        if (args.refine or args.rebound) and not Path(args.out).is_file():
            print(f"mrta optimal: --out {args.out}: --{'refine' if args.refine else 'rebound'}"
                  " works on the grid CSV of an earlier solve, and there is none",
                  file=sys.stderr)
            return 2
        why = _not_a_grid_csv(Path(args.out))
        if why:
            print(f"mrta optimal: --out {args.out}: {why}", file=sys.stderr)
            return 2
        handler = _grid
    from .workers import SweepTerminated, terminate_on_sigterm

    try:
        with terminate_on_sigterm():
            return handler(args)
    except (ImportError, OSError, ValueError) as exc:
        flags = {"num_robots": "--robots", "team.": "--team"}
        if args.task_file:
            flags[args.task_file] = "--task-file"
        print(f"mrta optimal: {name_flag(str(exc), flags)}", file=sys.stderr)
        return 2
    except KeyboardInterrupt as exc:
        term = isinstance(exc, SweepTerminated)
        kept = f"; the rows finished so far are in {args.out}" if args.grid else ""
        print(f"\nmrta optimal: {'terminated (SIGTERM)' if term else 'interrupted'}{kept}",
              file=sys.stderr)
        return 143 if term else 130


def add_optimal(sub: argparse._SubParsersAction) -> None:
    """The ``optimal`` subcommand."""
    op = sub.add_parser("optimal", help="optimal makespan and proven lower bound (offline)",
                        description="Minimise the makespan of the planning model (straight "
                        "lines at constant speed, distinct robots per task, one inspection at "
                        "a time) from the default deployment, with CP-SAT (extra [optimal]) "
                        "or HiGHS, and print status, makespan, lower bound, gap and schedule; "
                        "or solve the thesis grid into a CSV (resumable).")
    op.add_argument("--task-file", type=task_file, metavar="FILE",
                    help="task CSV of one instance, or a shipped world's name (t06_w00)")
    op.add_argument("--robots", type=_task_counts, metavar="N[,N...]",
                    help="team size (with --task-file); with --grid: only these team sizes of "
                    "the grid, e.g. 20 (with --refine: of the rows of --out)")
    op.add_argument("--grid", choices=("thesis",),
                    help="the thesis grid: 40 shipped worlds x 5, 10, 15, 20 robots")
    op.add_argument("--out", type=output_file,
                    help="grid CSV to write (appended as instances finish)")
    op.add_argument("--jobs", type=positive_int, default=1,
                    help="grid worker processes, one solver thread each (default 1)")
    op.add_argument("--speed", type=finite_positive_float,
                    help="m/s (default: the robots' top wheel speed, 0.5)")
    op.add_argument("--dwell", type=finite_non_negative_float, default=0.0,
                    help="s per inspection (default 0)")
    op.add_argument("--time-limit", type=finite_positive_float, default=60.0, metavar="S",
                    help="solver time limit per instance in s (default 60)")
    op.add_argument("--work-limit", type=finite_positive_float, metavar="W",
                    help="CP-SAT deterministic work limit per instance: results that do not "
                    "depend on the machine's load (default: none, the time limit rules)")
    op.add_argument("--solver", choices=("auto", "cpsat", "highs"), default="auto",
                    help="auto (default): CP-SAT when OR-Tools is installed, else HiGHS")
    op.add_argument("--hold", choices=("inspection", "claim"), default="inspection",
                    help="task rule: inspection (default; one robot inspects a task at a "
                    "time) or claim (the simulator's: one holder per task from its claim to "
                    "the end of its inspection; the optimum bounds the simulator from below)")
    op.add_argument("--tasks", type=_task_counts, metavar="N[,N...]",
                    help="with --grid: only the worlds with these task counts, e.g. 6,12")
    op.add_argument("--refine", action="store_true",
                    help="with --grid: solve again, with --time-limit and --work-limit, the "
                    "rows of --out not proven optimal (of --tasks only, when given), each with "
                    "its own dwell and hold; the rows record their limits")
    op.add_argument("--rebound", action="store_true",
                    help="with --grid: raise the bound of every row of --out to the cheap "
                    "proven bounds of this version (baselines.optimal.bounds; no solver), "
                    "proving the rows they close")
    op.add_argument("--linearization", type=int, choices=(0, 1, 2),
                    help="one instance or --refine: CP-SAT's linearization level (default 2 under "
                    "--hold inspection, 0 under claim; 2 proves some claim instances that 0 "
                    "leaves open)")
    op.add_argument("--cluster", type=_task_counts, metavar="K[,K...]",
                    help="--hold claim, one instance or --refine: where the solve leaves a gap, "
                    "raise the bound with relaxations restricted to every subset of K tasks "
                    "(baselines.optimal.cluster; 2 proved the 7 6-task rows left open)")
    op.add_argument("--team", type=_team, metavar="JSON",
                    help="a heterogeneous team (one instance only): the env's team section "
                    "as JSON, e.g. '{\"speeds\": [0.5, 0.3], \"sensors\": [[\"camera\"], "
                    "[\"thermal\"]]}'; the task file's sensor and confidence columns count "
                    "(solved by HiGHS)")
    op.add_argument("--json", action="store_true", help="print the result as JSON")
    op.set_defaults(handler=_optimal)
