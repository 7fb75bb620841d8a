"""``mrta train``, the recipe: every stage runs and is validated whatever the budget, the best
model is a trained one, the last message says where it is and how to evaluate it, resume,
the same seed gives the same weights. Tiny budgets (seconds); the shipped recipe is `slow`."""

from __future__ import annotations

import csv
import json
import re
import shlex

import numpy as np
import pytest

pytest.importorskip("sb3_contrib")

import policies  # noqa: E402
from train.cli import build_parser, main  # noqa: E402
from train.plot import xlimits  # noqa: E402

TINY = ["--robots", "2,3", "--tasks", "3", "--width", "8", "--workers", "1", "--wait-biases", "",
        "--bc-epochs", "2", "--dagger-epochs", "1", "--n-steps", "16", "--batch-size", "40",
        "--n-epochs", "1", "--eval-worlds", "1", "--teacher", "greedy", "--no-progress"]


def rows(out):
    with (out / "eval.csv").open() as f:
        return list(csv.DictReader(f))


def test_a_budget_below_eval_every_still_validates_and_keeps_a_trained_model(tmp_path, capsys):
    out = tmp_path / "run"
    assert main([*TINY, "--bc-episodes", "3", "--dagger-rounds", "1", "--dagger-episodes", "2",
                 "--steps", "80", "--eval-every", "100000", "--out", str(out)]) == 0
    said = capsys.readouterr().out
    stages = [r["stage"] for r in rows(out)]
    assert stages == ["bc", "dagger1", "final"]  # every stage, and the end of the run
    best = [r for r in rows(out) if r["best"] == "1"]
    assert best and best[-1]["stage"] in ("bc", "dagger1", "final")
    assert str(out / "best.safetensors") in said and "mrta evaluate" in said
    assert f"--model {out / 'best.safetensors'}" in said
    assert str(out / "final.zip") in said  # where to resume from
    run = json.loads((out / "run.json").read_text())
    assert run["command"].startswith("mrta train --robots 2,3")
    assert run["ppo_steps"] >= 80 and run["git_commit"]
    for stage in ("bc", "dagger1"):
        assert run["timing"]["stages"][stage]["robot_decisions_per_s"] > 0
    assert run["timing"]["ppo"]["collect_robot_decisions_per_s"] > 0
    assert (out / "curve.png").read_bytes()[:4] == b"\x89PNG"
    for name in ("best", "final", "bc", "dagger1"):
        policies.make_allocator("learned", path=out / f"{name}.safetensors")  # hash checked


def test_no_warm_start_never_makes_an_untrained_network_the_best(tmp_path):
    out = tmp_path / "cold"
    assert main([*TINY, "--bc-episodes", "0", "--dagger-rounds", "1", "--steps", "0",
                 "--out", str(out)]) == 0
    assert [r["best"] for r in rows(out)] == ["0"]  # validated, never a candidate
    run = json.loads((out / "run.json").read_text())
    assert "untrained" in run["best_stage"]["stage"]
    out2 = tmp_path / "ppo_only"
    assert main([*TINY, "--bc-episodes", "0", "--dagger-rounds", "0", "--steps", "48",
                 "--eval-every", "0", "--out", str(out2)]) == 0
    assert [(r["stage"], r["best"]) for r in rows(out2)] == [("final", "1")]


def test_resume_continues_the_ppo_stage(tmp_path):
    out = tmp_path / "r"
    base = [*TINY, "--bc-episodes", "2", "--dagger-rounds", "0", "--out", str(out)]
    assert main([*base, "--steps", "48", "--eval-every", "0"]) == 0
    first = json.loads((out / "run.json").read_text())
    assert main([*base, "--steps", "96", "--eval-every", "0", "--resume",
                 str(out / "final.zip")]) == 0
    again = json.loads((out / "run.json").read_text())
    assert again["ppo_steps"] >= 96 > first["ppo_steps"]
    assert again["wall_s"] >= first["wall_s"]
    assert [r["stage"] for r in rows(out)] == ["bc", "final", "final"]


def test_same_seed_same_weights(tmp_path):
    got = []
    for k, workers in enumerate(("1", "2")):
        out = tmp_path / f"s{k}"
        args = [*TINY, "--bc-episodes", "4", "--dagger-rounds", "1", "--dagger-episodes", "2",
                "--steps", "32", "--seed", "3", "--out", str(out)]
        args[args.index("--workers") + 1] = workers  # the collection's processes change nothing
        assert main(args) == 0
        got.append((out / "final.safetensors").read_bytes())
    assert got[0] == got[1]


def test_the_lookahead_teacher_with_a_small_budget(tmp_path):
    out = tmp_path / "la"
    args = [*TINY, "--bc-episodes", "2", "--dagger-rounds", "1", "--dagger-episodes", "1",
            "--steps", "0", "--out", str(out)]
    args[args.index("--teacher") + 1] = "lookahead[plan_iterations=20,iterations=5]"
    assert main(args) == 0
    run = json.loads((out / "run.json").read_text())
    assert run["timing"]["stages"]["bc"]["teacher_cpu_s"] > 0


