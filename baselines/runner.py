"""Run a grid: one episode per :class:`RunSpec`, in parallel, resumable.

Backends: ``serial`` (this process), ``process`` (a process pool, the default) and ``ray``
(a Ray cluster, the optional ``ray`` extra). Workers only compute; this process writes every
shard (:class:`baselines.results.ResultStore`), so a sweep stopped at any moment (Ctrl-C,
SIGKILL, a lost node) keeps every finished run and loses only the runs in flight. Running the
same grid into the same folder again skips what is done. A run's key names everything that
makes it (allocator, grid point, world content, seed, env overrides, the code of the env and
the allocators), so runs of changed code are run afresh, never mixed with stale ones.

A sweep is one pass. :func:`plan_sweep` builds a :class:`SweepPlan` once: the grid expanded,
every world checked for every team size (:func:`preflight`), the output folder checked to be
one the sweep can write (:func:`check_output_folder`) and to hold this grid or none
(:func:`check_same_grid`: another grid is refused unless ``force``,
:class:`GridMismatchError`). :func:`hold_folder` then takes the folder's lock once
(:mod:`baselines.lock`: a second sweep into the same folder is refused) and
:func:`run_plan` runs what is not done yet; :func:`run_grid` does the three. The process pool
starts at most one worker per run to do and per core, its workers end with their parent, a
worker killed mid-run (``kill -9``) costs a rerun of that run, not the sweep, and an
interrupted sweep (Ctrl-C, SIGTERM) stops its workers and still writes ``runs.csv``
(:mod:`baselines.workers`).
"""

from __future__ import annotations

import contextlib
import hashlib
import json
import os
import platform
import sys
import time
import traceback
from collections.abc import Callable, Iterator, Sequence
from dataclasses import asdict, dataclass, field
from importlib import metadata
from pathlib import Path
from typing import Any

from .grid import GridSpec, RunSpec, code_fingerprint, expand, grid_identity
from .results import ROBOTS_CSV, RUNS_CSV, SHARDS, ResultStore, atomic_write_text, make_rows

BACKENDS = ("serial", "process", "ray")
CONFIG_JSON = "config.json"
Result = tuple[dict[str, Any], list[dict[str, Any]]]


def run_one(spec: RunSpec) -> Result:
    """Run one episode and return its run row and robot rows. An exception in the env or
    the allocator becomes a row with ``error`` set (never raised)."""
    import policies

    from .measures import episode_measures

    start, cpu = time.perf_counter(), time.process_time()
    try:
        world = ({"tasks": list(spec.task_specs)} if spec.task_specs
                 else {"task_file": spec.world_file})
        allocator = policies.make_allocator(spec.allocator, **dict(spec.options))
        # the env carries out the allocator's rules (auto_retire), then the grid's overrides
        # and the run's scenario axes (motion, coordination, radio, failures)
        env = policies.make_env(allocator, num_robots=spec.robots, **world, **spec.run_env())
        metrics = policies.rollout(env, allocator, seed=spec.seed)
        ideal = env.config.coordination == "ideal"
        env.close()
        # extra columns: the allocator's decision stats (the team-wide allocator's; in the
        # distributed mode per-robot protocols decide, so they are left empty) and the
        # episode's path measures
        stats = policies.allocator_stats(allocator) if ideal else {}
        metrics = {**metrics, **stats, **episode_measures(metrics)}
    except Exception as exc:  # noqa: BLE001 - recorded in the row, the sweep goes on
        last = traceback.extract_tb(exc.__traceback__)[-1]
        where = f"{Path(last.filename).name}:{last.lineno}"
        return make_rows(spec, None, time.perf_counter() - start,
                         error=f"{type(exc).__name__}: {exc} ({where})",
                         cpu_time=time.process_time() - cpu)
    return make_rows(spec, metrics, time.perf_counter() - start,
                     cpu_time=time.process_time() - cpu)


def package_version() -> str:
    """The installed mrta version (or ``mrta_env.__version__`` from a source tree)."""
    try:
        return metadata.version("mrta")
    except metadata.PackageNotFoundError:
        import mrta_env

        return mrta_env.__version__


def env_config(spec: GridSpec) -> dict[str, Any]:
    """The full :class:`mrta_env.EnvConfig` of the grid's runs (robots and tasks aside) at
    the axes' defaults; each run's setting of the axes (``grid`` in ``config.json``, and the
    row) overrides ``motion``, ``coordination``, ``radio`` and ``faults.schedule``."""
    import mrta_env

    cfg = mrta_env.make_config(num_robots=1, tasks=[{"x": 0.0, "y": 0.0, "inspections": 1}],
                               **dict(spec.env))
    d = asdict(cfg)
    for key in ("num_robots", "tasks", "task_file"):
        d.pop(key)
    return d


