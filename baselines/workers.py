"""Worker processes that end with their parent, a pool that survives the death of one, and a
clean stop on SIGTERM and Ctrl-C.

A sweep's workers only compute; the parent writes every shard. So when the parent dies the
workers have nothing left to do and must not linger. Each worker, at start-up
(:func:`init_worker`, the pool initializer):

- asks the Linux kernel to send it SIGKILL when its parent dies (``prctl(PR_SET_PDEATHSIG)``
  through ctypes; nothing elsewhere);
- runs a watchdog thread that ends the worker when its parent pid changes (checked every
  ``WATCH_PERIOD`` s), the portable fallback;
- ignores SIGINT: Ctrl-C in a terminal reaches the whole process group, and it is the
  parent's to handle (it stops the workers itself, see :func:`stop_workers`);
- closes the inherited copy of the output folder's lock (:mod:`baselines.lock`).

**A worker that dies** (``kill -9``, the kernel's OOM killer, a crash in native code) breaks
a ``ProcessPoolExecutor`` for good: every run in flight or queued fails with
``BrokenProcessPool``. :func:`run_supervised` rebuilds the pool and goes on. Each worker
writes the label of the run it is doing into a small status file before it starts it, so
that the parent knows which run a dead worker held (the workers the pool stopped itself
exit with SIGTERM; one that died otherwise is the culprit). That run is run again, at most
``retries`` times (:data:`MAX_RERUNS`), then given up as :class:`WorkerDied`, which the
runner records as an error row; the other runs caught in the broken pool are run again
without counting against them. Each step is named on stderr.

**Signals.** In the parent, :func:`terminate_on_sigterm` turns SIGTERM into
:class:`SweepTerminated` (a ``KeyboardInterrupt``; Ctrl-C stays a ``KeyboardInterrupt``), so
that both take the same path: the runs finished so far are kept, ``runs.csv`` is rewritten,
the workers are stopped. The handler itself only records the signal, and raises where that
is safe: at once, unless the main thread is inside a :func:`critical` section (creating
worker processes: ``fork`` runs the at-fork hooks of ``logging`` and others, where an
exception is printed as "Exception ignored" and lost, which is how SIGTERM was lost with
thousands of workers), in which case it is raised as the section ends; loops that wait call
:func:`check_stop` at their safe points. A second signal during the clean-up is ignored.
"""

from __future__ import annotations

import contextlib
import ctypes
import os
import shutil
import signal
import sys
import tempfile
import threading
import time
from collections import deque
from collections.abc import Callable, Iterator, Sequence
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path
from typing import Any, TypeVar

from .lock import forget_inherited

__all__ = ["MAX_RERUNS", "SweepTerminated", "WorkerDied", "check_stop", "critical",
           "init_worker", "run_supervised", "stop_workers", "terminate_on_sigterm",
           "worker_count"]

WATCH_PERIOD = 0.5  # s
WAKE = 0.25  # s: how often a waiting parent looks at a recorded signal
MAX_RERUNS = 2  # times a run whose worker died is run again before it is given up
PR_SET_PDEATHSIG = 1  # from <linux/prctl.h>
_STATUS_DIR: Path | None = None  # in a worker: where it says which run it is doing

T = TypeVar("T")
R = TypeVar("R")


class SweepTerminated(KeyboardInterrupt):
    """The sweep got SIGTERM (handled like Ctrl-C, with exit status 143)."""


def worker_count(jobs: int, runs: int, cores: int | None = None) -> int:
    """The worker processes to start for ``runs`` runs when ``jobs`` are asked for: never
    more than the runs or the cores (``os.cpu_count()`` when ``cores`` is None), at least 1."""
    cores = cores if cores is not None else (os.cpu_count() or 1)
    return max(1, min(int(jobs), int(runs), int(cores)))


