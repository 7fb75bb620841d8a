"""The behaviour-cloning warm start: teacher specs, the nearest-uncontested rule, labels."""

from __future__ import annotations

import numpy as np
import pytest

pytest.importorskip("sb3_contrib")

import policies  # noqa: E402
from mrta_env.api.features import OWN, SLOT_NEARER, TASK, FeatureConfig  # noqa: E402
from train.imitation import NearestUncontested, collect, make_teacher  # noqa: E402
from train.train import TrainConfig  # noqa: E402


def test_teacher_spec_per_team_size():
    spec = "5:nearest_uncontested,15:auction,greedy"
    assert isinstance(make_teacher(spec, 15, FeatureConfig()), policies.AuctionAllocator)
    assert isinstance(make_teacher(spec, 10, FeatureConfig()), policies.GreedyAllocator)
    rule = make_teacher(spec, 5, FeatureConfig())
    assert isinstance(rule.model, NearestUncontested)
    with pytest.raises(ValueError, match="no teacher"):
        make_teacher("5:greedy", 10, FeatureConfig())


def test_nearest_uncontested_rule():
    k = 3
    obs = np.zeros((3, OWN + TASK * k), np.float32)
    masks = np.array([[1, 1, 1, 0], [1, 1, 1, 1], [1, 0, 0, 0]], bool)
    obs[0, OWN + SLOT_NEARER] = 0.25  # robot 0: someone is nearer to its nearest task
    obs[1, OWN + np.arange(k) * TASK + SLOT_NEARER] = 0.5  # robot 1: contested everywhere
    act, _ = NearestUncontested().predict(obs, action_masks=masks)
    assert act.tolist() == [2, 1, 0]


def test_collect_labels_are_valid_slots():
    cfg = TrainConfig(robots=(2, 3), tasks=(3,), teacher="greedy",
                      features=FeatureConfig(k_tasks=3, k_mates=1))
    data = collect(cfg, 2)
    n = len(data["obs"])
    assert data["masks"].shape == (n, 4) and data["returns"].shape == (n,)
    labelled = np.flatnonzero(data["labels"] >= 0)
    assert len(labelled) > 0
    assert data["masks"][labelled, data["labels"][labelled]].all()
    assert np.isfinite(data["returns"]).all() and data["returns"].min() < 0  # time penalty


def test_dagger_student_acts_teacher_labels():
    cfg = TrainConfig(robots=(3,), tasks=(3,), teacher="greedy",
                      features=FeatureConfig(k_tasks=3, k_mates=1))
    student = make_teacher("nearest_uncontested", 3, cfg.features)
    a = collect(cfg, 1, student=student)
    b = collect(cfg, 1)
    assert a["obs"].shape[1] == b["obs"].shape[1]
    assert not (len(a["obs"]) == len(b["obs"]) and np.array_equal(a["obs"], b["obs"]))
