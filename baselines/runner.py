"""Run a grid: one episode per :class:`RunSpec`, in parallel, resumable.

Backends: ``serial`` (this process), ``process`` (a process pool, the default) and ``ray``
(a Ray cluster, the optional ``ray`` extra). Workers only compute; this process writes every
shard (:class:`baselines.results.ResultStore`), so a sweep stopped at any moment (Ctrl-C,
SIGKILL, a lost node) keeps every finished run and loses only the runs in flight. Running the
same grid into the same folder again skips what is done. A run's key names everything that
makes it (allocator, grid point, world content, seed, env overrides, the code of the env and
the allocators), so runs of changed code are run afresh, never mixed with stale ones.

Before any run starts, :func:`run_grid` checks the whole grid (:func:`preflight`: every world
file reads and makes a possible world for every team size), takes the output folder's lock
(:mod:`baselines.lock`: a second sweep into the same folder is refused), and refuses a grid
that differs from the one the folder's ``config.json`` records unless ``force``
(:class:`GridMismatchError`). Pool workers end with their parent, and an interrupted sweep
(Ctrl-C, SIGTERM) stops its workers and still writes ``runs.csv`` (:mod:`baselines.workers`).
"""

from __future__ import annotations

import contextlib
import json
import os
import platform
import sys
import time
import traceback
from collections.abc import Callable, Iterator, Sequence
from dataclasses import asdict, dataclass
from importlib import metadata
from pathlib import Path
from typing import Any

from .grid import GridSpec, RunSpec, code_fingerprint, expand, grid_identity
from .results import ResultStore, atomic_write_text, make_rows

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
    config of each run is built and its scenario checked (tasks reachable, inspections
    possible, start poses free), so that an impossible world is a
    :class:`mrta_env.ConfigError` naming its file and line now, not an error row later."""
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


def _serial(specs: Sequence[RunSpec], jobs: int, address: str | None) -> Iterator[Result]:
    for spec in specs:
        yield run_one(spec)


def _process(specs: Sequence[RunSpec], jobs: int, address: str | None) -> Iterator[Result]:
    from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait

    from .workers import init_worker, stop_workers  # the sweep's, not part of a run's result

    pool = ProcessPoolExecutor(max_workers=jobs, initializer=init_worker,
                               initargs=(os.getpid(),))
    finished_cleanly = False
    try:
        pending = set()
        todo = iter(specs)
        for spec in todo:  # keep a short queue so that an interrupt cancels little
            pending.add(pool.submit(run_one, spec))
            if len(pending) >= 2 * jobs:
                break
        while pending:
            finished, pending = wait(pending, return_when=FIRST_COMPLETED)
            for fut in finished:
                yield fut.result()
                nxt = next(todo, None)
                if nxt is not None:
                    pending.add(pool.submit(run_one, nxt))
        finished_cleanly = True
    finally:
        if finished_cleanly:
            pool.shutdown(wait=True)
        else:  # interrupted (Ctrl-C, SIGTERM, an error): the runs in flight are dropped
            stop_workers(pool)


def _ray(specs: Sequence[RunSpec], jobs: int, address: str | None) -> Iterator[Result]:
    try:
        import ray
    except ImportError:
        raise ImportError("the ray backend needs Ray: pip install -e '.[ray]'") from None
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
    """What :func:`run_grid` did: paths of the tables and counts of runs."""

    runs_csv: Path
    robots_csv: Path
    config_json: Path
    total: int
    skipped: int
    ran: int
    failed: int


def _progress(total: int, initial: int, enabled: bool) -> Any:
    try:
        from tqdm import tqdm
    except ImportError:  # tqdm is in the `eval` extra; without it, no bar
        return None
    return tqdm(total=total, initial=initial, unit="run", disable=not enabled,
                file=sys.stderr, dynamic_ncols=True, smoothing=0.05)


def run_grid(spec: GridSpec, out_dir: str | os.PathLike[str], jobs: int = 1,
             backend: str = "process", address: str | None = None, progress: bool = True,
             on_result: Callable[[Result], None] | None = None,
             force: bool = False) -> SweepResult:
    """Run every run of ``spec`` that has no sound shard in ``out_dir`` yet, then write
    ``runs.csv``, ``robots.csv`` and ``config.json`` there. ``jobs``: worker processes
    (``process``) or CPUs for a local Ray instance. The tables are rewritten even when the
    sweep is interrupted, with the runs finished so far.

    Raises, before any run: :class:`mrta_env.ConfigError` for an impossible world
    (:func:`preflight`), :class:`baselines.lock.OutputLockedError` when another sweep holds
    ``out_dir``, :class:`GridMismatchError` when ``out_dir`` holds another grid and not
    ``force``."""
    if backend not in _BACKENDS:
        raise ValueError(f"unknown backend {backend!r}; expected one of {', '.join(BACKENDS)}")
    if jobs < 1:
        raise ValueError(f"jobs must be >= 1, got {jobs}")
    from .lock import output_lock  # the sweep's, not part of a run's result

    out = Path(out_dir)
    runs = expand(spec)
    preflight(runs)
    with output_lock(out):
        check_same_grid(out, spec, force)
        return _sweep(spec, runs, out, jobs, backend, address, progress, on_result)


def _sweep(spec: GridSpec, runs: list[RunSpec], out: Path, jobs: int, backend: str,
           address: str | None, progress: bool,
           on_result: Callable[[Result], None] | None) -> SweepResult:
    keys = [r.key for r in runs]
    store = ResultStore(out)
    store.remove_stale_temporaries()  # a killed sweep's write in flight (we hold the lock)
    config_path = write_config(out, spec, runs)
    done = store.done()
    todo = [r for r in runs if r.key not in done]
    if backend == "process" and jobs == 1:
        backend = "serial"
    bar = _progress(len(runs), len(runs) - len(todo), progress)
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
    return SweepResult(runs_csv, robots_csv, config_path, len(runs), len(runs) - len(todo),
                       ran, failed)