# ----------------------------------------------------------------- the workers' side
def init_worker(parent_pid: int, status_dir: str | None = None) -> None:
    """Pool initializer: see the module docstring. ``status_dir``: the folder of the status
    files of :func:`run_supervised` (None: none kept)."""
    global _STATUS_DIR
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, signal.SIG_DFL)
    forget_inherited()
    _STATUS_DIR = Path(status_dir) if status_dir else None
    if sys.platform.startswith("linux"):
        try:
            libc = ctypes.CDLL(None, use_errno=True)
            libc.prctl(PR_SET_PDEATHSIG, int(signal.SIGKILL), 0, 0, 0)
        except (OSError, AttributeError):  # pragma: no cover - no prctl: the watchdog stays
            pass
    if os.getppid() != parent_pid:  # the parent died before the request took effect
        os._exit(1)
    threading.Thread(target=_watch, args=(parent_pid,), name="mrta-parent-watchdog",
                     daemon=True).start()


def _watch(parent_pid: int) -> None:
    while True:
        if os.getppid() != parent_pid:
            os._exit(1)
        time.sleep(WATCH_PERIOD)


def _say_doing(label: str) -> None:
    if _STATUS_DIR is not None:
        (_STATUS_DIR / str(os.getpid())).write_text(label, encoding="utf-8")


def _call(fn: Callable[[T], R], label: str, item: T) -> R:
    """In a worker: ``fn(item)``, with the status file naming ``label`` meanwhile."""
    _say_doing(label)
    try:
        return fn(item)
    finally:
        _say_doing("")


# ----------------------------------------------------------------- the parent's side
@dataclass(frozen=True)
class WorkerDied:
    """A run given up because its worker process died while running it ``attempts`` times;
    ``exitcode`` is the last one (negative: killed by that signal)."""

    attempts: int
    exitcode: int | None

    def describe(self) -> str:
        """``killed by SIGKILL``, ``exit code 1``, ... of the last death."""
        return _death(self.exitcode)


def _death(code: int | None) -> str:
    if code is None:
        return "exit code unknown"
    if code < 0:
        try:
            return f"killed by {signal.Signals(-code).name}"
        except ValueError:
            return f"killed by signal {-code}"
    return f"exit code {code}"


def _warn(text: str) -> None:
    print(f"mrta: {text}", file=sys.stderr, flush=True)


def run_supervised(fn: Callable[[T], R], items: Sequence[T], jobs: int,
                   label: Callable[[T], str], retries: int = MAX_RERUNS,
                   warn: Callable[[str], None] = _warn) -> Iterator[tuple[T, R | WorkerDied]]:
    """``fn(item)`` for every item on a pool of ``jobs`` worker processes (:func:`init_worker`),
    yielding ``(item, result)`` as runs finish, in any order. ``label(item)`` names a run
    (unique). A worker that dies takes its run with it: the pool is rebuilt, that run is run
    again up to ``retries`` times and then yielded as :class:`WorkerDied`; the other runs the
    broken pool held are run again (see the module docstring). An interrupt or any other
    exception stops the workers at once (:func:`stop_workers`)."""
    from concurrent.futures.process import BrokenProcessPool

    status = Path(tempfile.mkdtemp(prefix="mrta-workers-"))
    todo: deque[int] = deque(range(len(items)))
    deaths: dict[int, int] = {}  # item index -> deaths of its worker charged to it
    idle_breaks = 0  # pool breaks in a row that neither finished nor charged any run
    pool = None
    try:
        while todo:
            pool, procs = _start_pool(jobs, status), {}
            finished, lost, broken = yield from _drain(pool, procs, fn, items, todo, jobs,
                                                       label, BrokenProcessPool)
            pool.shutdown(wait=True)  # a broken pool has stopped its workers already
            pool = None
            if not broken:
                continue
            charged = yield from _after_break(procs, status, lost, items, label, deaths,
                                              retries, todo, warn)
            idle_breaks = 0 if finished or charged else idle_breaks + 1
            if idle_breaks > max(3, jobs):
                raise RuntimeError(f"the worker pool broke {idle_breaks} times in a row "
                                   "without finishing a run (are workers being killed from "
                                   "outside?); run the same command again to resume")
    except BaseException:
        if pool is not None:
            stop_workers(pool)
        raise
    finally:
        shutil.rmtree(status, ignore_errors=True)


