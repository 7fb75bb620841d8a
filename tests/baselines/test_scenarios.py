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


def test_every_registered_kind_has_its_worlds_objective_and_known_features():
    from baselines.scenarios import KINDS
    from mrta_env.sim.scenario import FEATURES
    from mrta_env.worlds import SCENARIOS, find_worlds

    assert {"priorities", "deadlines"} <= set(KINDS)
    for name, kind in KINDS.items():
        assert kind.objective == SCENARIOS[name] != "makespan"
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
