"""``mrta bench lookahead-scale`` and ``mrta bench allocators --mode episodes``: the cases and
worlds they run, every decision timed, the episode unchanged by the timing, the report."""

from __future__ import annotations

import re

import pytest

import policies
from baselines.bench import allocators
from baselines.bench import lookahead_scale as ls


def test_cases_are_read_and_checked():
    assert ls.parse_case("100x100@20") == (100, 100, 20.0)
    assert ls.parse_case("1000x1000@200") == (1000, 1000, 200.0)
    for bad in ("100x100", "ax5@20", "0x5@20", "5x5@1", "5x5@x"):
        with pytest.raises(ValueError):
            ls.parse_case(bad)


def test_random_worlds_are_seeded_and_inside_the_arena():
    world = ls.random_world(40, 20.0, 3)
    assert world == ls.random_world(40, 20.0, 3) != ls.random_world(40, 20.0, 4)
    assert len(world) == 40
    assert all(abs(t["x"]) <= 9 and abs(t["y"]) <= 9 and 3 <= t["inspections"] <= 5
               for t in world)


def test_every_decision_is_timed_and_the_episode_is_unchanged():
    out = ls.timed_episode("greedy", 12, 10, 20.0, 2)
    allocator = policies.make_allocator("greedy")
    env = policies.make_env(allocator, num_robots=12, motion="kinematic",
                            tasks=ls.random_world(10, 20.0, 2),
                            arena={"width": 20.0, "height": 20.0})
    plain = policies.rollout(env, allocator, seed=2)
    assert out["completion_time"] == float(plain["completion_time"])
    assert len(out["times"]) >= allocator.stats()["rounds"] > 0
    assert out["wall"] >= sum(out["times"]) > 0 and out["work_units"] == ""
    la = ls.timed_episode("lookahead[iterations=10]", 12, 10, 20.0, 2)
    assert la["all_tasks_complete"] and la["work_units"] > 0


def test_main_prints_each_policy_the_comparison_and_no_target_for_other_sizes(capsys,
                                                                               tmp_path):
    csv = tmp_path / "scale.csv"
    assert ls.main(["--cases", "12x10@20", "--seeds", "0,1", "--policies",
                    "lookahead[iterations=10,plan_iterations=20],hungarian_online,greedy",
                    "--csv", str(csv)]) == 0
    out = capsys.readouterr().out
    assert "12 robots x 10 tasks, 20 m arena:" in out
    for name in ("lookahead[iterations=10,plan_iterations=20]", "hungarian_online",
                 "greedy"):
        assert re.search(rf"^  {re.escape(name)} +\d+ decisions, mean ", out, re.M)
    assert "(greedy's x" in out and "vs best other" in out and "target" not in out
    assert len(csv.read_text().strip().splitlines()) == 1 + 2 * 3


@pytest.mark.parametrize("argv", [["--cases", "5x5"], ["--seeds", "a"], ["--seeds", "1,1"],
                                  ["--policies", "nosuch"]])
def test_bad_arguments_exit_with_status_2(argv, capsys):
    with pytest.raises(SystemExit) as stop:
        ls.main(argv)
    assert stop.value.code == 2


def test_allocators_episodes_mode_prints_lookahead_beside_greedy(capsys):
    cases = [("8 robots x t06_w00", dict(robots=8, tasks=0, arena=20.0, seed=1,
                                          task_file=allocators.episode_cases()[0][1]
                                          ["task_file"].replace("t24", "t06"))),
             ("10 robots x 8 tasks", dict(robots=10, tasks=8, arena=20.0, seed=0))]
    lines = allocators.episodes(0, cases)
    ratios = [ln for ln in lines if ln.startswith("lookahead/greedy decision time ratio")]
    shape = r"mean \d+, max \d+ \(CPU: mean \d+, max \d+\)$"
    assert len(ratios) == 2 and all(re.search(shape, r) for r in ratios)
    labels = [c for c, _ in allocators.episode_cases(0)]
    assert labels == ["20 robots x t24_w00", "100 robots x 100 tasks, 20 m arena"]
