"""The scenario suite (issue 34): its shipped worlds, ``mrta make-worlds --scenario`` and
``mrta scenarios``."""

from __future__ import annotations

import filecmp

import pytest

from baselines.cli import main
from baselines.scenarios import report, run_suite
from mrta_env.sim.taskfile import read_task_file
from mrta_env.worlds import (
    DEADLINE_MIN,
    DEADLINE_PER_TASK,
    PRIORITY_LEVELS,
    generate_worlds,
    path,
    scenario_dir,
    scenario_team,
)


@pytest.mark.parametrize("kind", ["priorities", "deadlines"])
def test_the_shipped_suites_are_seed_2013_and_keep_the_thesis_positions(kind, tmp_path):
    written = generate_worlds(tmp_path, seed=2013, scenario=kind)
    assert len(written) == 40
    for p in written:
        assert filecmp.cmp(p, scenario_dir(kind) / p.name, shallow=False), p.name
        thesis = read_task_file(path(p.stem))
        tasks = read_task_file(p)
        n = len(tasks)
        assert [(t.x, t.y, t.inspections) for t in tasks] == \
            [(t.x, t.y, t.inspections) for t in thesis]
        assert {t.priority for t in tasks} <= set(PRIORITY_LEVELS)
        for t in tasks:
            if kind == "deadlines":
                assert DEADLINE_MIN <= t.deadline <= DEADLINE_MIN + DEADLINE_PER_TASK * n
            else:
                assert t.deadline is None


def test_make_worlds_refuses_an_unknown_scenario(tmp_path, capsys):
    with pytest.raises(SystemExit):
        main(["make-worlds", "--out", str(tmp_path / "w"), "--scenario", "weather"])
    assert "--scenario" in capsys.readouterr().err


def test_the_suite_runs_refuses_by_name_and_reports(tmp_path):
    rows = run_suite(["priorities", "deadlines"], robots=[5], tiers=[6], worlds=1,
                     allocators=["greedy", "cbba"])
    ran = [r for r in rows if r["end_reason"] != "refused"]
    assert {(r["scenario"], r["variant"]) for r in ran} == {
        (k, v) for k in ("priorities", "deadlines") for v in ("aware", "blind")}
    assert all(r["end_reason"] in ("complete", "expired") for r in ran)
    refused = [r for r in rows if r["end_reason"] == "refused"]
    assert {r["allocator"] for r in refused} == {"cbba"}
    assert all("cbba does not handle" in r["error"] for r in refused)
    text = report(rows)
    assert "## priorities (objective weighted_completion)" in text
    assert "## deadlines (objective missed_weighted)" in text
    assert "| greedy |" in text and "cbba: refused" in text


def test_mrta_scenarios_writes_rows_report_and_figure(tmp_path, capsys):
    out = tmp_path / "s"
    assert main(["scenarios", "--out", str(out), "--kinds", "deadlines", "--robots", "5",
                 "--tasks", "6", "--worlds", "1", "--policies", "greedy", "--no-progress"]) == 0
    for name in ("scenario_runs.csv", "scenario_report.md", "scenario_objectives.png"):
        assert (out / name).stat().st_size > 0
    assert "missed_weighted" in capsys.readouterr().out
    with pytest.raises(SystemExit):
        main(["scenarios", "--out", str(out), "--kinds", "weather"])


def test_the_discovery_suite_is_the_thesis_worlds_as_they_are(tmp_path):
    written = generate_worlds(tmp_path, seed=2013, scenario="discovery")
    assert len(written) == 40
    for p in written:
        assert filecmp.cmp(p, scenario_dir("discovery") / p.name, shallow=False), p.name
        assert filecmp.cmp(p, path(p.stem), shallow=False), p.name


