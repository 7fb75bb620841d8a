"""Bad paths and values fail before any run, with one error line naming the argument."""

from __future__ import annotations

import os
from pathlib import Path

import pytest

from baselines.results import SHARDS

from .harness_common import ROOT
from .harness_common import one_line_error as _one_line_error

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
