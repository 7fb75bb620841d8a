"""``docs/adding-a-motion-model.md``: its worked example, the guide's own code, is one module
and one registry line, and runs every allocator in both coordination modes, renders, and
joins the evaluation's motion axis, with no change anywhere else."""

from __future__ import annotations

import csv
import importlib
import os
import re
import sys
from pathlib import Path

import pytest

os.environ.setdefault("SDL_VIDEODRIVER", "dummy")

import mrta_env  # noqa: E402
import policies  # noqa: E402
from baselines.evaluate import evaluate  # noqa: E402
from baselines.grid import GridSpec  # noqa: E402
from mrta_env.config import ConfigError, motion_names, unregister_motion_model  # noqa: E402

GUIDE = Path(__file__).resolve().parents[2] / "docs" / "adding-a-motion-model.md"
WORLD = str(mrta_env.worlds.path("t12_w00"))


def _module_code() -> str:
    blocks = re.findall(r"```python\n(.*?)```", GUIDE.read_text(encoding="utf-8"), re.S)
    assert blocks and "register_motion_model(" in blocks[0]
    return blocks[0]


@pytest.fixture(scope="module")
def points(tmp_path_factory):
    """The guide's module, written out as it stands and imported (it registers itself);
    unregistered afterwards."""
    root = tmp_path_factory.mktemp("motion")
    (root / "points.py").write_text(_module_code(), encoding="utf-8")
    sys.path.insert(0, str(root))
    try:
        yield importlib.import_module("points")
    finally:
        unregister_motion_model("points")
        sys.path.remove(str(root))
        sys.modules.pop("points", None)


def test_the_config_knows_the_name_only_once_registered(points):
    assert "points" in motion_names()
    env = mrta_env.parallel_env(num_robots=5, task_file=WORLD, motion="points")
    assert type(env.world).__name__ == "PointWorld"
    with pytest.raises(ConfigError, match="motion must be one of"):
        mrta_env.parallel_env(num_robots=5, task_file=WORLD, motion="teleport")


@pytest.mark.parametrize("name", ["greedy", "spatial_queue", "auction", "hungarian",
                                  "hungarian_online", "lookahead"])
def test_every_allocator_completes_in_the_ideal_mode(points, name):
    env = mrta_env.parallel_env(num_robots=5, task_file=WORLD, motion="points")
    metrics = policies.rollout(env, policies.make_allocator(name), seed=1)
    assert metrics["all_tasks_complete"] and not metrics["truncated"]
    # straight lines at 0.5 m/s: no robot's clock is shorter than its path allows
    for robot in metrics["robots"]:
        assert robot["sim_time"] >= robot["distance"] / points.SPEED - 0.1


@pytest.mark.parametrize("name", ["greedy", "auction", "hungarian_online"])
def test_the_distributed_mode_runs_on_it(points, name):
    env = mrta_env.parallel_env(num_robots=5, task_file=WORLD, motion="points",
                                coordination="distributed", radio={"loss": 0.2})
    metrics = policies.rollout(env, policies.make_allocator(name), seed=2)
    assert metrics["all_tasks_complete"]
    a = policies.rollout(env, policies.make_allocator(name), seed=2)
    assert a == metrics  # the same seed, the same episode


def test_it_renders(points):
    env = mrta_env.parallel_env(render_mode="rgb_array", num_robots=5, task_file=WORLD,
                                motion="points")
    env.reset(seed=0)
    frame = env.render()
    assert frame.ndim == 3 and frame.shape[2] == 3
    env.close()


def test_it_joins_the_motion_axis_of_the_grid(points, tmp_path):
    spec = GridSpec(policies=("greedy",), robots=(5,), tasks=(6,), worlds=2,
                    motion=("points", "kinematic"))
    out = evaluate(spec, tmp_path / "eval", jobs=1, backend="serial", progress=False)
    with out.sweep.runs_csv.open(encoding="utf-8") as f:
        rows = list(csv.DictReader(f))
    assert sorted(r["motion"] for r in rows) == ["kinematic", "kinematic", "points", "points"]
    assert all(r["error"] == "" and r["all_tasks_complete"] == "True" for r in rows)