def write_config(out: Path, spec: GridSpec, runs: Sequence[RunSpec]) -> Path:
    """``config.json``: the grid, the env config, the worlds (name and hash), versions."""
    import numpy
    import pymunk

    worlds = sorted({(Path(r.world_file).name, r.world_hash) for r in runs})
    info = {
        "mrta_version": package_version(),
        "code_fingerprint": runs[0].code if runs else code_fingerprint(),
        "grid": spec.to_dict(),
        "env_config": env_config(spec),
        "worlds": [{"file": f, "sha1_10": h} for f, h in worlds],
        "runs": len(runs),
        "python": platform.python_version(),
        "numpy": numpy.__version__,
        "pymunk": pymunk.version,
        "platform": platform.platform(),
    }
    path = out / CONFIG_JSON
    atomic_write_text(path, json.dumps(info, indent=2, default=str) + "\n")
    return path


class GridMismatchError(ValueError):
    """The output folder holds the results of another grid."""


def _plain(value: Any) -> Any:
    return json.loads(json.dumps(value, default=str))


def check_same_grid(out: Path, spec: GridSpec, force: bool = False) -> None:
    """Refuse to run ``spec`` into ``out`` when the folder's ``config.json`` records another
    grid, unless ``force`` (then ``runs.csv`` and the summary list only this grid's runs;
    the other grid's shards stay in ``runs/`` and are reused where keys match)."""
    path = out / CONFIG_JSON
    if force or not path.is_file():
        return
    try:
        there = grid_identity(json.loads(path.read_text(encoding="utf-8"))["grid"])
    except (OSError, ValueError, KeyError, TypeError, AttributeError):
        raise GridMismatchError(f"{path} cannot be read, so it is unknown which grid {out} "
                                "holds; give another --out, or --force to run this grid "
                                "there") from None
    here = _plain(spec.identity())
    differ = [k for k in sorted(set(here) | set(there)) if here.get(k) != there.get(k)]
    if differ:
        what = "; ".join(f"{k}: {there.get(k)!r} there, {here.get(k)!r} here" for k in differ)
        raise GridMismatchError(f"{out} holds the results of another grid ({what}); give "
                                "another --out, or --force to run this grid there (its "
                                "runs.csv then lists only this grid's runs)")


def preflight(runs: Sequence[RunSpec]) -> None:
    """Check every world of ``runs`` for every team size before any run starts: the env
    config of each distinct (world, team size, setting) is built and its scenario checked
    (tasks reachable, inspections possible, start poses free, the team's memory), so that an
    impossible world is a :class:`mrta_env.ConfigError` naming its file and line now, not an
    error row later. The runs themselves build their configs in their workers."""
    import mrta_env
    from mrta_env.sim.scenario import build_scenario

    seen = set()
    for r in runs:
        env = r.run_env()
        ident = (r.world_file, r.world_hash, r.robots, repr(sorted(env.items())))
        if ident in seen:
            continue
        seen.add(ident)
        world: dict[str, Any] = {"task_file": r.world_file} if Path(r.world_file).is_file() \
            else {"tasks": list(r.task_specs)}
        build_scenario(mrta_env.make_config(num_robots=r.robots, **world, **env))


# what a sweep writes into its folder: files, and folders
OUTPUT_FILES = (CONFIG_JSON, RUNS_CSV, ROBOTS_CSV, "summary.csv", "summary.md", "report.md")
OUTPUT_FOLDERS = (SHARDS, "figures")


def check_output_folder(out: Path) -> None:
    """Refuse (ValueError naming it) an ``out`` that is a file, or that holds something of
    the wrong kind where the sweep writes (a folder named ``config.json``, a file named
    ``runs``, ...), before any run."""
    if out.exists() and not out.is_dir():
        raise ValueError(f"the output folder (--out) {out} is a file, expected a folder")
    for name in OUTPUT_FILES:
        if (out / name).exists() and not (out / name).is_file():
            raise ValueError(f"the output folder (--out) {out}: {out / name} is not a file, so "
                             "the sweep cannot write it; move it away or give another --out")
    for name in OUTPUT_FOLDERS:
        if (out / name).exists() and not (out / name).is_dir():
            raise ValueError(f"the output folder (--out) {out}: {out / name} is not a folder, "
                             "so the sweep cannot write into it; move it away or give another "
                             "--out")


