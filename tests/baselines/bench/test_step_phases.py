"""``mrta bench step-phases``: the phases it times lie inside ``env.step`` and are counted once
per step, and the physics episodes it runs beside them are the bench's."""

from __future__ import annotations

import pytest

from baselines.bench import step_phases as sp


def test_phases_are_inside_env_step_and_the_episode_is_the_bench_one():
    run = sp.episode()
    # the kinematic t24_w00 episode of `mrta bench motion`: 82 decisions, 110.3 s
    assert run["steps"] == 82
    assert run["simulated"] == pytest.approx(110.3, abs=0.05)
    assert all(run[k] > 0 for k in sp.PHASES)
    assert sum(run[k] for k in sp.PHASES) <= run["env.step"]  # disjoint calls inside steps


def test_physics_episodes_are_spread_and_counted():
    kinematic, physical = sp.measure(episodes=2, physics=1, warmup=0)
    assert len(kinematic) == 2 and len(physical) == 1
    assert physical[0]["sim_time"] == pytest.approx(126.1, abs=0.05)  # bench motion's
    assert physical[0]["steps"] == 82 and 0 < physical[0]["world"] <= physical[0]["step"]


def test_main_prints_every_phase_and_the_50x_budget(capsys):
    assert sp.main(["--episodes", "1", "--physics", "1", "--warmup", "0"]) == 0
    lines = capsys.readouterr().out.strip().splitlines()
    for key in sp.PHASES + ("rest of the step", "env.step"):
        assert any(line.strip().startswith(key) for line in lines)
    last = lines[-1].split()
    assert lines[-1].startswith("50x per simulated second needs ")
    # the budget is the physics rate (ms per simulated s) / 50 over the kinematic steps
    need, rate = float(last[5]), float(last[11])
    assert need == pytest.approx(rate * 1e3 / 50 * 110.33 / 82, rel=2e-3)


@pytest.mark.parametrize("argv", [["--episodes", "0"], ["--physics", "0"],
                                  ["--observation", "none"]])
def test_bad_arguments_are_refused(argv):
    with pytest.raises(SystemExit):
        sp.main(argv)
