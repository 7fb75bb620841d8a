"""The evaluation harness protects its results (issue 11, "The evaluation harness"): damaged
shards are moved aside and rerun, an output folder is locked and bound to one grid, default
folders do not collide, stale figures go, workers die with their parent, and bad paths and
values fail before any run with one line naming the argument."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from baselines.cli import main as mrta
from baselines.evaluate import write_outputs
from baselines.grid import GridSpec
from baselines.lock import OutputLockedError, output_lock
from baselines.results import SHARDS, make_rows, read_csv, to_csv
from baselines.runner import GridMismatchError, run_grid

from .synthetic import rows

ROOT = Path(__file__).resolve().parents[2]
GRID = GridSpec(policies=("hungarian",), robots=(5,), tasks=(6,), worlds=2)
ENV = {**os.environ, "MPLBACKEND": "Agg", "PYTHONPATH": str(ROOT)}


@pytest.fixture
def quick_runs(monkeypatch: pytest.MonkeyPatch) -> None:
    """Runs that take no time: the harness is under test here, not the episodes (the
    serial backend calls ``baselines.runner.run_one``)."""

    def fake(spec):
        robots = [{"agent": f"corobot_{i}", "sim_time": 1.0, "inspections": 1}
                  for i in range(spec.robots)]
        metrics = {"completion_time": 1.0, "all_tasks_complete": True, "truncated": False,
                   "tasks_completed": spec.tasks, "robots": robots}
        return make_rows(spec, metrics, 0.0, cpu_time=0.0)

    monkeypatch.setattr("baselines.runner.run_one", fake)


# ------------------------------------------------------------------ damaged shards
DAMAGE = {
    "truncated": lambda text: text[: len(text) // 2],
    "garbage": lambda text: "\x00\x13 not json at all {{{",
    "empty": lambda text: "",
    "missing": lambda text: json.dumps({"run": {"key": json.loads(text)["run"]["key"]}}),
    "types": lambda text: text.replace('"robots": 5', '"robots": "five"', 1),
}


def test_damaged_shards_are_moved_aside_named_and_rerun(tmp_path, fixed_code, quick_runs,
                                                        capsys):
    grid = GridSpec(policies=("hungarian", "greedy", "random"), robots=(5,), tasks=(6,),
                    worlds=2)
    run_grid(grid, tmp_path, jobs=1, backend="serial", progress=False)
    shards = sorted((tmp_path / SHARDS).glob("*.json"))
    assert len(shards) == 6
    damaged = dict(zip(DAMAGE, shards))
    for kind, path in damaged.items():
        path.write_text(DAMAGE[kind](path.read_text()))
    capsys.readouterr()
    res = run_grid(grid, tmp_path, jobs=1, backend="serial", progress=False)
    assert (res.ran, res.skipped) == (len(DAMAGE), 6 - len(DAMAGE))
    err = capsys.readouterr().err
    bad = tmp_path / SHARDS / "bad"
    for path in damaged.values():
        assert path.name in err
        assert len(list(bad.glob(path.name + ".*"))) == 1
    assert "not valid JSON" in err and "empty" in err and "robots" in err
    runs = read_csv(tmp_path / "runs.csv")
    assert len(runs) == 6 and all(r["error"] == "" for r in runs)


def test_a_shard_whose_key_differs_from_its_name_is_moved_aside(tmp_path, fixed_code,
                                                                quick_runs, capsys):
    run_grid(GRID, tmp_path, jobs=1, backend="serial", progress=False)
    a, b = sorted((tmp_path / SHARDS).glob("*.json"))
    a.write_text(b.read_text())  # a copy under the wrong name
    res = run_grid(GRID, tmp_path, jobs=1, backend="serial", progress=False)
    assert res.ran == 1 and a.name in capsys.readouterr().err


# ------------------------------------------------------------------ one sweep per folder
HOLD = ("import sys, time\nfrom baselines.lock import output_lock\n"
        "with output_lock(sys.argv[1]):\n    print('held', flush=True)\n    time.sleep(60)\n")


def test_a_locked_folder_is_refused_and_a_killed_holder_leaves_no_lock(tmp_path, fixed_code,
                                                                       quick_runs):
    holder = subprocess.Popen([sys.executable, "-c", HOLD, str(tmp_path)], cwd=ROOT, env=ENV,
                              stdout=subprocess.PIPE, text=True)
    try:
        assert holder.stdout.readline().strip() == "held"
        with pytest.raises(OutputLockedError, match=rf"pid {holder.pid}.*{tmp_path.name}"):
            run_grid(GRID, tmp_path, jobs=1, backend="serial", progress=False)
        assert not (tmp_path / SHARDS).exists()
    finally:
        holder.kill()
        holder.wait()
    res = run_grid(GRID, tmp_path, jobs=1, backend="serial", progress=False)
    assert res.ran == 2


def test_the_lock_is_reentrant_in_one_process_and_exclusive_across(tmp_path):
    with output_lock(tmp_path), output_lock(tmp_path):
        pass
    with output_lock(tmp_path):
        probe = subprocess.run([sys.executable, "-c",
                                "import sys\nfrom baselines.lock import output_lock\n"
                                "try:\n    output_lock(sys.argv[1]).__enter__()\n"
                                "except Exception as e:\n    print(type(e).__name__)\n",
                                str(tmp_path)], cwd=ROOT, env=ENV, capture_output=True,
                               text=True, timeout=60)
    assert probe.stdout.strip() == "OutputLockedError"


def test_another_grid_in_the_same_folder_is_refused_unless_forced(tmp_path, fixed_code,
                                                                   quick_runs):
    run_grid(GRID, tmp_path, jobs=1, backend="serial", progress=False)
    other = GridSpec(policies=("greedy",), robots=(5,), tasks=(6,), worlds=2)
    with pytest.raises(GridMismatchError, match="policies.*--force"):
        run_grid(other, tmp_path, jobs=1, backend="serial", progress=False)
    res = run_grid(other, tmp_path, jobs=1, backend="serial", progress=False, force=True)
    assert res.ran == 2
    assert {r["allocator"] for r in read_csv(tmp_path / "runs.csv")} == {"greedy"}
    config = json.loads((tmp_path / "config.json").read_text())
    assert config["grid"]["policies"] == ["greedy"]


def test_the_cli_names_force_when_the_grid_differs(tmp_path, quick_runs, capsys, monkeypatch):
    monkeypatch.setattr("baselines.figures.write_figures", lambda summary, out, **kw: [])  # speed
    base = ["evaluate", "--robots", "5", "--tasks", "6", "--worlds", "1", "--jobs", "1",
            "--no-progress", "--out", str(tmp_path)]
    assert mrta([*base, "--policies", "hungarian"]) == 0
    capsys.readouterr()
    assert mrta([*base, "--policies", "greedy"]) == 2
    err = capsys.readouterr().err.strip()
    assert "--force" in err and len(err.splitlines()) == 1
    assert mrta([*base, "--policies", "greedy", "--force"]) == 0


def test_default_out_folders_differ_between_grids_and_stay_put_for_one(capsys):
    from baselines.cli_eval import default_out
    from baselines.grid import named_grid

    readme = named_grid("small", policies=("greedy", "auction"), robots=(5, 10),
                        tasks=(6, 12), worlds=3)
    a, b, c = (default_out(g, "small") for g in (readme, named_grid("small"),
                                                  named_grid("small")))
    assert a != b and b == c
    assert str(b).startswith(os.path.join("out", "eval-small-"))
    assert default_out(named_grid("thesis"), "thesis") != b
    # the command line uses it: --report-only without --out looks there
    err = _one_line_error(capsys, "evaluate", "--report-only")
    assert str(b) in err


def test_trusting_a_model_does_not_make_another_grid(tmp_path):
    from baselines.cli_eval import default_out
    from baselines.grid import expand, named_grid

    model = str(ROOT / "policies" / "models" / "learned.zip")
    plain, trusted = (named_grid("small", policies=("learned",), robots=(5,), tasks=(6,),
                                 worlds=1, options={"learned": opts})
                      for opts in ({"path": model}, {"path": model, "trust": True}))
    assert plain.identity() == trusted.identity()
    assert default_out(plain, "small") == default_out(trusted, "small")
    assert [r.key for r in expand(plain)] == [r.key for r in expand(trusted)]


def test_figures_of_an_earlier_grid_are_removed(tmp_path):
    wide = tmp_path / "wide.csv"
    two = ("greedy", "hungarian")
    wide.write_text(to_csv(rows(robots=(5, 10), tasks=(6,), methods=two), list(rows()[0])))
    _, _, _, figures = write_outputs(wide, tmp_path)
    assert "fig4_7_ratio_to_fewest_robots" in {p.stem for p in figures}
    narrow = tmp_path / "narrow.csv"
    narrow.write_text(to_csv(rows(robots=(5,), tasks=(6,), methods=two), list(rows()[0])))
    _, _, _, figures = write_outputs(narrow, tmp_path)
    on_disk = {p.name for p in (tmp_path / "figures").iterdir()}
    assert on_disk == {f"{p.stem}{s}" for p in figures for s in (".png", ".svg")}


# ------------------------------------------------------------------ workers and signals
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
    assert not list(out.rglob("*.tmp"))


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


# ------------------------------------------------------------------ bad paths and values
def _one_line_error(capsys, *argv: str) -> str:
    """The error line of a command that must fail with status 2 (argparse's usage line
    may come before it)."""
    try:
        code = mrta(list(argv))
    except SystemExit as exc:  # argparse rejected a flag
        code = exc.code
    assert code == 2
    err = capsys.readouterr().err.strip()
    assert "Traceback" not in err
    return err.splitlines()[-1]


SMALL = ["evaluate", "--policies", "greedy", "--robots", "5", "--tasks", "6", "--worlds", "1",
         "--jobs", "1", "--no-progress"]


def test_bad_out_folders_fail_early_naming_out(tmp_path, capsys):
    afile = tmp_path / "afile"
    afile.write_text("x")
    for out in (str(afile), str(afile / "sub"), ""):
        err = _one_line_error(capsys, *SMALL, "--out", out)
        assert "--out" in err, err
    assert afile.read_text() == "x"


@pytest.mark.parametrize("value", ["-5", "nan", "inf", "0", "soon"])
def test_bad_max_time_fails_early(value, capsys):
    assert "--max-time" in _one_line_error(capsys, *SMALL, "--max-time", value)


def test_a_read_only_out_folder_fails_early(tmp_path, capsys):
    ro = tmp_path / "ro"
    ro.mkdir()
    ro.chmod(0o555)
    try:
        if os.access(ro, os.W_OK):  # root ignores the mode: take a read-only mount instead
            ro = Path("/proc/sys")
            if not ro.is_dir() or os.access(ro, os.W_OK):
                pytest.skip("no folder here that this user cannot write")
        err = _one_line_error(capsys, *SMALL, "--out", str(ro / "mrta-out"))
        assert "--out" in err and "not writable" in err
        assert not (ro / "mrta-out").exists()
    finally:
        (tmp_path / "ro").chmod(0o755)


def test_a_malformed_world_fails_before_any_run_naming_file_and_line(tmp_path, capsys):
    from baselines.worlds import generate_worlds

    worlds = tmp_path / "worlds"
    generate_worlds(worlds, seed=3, tiers=(6,), per_tier=2)
    bad = worlds / "t06_w01.csv"
    bad.write_text(bad.read_text().replace(",3\n", ",3_0\n", 1).replace(",4\n", ",4_0\n", 1)
                   .replace(",5\n", ",5_0\n", 1))
    out = tmp_path / "out"
    err = _one_line_error(capsys, "evaluate", "--policies", "greedy", "--robots", "5",
                          "--worlds-dir", str(worlds), "--worlds", "2", "--jobs", "1",
                          "--no-progress", "--out", str(out))
    assert "t06_w01.csv:" in err
    assert not (out / SHARDS).exists()


def test_an_impossible_world_fails_before_any_run(tmp_path, capsys):
    worlds = tmp_path / "worlds"
    worlds.mkdir()
    (worlds / "t01_w00.csv").write_text("x,y,inspections\n0,0,9\n")
    out = tmp_path / "out"
    err = _one_line_error(capsys, "evaluate", "--policies", "greedy", "--robots", "5",
                          "--worlds-dir", str(worlds), "--jobs", "1", "--no-progress",
                          "--out", str(out))
    assert "t01_w00.csv:2" in err and "9 inspections" in err
    assert not (out / SHARDS).exists()


def test_run_video_into_a_folder_that_cannot_be_written_fails_before_the_episode(
        tmp_path, capsys, monkeypatch):
    import policies

    def no_episode(*args, **kwargs):
        raise AssertionError("the episode ran before the --video check")

    monkeypatch.setattr(policies, "rollout", no_episode)
    afile = tmp_path / "afile"
    afile.write_text("x")
    world = str(ROOT / "mrta_env" / "worlds" / "data" / "t06_w00.csv")
    base = ["run", "--policy", "greedy", "--robots", "5", "--task-file", world, "--video"]
    for video in (str(afile / "ep.gif"), str(tmp_path / "ep.avi"), str(tmp_path)):
        assert "--video" in _one_line_error(capsys, *base, video)


def test_make_worlds_refuses_a_file_and_an_impossible_tier(tmp_path, capsys):
    afile = tmp_path / "afile"
    afile.write_text("x")
    assert "--out" in _one_line_error(capsys, "make-worlds", "--out", str(afile))
    out = tmp_path / "w"
    err = _one_line_error(capsys, "make-worlds", "--out", str(out), "--tiers", "6,500")
    assert "--tiers" in err and "500" in err and "at most 112" in err
    assert not out.exists() or not list(out.iterdir())
