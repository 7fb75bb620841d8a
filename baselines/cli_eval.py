"""``mrta evaluate`` and ``mrta make-worlds``: the evaluation side of the command line.

Every argument is checked before any run starts, and a bad one gets one line naming it: paths
(``--out`` must be a folder that can be written, ``--worlds-dir`` a folder whose every task
file reads and makes a possible world), values (``--max-time`` finite and positive), the
model (its recorded SHA-256, see :mod:`policies.learned.trust`), the scenario axes
(``--motion``, ``--coordination``, ``--radio-loss``, ``--radio-latency``, ``--radio-range``,
``--failures``, ``--failure-time``; see :mod:`baselines.axes`) and the scenario kinds
(``--scenario``, :data:`baselines.scenarios.KINDS`: the grid's allocators on each kind's
shipped worlds, with its objective, into ``OUT/scenario_runs.csv``; a section and a figure
per kind in the report).
"""

from __future__ import annotations

import argparse
import hashlib
import json
import os
import sys
from collections.abc import Callable
from pathlib import Path
from typing import Any

from . import axes as ax
from .axes import AxisError
from .cli_axes import (
    coordination_list,
    failure_time,
    failures_list,
    latency_list,
    loss_list,
    motion_list,
    range_list,
)
from .cli_types import (
    config_value,
    existing_file,
    int_at_most,
    name_flag,
    output_folder,
    positive_int,
    seed,
)
from .grid import GRIDS, GridSpec, named_grid, parse_int_list, parse_name_list
from .worlds import (
    SCENARIOS,
    SHIPPED_SEED,
    TIERS,
    WORLDS_PER_TIER,
    find_worlds,
    generate_worlds,
)

# the env config keys the flags of evaluate set (for a ConfigError of the preflight)
EVALUATE_FLAGS = {"num_robots": "--robots", "max_time": "--max-time"}


def _typed(parse: Callable[[str], Any]) -> Callable[[str], Any]:
    def convert(text: str) -> Any:
        try:
            return parse(text)
        except ValueError as exc:
            raise argparse.ArgumentTypeError(str(exc)) from None
    convert.__name__ = parse.__name__
    return convert


def _policies(text: str) -> tuple[str, ...]:
    from policies import ALLOCATORS

    return parse_name_list(text, ALLOCATORS)


def _directory(text: str) -> str:
    if not text.strip() or not Path(text).is_dir():
        raise argparse.ArgumentTypeError(f"expected a folder of task files, got {text!r} "
                                         "(not a folder)")
    return text


def default_out(spec: GridSpec, grid: str) -> Path:
    """The default ``--out`` of a grid: ``out/eval-<grid>-<hash>``, the hash (8 hex digits)
    of everything the grid holds, so that two different grids never share a folder and the
    same command always finds its own."""
    blob = json.dumps(spec.identity(), sort_keys=True, default=str).encode()
    return Path("out") / f"eval-{grid}-{hashlib.sha1(blob).hexdigest()[:8]}"


def grid_from_args(args: argparse.Namespace) -> GridSpec:
    """The grid the flags describe: ``--grid`` defaults, then each flag given."""
    tasks, worlds = args.tasks, args.worlds
    if args.worlds_dir is not None:
        try:
            found = find_worlds(args.worlds_dir, tasks)
        except FileNotFoundError as exc:
            raise FileNotFoundError(f"--worlds-dir: {exc}") from None
        if not found:
            raise FileNotFoundError(f"--worlds-dir: no task files (*.csv) in {args.worlds_dir}")
        tasks = tasks or tuple(found)
        worlds = worlds or min(len(found[n]) for n in tasks)
    env = {"max_time": args.max_time} if args.max_time is not None else {}
    axes = {"motion": args.motion, "coordination": args.coordination,
            "radio_loss": args.radio_loss, "radio_latency": args.radio_latency,
            "radio_range": args.radio_range, "failures": args.failures,
            "failure_time": args.failure_time}
    options = {"learned": _model_options(args)} if args.model is not None else None
    return named_grid(args.grid, policies=args.policies, robots=args.robots, tasks=tasks,
                      worlds=worlds, worlds_dir=args.worlds_dir, seed=args.seed, env=env,
                      options=options, **axes)