def _start_pool(jobs: int, status: Path) -> Any:
    """A pool of ``jobs`` workers, forked where the platform can: the workers rely on fork
    (they close the inherited lock, start without importing the whole stack again, and run
    the parent's ``run_one``), and a library that changes the global start method on import
    (torchrl sets ``spawn``) must not change the sweep's."""
    import multiprocessing
    from concurrent.futures import ProcessPoolExecutor

    ctx = (multiprocessing.get_context("fork")
           if "fork" in multiprocessing.get_all_start_methods() else None)
    return ProcessPoolExecutor(max_workers=jobs, mp_context=ctx, initializer=init_worker,
                               initargs=(os.getpid(), str(status)))


def _drain(pool: Any, procs: dict[int, Any], fn: Callable[[T], R], items: Sequence[T],
           todo: deque[int], jobs: int, label: Callable[[T], str], broken_error: type
           ) -> Iterator[tuple[T, R]]:
    """Keep a short queue on ``pool`` (so that an interrupt cancels little) and yield the
    results; returns ``(runs finished, item indices lost, whether the pool broke)``.
    ``procs`` gets every worker process the pool started (pid -> process), for their exit
    codes."""
    from concurrent.futures import FIRST_COMPLETED, wait

    pending: dict[Any, int] = {}
    lost: list[int] = []
    finished, broken = 0, False

    def fill() -> None:
        nonlocal broken
        while not broken and todo and len(pending) < 2 * jobs:
            try:
                with critical():  # submit forks the workers
                    fut = pool.submit(_call, fn, label(items[todo[0]]), items[todo[0]])
            except broken_error:  # a worker died since the last look
                broken = True
                break
            finally:
                procs.update(getattr(pool, "_processes", None) or {})
            pending[fut] = todo.popleft()

    fill()
    while pending:
        done, _ = wait(pending, timeout=WAKE, return_when=FIRST_COMPLETED)
        check_stop()
        for fut in done:
            i = pending.pop(fut)
            try:
                result = fut.result()
            except broken_error:
                broken = True
                lost.append(i)
                continue
            finished += 1
            yield items[i], result
        if broken:  # every other future of a broken pool ends at once, most with the error
            rest, _ = wait(pending, timeout=60)
            for fut in rest:
                i = pending.pop(fut)
                if fut.exception() is None:
                    finished += 1
                    yield items[i], fut.result()
                else:
                    lost.append(i)
            lost.extend(pending.values())
            break
        fill()
    return finished, lost, broken


def _after_break(procs: dict[int, Any], status: Path, lost: list[int], items: Sequence[T],
                 label: Callable[[T], str], deaths: dict[int, int], retries: int,
                 todo: deque[int], warn: Callable[[str], None]
                 ) -> Iterator[tuple[T, WorkerDied]]:
    """Charge the runs whose workers died, give up those past ``retries`` (yielded as
    :class:`WorkerDied`) and queue the rest again, first; returns how many were charged."""
    doing: dict[str, int | None] = {}  # label of a run in flight -> its worker's exit code
    dead: set[int] = set()  # workers that ended otherwise than the pool stopped them
    for pid, proc in procs.items():
        if proc.exitcode not in (0, -signal.SIGTERM, None):  # the pool stops with SIGTERM
            dead.add(pid)
        path = status / str(pid)
        with contextlib.suppress(OSError):
            text = path.read_text(encoding="utf-8")
            path.unlink()
            if text:
                doing[text] = proc.exitcode
    if dead:  # the runs of the workers that died (none when one died between two runs)
        culprits = {k: c for k, c in doing.items() if c not in (0, -signal.SIGTERM, None)}
    else:  # nobody to blame for sure: every run in flight is charged
        culprits = doing
    charged, again, rerun = 0, [], 0
    for i in lost:
        name = label(items[i])
        if name not in culprits:
            again.append(i)
            continue
        charged += 1
        deaths[i] = deaths.get(i, 0) + 1
        how = _death(culprits[name])
        if deaths[i] > retries:
            warn(f"{name}: its worker process died ({how}) in each of {deaths[i]} attempts; "
                 "recorded as an error row, the sweep goes on")
            yield items[i], WorkerDied(deaths[i], culprits[name])
            continue
        warn(f"a worker process died ({how}) while running {name}; running it again "
             f"(attempt {deaths[i] + 1} of {retries + 1})")
        again.append(i)
        rerun += 1
    if len(again) > rerun:
        warn(f"rebuilt the worker pool; {len(again) - rerun} other run(s) it held are queued "
             "again")
    todo.extendleft(reversed(again))
    return charged


