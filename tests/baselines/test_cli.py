"""The mrta command line: run, evaluate, make-worlds, help, errors for bad flags."""

from __future__ import annotations

import json

import pytest

from baselines.cli import build_parser, main
from baselines.results import read_csv
from baselines.worlds import SHIPPED_DIR, generate_worlds

WORLD = str(SHIPPED_DIR / "t06_w00.csv")
COMMANDS = (["run"], ["evaluate"], ["make-worlds"], ["demo"], ["bench"], [])


@pytest.mark.parametrize("command", COMMANDS, ids=lambda c: c[0] if c else "mrta")
def test_help_on_every_command(command, capsys):
    with pytest.raises(SystemExit) as exc:
        main([*command, "--help"])
    assert exc.value.code == 0
    assert "usage: mrta" in capsys.readouterr().out


@pytest.mark.parametrize("argv, expected", [
    (["run", "--policy", "nope", "--robots", "5", "--task-file", WORLD], "invalid choice"),
    (["run", "--policy", "greedy", "--robots", "0", "--task-file", WORLD],
     "expected a positive integer"),
    (["run", "--policy", "greedy", "--robots", "5", "--task-file", "missing.csv"],
     "expected an existing file"),
    (["evaluate", "--robots", "5,ten"], "expected comma-separated positive integers"),
    (["evaluate", "--grid", "huge"], "invalid choice"),
    (["evaluate", "--policies", "greedy,nope"], "expected comma-separated policy names"),
    (["evaluate", "--policies", "spatial_queue[matrix=mine]"], "unknown matrix 'mine'"),
    (["run", "--policy", "greedy[retire=never]", "--robots", "5", "--task-file", WORLD],
     "unknown retire 'never' for greedy"),
    (["evaluate", "--jobs", "0"], "expected a positive integer"),
    (["evaluate", "--backend", "mpi"], "invalid choice"),
    (["evaluate", "--worlds-dir", "/no/such/dir"], "expected a folder of task files"),
    (["make-worlds"], "the following arguments are required: --out"),
])
def test_bad_flags_say_what_was_expected(argv, expected, capsys):
    with pytest.raises(SystemExit) as exc:
        main(argv)
    assert exc.value.code == 2
    assert expected in capsys.readouterr().err


def test_run_prints_metrics_as_json(capsys):
    assert main(["run", "--policy", "hungarian", "--robots", "5", "--task-file", WORLD,
                 "--seed", "1", "--json"]) == 0
    metrics = json.loads(capsys.readouterr().out)
    assert metrics["all_tasks_complete"] and metrics["completion_time"] > 0
    assert len(metrics["robots"]) == 5


def test_run_text_output_and_video(tmp_path, capsys):
    pytest.importorskip("PIL")
    video = tmp_path / "ep.gif"
    assert main(["run", "--policy", "hungarian", "--robots", "5", "--task-file", WORLD,
                 "--video", str(video), "--fps", "2", "--every", "4"]) == 0
    out = capsys.readouterr().out
    assert "completion_time" in out and " s" in out and f"video written to {video}" in out
    assert "at 2 fps: one video second = 4 simulated seconds" in out
    assert video.read_bytes()[:6] in (b"GIF89a", b"GIF87a")


def test_run_takes_a_variant_and_its_retire_rule(capsys):
    assert main(["run", "--policy", "greedy[retire=when_useless]", "--robots", "5",
                 "--task-file", WORLD, "--json"]) == 0
    useless = json.loads(capsys.readouterr().out)
    assert main(["run", "--policy", "greedy", "--robots", "5", "--task-file", WORLD,
                 "--json"]) == 0
    at_end = json.loads(capsys.readouterr().out)
    assert at_end["mean_sim_time"] == at_end["completion_time"]  # every robot to the end
    assert useless["mean_sim_time"] < useless["completion_time"]


def test_run_refuses_render_with_video(capsys):
    assert main(["run", "--policy", "greedy", "--robots", "5", "--task-file", WORLD,
                 "--render", "--video", "x.gif"]) == 2
    assert "exclude each other" in capsys.readouterr().err


def test_make_worlds_writes_a_seeded_set(tmp_path, capsys):
    assert main(["make-worlds", "--out", str(tmp_path), "--seed", "5", "--tiers", "6,12",
                 "--per-tier", "2"]) == 0
    assert sorted(p.name for p in tmp_path.iterdir()) == [
        "t06_w00.csv", "t06_w01.csv", "t12_w00.csv", "t12_w01.csv"]
    assert "4 worlds written" in capsys.readouterr().out


def test_evaluate_on_a_worlds_dir_writes_everything(tmp_path, capsys):
    worlds = tmp_path / "worlds"
    generate_worlds(worlds, seed=11, tiers=(6, 12), per_tier=2)
    out = tmp_path / "out"
    code = main(["evaluate", "--policies", "hungarian", "--robots", "5", "--tasks", "6",
                 "--worlds-dir", str(worlds), "--jobs", "1", "--no-progress",
                 "--out", str(out)])
    assert code == 0
    printed = capsys.readouterr().out
    assert "| H | 5 | 6 | 2 |" in printed and f"report: {out / 'report.md'}" in printed
    runs = read_csv(out / "runs.csv")
    assert len(runs) == 2 and {r["tasks"] for r in runs} == {6}
    # the task files of --worlds-dir, not the shipped ones
    shipped = {(SHIPPED_DIR / r["world_file"]).read_text() for r in runs}
    mine = {(worlds / r["world_file"]).read_text() for r in runs}
    assert mine.isdisjoint(shipped)
    for name in ("robots.csv", "config.json", "summary.csv", "summary.md", "report.md"):
        assert (out / name).stat().st_size > 0
    assert (out / "figures" / "fig4_4_completion_robots_fixed.png").exists()
    (out / "report.md").unlink()
    assert main(["evaluate", "--report-only", "--out", str(out)]) == 0
    rebuilt = (out / "report.md").read_text()
    cpu = sum(r["cpu_time"] for r in runs)
    assert "rebuilt from" in rebuilt and "config.json beside this report" in rebuilt
    assert f"CPU time of all runs listed: {cpu:.0f} s" in rebuilt
    assert main(["evaluate", "--report-only", "--out", str(tmp_path / "none")]) == 2


def test_demo_prints_metrics_with_units_like_run(tmp_path, capsys):
    pytest.importorskip("PIL")
    video = tmp_path / "demo.gif"
    assert main(["demo", "--robots", "5", "--task-file", WORLD, "--video", str(video),
                 "--every", "20"]) == 0
    out = capsys.readouterr().out.splitlines()
    shown = {line.split()[0]: line.split()[1:] for line in out if line.startswith("  ")}
    assert shown["completion_time"][-1] == "s" and shown["mean_distance"][-1] == "m"
    assert shown["total_energy"][-1] == "J" and shown["mean_idle_time"][-1] == "s"
    assert video.stat().st_size > 0 and out[-1] == f"video written to {video}"


def test_bench_and_demo_are_still_wired():
    parser = build_parser()
    args = parser.parse_args(["bench", "env", "--help-me"])
    assert args.what == "env" and args.rest == ["--help-me"]
    assert parser.parse_args(["demo"]).video == "out/demo.gif"
