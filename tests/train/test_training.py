"""Training smoke tests: a few hundred steps train, save, reload, resume; the CLI and plot."""

from __future__ import annotations

import json
import re

import numpy as np
import pytest

pytest.importorskip("sb3_contrib")

import mrta_env  # noqa: E402
import policies  # noqa: E402
from mrta_env.api.features import FeatureConfig  # noqa: E402
from policies.learned.trust import verify_model  # noqa: E402
from train.cli import main, parse_counts  # noqa: E402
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


def test_cli_trains_shows_progress_and_plots(tmp_path, capsys):
    out = tmp_path / "cli"
    rc = main(["--steps", "100", "--robots", "2,3", "--tasks", "3", "--seed", "4", "--out",
               str(out), "--n-steps", "32", "--batch-size", "80", "--eval-every", "0",
               "--checkpoint-every", "0", "--k-tasks", "3", "--k-mates", "2",
               "--bc-episodes", "2", "--max-minutes", "5"])
    assert rc == 0
    err = capsys.readouterr().err.replace("\r", "\n")
    # the warm start's bars, then the PPO bar, which ends at the announced step count:
    # 100 steps rounded up to one rollout of 32 steps x 5 robots
    assert "[bc] teacher episodes: 100%" in err and "2/2" in err
    assert "[bc] fitting: 100%" in err and "20/20" in err
    assert "training 160 robot decisions (--steps rounded up" in err
    counts = [int(n) for n in re.findall(r"PPO:.*?(\d+)/160", err)]
    assert counts and counts[-1] == 160 and max(counts) == 160
    run = json.loads((out / "run.json").read_text())
    assert run["timesteps"] == 160
    assert run["command"].startswith("mrta train --steps 100")
    assert run["config"]["seed"] == 4 and run["config"]["robots"] == [2, 3]
    png = (out / "curve.png").read_bytes()
    assert png[:8] == b"\x89PNG\r\n\x1a\n"


def test_every_option_has_help_and_shows_its_default():
    from train.cli import build_parser

    text = build_parser().format_help().split("options:", 1)[1]
    blocks = re.split(r"\n(?=  -)", text.strip("\n"))
    assert len(blocks) == 27  # -h and 26 options
    for block in blocks[1:]:
        words = " ".join(block.split())
        assert "(default: " in words and len(words.split()) > 4, block
    assert "(default: 1500000)" in text and "(default: 5,10,15,20)" in text


def test_cli_rejects_missing_checkpoint(tmp_path, capsys):
    assert main(["--resume", str(tmp_path / "nope.zip"), "--out", str(tmp_path)]) == 2
    assert "no checkpoint" in capsys.readouterr().err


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