def test_queue_actions_learn_the_teachers_plan_heads(tmp_path):
    from policies.learned import LearnedAllocator
    from train.distill import collect
    from train.set_env import Pads
    from train.vec_env import make_samplers

    teacher = "lookahead[plan_iterations=20,iterations=5]"
    pads = Pads.of((3, 4), (6,))
    data = collect(make_samplers((3, 4), (6,), None), 4, 0, teacher, pads, 0.99, queue=True)
    lab = data.labels[data.labels > 0] - 1
    at = np.flatnonzero(data.labels > 0)
    claimable = data.obs["tasks"][at, lab, 0] > 0.5
    held = data.obs["tasks"][at, lab, 5] > 0.5
    assert (data.masks[np.arange(len(data)), np.maximum(data.labels, 0)] | (data.labels < 0)).all()
    assert (~claimable).any() and held[~claimable].all()  # some labels queue for a held task
    plain = collect(make_samplers((3, 4), (6,), None), 4, 0, teacher, pads, 0.99)
    lab = plain.labels[plain.labels > 0] - 1  # the claims only: every label claimable
    assert (plain.obs["tasks"][np.flatnonzero(plain.labels > 0), lab, 0] > 0.5).all()
    out = tmp_path / "queue"
    args = [*TINY, "--actions", "queue", "--bc-episodes", "2", "--dagger-rounds", "1",
            "--dagger-episodes", "1", "--steps", "40", "--out", str(out)]
    args[args.index("--teacher") + 1] = teacher
    assert main(args) == 0
    for name in ("best", "final", "bc", "dagger1"):
        alloc = LearnedAllocator(path=out / f"{name}.safetensors")
        assert alloc.net is not None and alloc.net.queue, name


def test_task_mixing_blocks_train_ship_and_resume(tmp_path, capsys):
    out = tmp_path / "mix"
    base = [*TINY, "--mix", "1", "--bc-episodes", "2", "--dagger-rounds", "1",
            "--dagger-episodes", "1", "--out", str(out)]
    assert main([*base, "--steps", "32", "--eval-every", "0"]) == 0
    for name in ("best", "final", "bc", "dagger1"):
        alloc = policies.make_allocator("learned", path=out / f"{name}.safetensors")
        assert alloc.net.cfg.mix == 1 and "mix0.v.weight" in alloc.net.w, name
    assert main([*base, "--steps", "64", "--eval-every", "0", "--resume",
                 str(out / "final.zip")]) == 0
    alloc = policies.make_allocator("learned", path=out / "final.safetensors")
    assert alloc.net.cfg.mix == 1
    for bad in ("-1", "5", "x"):
        with pytest.raises(SystemExit):
            main([*TINY, "--mix", bad, "--out", str(tmp_path / "bad")])
        assert "--mix" in capsys.readouterr().err


def _tensors(path):
    from policies.learned.weights import load_weights

    return load_weights(path)[0]


def test_init_starts_from_a_weights_file_and_dagger_continues_without_bc(tmp_path):
    first = tmp_path / "first"
    assert main([*TINY, "--bc-episodes", "2", "--dagger-rounds", "0", "--steps", "0",
                 "--out", str(first)]) == 0
    start = first / "bc.safetensors"
    # nothing to fit: the run's weights are the file's, tensor for tensor
    same = tmp_path / "same"
    assert main([*TINY, "--init", str(start), "--bc-episodes", "0", "--dagger-rounds", "0",
                 "--steps", "0", "--out", str(same)]) == 0
    a, b = _tensors(start), _tensors(same / "final.safetensors")
    assert set(a) == set(b) and all(np.array_equal(a[k], b[k]) for k in a)
    assert [r["stage"] for r in rows(same)] == ["init", "final"]
    assert rows(same)[0]["best"] == "1"  # a trained network: a candidate
    # DAgger with no BC stage continues from it (without --init it is skipped)
    cont = tmp_path / "cont"
    args = [*TINY, "--init", str(start), "--bc-episodes", "0", "--dagger-rounds", "1",
            "--dagger-episodes", "2", "--steps", "0", "--out", str(cont)]
    args[args.index("--width") + 1] = "16"  # the file's width wins
    assert main(args) == 0
    assert [r["stage"] for r in rows(cont)] == ["init", "dagger1", "final"]
    run = json.loads((cont / "run.json").read_text())
    assert run["timing"]["stages"]["dagger1"]["samples"] > 0
    net, _ = policies.learned.SetNet.load(cont / "final.safetensors")
    assert net.cfg.width == 8
    assert not np.array_equal(_tensors(cont / "final.safetensors")["score.2.weight"],
                              a["score.2.weight"])  # fitted further