def _model_options(args: argparse.Namespace) -> dict[str, Any]:
    """The learned allocator's options for ``--model`` (checked: the grid runs ``learned``,
    and the model matches its recorded SHA-256 unless ``--trust-model``)."""
    from policies import canonical_name
    from policies.learned.trust import verify_model

    names = args.policies if args.policies is not None else GRIDS[args.grid]["policies"]
    if "learned" not in {canonical_name(n) for n in names}:
        raise ValueError("--model is the learned allocator's model: add learned to "
                         "--policies")
    try:
        verify_model(args.model, trust=args.trust_model)
    except ValueError as exc:
        raise ValueError(f"--model {exc}") from None
    options: dict[str, Any] = {"path": str(Path(args.model).resolve())}
    if args.trust_model:
        options["trust"] = True
    return options


def _jobs_text(args: argparse.Namespace, runs: int) -> tuple[int, str]:
    """The worker processes of the sweep (:func:`baselines.workers.worker_count`: at most
    one per run and per core) and how the header says it."""
    from .workers import worker_count

    cores = os.cpu_count() or 1
    asked = args.jobs or cores
    if args.backend == "serial" or (args.backend == "ray" and args.address):
        return asked, f"{asked} job(s)"
    jobs = worker_count(asked, runs, cores)
    if args.jobs is not None and jobs < args.jobs:
        return jobs, (f"{jobs} job(s) (--jobs {args.jobs} capped at min(jobs, runs {runs}, "
                      f"cores {cores}))")
    return jobs, f"{jobs} job(s)"


def scenario_allocators(args: argparse.Namespace, spec: GridSpec
                        ) -> dict[str, tuple[str, ...]]:
    """For ``--scenario``: each kind -> the grid's allocators that handle its features.
    Checked before any run (ValueError naming the flag): the kinds' shipped worlds have the
    grid's tiers and worlds, the grid runs with ``coordination`` ideal (the scenario worlds
    are refused in the distributed mode) and without ``--worlds-dir``; an allocator named in
    ``--policies`` that does not handle a kind is refused; one of the grid's defaults that
    does not is skipped, with one line on stderr per kind naming those skipped."""
    from .scenarios import check_suite, unsupported

    kinds = args.scenario or ()
    if not kinds:
        return {}
    if args.worlds_dir is not None:
        raise ValueError("--scenario runs on the shipped worlds of each kind: leave out "
                         "--worlds-dir")
    if tuple(spec.coordination) != ("ideal",):
        raise ValueError("--scenario: the scenario worlds run with --coordination ideal only "
                         "(priorities, deadlines and speeds are refused in the distributed "
                         "mode)")
    check_suite(kinds, spec.robots, spec.tasks, spec.worlds, flag="--scenario")
    out: dict[str, tuple[str, ...]] = {}
    for kind in kinds:
        skip = unsupported(kind, spec.policies)
        if skip and args.policies is not None:
            raise ValueError(f"--scenario {kind}: {', '.join(skip)} do(es) not handle the "
                             f"features of its worlds; leave them out of --policies")
        if skip:
            print(f"mrta evaluate: --scenario {kind}: skipping {', '.join(skip)} (they do "
                  "not handle its features)", file=sys.stderr)
        out[kind] = tuple(n for n in spec.policies if n not in skip)
    return out


def _run_scenarios(args: argparse.Namespace, spec: GridSpec, kinds: dict[str, tuple[str, ...]],
                   out: Path) -> None:
    """Run each kind's allocators on its shipped worlds (every motion model of the grid, the
    grid's robots, tiers, worlds and seed) into ``out/scenario_runs.csv``; without
    ``--scenario`` remove a ``scenario_runs.csv`` an earlier command left, so that the report
    describes this command."""
    from .scenarios import SCENARIO_CSV, run_suite, write_rows

    path = out / SCENARIO_CSV
    if not kinds:
        if path.is_file():
            path.unlink()
        return
    rows = []
    for motion in spec.motion:
        for kind, names in kinds.items():
            rows += run_suite([kind], spec.robots, spec.tasks, spec.worlds, motion=motion,
                              allocators=names, seed=spec.seed,
                              max_time=float(spec.env.get("max_time", 1800.0)),
                              variants=("aware",))
    out.mkdir(parents=True, exist_ok=True)
    write_rows(rows, path)
    print(f"{len(rows)} scenario runs ({', '.join(kinds)}) in {path}", file=sys.stderr)


