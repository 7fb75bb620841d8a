"""One sweep per output folder: an OS-level lock on ``OUT/.mrta-sweep.lock``.

The lock is ``fcntl.flock`` on an open lock file, so the kernel releases it when the process
that holds it ends, however it ends (``kill -9`` included): a stale lock file never blocks a
later sweep. The file holds the holder's pid, for the message a second sweep gets. A sweep
takes the lock once (:func:`baselines.runner.hold_folder`), so it is not re-entrant: taking
it again in the process that holds it is a :class:`OutputLockedError` too (a bug of the
caller, named as such); :func:`is_held` says whether this process holds it. Worker
processes forked while it is held close their inherited copy (:func:`forget_inherited`), so
that only the sweep's own process keeps the folder locked.
Where ``fcntl`` is missing (Windows) there is no lock.
"""

from __future__ import annotations

import contextlib
import os
import time
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

try:
    import fcntl
except ImportError:  # pragma: no cover - Windows
    fcntl = None  # type: ignore[assignment]

__all__ = ["LOCK_NAME", "OutputLockedError", "forget_inherited", "is_held", "output_lock"]

LOCK_NAME = ".mrta-sweep.lock"
_HELD: dict[Path, int] = {}  # lock file -> file descriptor, for the locks this process holds


class OutputLockedError(RuntimeError):
    """Another sweep holds the output folder."""


@contextmanager
def output_lock(out_dir: str | os.PathLike[str], wait: float = 0.0) -> Iterator[Path]:
    """Hold the lock of ``out_dir`` (created if missing) for the ``with`` block; waits up to
    ``wait`` seconds for another holder, then raises :class:`OutputLockedError` naming its pid."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    path = (out / LOCK_NAME).resolve()
    if path in _HELD:
        raise OutputLockedError(f"this process (pid {os.getpid()}) already holds the lock of "
                                f"{out}: a sweep takes it once")
    if fcntl is None:  # pragma: no cover - Windows: no lock
        yield path
        return
    fd = os.open(path, os.O_RDWR | os.O_CREAT, 0o644)
    try:
        _acquire(fd, out, wait)
        os.ftruncate(fd, 0)
        os.write(fd, f"{os.getpid()}\n".encode())
        _HELD[path] = fd
        try:
            yield path
        finally:
            del _HELD[path]
            fcntl.flock(fd, fcntl.LOCK_UN)
    finally:
        os.close(fd)


def _acquire(fd: int, out: Path, wait: float) -> None:
    deadline = time.monotonic() + max(0.0, wait)
    while True:
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
            return
        except BlockingIOError:
            if time.monotonic() >= deadline:
                holder = os.pread(fd, 32, 0).decode(errors="replace").strip() or "unknown"
                raise OutputLockedError(
                    f"another mrta sweep (pid {holder}) is writing into {out}; wait for it "
                    "to finish or give another --out") from None
            time.sleep(0.2)


def is_held(out_dir: str | os.PathLike[str]) -> bool:
    """Whether this process holds the lock of ``out_dir`` (always True without ``fcntl``)."""
    return fcntl is None or (Path(out_dir) / LOCK_NAME).resolve() in _HELD


def forget_inherited() -> None:
    """In a forked worker: close the lock files inherited from the parent without unlocking
    them (the parent still holds the locks; the worker no longer keeps them alive)."""
    for fd in list(_HELD.values()):
        with contextlib.suppress(OSError):
            os.close(fd)
    _HELD.clear()
