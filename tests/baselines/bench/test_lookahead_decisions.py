"""``mrta bench lookahead-decisions``: it times every decision of the allocator, and the
episode it times is the grid's (same seed, same completion time)."""

from __future__ import annotations

import pytest

import policies
from baselines.bench import lookahead_decisions as ld
from mrta_env.worlds import path as world_path


def test_the_seed_is_the_grids():
    # the run key of 20 robots x t18_w00 in the thesis grid carries seed 594704484
    assert ld.grid_seed(20, "t18_w00") == 594704484


def test_every_decision_is_timed_and_the_episode_is_unchanged():
    seed = ld.grid_seed(5, "t06_w01")
    out = ld.timed_episode("lookahead", 5, "t06_w01", "kinematic", seed)
    allocator = policies.make_allocator("lookahead")
    env = policies.make_env(allocator, num_robots=5, task_file=str(world_path("t06_w01")),
                            motion="kinematic")
    plain = policies.rollout(env, allocator, seed=seed)
    assert out["completion_time"] == pytest.approx(float(plain["completion_time"]), abs=0)
    # a round is a decision at which some robot could claim: each is one timed call
    assert len(out["times"]) >= allocator.stats()["rounds"] > 0
    assert all(t > 0 for t in out["times"]) and out["cpu"] > 0


def test_main_prints_one_line_per_policy_and_the_ratios(capsys):
    ld.main(["--robots", "5", "--world", "t06_w00", "--policy", "lookahead",
             "--policy", "lookahead[targeted=1.0]", "--policy", "learned"])
    lines = capsys.readouterr().out.strip().splitlines()
    assert lines[0].startswith("5 robots, t06_w00, kinematic, seed ")
    assert "OMP_NUM_THREADS=" in lines[0] and "load average" in lines[0]
    assert lines[1].startswith("lookahead: ") and lines[2].startswith("lookahead[targeted=1.0]: ")
    assert lines[3].startswith("learned: ")
    assert all(" decisions, mean " in line and "(CPU " in line and "completion" in line
               for line in lines[1:4])
    assert lines[4].startswith("lookahead / lookahead[targeted=1.0], mean decision time: ")
    assert lines[5].startswith("lookahead / learned, mean decision time: ")
    assert lines[5].endswith("x CPU") and len(lines) == 6


def test_the_learned_allocator_is_timed_too():
    seed = ld.grid_seed(5, "t06_w01")
    out = ld.timed_episode("learned", 5, "t06_w01", "kinematic", seed)
    assert len(out["times"]) == len(out["cpus"]) > 0 and out["completion_time"] > 0