def _evaluate(args: argparse.Namespace) -> int:
    from .evaluate import evaluate_plan
    from .runner import plan_sweep
    from .workers import SweepTerminated, terminate_on_sigterm

    try:
        if args.address is not None and args.backend != "ray":
            raise ValueError(f"--address {args.address!r} is a Ray cluster's address: give it "
                             "with --backend ray")
        spec = grid_from_args(args)
        out = Path(args.out) if args.out is not None else default_out(spec, args.grid)
        if args.report_only:
            return _report_only(out)
        kinds = scenario_allocators(args, spec)
        plan = plan_sweep(spec, out, args.force)
    except AxisError as exc:
        print(f"mrta evaluate: {exc.flag}: {exc.detail}", file=sys.stderr)
        return 2
    except (FileNotFoundError, ValueError) as exc:
        print(f"mrta evaluate: {name_flag(str(exc), EVALUATE_FLAGS)}", file=sys.stderr)
        return 2
    jobs, jobs_text = _jobs_text(args, len(plan.runs))
    print(f"{len(plan.runs)} runs: {', '.join(spec.policies)} x robots {list(spec.robots)} x "
          f"tasks {list(spec.tasks)} x {spec.worlds} worlds{_axes_text(spec)}; {jobs_text}, "
          f"backend {args.backend}; results in {out}/", file=sys.stderr)
    try:
        _run_scenarios(args, spec, kinds, out)
        with terminate_on_sigterm():
            outputs = evaluate_plan(plan, jobs=jobs, backend=args.backend,
                                    address=args.address, progress=not args.no_progress)
    except (ImportError, RuntimeError, FileNotFoundError, ValueError) as exc:
        print(f"mrta evaluate: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt as exc:
        term = isinstance(exc, SweepTerminated)
        done = _rows_kept(out)
        print(f"\n{'terminated (SIGTERM)' if term else 'interrupted'}: {done} finished runs "
              f"kept in {out}/runs and listed in {out}/runs.csv; run the same command again "
              "to resume", file=sys.stderr)
        return 143 if term else 130
    _print_outputs(outputs)
    return 0


def _axes_text(spec: GridSpec) -> str:
    """`` x motion [...] x ...`` for each axis with more than its default value."""
    parts = []
    for axis in ax.AXES:
        values = list(getattr(spec, axis))
        if values != [ax.DEFAULTS[axis]]:
            shown = ["unlimited" if v is None else v for v in values]
            parts.append(f" x {axis.replace('_', ' ')} {shown}")
    if any(spec.failures):
        parts.append(f" (robots 1..k fail at {spec.failure_time:g} s)")
    return "".join(parts)


def _rows_kept(out: Path) -> int:
    from .results import read_csv

    try:
        return len(read_csv(out / "runs.csv"))
    except (OSError, ValueError):
        return 0


def _print_outputs(outputs: Any) -> None:
    print(outputs.summary_md.read_text(encoding="utf-8"))
    s = outputs.sweep
    print(f"{s.ran} runs done, {s.skipped} resumed from earlier, {s.failed} failed, in "
          f"{outputs.wall_time:.0f} s")
    print(f"rows: {s.runs_csv} and {s.robots_csv} (config: {s.config_json})")
    print(f"summary: {outputs.summary_csv}, {outputs.summary_md}")
    print(f"report: {outputs.report_md}")
    print(f"figures ({len(outputs.figures)}, PNG and SVG): {outputs.figures[0].parent}/"
          if outputs.figures else "figures: none")


def _report_only(out: Path) -> int:
    from .evaluate import cpu_seconds, write_outputs
    from .lock import output_lock
    from .results import read_runs_table
    from .runner import check_output_folder, package_version

    runs_csv = out / "runs.csv"
    if not runs_csv.is_file():
        print(f"mrta evaluate: --report-only needs {runs_csv} from an earlier sweep",
              file=sys.stderr)
        return 2
    try:
        check_output_folder(out)
        runs = read_runs_table(runs_csv)
        # what the rows themselves tell of the sweep (its wall time was not kept)
        context = {"rebuilt from": f"{runs_csv} (no runs made)",
                   "mrta version of this rebuild": package_version(),
                   "CPU time of all runs listed": f"{cpu_seconds(runs):.0f} s"}
        if (out / "config.json").is_file():
            context["config"] = "config.json beside this report"
        with output_lock(out):
            summary_csv, summary_md, report, figures = write_outputs(runs_csv, out, context,
                                                                     runs=runs)
    except (OSError, RuntimeError, ValueError) as exc:
        print(f"mrta evaluate: --report-only: {exc}", file=sys.stderr)
        return 2
    print(summary_md.read_text(encoding="utf-8"))
    print(f"summary: {summary_csv}, {summary_md}\nreport: {report}")
    print(f"figures ({len(figures)}, PNG and SVG): {out / 'figures'}/")
    return 0


def add_evaluate(sub: argparse._SubParsersAction) -> None:
    """The ``evaluate`` subcommand."""
    ev = sub.add_parser("evaluate", help="run a grid of allocators; write rows, summary, "
                        "figures and report",
                        description="Run every allocator on every (robots, tasks, world) "
                        "point of a grid in parallel, then write runs.csv, robots.csv, "
                        "summary.csv/.md, the thesis's figures and report.md into --out. "
                        "Resumable: run the same command again after an interruption.")
    ev.add_argument("--grid", choices=sorted(GRIDS), default="small",
                    help=f"defaults: small = {len(GRIDS['small']['policies'])} allocators "
                    "x robots 5,10 x tasks 6,12 x 2 worlds; thesis = robots 5,10,15,20 x "
                    "tasks 6,12,18,24 x 10 worlds")
    ev.add_argument("--policies", type=_typed(_policies), help="comma-separated allocators")
    ev.add_argument("--robots", type=_typed(parse_int_list), help="team sizes, e.g. 5,10")
    ev.add_argument("--tasks", type=_typed(parse_int_list), help="task tiers, e.g. 6,12")
    ev.add_argument("--worlds", type=positive_int, help="worlds per tier")
    ev.add_argument("--worlds-dir", type=_directory,
                    help="folder of task files to use instead of the shipped worlds")
    ev.add_argument("--jobs", type=positive_int, help="worker processes (default: all cores)")
    ev.add_argument("--backend", choices=("process", "ray", "serial"), default="process",
                    help="process pool (default), a Ray cluster, or this process")
    ev.add_argument("--address", help="Ray cluster address (default: a local Ray)")
    ev.add_argument("--seed", type=seed, default=0, help="grid seed for the episodes")
    ev.add_argument("--max-time", type=config_value("max_time"),
                    help="episode time limit in s (default 1800; at least one control "
                    "period, 0.1 s)")
    _add_axis_options(ev)
    ev.add_argument("--scenario", type=_typed(_kinds), metavar="KIND[,KIND]",
                    help="scenario kinds (" + ", ".join(_kind_names()) + "): also run the "
                    "grid's allocators that handle each kind on its shipped worlds with its "
                    "objective (each --motion, ideal coordination), into "
                    "OUT/scenario_runs.csv, with a report section and a figure per kind; "
                    "allocators of the default list that do not handle a kind are skipped "
                    "(one line names them), ones named in --policies refused")
    _add_model_options(ev)
    ev.add_argument("--out", type=output_folder,
                    help="output folder (default out/eval-GRID-HASH, HASH from the grid's "
                    "content, so that different grids never share a folder)")
    ev.add_argument("--force", action="store_true",
                    help="run into an --out that holds another grid (its runs.csv, summary "
                    "and figures then describe only this grid)")
    ev.add_argument("--no-progress", action="store_true", help="no progress bar")
    ev.add_argument("--report-only", action="store_true",
                    help="run nothing: rebuild summary, figures and report from OUT/runs.csv")
    ev.set_defaults(handler=_evaluate)


def _add_axis_options(ev: argparse.ArgumentParser) -> None:
    """The scenario axes of ``evaluate`` (:mod:`baselines.axes`): motion, coordination,
    radio loss, latency (s) and range (m), failures and their time (s)."""
    from mrta_env.config import MOTION_MODELS

    models = "; ".join(f"{m.name}: {m.summary}" for m in MOTION_MODELS.values())
    ev.add_argument("--motion", type=motion_list, metavar="M[,M]",
                    help=f"motion models, an axis (default physics; {models}; mrta bench "
                    "motion compares their speeds)")
    ev.add_argument("--coordination", type=coordination_list, metavar="C[,C]",
                    help="coordination modes, an axis: ideal (default; every robot knows the "
                    "truth) and/or distributed (each robot runs its own allocator on its own "
                    "belief, over the radio; every allocator needs a distributed protocol, "
                    "lookahead has none)")
    ev.add_argument("--radio-loss", type=loss_list, metavar="P[,P...]",
                    help="radio loss probabilities in [0, 1), an axis (default 0)")
    ev.add_argument("--radio-latency", type=latency_list, metavar="S[,S...]",
                    help="radio latencies in s, an axis (default 0)")
    ev.add_argument("--radio-range", type=range_list, metavar="M[,M...]",
                    help="radio ranges in m, an axis; inf = unlimited (default)")
    ev.add_argument("--failures", type=failures_list, metavar="K[,K...]",
                    help="robots that fail, an axis (default 0): with K, robots 1..K "
                    "(corobot_1 .. corobot_K) fail at --failure-time; K must be below every "
                    "team size")
    ev.add_argument("--failure-time", type=failure_time, metavar="S",
                    help=f"when the --failures robots fail, s (default "
                    f"{ax.DEFAULT_FAILURE_TIME:g})")


def _add_model_options(ev: argparse.ArgumentParser) -> None:
    """The learned allocator's model of ``evaluate`` and whether to trust it."""
    ev.add_argument("--model", type=existing_file, metavar="FILE",
                    help="model of the learned allocator (default: the one that ships): "
                    "weights (.safetensors, read without unpickling; a recorded SHA-256 "
                    "beside it must match) or a version-1 zip, which is unpickled and can "
                    "run any code in it, so it must match the SHA-256 recorded beside it "
                    "(ZIP.sha256); its content is part of the run keys")
    ev.add_argument("--trust-model", action="store_true",
                    help="load --model even without a matching recorded SHA-256 (only for "
                    "files you trust)")


def _scenarios(args: argparse.Namespace) -> int:
    from . import scenarios as sc

    try:
        sc.check_suite(args.kinds, args.robots, args.tasks, args.worlds)
    except ValueError as exc:
        print(f"mrta scenarios: {exc}", file=sys.stderr)
        return 2
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    rows = sc.run_suite(args.kinds, args.robots, args.tasks, args.worlds, motion=args.motion,
                        allocators=args.policies or sc.ALLOCATORS, seed=args.seed,
                        max_time=args.max_time, progress=not args.no_progress)
    sc.write_rows(rows, out / "scenario_runs.csv")
    text = sc.report(rows)
    (out / "scenario_report.md").write_text(text + "\n", encoding="utf-8")
    sc.figure(rows, out / "scenario_objectives.png")
    print(text)
    print(f"rows: {out / 'scenario_runs.csv'}; report: {out / 'scenario_report.md'}; "
          f"figure: {out / 'scenario_objectives.png'}")
    return 0


def _kind_names() -> tuple[str, ...]:
    """The registered scenario kinds (:data:`baselines.scenarios.KINDS`)."""
    from .scenarios import KINDS

    return tuple(KINDS)


def _kinds(text: str) -> tuple[str, ...]:
    """``"priorities,deadlines"`` -> the kinds; ValueError naming an unknown one or one
    listed twice."""
    known = _kind_names()
    kinds = tuple(k.strip() for k in text.split(",") if k.strip())
    bad = [k for k in kinds if k not in known]
    if bad or not kinds:
        raise ValueError(f"expected scenario kinds from {', '.join(known)}; got {text!r}")
    if len(set(kinds)) != len(kinds):
        raise ValueError(f"a scenario kind is listed twice in {text!r}")
    return kinds


def add_scenarios(sub: argparse._SubParsersAction) -> None:
    """The ``scenarios`` subcommand: the scenario suite's evaluation."""
    from .scenarios import ALLOCATORS, KINDS

    sc = sub.add_parser("scenarios", help="the scenario suite: every allocator, priority-aware "
                        "and blind, on the priority, deadline, heterogeneous and discovery "
                        "worlds",
                        description="Run every allocator (and its priority-blind version, "
                        "NAME[priority_aware=False]) on the shipped worlds of each scenario "
                        "kind with its objective (priorities: weighted_completion; deadlines: "
                        "missed_weighted; heterogeneous: makespan, with a team of mixed "
                        "speeds and sensor types, aware only; discovery: makespan, every "
                        "task hidden until a robot finds it, aware only); allocators that "
                        "do not handle a kind are recorded as refused. Writes "
                        "scenario_runs.csv, scenario_report.md and scenario_objectives.png "
                        "into --out.")
    sc.add_argument("--kinds", type=_typed(_kinds), default=tuple(KINDS),
                    help=f"scenario kinds (default {','.join(KINDS)})")
    sc.add_argument("--policies", type=_typed(lambda t: parse_name_list(t, ALLOCATORS)),
                    help=f"allocators (default {','.join(ALLOCATORS)})")
    sc.add_argument("--robots", type=_typed(parse_int_list), default=(5, 10),
                    help="team sizes (default 5,10)")
    sc.add_argument("--tasks", type=_typed(parse_int_list), default=(12, 24),
                    help="task tiers (default 12,24)")
    sc.add_argument("--worlds", type=positive_int, default=10, help="worlds per tier (10)")
    sc.add_argument("--motion", choices=("kinematic", "physics"), default="kinematic",
                    help="motion model (default kinematic)")
    sc.add_argument("--seed", type=seed, default=0, help="episode seed (default 0)")
    sc.add_argument("--max-time", type=config_value("max_time"), default=1800.0,
                    help="episode time limit in s (default 1800)")
    sc.add_argument("--out", required=True, type=output_folder, help="output folder")
    sc.add_argument("--no-progress", action="store_true", help="no progress lines")
    sc.set_defaults(handler=_scenarios)


MAX_PER_TIER = 1000  # worlds per tier that make-worlds writes at most (the thesis has 10)


def _make_worlds(args: argparse.Namespace) -> int:
    from mrta_env.sim.placement import packing_bound

    bound = packing_bound((10.0, 10.0), 1.0, 2.0)
    too_many = [n for n in args.tiers if n > bound]
    if too_many:
        print(f"mrta make-worlds: --tiers {','.join(map(str, too_many))}: at most {bound} "
              "tasks fit the thesis's 20 x 20 m arena 2 m apart and 1 m from the walls "
              "(Oler's packing bound), and random placement gets stuck before that",
              file=sys.stderr)
        return 2
    try:
        paths = generate_worlds(args.out, seed=args.seed, tiers=args.tiers,
                                per_tier=args.per_tier, scenario=args.scenario)
    except ValueError as exc:
        print(f"mrta make-worlds: --tiers {','.join(map(str, args.tiers))}: {exc}",
              file=sys.stderr)
        return 2
    kind = "" if args.scenario == "thesis" else f", scenario {args.scenario}"
    print(f"{len(paths)} worlds written to {args.out}/ ({paths[0].name} .. {paths[-1].name}), "
          f"seed {args.seed}{kind}")
    return 0


def add_make_worlds(sub: argparse._SubParsersAction) -> None:
    """The ``make-worlds`` subcommand."""
    mw = sub.add_parser("make-worlds", help="write a new set of thesis worlds (task files)",
                        description="Write task files by the thesis's rules (4.3): "
                        "coordinates to the hundredths, at least 1 m from the walls, at "
                        "least 2 m apart, 3 to 5 inspections; one file per world, named "
                        "tNN_wKK.csv. The shipped worlds are --seed 2013.")
    mw.add_argument("--out", required=True, type=output_folder,
                    help="folder to write into (created)")
    mw.add_argument("--seed", type=seed, default=SHIPPED_SEED,
                    help=f"seed (default {SHIPPED_SEED}, the shipped worlds)")
    mw.add_argument("--tiers", type=_typed(parse_int_list), default=TIERS,
                    help="task counts, default 6,12,18,24")
    mw.add_argument("--per-tier", type=int_at_most(MAX_PER_TIER), default=WORLDS_PER_TIER,
                    help=f"worlds per tier (default {WORLDS_PER_TIER}, at most {MAX_PER_TIER})")
    mw.add_argument("--scenario", choices=tuple(SCENARIOS), default="thesis",
                    help="kind of world: thesis (default); priorities (each task's priority "
                    "1, 2 or 4, uniformly); deadlines (priorities and an absolute deadline "
                    "uniform in 60 .. 60 + 10 n s for n tasks); discovery (the thesis "
                    "worlds as they are, run with tasks hidden until found). The same seed "
                    "gives the "
                    "thesis world's positions and inspections; the shipped suites are "
                    "--seed 2013 (mrta_env/worlds/scenarios/)")
    mw.set_defaults(handler=_make_worlds)
