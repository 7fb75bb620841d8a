"""The count-independent features: slots nearest first, competition, masks, action mapping."""

from __future__ import annotations

import numpy as np
import pytest

from mrta_env import BoardView, Status
from mrta_env.api.features import OWN, TASK, FeatureBuilder, FeatureConfig


def board(robot_xy, task_xy, status=None, remaining=None):
    rxy = np.asarray(robot_xy, float)
    txy = np.asarray(task_xy, float)
    m, n = len(rxy), len(txy)
    remaining = np.full(n, 3) if remaining is None else np.asarray(remaining)
    status = np.full(m, Status.FREE) if status is None else np.asarray(status)
    on = remaining > 0
    view = BoardView(time=0.0, task_xy=txy, required=remaining, remaining=remaining,
                     on_board=on, complete=~on, assigned=np.full(n, -1),
                     inspected=np.zeros((m, n), bool), poses=np.column_stack([rxy, np.zeros(m)]),
                     status=status, task=np.full(m, -1), events=(), more_arrivals=False)
    masks = np.zeros((m, n + 1), np.int8)
    masks[:, 0] = 1
    masks[:, 1:] = (status == Status.FREE)[:, None] & on[None, :]
    return view, masks


def slot(obs, robot, k, feature):
    return obs[robot, OWN + TASK * k + feature]


def test_slots_are_nearest_first_and_mapped_back():
    view, masks = board([[0, 0], [5, 0]], [[4, 0], [1, 0], [-3, 0]])
    f = FeatureBuilder(FeatureConfig(k_tasks=2, k_mates=1)).build(view, masks, np.ones(2, bool))
    assert f.slots.tolist() == [[1, 2], [0, 1]]
    assert f.masks.tolist() == [[True, True, True]] * 2
    assert f.obs.shape == (2, FeatureConfig(k_tasks=2, k_mates=1).size)
    assert slot(f.obs, 0, 0, 3) == pytest.approx(1 / 20)  # distance 1 m, scaled by 20 m
    # robot 0 is nearest to task 1; robot 1 is nearer to task 0
    assert slot(f.obs, 0, 0, 5) == 0.0
    assert slot(f.obs, 1, 1, 5) == pytest.approx(0.25)  # one robot nearer to task 1
    assert slot(f.obs, 0, 0, 6) == pytest.approx((1 - 4) / 10)  # 1 m vs robot 1's 4 m
    actions = FeatureBuilder.to_env_actions(np.array([1, 2]), f)
    assert actions.tolist() == [2, 2]  # both claim task 1 (env action = task + 1)
    assert FeatureBuilder.to_env_actions(np.array([0, 1]), f).tolist() == [0, 1]


def test_busy_and_retired_robots_may_only_wait():
    view, masks = board([[0, 0], [5, 0], [9, 9]], [[4, 0], [1, 0]],
                        status=[Status.FREE, Status.ASSIGNED, Status.RETIRED])
    alive = np.array([True, True, False])
    f = FeatureBuilder(FeatureConfig(k_tasks=3, k_mates=2)).build(view, masks, alive)
    assert f.masks.tolist() == [[True, True, True, False], [True, False, False, False],
                                [True, False, False, False]]
    assert (f.slots[1:] == -1).all()
    assert not f.obs[2].any()  # out of play: zero observation
    assert f.obs[1].any()
    with pytest.raises(ValueError, match="masked slot"):
        FeatureBuilder.to_env_actions(np.array([3, 0, 0]), f)
    assert FeatureBuilder.to_env_actions(np.array([3, 1, 0]), f, invalid="wait").tolist() == \
        [0, 0, 0]


@pytest.mark.parametrize("m,n", [(5, 6), (20, 24), (1, 1)])
def test_size_does_not_depend_on_counts(m, n):
    rng = np.random.default_rng(m * 100 + n)
    view, masks = board(rng.uniform(-9, 9, (m, 2)), rng.uniform(-9, 9, (n, 2)))
    cfg = FeatureConfig()
    f = FeatureBuilder(cfg).build(view, masks, np.ones(m, bool))
    assert f.obs.shape == (m, cfg.size) and f.masks.shape == (m, cfg.n_actions)
    assert f.obs.dtype == np.float32 and np.isfinite(f.obs).all()
    assert (f.masks[:, 1:].sum(axis=1) == min(n, cfg.k_tasks)).all()
    d = np.array([[slot(f.obs, i, k, 3) for k in range(min(n, cfg.k_tasks))] for i in range(m)])
    assert (np.diff(d, axis=1) >= 0).all()  # nearest first