def _stamp(out: Path) -> str:
    """What the grid check saw of ``out``'s ``config.json``: the SHA-1 of its bytes, or ""."""
    try:
        return hashlib.sha1((out / CONFIG_JSON).read_bytes()).hexdigest()
    except FileNotFoundError:
        return ""


@dataclass(frozen=True)
class SweepPlan:
    """A sweep checked and ready to run, built once by :func:`plan_sweep`: the grid, its
    runs (expanded once, every world preflighted), the output folder (checked to hold this
    grid, or ``force``) and what that check saw of the folder's ``config.json``
    (``stamp``: its SHA-1, "" when absent), which :func:`hold_folder` compares once it holds
    the folder's lock, so that a grid written there in between is refused, not mixed in."""

    spec: GridSpec
    runs: tuple[RunSpec, ...]
    out: Path
    force: bool = False
    stamp: str = ""


def plan_sweep(spec: GridSpec, out_dir: str | os.PathLike[str], force: bool = False,
               code: str | None = None) -> SweepPlan:
    """Expand ``spec`` (``code``: the fingerprint for the keys, None: this code's), check
    every world (:func:`preflight`), the output folder (:func:`check_output_folder`) and that
    the folder holds this grid or none (:func:`check_same_grid`, unless ``force``); nothing
    is written. Raises :class:`mrta_env.ConfigError`, ValueError,
    :class:`GridMismatchError` or FileNotFoundError naming what is wrong."""
    out = Path(out_dir)
    check_output_folder(out)
    runs = tuple(expand(spec, code))
    preflight(runs)
    stamp = _stamp(out)
    check_same_grid(out, spec, force)
    return SweepPlan(spec, runs, out, force, stamp)


@contextlib.contextmanager
def hold_folder(plan: SweepPlan) -> Iterator[Path]:
    """Hold the lock of ``plan.out`` (:mod:`baselines.lock`; taken once per sweep, and not
    re-entrant) for the block, after checking that the folder's ``config.json`` is still
    the one the plan checked. Raises :class:`baselines.lock.OutputLockedError` when another
    sweep holds the folder, :class:`GridMismatchError` when its grid changed since."""
    from .lock import output_lock  # the sweep's, not part of a run's result

    with output_lock(plan.out) as path:
        if _stamp(plan.out) != plan.stamp:
            raise GridMismatchError(f"{plan.out / CONFIG_JSON} changed while this sweep was "
                                    "being planned (another sweep?); run the command again")
        yield path


def _serial(specs: Sequence[RunSpec], jobs: int, address: str | None) -> Iterator[Result]:
    for spec in specs:
        yield run_one(spec)


def _run_in_worker(spec: RunSpec) -> Result:
    """:func:`run_one`, looked up when the worker calls it (what the pool pickles is this
    function's name, so that a replaced ``run_one``, a test's, runs in forked workers)."""
    return run_one(spec)


def _process(specs: Sequence[RunSpec], jobs: int, address: str | None) -> Iterator[Result]:
    from .workers import WorkerDied, run_supervised  # the sweep's, not part of a run's result

    for spec, result in run_supervised(_run_in_worker, specs, jobs, label=lambda s: s.key):
        if isinstance(result, WorkerDied):
            result = make_rows(spec, None, 0.0, error=(
                f"WorkerDied: the worker process running it died ({result.describe()}) in "
                f"each of {result.attempts} attempts; not run again"))
        yield result


def _ray(specs: Sequence[RunSpec], jobs: int, address: str | None) -> Iterator[Result]:
    try:
        import ray
    except ImportError:
        raise ImportError("the ray backend needs Ray: pip install ray (mrta's extra [ray]: "
                          "pip install 'mrta[ray]', or pip install -e '.[ray]' in a "
                          "clone)") from None
    if not ray.is_initialized():
        if address:
            ray.init(address=address, log_to_driver=False)
        else:
            ray.init(num_cpus=jobs, log_to_driver=False, include_dashboard=False)
    remote = ray.remote(num_cpus=1)(run_one)
    pending = [remote.remote(s) for s in specs]
    try:
        while pending:
            ready, pending = ray.wait(pending, num_returns=1)
            for ref in ready:
                yield ray.get(ref)
    finally:
        for ref in pending:
            ray.cancel(ref, force=True)