def test_init_refuses_a_bad_file_before_any_work(tmp_path, capsys):
    first = tmp_path / "first"
    assert main([*TINY, "--bc-episodes", "2", "--dagger-rounds", "0", "--steps", "0",
                 "--out", str(first)]) == 0
    start = first / "bc.safetensors"
    base = [*TINY, "--bc-episodes", "0", "--dagger-rounds", "1", "--steps", "0"]
    assert main([*base, "--init", str(tmp_path / "none.safetensors"),
                 "--out", str(tmp_path / "a")]) == 2
    assert "--init: no weights file" in capsys.readouterr().err
    junk = tmp_path / "junk.safetensors"
    junk.write_bytes(b"not a weights file")
    assert main([*base, "--init", str(junk), "--out", str(tmp_path / "b")]) == 2
    err = capsys.readouterr().err
    assert "--init" in err and str(junk) in err
    assert not (tmp_path / "b" / "eval.csv").exists()  # refused before any work
    tampered = tmp_path / "tampered.safetensors"
    data = bytearray(start.read_bytes())
    data[-1] ^= 1
    tampered.write_bytes(bytes(data))
    (tmp_path / "tampered.safetensors.sha256").write_text(
        (first / "bc.safetensors.sha256").read_text())
    assert main([*base, "--init", str(tampered), "--out", str(tmp_path / "c")]) == 2
    assert str(tampered) in capsys.readouterr().err
    assert main([*base, "--init", str(start), "--actions", "claim",
                 "--out", str(tmp_path / "d")]) == 2
    assert "'queue' actions" in capsys.readouterr().err
    with pytest.raises(SystemExit):
        main([*base, "--init", str(start), "--resume", str(first / "final.zip"),
              "--out", str(tmp_path / "e")])
    assert "--init and --resume" in capsys.readouterr().err
    from train.recipe import RecipeConfig, run_recipe

    with pytest.raises(ValueError, match="--init and --resume"):
        run_recipe(RecipeConfig(init=str(start), resume=str(first / "final.zip"),
                                out=str(tmp_path / "f")))


def test_every_option_has_help_and_shows_its_default():
    text = build_parser().format_help().split("options:", 1)[1]
    blocks = re.split(r"\n(?=  -)", text.strip("\n"))
    for block in blocks[1:]:
        words = " ".join(block.split())
        assert "(default: " in words and len(words.split()) > 4, block
    assert "(default: 5,10,15,20)" in text and "lookahead[" in text


def test_bad_flags_are_refused_before_any_work(tmp_path, capsys):
    with pytest.raises(SystemExit):
        main(["--teacher", "nonsense", "--out", str(tmp_path / "x")])
    assert "--teacher" in capsys.readouterr().err
    assert main(["--resume", str(tmp_path / "nope.zip"), "--out", str(tmp_path)]) == 2


def test_a_lone_validation_point_gets_a_real_axis():
    lo, hi = xlimits(np.array([0.0]))
    assert lo < 0 < 1 <= hi
    lo, hi = xlimits(np.array([0.0, 40_000.0]))
    assert lo < 0 and hi > 40_000


RESULTS_COMMAND = None  # read from train/RESULTS.md by the slow test


@pytest.mark.slow
def test_the_shipped_recipe_runs(tmp_path):
    """The recipe as RESULTS.md writes it (about an hour on 2 cores)."""
    from pathlib import Path

    text = (Path(__file__).resolve().parents[2] / "train" / "RESULTS.md").read_text()
    line = next(ln.strip() for ln in text.splitlines()
                if ln.strip().startswith("mrta train ") and "--out" in ln)
    args = shlex.split(line)[2:]
    args[args.index("--out") + 1] = str(tmp_path / "shipped")
    assert main(args) == 0
    best = json.loads((tmp_path / "shipped" / "run.json").read_text())["best_stage"]
    assert best["ratio_teacher"] < 1.5


def test_the_wait_calibration_validates_each_bias_and_records_the_one_folded(tmp_path):
    out = tmp_path / "cal"
    args = [*TINY, "--bc-episodes", "3", "--dagger-rounds", "0", "--steps", "0", "--out",
            str(out)]
    args[args.index("--wait-biases") + 1] = "1,2"
    assert main(args) == 0
    stages = [r["stage"] for r in rows(out)]
    assert stages[:3] == ["bc", "bc, wait bias 1", "bc, wait bias 2"]
    run = json.loads((out / "run.json").read_text())
    folded = run["timing"]["stages"]["bc"]["wait_bias"]
    by_stage = {r["stage"]: float(r["ratio_teacher"]) for r in rows(out)[:3]}
    best_bias = min(((by_stage[s], b) for s, b in (("bc", 0.0), ("bc, wait bias 1", 1.0),
                                                    ("bc, wait bias 2", 2.0))))[1]
    assert folded == best_bias
