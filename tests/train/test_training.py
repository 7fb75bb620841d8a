"""The first-generation trainer (:func:`train.train.train`, ``learned[version=1]``): a few
hundred steps train, save, reload, resume; the same seed, the same training. ``mrta train``
itself (the second generation's recipe) is tested in test_recipe.py."""

from __future__ import annotations

import json

import numpy as np
import pytest

pytest.importorskip("sb3_contrib")

import mrta_env  # noqa: E402
import policies  # noqa: E402
from mrta_env.api.features import FeatureConfig  # noqa: E402
from policies.learned.trust import verify_model  # noqa: E402
from train.cli import parse_counts  # noqa: E402
from train.ship import ship  # noqa: E402
from train.train import TrainConfig, train  # noqa: E402

SMALL = {"robots": (2, 3), "tasks": (3,), "n_steps": 32, "batch_size": 80, "n_epochs": 2,
         "features": FeatureConfig(k_tasks=3, k_mates=2), "progress": False, "bc_episodes": 0}


def test_train_save_reload_and_resume(tmp_path):
    out = tmp_path / "run"
    cfg = TrainConfig(steps=320, out=str(out), eval_every=160, eval_worlds=1,
                      checkpoint_every=160, **{**SMALL, "bc_episodes": 2})
    info = train(cfg)
    assert info["timesteps"] >= 320
    for name in ("final.zip", "best.zip", "episodes.csv", "eval.csv", "run.json"):
        assert (out / name).is_file(), name
    ckpts = sorted((out / "checkpoints").glob("ckpt_*_steps.zip"))
    assert ckpts
    assert list((out / "logs").glob("events.out.tfevents.*"))  # TensorBoard
    assert (out / "logs" / "progress.csv").is_file()
    # every model written carries its SHA-256 (checked on load), shipped copies too
    for model in (out / "final.zip", out / "best.zip", *ckpts):
        verify_model(model)
    ship(out, "final", tmp_path / "shipped")
    verify_model(tmp_path / "shipped" / "learned.zip")

    alloc = policies.make_allocator("learned", path=out / "final.zip")
    env = mrta_env.parallel_env(num_robots=3, tasks=[
        {"x": 0.0, "y": -5.0, "inspections": 2}, {"x": 4.0, "y": 0.0, "inspections": 1}])
    met = policies.rollout(env, alloc, seed=0, max_steps=200)
    assert met["inspections"] > 0

    resumed = train(TrainConfig(steps=640, out=str(out), eval_every=0, checkpoint_every=0,
                                resume=str(ckpts[-1]), **SMALL))
    assert resumed["timesteps"] >= 640
    assert json.loads((out / "run.json").read_text())["wall_s"] >= info["wall_s"]


def test_parse_counts():
    assert parse_counts("5,10, 20") == (5, 10, 20)
    assert parse_counts("6-9,12") == (6, 7, 8, 9, 12)
    with pytest.raises(Exception, match="positive"):
        parse_counts("0")


def test_same_seed_same_training(tmp_path):
    runs = []
    for k in range(2):
        train(TrainConfig(steps=160, out=str(tmp_path / f"s{k}"), eval_every=0,
                          checkpoint_every=0, seed=3, **SMALL))
        from sb3_contrib import MaskablePPO

        model = MaskablePPO.load(tmp_path / f"s{k}" / "final.zip", device="cpu")
        runs.append(np.concatenate([p.detach().numpy().ravel()
                                    for p in model.policy.parameters()]))
    assert np.array_equal(runs[0], runs[1])