_BACKENDS: dict[str, Callable[[Sequence[RunSpec], int, str | None], Iterator[Result]]] = {
    "serial": _serial, "process": _process, "ray": _ray}


@dataclass
class SweepResult:
    """What :func:`run_plan` did: paths of the tables, counts of runs, the worker processes
    it used (``jobs``, after :func:`baselines.workers.worker_count`) and the run rows of
    ``runs.csv`` as the file gives them back (``rows``, so that the summary needs no second
    read)."""

    runs_csv: Path
    robots_csv: Path
    config_json: Path
    total: int
    skipped: int
    ran: int
    failed: int
    jobs: int = 1
    rows: list[dict[str, Any]] = field(default_factory=list)


def _progress(total: int, initial: int, enabled: bool) -> Any:
    try:
        from tqdm import tqdm
    except ImportError:  # tqdm is in the `eval` extra; without it, no bar
        return None
    return tqdm(total=total, initial=initial, unit="run", disable=not enabled,
                file=sys.stderr, dynamic_ncols=True, smoothing=0.05)


def _check_backend(backend: str, jobs: int) -> None:
    if backend not in _BACKENDS:
        raise ValueError(f"unknown backend {backend!r}; expected one of {', '.join(BACKENDS)}")
    if jobs < 1:
        raise ValueError(f"jobs must be >= 1, got {jobs}")


def run_grid(spec: GridSpec, out_dir: str | os.PathLike[str], jobs: int = 1,
             backend: str = "process", address: str | None = None, progress: bool = True,
             on_result: Callable[[Result], None] | None = None,
             force: bool = False) -> SweepResult:
    """Run every run of ``spec`` that has no sound shard in ``out_dir`` yet, then write
    ``runs.csv``, ``robots.csv`` and ``config.json`` there: :func:`plan_sweep`, then
    :func:`run_plan` under :func:`hold_folder`. ``jobs``: worker processes (``process``) or
    CPUs for a local Ray instance, at most one per run to do and per core. The tables are
    rewritten even when the sweep is interrupted, with the runs finished so far.

    Raises, before any run: :class:`mrta_env.ConfigError` for an impossible world
    (:func:`preflight`), :class:`baselines.lock.OutputLockedError` when another sweep holds
    ``out_dir``, :class:`GridMismatchError` when ``out_dir`` holds another grid and not
    ``force``."""
    _check_backend(backend, jobs)
    plan = plan_sweep(spec, out_dir, force)
    with hold_folder(plan):
        return run_plan(plan, jobs, backend, address, progress, on_result)


def run_plan(plan: SweepPlan, jobs: int = 1, backend: str = "process",
             address: str | None = None, progress: bool = True,
             on_result: Callable[[Result], None] | None = None) -> SweepResult:
    """Run the runs of ``plan`` that have no sound shard in its folder yet and write the
    tables; the caller holds the folder (:func:`hold_folder`), as :func:`run_grid` and
    :func:`baselines.evaluate.evaluate_plan` do. See :func:`run_grid` for the rest."""
    from .lock import is_held  # the sweep's, not part of a run's result
    from .workers import worker_count

    _check_backend(backend, jobs)
    if not is_held(plan.out):
        raise RuntimeError(f"run_plan needs the lock of {plan.out}: call it inside "
                           "hold_folder(plan)")
    keys = [r.key for r in plan.runs]
    store = ResultStore(plan.out)
    store.remove_stale_temporaries()  # a killed sweep's write in flight (we hold the lock)
    config_path = write_config(plan.out, plan.spec, plan.runs)
    done = store.done()
    todo = [r for r in plan.runs if r.key not in done]
    if backend == "process" or (backend == "ray" and not address):
        jobs = worker_count(jobs, len(todo))
    if backend == "process" and jobs == 1:
        backend = "serial"
    bar = _progress(len(plan.runs), len(plan.runs) - len(todo), progress)
    failed = ran = 0
    try:
        with contextlib.closing(_BACKENDS[backend](todo, jobs, address)) as results:
            for run_row, robot_rows in results:
                store.save(run_row, robot_rows)
                ran += 1
                failed += bool(run_row["error"])
                if on_result is not None:
                    on_result((run_row, robot_rows))
                if bar is not None:
                    bar.update(1)
    finally:
        if bar is not None:
            bar.close()
        runs_csv, robots_csv = store.write_tables(keys)
    return SweepResult(runs_csv, robots_csv, config_path, len(plan.runs),
                       len(plan.runs) - len(todo), ran, failed, jobs, store.runs_written)
