"""The sweep's workers (issue 35, "Limits that are missing"): a worker killed with kill -9
costs a rerun of its run, not the sweep; a run that kills its worker every time becomes an
error row; --jobs is capped at the runs and the cores; a SIGTERM that lands while workers
are being forked is not lost."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from baselines.cli import main as mrta
from baselines.grid import GridSpec
from baselines.results import make_rows, read_csv
from baselines.runner import run_grid
from baselines.workers import (
    SweepTerminated,
    check_stop,
    critical,
    terminate_on_sigterm,
    worker_count,
)

from .harness_common import ENV, ROOT

GRID = GridSpec(policies=("greedy", "hungarian", "random"), robots=(5,), tasks=(6,), worlds=2)
linux_only = pytest.mark.skipif(not sys.platform.startswith("linux"), reason="reads /proc")


def _quick(spec):
    robots = [{"agent": f"corobot_{i}", "sim_time": 1.0} for i in range(spec.robots)]
    metrics = {"completion_time": 1.0, "all_tasks_complete": True, "truncated": False,
               "tasks_completed": spec.tasks, "robots": robots}
    return make_rows(spec, metrics, 0.0, cpu_time=0.0)


@pytest.fixture
def killer(monkeypatch, tmp_path):
    """Runs that take a moment, where the greedy run of world 1 kills its own worker with
    SIGKILL the first ``kills`` times it starts (``kills`` None: every time); the attempts
    are counted in marker files."""
    marks = tmp_path / "attempts"
    marks.mkdir()

    def arm(kills: int | None) -> Path:
        def run(spec):
            if spec.allocator == "greedy" and spec.world == 1:
                n = len(list(marks.iterdir()))
                (marks / str(n)).write_text(str(os.getpid()))
                if kills is None or n < kills:
                    os.kill(os.getpid(), signal.SIGKILL)
            time.sleep(0.2)
            return _quick(spec)

        monkeypatch.setattr("baselines.runner.run_one", run)
        return marks
    return arm


def test_a_worker_killed_mid_run_costs_a_rerun_of_that_run(tmp_path, killer, fixed_code,
                                                           capsys):
    marks = killer(1)
    res = run_grid(GRID, tmp_path / "out", jobs=2, backend="process", progress=False)
    assert (res.total, res.ran, res.failed) == (6, 6, 0)
    runs = read_csv(tmp_path / "out" / "runs.csv")
    assert len(runs) == 6 and all(r["error"] == "" for r in runs)
    assert len(list(marks.iterdir())) == 2  # killed once, run again once
    err = capsys.readouterr().err
    victim = next(r["key"] for r in runs if r["allocator"] == "greedy" and r["world"] == 1)
    assert f"died (killed by SIGKILL) while running {victim}; running it again" in err


def test_a_run_that_always_kills_its_worker_becomes_an_error_row(tmp_path, killer,
                                                                 fixed_code, capsys):
    marks = killer(None)
    res = run_grid(GRID, tmp_path / "out", jobs=2, backend="process", progress=False)
    assert (res.ran, res.failed) == (6, 1)
    runs = {r["key"]: r for r in read_csv(tmp_path / "out" / "runs.csv")}
    bad = [r for r in runs.values() if r["error"]]
    assert len(bad) == 1 and bad[0]["allocator"] == "greedy" and bad[0]["world"] == 1
    assert "WorkerDied" in bad[0]["error"] and "3 attempts" in bad[0]["error"]
    assert len(list(marks.iterdir())) == 3  # the first try and two reruns
    assert f"{bad[0]['key']}: its worker process died" in capsys.readouterr().err
    again = run_grid(GRID, tmp_path / "out", jobs=2, backend="process", progress=False)
    assert again.ran == 0  # an error row is a finished run, as for any other error


@linux_only
def test_kill_9_of_a_worker_from_outside_the_sweep_completes(tmp_path):
    out, tmp = tmp_path / "sweep", tmp_path / "tmp"
    tmp.mkdir()
    cmd = [sys.executable, "-m", "baselines.cli", "evaluate", "--policies", "greedy,hungarian",
           "--robots", "5", "--tasks", "6", "--worlds", "5", "--jobs", "2", "--no-progress",
           "--out", str(out)]
    # the workers' status files (which run each is doing) go under TMPDIR: here, tmp
    proc = subprocess.Popen(cmd, cwd=ROOT, env={**ENV, "TMPDIR": str(tmp)},
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    victim = None
    try:
        deadline = time.monotonic() + 120
        while victim is None and time.monotonic() < deadline and proc.poll() is None:
            for status in tmp.glob("mrta-workers-*/*"):
                try:
                    if status.read_text():  # this worker is in the middle of a run
                        victim = int(status.name)
                        break
                except OSError:
                    continue
            time.sleep(0.01)
        assert victim is not None, "no worker caught in a run"
        os.kill(victim, signal.SIGKILL)
        _, err = proc.communicate(timeout=300)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    assert proc.returncode == 0, err
    assert "Traceback" not in err
    assert "a worker process died (killed by SIGKILL) while running" in err
    runs = read_csv(out / "runs.csv")
    assert len(runs) == 10 and all(r["error"] == "" for r in runs)
    assert not list(tmp.iterdir())  # the status files went with the sweep


def test_jobs_are_capped_at_the_runs_and_the_cores(tmp_path, monkeypatch, capsys):
    assert worker_count(100_000, 1, cores=16) == 1
    assert worker_count(100_000, 50, cores=16) == 16
    assert worker_count(3, 50, cores=16) == 3
    assert worker_count(4, 0, cores=16) == 1
    monkeypatch.setattr("baselines.runner.run_one", _quick)
    monkeypatch.setattr("baselines.figures.write_figures", lambda summary, out, **kw: [])
    started = []
    import baselines.workers as workers

    real = workers._start_pool
    monkeypatch.setattr(workers, "_start_pool",
                        lambda jobs, status: started.append(jobs) or real(jobs, status))
    code = mrta(["evaluate", "--policies", "greedy,hungarian,random", "--robots", "5",
                 "--tasks", "6", "--worlds", "1", "--jobs", "100000", "--no-progress",
                 "--out", str(tmp_path)])
    assert code == 0
    cores = os.cpu_count() or 1
    expected = min(3, cores)
    err = capsys.readouterr().err
    assert f"{expected} job(s) (--jobs 100000 capped at min(jobs, runs 3, cores {cores}))" \
        in err
    assert started == ([expected] if expected > 1 else [])  # one worker: run in this process
    assert len(read_csv(tmp_path / "runs.csv")) == 3


# ----------------------------------------------------------------------- signals
def test_a_signal_inside_a_critical_section_is_raised_as_it_ends():
    with terminate_on_sigterm():
        reached = []
        with pytest.raises(SweepTerminated), critical():
            os.kill(os.getpid(), signal.SIGTERM)
            time.sleep(0.05)  # the handler has run by now, and raised nothing here
            reached.append("end of the section")
        assert reached == ["end of the section"]
        os.kill(os.getpid(), signal.SIGTERM)  # a second signal, during the clean-up
        time.sleep(0.05)
        check_stop()  # ignored: nothing raised


def test_a_signal_outside_critical_sections_is_raised_at_once():
    with terminate_on_sigterm(), pytest.raises(SweepTerminated):
        os.kill(os.getpid(), signal.SIGTERM)
        time.sleep(1.0)
        pytest.fail("SIGTERM was not raised")


FORK_HOOK = """
import os, signal, sys
fired = []
def hook():  # SIGTERM arrives while the sweep forks its first worker
    if not fired:
        fired.append(1)
        os.kill(os.getpid(), signal.SIGTERM)
os.register_at_fork(after_in_parent=hook)
from baselines.cli import main
sys.exit(main(["evaluate", "--policies", "greedy,random", "--robots", "5", "--tasks", "6",
               "--worlds", "4", "--motion", "kinematic", "--jobs", "2", "--no-progress",
               "--out", sys.argv[1]]))
"""


@linux_only
def test_sigterm_while_workers_are_forked_is_not_lost(tmp_path):
    done = subprocess.run([sys.executable, "-c", FORK_HOOK, str(tmp_path / "out")], cwd=ROOT,
                          env=ENV, capture_output=True, text=True, timeout=300)
    assert done.returncode == 143, done.stderr
    assert "terminated (SIGTERM)" in done.stderr
    assert "Exception ignored" not in done.stderr and "Traceback" not in done.stderr
