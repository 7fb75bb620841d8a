"""``--task-file`` takes a shipped world's name wherever it takes a task file, from any
folder; ``mrta --version``."""

from __future__ import annotations

import json

import pytest

import mrta_env
from baselines.cli import main


@pytest.fixture
def elsewhere(tmp_path, monkeypatch):
    """The current folder is an empty one outside the repository."""
    monkeypatch.chdir(tmp_path)
    return tmp_path


def test_run_takes_a_world_name_from_any_folder(elsewhere, capsys):
    assert main(["run", "--policy", "greedy", "--robots", "5", "--task-file", "t06_w00",
                 "--json"]) == 0
    by_name = json.loads(capsys.readouterr().out)
    path = str(mrta_env.worlds.path("t06_w00"))
    assert main(["run", "--policy", "greedy", "--robots", "5", "--task-file", path,
                 "--json"]) == 0
    assert json.loads(capsys.readouterr().out) == by_name  # the same world, the same run
    assert main(["run", "--policy", "greedy", "--robots", "5", "--task-file",
                 "t06_w00.csv", "--json"]) == 0


def test_a_local_file_of_that_name_wins(elsewhere, capsys):
    (elsewhere / "t06_w00.csv").write_text("x,y,inspections\n1.0,1.0,1\n")
    assert main(["run", "--policy", "greedy", "--robots", "2", "--task-file", "t06_w00.csv",
                 "--json"]) == 0
    assert len(json.loads(capsys.readouterr().out)["tasks"]) == 1


def test_demo_and_optimal_take_world_names(elsewhere, capsys):
    assert main(["demo", "--robots", "5", "--task-file", "t06_w01", "--video", "",
                 "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["all_tasks_complete"]
    assert main(["optimal", "--task-file", "t06_w00", "--robots", "5", "--time-limit", "5",
                 "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["robots"] == 5


@pytest.mark.parametrize("bad, says", [
    ("t99_w00", "no shipped world 't99_w00'"),
    ("nothing", "expected an existing file or the name of a shipped world"),
    ("sub/t06_w00", "expected an existing file"),  # a path is a path, not a name
])
def test_unknown_names_are_refused_naming_the_flag(elsewhere, capsys, bad, says):
    with pytest.raises(SystemExit) as exc:
        main(["run", "--policy", "greedy", "--robots", "5", "--task-file", bad])
    assert exc.value.code == 2
    err = capsys.readouterr().err
    assert "--task-file" in err and says in err and "t06_w00 .. t24_w09" in err


def test_version(capsys):
    with pytest.raises(SystemExit) as exc:
        main(["--version"])
    assert exc.value.code == 0
    assert capsys.readouterr().out.strip() == f"mrta {mrta_env.__version__}"
