"""``docs/adding-an-allocator.md``: its worked example, the guide's own code, is one package
and one registry line, and runs in both coordination modes and in the evaluation grid with
its label, colour and message kind, and no change anywhere else."""

from __future__ import annotations

import csv
import importlib
import re
import sys
from pathlib import Path

import pytest

import mrta_env
import policies
from baselines.evaluate import evaluate
from baselines.grid import GridSpec
from baselines.styles import label, style_of

GUIDE = Path(__file__).resolve().parents[2] / "docs" / "adding-an-allocator.md"
WORLD = str(mrta_env.worlds.path("t12_w00"))


def _package_code() -> str:
    """The guide's first Python block: the plug-in package's ``__init__.py``."""
    blocks = re.findall(r"```python\n(.*?)```", GUIDE.read_text(encoding="utf-8"), re.S)
    assert blocks and "SPEC = AllocatorSpec(" in blocks[0]
    return blocks[0]


@pytest.fixture(scope="module")
def plugin(tmp_path_factory):
    """The guide's package, written out as it stands, imported and registered (the one
    registry line at run time); unregistered afterwards."""
    root = tmp_path_factory.mktemp("plugins")
    (root / "task_nearest").mkdir()
    (root / "task_nearest" / "__init__.py").write_text(_package_code(), encoding="utf-8")
    sys.path.insert(0, str(root))
    try:
        module = importlib.import_module("task_nearest")
        policies.register(module.SPEC)
        yield module
    finally:
        policies.unregister("task_nearest")
        sys.path.remove(str(root))
        sys.modules.pop("task_nearest", None)


def _env(**config):
    return mrta_env.parallel_env(num_robots=5, task_file=WORLD, motion="kinematic", **config)


def test_the_ideal_mode_gives_greedys_claims(plugin):
    """Nearest task first is Algorithm 2's outcome written out: the same inspections at the
    same times as greedy with the same retire rule (greedy also counts its bids)."""
    mine = policies.rollout(_env(), policies.make_allocator("task_nearest"), seed=4)
    greedy = policies.rollout(_env(), policies.make_allocator("greedy[retire=when_useless]"),
                              seed=4)
    assert mine["all_tasks_complete"]
    for key in ("completion_time", "inspections", "mean_sim_time", "total_distance"):
        assert mine[key] == greedy[key]
    assert mine["messages_sent"] < greedy["messages_sent"]  # no BIDs


@pytest.mark.parametrize("loss", [0.0, 0.3])
def test_the_distributed_mode_runs_its_own_messages(plugin, loss):
    env = _env(coordination="distributed", radio={"loss": loss, "latency": 0.1})
    metrics = policies.rollout(env, policies.make_allocator("task_nearest"), seed=2)
    assert metrics["all_tasks_complete"] and not metrics["truncated"]
    sent = env.world.radio.counts
    intents = int(sent.kind("INTENT").sum())
    assert intents > 0
    assert int(sent.kind("BID").sum()) == 0  # only the kinds its spec declares
    assert plugin.INTENT.size((0, 1.0)) == 10  # a 4-byte header and its 6-byte schema


def test_it_joins_the_grid_the_summary_and_the_figures(plugin, tmp_path):
    spec = GridSpec(policies=("task_nearest", "greedy"), robots=(5,), tasks=(6,), worlds=2,
                    motion=("kinematic",))
    out = evaluate(spec, tmp_path / "eval", jobs=1, backend="serial", progress=False)
    with out.sweep.runs_csv.open(encoding="utf-8") as f:
        rows = list(csv.DictReader(f))
    mine = [r for r in rows if r["allocator"] == "task_nearest"]
    assert len(mine) == 2 and all(r["error"] == "" for r in mine)
    assert label("task_nearest") == "NT" and style_of("task_nearest").color == "#f0e442"
    assert "| NT |" in out.summary_md.read_text(encoding="utf-8")
    assert out.figures and out.report_md.exists()


def test_the_guide_touches_one_package_and_one_registry_line():
    """The worked example imports only public building blocks (no private names, nothing of
    baselines or train), and the guide names the two places it adds."""
    code = _package_code()
    assert not re.search(r"import _|\._[a-z]", code)
    assert "baselines" not in code and "train" not in code
    text = GUIDE.read_text(encoding="utf-8")
    assert "PLUGINS" in text and "policies.register(SPEC)" in text