def stop_workers(pool: Any, timeout: float = 5.0) -> None:
    """Terminate the worker processes of a ``ProcessPoolExecutor`` now (runs in flight are
    lost; the sweep redoes them on resume) and shut the pool down. Python 3.11 has no public
    call for this, so the pool's process table is read (``_processes``)."""
    processes = list(getattr(pool, "_processes", None) or {})
    procs = [pool._processes[pid] for pid in processes if pid in pool._processes]
    for proc in procs:
        if proc.is_alive():
            proc.terminate()
    pool.shutdown(wait=False, cancel_futures=True)
    for proc in procs:
        proc.join(timeout)


# ----------------------------------------------------------------- signals
class _Stop:
    """The signal recorded by :func:`terminate_on_sigterm`'s handler."""

    def __init__(self) -> None:
        self.pending: type[KeyboardInterrupt] | None = None
        self.raised = False
        self.depth = 0  # critical sections entered


_ACTIVE: _Stop | None = None


def _handler(signum: int, frame: Any) -> None:
    stop = _ACTIVE
    if stop is None or stop.pending is not None:  # a second signal: ignored
        return
    stop.pending = SweepTerminated if signum == signal.SIGTERM else KeyboardInterrupt
    if stop.depth == 0:
        stop.raised = True
        raise stop.pending()


def check_stop() -> None:
    """Raise the recorded signal's exception now, if one is recorded and not raised yet (a
    safe point of a waiting loop); nothing otherwise."""
    stop = _ACTIVE
    if stop is not None and stop.pending is not None and not stop.raised and stop.depth == 0:
        stop.raised = True
        raise stop.pending()


@contextmanager
def critical() -> Iterator[None]:
    """A section the signal handler must not raise into (see the module docstring); a
    signal that arrives inside is raised as it ends. A no-op outside
    :func:`terminate_on_sigterm`."""
    stop = _ACTIVE
    if stop is None:
        yield
        return
    stop.depth += 1
    try:
        yield
    finally:
        stop.depth -= 1
    check_stop()


@contextmanager
def terminate_on_sigterm() -> Iterator[None]:
    """Within the block, SIGTERM raises :class:`SweepTerminated` and Ctrl-C (SIGINT, when
    Python's own handler is installed) ``KeyboardInterrupt`` in the main thread, where that
    is safe (see the module docstring); a second signal during the clean-up is ignored.
    Restores the old handlers after."""
    global _ACTIVE
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    wanted = [signal.SIGTERM]
    if signal.getsignal(signal.SIGINT) is signal.default_int_handler:
        wanted.append(signal.SIGINT)  # an ignored Ctrl-C (a background job) stays ignored
    outer, _ACTIVE = _ACTIVE, _Stop()
    old = {sig: signal.signal(sig, _handler) for sig in wanted}
    try:
        yield
    finally:
        for sig, handler in old.items():
            signal.signal(sig, handler)
        _ACTIVE = outer
