"""``mrta bench motion``: what each timed episode reports, and the lines it prints."""

from __future__ import annotations

import re

from baselines.bench.motion import speed_up, timed_episode
from mrta_env.config import make_config


def test_a_timed_episode_splits_the_step_into_the_world_and_its_advance():
    cfg = make_config(num_robots=3, motion="kinematic", tasks=[
        {"x": 1.0, "y": 2.0, "inspections": 2}, {"x": -3.0, "y": 0.5, "inspections": 1}])
    run = timed_episode(cfg)
    assert run["steps"] > 0 and run["sim_time"] > 0
    assert run["completion_time"] == run["sim_time"]
    # the world's time (claims + advance) holds its advance and sits inside env.step's
    assert 0 < run["advance"] <= run["world"] <= run["step"]


def test_the_speed_up_lines_name_both_ratios_per_simulated_second():
    lines = speed_up(repeats=1)
    per_run = [line for line in lines if line.startswith("per-run speed-ups")]
    assert len(per_run) == 1 and "(env.step)" in per_run[0] and "(world)" in per_run[0]
    assert any(line.startswith("the world's advance alone") for line in lines)
    last = re.fullmatch(r"kinematic/physics speed-up per simulated second: ([\d.]+) "
                        r"\(env\.step\), ([\d.]+) \(world\)", lines[-1])
    assert last is not None  # (the figures themselves are the bench's, not a test's)
