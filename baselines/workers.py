"""Worker processes that end with their parent, and a clean stop on SIGTERM.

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

In the parent, :func:`terminate_on_sigterm` turns SIGTERM into :class:`SweepTerminated` (a
``KeyboardInterrupt``), so that SIGTERM and Ctrl-C take the same path: the runs finished so
far are kept, ``runs.csv`` is rewritten, the workers are stopped.
"""

from __future__ import annotations

import ctypes
import os
import signal
import sys
import threading
import time
from collections.abc import Iterator
from contextlib import contextmanager
from typing import Any

from .lock import forget_inherited

__all__ = ["SweepTerminated", "init_worker", "stop_workers", "terminate_on_sigterm"]

WATCH_PERIOD = 0.5  # s
PR_SET_PDEATHSIG = 1  # from <linux/prctl.h>


class SweepTerminated(KeyboardInterrupt):
    """The sweep got SIGTERM (handled like Ctrl-C, with exit status 143)."""


def init_worker(parent_pid: int) -> None:
    """Pool initializer: see the module docstring."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, signal.SIG_DFL)
    forget_inherited()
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


@contextmanager
def terminate_on_sigterm() -> Iterator[None]:
    """Within the block, SIGTERM raises :class:`SweepTerminated` in the main thread (a
    second SIGTERM during the clean-up is ignored). Restores the old handler after."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return

    def handler(signum: int, frame: Any) -> None:
        signal.signal(signal.SIGTERM, signal.SIG_IGN)
        raise SweepTerminated()

    old = signal.signal(signal.SIGTERM, handler)
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, old)