def test_the_discovery_kind_runs_once_per_allocator_with_time_to_discover(tmp_path):
    rows = run_suite(["discovery"], robots=[5], tiers=[6], worlds=2,
                     allocators=["greedy", "hungarian", "lookahead"])
    ran = [r for r in rows if r["end_reason"] != "refused"]
    assert {r["variant"] for r in ran} == {"aware"} and len(ran) == 4
    assert all(r["end_reason"] == "complete" for r in ran)
    assert all(0 < r["mean_time_to_discover"] <= r["max_time_to_discover"]
               <= r["completion_time"] and 0 < r["coverage"] <= 1 for r in ran)
    assert [r["allocator"] for r in rows if r["end_reason"] == "refused"] == ["lookahead"]
    text = report(rows)
    assert "## discovery (objective makespan)" in text
    assert "| greedy |" in text and "mean time to discover" in text
    assert "lookahead: refused" in text and "blind" not in text.split("## discovery")[1]
def test_the_heterogeneous_suite_is_seed_2013_with_the_thesis_positions(tmp_path):
    written = generate_worlds(tmp_path, seed=2013, scenario="heterogeneous")
    assert len(written) == 40
    sensors = set()
    for p in written:
        assert filecmp.cmp(p, scenario_dir("heterogeneous") / p.name, shallow=False), p.name
        tasks, thesis = read_task_file(p), read_task_file(path(p.stem))
        assert [(t.x, t.y, t.inspections) for t in tasks] == \
            [(t.x, t.y, t.inspections) for t in thesis]
        for t in tasks:
            sensors.add(t.sensor)
            allowed = {None: {t.inspections - 1.0}, "camera": {1.0, 2.0},
                       "thermal": {0.5, 1.0, 1.5}}[t.sensor]
            assert t.confidence in allowed, (p.name, t)
    assert sensors == {None, "camera", "thermal"}


def test_the_heterogeneous_team_mixes_speeds_and_sensors():
    team = scenario_team("heterogeneous", 10)
    assert len(team["speeds"]) == len(team["sensors"]) == 10
    assert team["sensors"][5] == team["sensors"][0] and len(set(team["speeds"])) == 3
    assert scenario_team("priorities", 5) is None


def test_the_heterogeneous_suite_completes_and_keeps_the_sensor_rule():
    import policies

    rows = run_suite(["heterogeneous"], robots=[5], tiers=[24], worlds=2,
                     allocators=["greedy", "hungarian", "spatial_queue", "lookahead"])
    ran = [r for r in rows if r["end_reason"] != "refused"]
    assert len(ran) == 6 and all(r["end_reason"] == "complete" for r in ran)
    assert all(r["variant"] == "aware" for r in rows)
    assert [r["allocator"] for r in rows if r["end_reason"] == "refused"] == ["lookahead"]
    # the rule, against the event log of one episode
    team = scenario_team("heterogeneous", 5)
    world = scenario_dir("heterogeneous") / "t24_w00.csv"
    tasks = read_task_file(world)
    alloc = policies.make_allocator("auction")
    env = policies.make_env(alloc, num_robots=5, task_file=str(world), motion="kinematic",
                            team=team)
    assert policies.rollout(env, alloc, seed=0)["end_reason"] == "complete"
    for e in env.world.events:
        if e.kind in ("claim", "inspection") and tasks[e.task].sensor is not None:
            assert tasks[e.task].sensor in team["sensors"][e.robot]
    assert "| greedy |" in report(rows) and "| mean | ends |" in report(rows)


def test_the_heterogeneous_optimum_bounds_every_allocator():
    from baselines.scenario_optimum import optimum_rows

    (row,) = optimum_rows("heterogeneous", 5, 6, worlds=1, allocators=("greedy", "hungarian"))
    assert row["status"] == "optimal" and row["world"] == "t06_w00"
    assert row["optimum_s"] <= min(row["greedy"], row["hungarian"]) + 1e-6


def test_every_registered_kind_has_its_worlds_objective_and_known_features():
    from baselines.scenarios import KINDS
    from mrta_env.sim.scenario import FEATURES
    from mrta_env.worlds import SCENARIOS, find_worlds

    assert {"priorities", "deadlines", "heterogeneous"} <= set(KINDS)
    for name, kind in KINDS.items():
        assert kind.objective == SCENARIOS[name]
        assert set(kind.variants) <= {"aware", "blind"} and kind.variants
        assert kind.features <= set(FEATURES) and kind.features
        assert find_worlds(scenario_dir(name))


