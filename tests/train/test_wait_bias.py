"""The wait-bias calibration per team size (train.wait_bias): the pick, the schedule it
writes into a weights file, and a real calibration run on a small point."""

from __future__ import annotations

import json
import shutil

import pytest

import policies
from policies.learned import DEFAULT_WEIGHTS, WeightsError, load_weights
from train.wait_bias import calibrate, main, schedule, write_schedule


def _rows(robots, by_bias):
    return [{"robots": robots, "tasks": robots, "world": w, "bias": b, "completion_time": t,
             "all_tasks_complete": ok}
            for b, runs in by_bias.items() for w, (t, ok) in enumerate(runs)]


def test_the_pick_is_the_lowest_mean_of_complete_biases_ties_to_the_lower():
    rows = (_rows(50, {2.0: [(70, True), (60, True)], 3.0: [(60, True), (60, True)],
                       4.0: [(55, True), (65, True)]})
            + _rows(100, {2.0: [(80, True)], 3.0: [(40, False)], 3.5: [(50, True)]})
            + _rows(10, {2.0: [(30, True)], 3.0: [(20, True)]}))
    sched, means = schedule(rows, base=2.0, keep=20)
    # 10 robots is at or below keep: the model's own bias stays there
    assert sched == [[20, 2.0], [50, 3.0], [100, 3.5]]  # 3.0 at 100 did not complete
    assert means[(50, 2.0)] == 65.0
    with pytest.raises(ValueError, match="no bias completed every world at 100 robots"):
        schedule(_rows(100, {3.0: [(40, False)]}), 2.0, 20)


def test_the_schedule_goes_into_the_weights_file_and_is_read_back(tmp_path):
    path = tmp_path / DEFAULT_WEIGHTS.name
    for suffix in ("", ".sha256"):
        shutil.copyfile(str(DEFAULT_WEIGHTS) + suffix, str(path) + suffix)
    shutil.copyfile(DEFAULT_WEIGHTS.with_suffix(".json"), path.with_suffix(".json"))
    before, _ = load_weights(path)
    write_schedule(path, [[20, 2.0], [60, 3.25]], command="python -m train.wait_bias ...")
    after, meta = load_weights(path)
    assert before.keys() == after.keys() and all((before[k] == after[k]).all() for k in before)
    alloc = policies.make_allocator("learned", path=str(path))  # the new SHA-256 checks out
    assert alloc.net.bias_for(60) == 3.25 and alloc.net.bias_for(10) == 2.0
    info = json.loads(path.with_suffix(".json").read_text())
    assert info["wait_bias_by_team"] == [[20, 2.0], [60, 3.25]]
    assert info["wait_bias_command"].startswith("python -m train.wait_bias")
    with pytest.raises(WeightsError, match="increase"):
        write_schedule(path, [[60, 2.0], [20, 3.0]])


def test_a_calibration_run_is_deterministic_and_completes():
    a = calibrate([(6, 6)], [1.0, 3.0], worlds=1, seed=1)
    assert a == calibrate([(6, 6)], [1.0, 3.0], worlds=1, seed=1)
    assert [r["bias"] for r in a] == [1.0, 3.0] and all(r["all_tasks_complete"] for r in a)


def test_bad_arguments_are_refused_by_name(capsys):
    for argv in (["--points", "50"], ["--points", "axb"], ["--biases", "nan"],
                 ["--worlds", "0"]):
        with pytest.raises(SystemExit):
            main(argv)
        assert "--points" in capsys.readouterr().err
