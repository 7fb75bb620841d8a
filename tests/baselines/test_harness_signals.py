"""Sweep workers and optimal solvers end with their parent; SIGTERM and Ctrl-C exit cleanly."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from baselines.results import SHARDS, TEMPORARY, ResultStore, read_csv

from .harness_common import ENV, ROOT


def _children(pid: int) -> set[int]:
    found = set()
    for entry in Path("/proc").iterdir():
        if entry.name.isdigit():
            try:
                stat = (entry / "stat").read_text()
            except OSError:
                continue
            if int(stat.rsplit(")", 1)[1].split()[1]) == pid:
                found.add(int(entry.name))
    return found


def _alive(pids: set[int]) -> set[int]:
    alive = set()
    for pid in pids:
        try:
            state = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
        except OSError:
            continue
        if state != "Z":
            alive.add(pid)
    return alive


def _sweep(out: Path, *flags: str) -> subprocess.Popen:
    cmd = [sys.executable, "-m", "baselines.cli", "evaluate", "--jobs", "2", "--no-progress",
           "--out", str(out), *flags]
    # the sweep starts as a shell starts a foreground command, with Ctrl-C's default action,
    # even when the test suite itself runs with SIGINT ignored (a background job of a
    # non-interactive shell inherits SIG_IGN, and Python then installs no Ctrl-C handler)
    return subprocess.Popen(cmd, cwd=ROOT, env=ENV, stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True, start_new_session=True,
                            preexec_fn=_default_sigint)


def _default_sigint() -> None:
    signal.signal(signal.SIGINT, signal.SIG_DFL)


def _wait_for(cond, timeout: float) -> bool:
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if cond():
            return True
        time.sleep(0.05)
    return False


def _shards_whole(out: Path) -> list[Path]:
    shards = list((out / SHARDS).glob("*.json"))
    for p in shards:
        assert set(json.loads(p.read_text())) == {"run", "robots"}
    return shards


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="reads /proc")
def test_workers_end_when_the_parent_is_killed(tmp_path):
    out = tmp_path / "killed"
    proc = _sweep(out, "--grid", "thesis", "--policies", "greedy", "--robots", "20",
                  "--tasks", "24", "--worlds", "4")
    workers: set[int] = set()
    try:
        assert _wait_for(lambda: len(_children(proc.pid)) >= 2, 120), "no workers started"
        workers = _children(proc.pid)
        time.sleep(1.0)  # the workers are inside their first episodes
        os.kill(proc.pid, signal.SIGKILL)
        proc.wait()
        assert _wait_for(lambda: not _alive(workers), 4.0), f"orphans: {_alive(workers)}"
    finally:
        proc.kill()
        proc.wait()
        for pid in _alive(workers):  # clean up after a failure: only our own workers
            os.kill(pid, signal.SIGKILL)
    _shards_whole(out)
    # the kill may land between a shard's temporary write and its rename (atomic_write_text):
    # at most the parent's one write in flight is left, hidden, never read as a shard, and
    # the next sweep into the folder removes it (under the folder's lock)
    left = list(out.rglob("*.tmp"))
    assert len(left) <= 1 and all(TEMPORARY.fullmatch(p.name) for p in left)
    assert ResultStore(out).remove_stale_temporaries() == left


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="reads /proc")
@pytest.mark.parametrize("sig, code", [(signal.SIGTERM, 143), (signal.SIGINT, 130)],
                         ids=["sigterm", "ctrl-c"])
def test_sigterm_and_ctrl_c_write_what_is_done_and_exit_cleanly(tmp_path, sig, code):
    out = tmp_path / "stopped"
    proc = _sweep(out, "--policies", "greedy,hungarian", "--robots", "5", "--tasks", "6",
                  "--worlds", "6")
    try:
        assert _wait_for(lambda: any((out / SHARDS).glob("*.json")), 120)
        workers = _children(proc.pid)
        if sig == signal.SIGINT:  # a terminal sends Ctrl-C to the whole process group
            os.killpg(proc.pid, sig)
        else:
            proc.send_signal(sig)
        _, err = proc.communicate(timeout=60)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode == code, err
    assert "run the same command again to resume" in err and "Traceback" not in err
    assert _wait_for(lambda: not _alive(workers), 4.0)
    shards = _shards_whole(out)
    assert 1 <= len(shards) < 12
    assert len(read_csv(out / "runs.csv")) == len(shards)


def _optimal_grid(out: Path) -> subprocess.Popen:
    """``mrta optimal --grid thesis`` on the 24-task worlds with 2 workers: each solve runs
    for its whole 60 s time limit, so the workers are busy when the test stops the parent."""
    cmd = [sys.executable, "-m", "baselines.cli", "optimal", "--grid", "thesis", "--tasks",
           "24", "--time-limit", "60", "--jobs", "2", "--out", str(out)]
    return subprocess.Popen(cmd, cwd=ROOT, env=ENV, stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True, start_new_session=True,
                            preexec_fn=_default_sigint)


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="reads /proc")
@pytest.mark.parametrize("sig", [signal.SIGTERM, signal.SIGKILL], ids=["sigterm", "kill"])
def test_optimal_grid_solvers_end_with_their_parent(tmp_path, sig):
    proc = _optimal_grid(tmp_path / "grid.csv")
    workers: set[int] = set()
    try:
        assert _wait_for(lambda: len(_children(proc.pid)) >= 2, 120), "no workers started"
        time.sleep(3.0)  # the workers have imported the solver and are solving
        workers = _children(proc.pid)
        proc.send_signal(sig)
        _, err = proc.communicate(timeout=30)
        assert _wait_for(lambda: not _alive(workers), 4.0), f"orphans: {_alive(workers)}"
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
        for pid in _alive(workers):  # clean up after a failure: only our own workers
            os.kill(pid, signal.SIGKILL)
    if sig == signal.SIGTERM:
        assert proc.returncode == 143, err
        assert "terminated (SIGTERM)" in err and "Traceback" not in err