def test_unsupported_names_the_allocators_that_do_not_handle_a_kind():
    from baselines.scenarios import unsupported

    names = ["greedy", "lookahead", "cbba", "spatial_queue[matrix=own]", "dplan", "nosuch"]
    assert unsupported("deadlines", names) == ["cbba", "dplan"]
    assert unsupported("priorities", ["hungarian", "cbba"]) == ["cbba"]


def _evaluate(tmp_path, *extra):
    return main(["evaluate", "--policies", "greedy,lookahead", "--robots", "5", "--tasks", "6",
                 "--worlds", "1", "--motion", "kinematic", "--no-progress", "--jobs", "1",
                 "--out", str(tmp_path / "ev"), *extra])


def test_evaluate_scenario_adds_a_report_section_and_a_figure_per_kind(tmp_path, capsys):
    from baselines.scenarios import read_rows

    assert _evaluate(tmp_path, "--scenario", "deadlines,priorities") == 0
    out = tmp_path / "ev"
    rows = read_rows(out / "scenario_runs.csv")
    assert {(r["scenario"], r["allocator"]) for r in rows} == {
        (k, a) for k in ("deadlines", "priorities") for a in ("greedy", "lookahead")}
    assert all(r["variant"] == "aware" and r["motion"] == "kinematic" for r in rows)
    report = (out / "report.md").read_text()
    assert "## Scenario: deadlines (objective missed_weighted)" in report
    assert "## Scenario: priorities (objective weighted_completion)" in report
    assert "| lookahead |" in report.split("## Scenario: deadlines")[1]
    for kind in ("deadlines", "priorities"):
        assert (out / "figures" / f"scenario_{kind}.png").stat().st_size > 0
    runs = (out / "runs.csv").read_text()
    capsys.readouterr()
    # the same command without --scenario: the same grid rows, no scenario section left
    assert _evaluate(tmp_path) == 0
    assert (out / "runs.csv").read_text() == runs
    assert not (out / "scenario_runs.csv").exists()
    assert "## Scenario:" not in (out / "report.md").read_text()
    assert not (out / "figures" / "scenario_deadlines.png").exists()


def test_evaluate_scenario_refuses_named_allocators_and_skips_default_ones(tmp_path, capsys,
                                                                           monkeypatch):
    import baselines.cli_eval as cli_eval
    from baselines.grid import named_grid

    code = main(["evaluate", "--policies", "greedy,cbba", "--scenario", "deadlines",
                 "--out", str(tmp_path / "a")])
    err = capsys.readouterr().err
    assert code == 2 and "--scenario deadlines: cbba" in err and "--policies" in err
    # a default list: the ones that do not handle the kind are skipped, in one line
    spec = named_grid("small", policies=("greedy", "cbba", "dplan"))
    args = cli_eval.argparse.Namespace(scenario=("deadlines", "priorities"), policies=None,
                                       worlds_dir=None)
    kinds = cli_eval.scenario_allocators(args, spec)
    assert kinds == {"deadlines": ("greedy",), "priorities": ("greedy",)}
    lines = capsys.readouterr().err.strip().splitlines()
    assert lines == [f"mrta evaluate: --scenario {k}: skipping cbba, dplan (they do not "
                     "handle its features)" for k in ("deadlines", "priorities")]
    for bad, flag in ((["--scenario", "weather"], "--scenario"),
                      (["--scenario", "deadlines", "--coordination", "distributed",
                        "--policies", "greedy"], "--scenario"),
                      (["--scenario", "deadlines", "--worlds", "11"], "--worlds")):
        try:
            code = main(["evaluate", "--out", str(tmp_path / "b"), *bad])
        except SystemExit as exc:
            code = exc.code
        assert code == 2 and flag in capsys.readouterr().err, bad
