"""The set observation and the network over it: invariant to the order of tasks and
teammates, any team or task count, the wait rule, and what each robot may see."""

from __future__ import annotations

import numpy as np
import pytest

from mrta_env import Status
from policies.common.snapshot import snapshot
from policies.learned import build_sets
from policies.learned.sets import MATE_FEATURES, OWN_FEATURES, TASK_FEATURES

from .helpers import random_net

RNG = np.random.default_rng(5)
ROBOTS = RNG.uniform(-9, 9, (6, 2))
TASKS = RNG.uniform(-9, 9, (8, 2))
REMAINING = np.array([3, 1, 2, 4, 1, 2, 5, 1])


def board(kit, perm_r=None, perm_t=None, **kw):
    """A decision point: robot 1 holds task 2 (assigned), robot 4 retired, robot 0 inspected
    task 5; robots and tasks optionally reordered."""
    m, n = len(ROBOTS), len(TASKS)
    pr = np.arange(m) if perm_r is None else np.asarray(perm_r)
    pt = np.arange(n) if perm_t is None else np.asarray(perm_t)
    inv_r, inv_t = np.argsort(pr), np.argsort(pt)
    status = np.full(m, Status.FREE)
    status[1], status[4] = Status.ASSIGNED, Status.RETIRED
    task = np.full(m, -1)
    task[1] = 2
    assigned = np.full(n, -1)
    assigned[2] = 1
    inspected = np.zeros((m, n), bool)
    inspected[0, 5] = True
    return kit.board_point(ROBOTS[pr], TASKS[pt], REMAINING[pt], status=status[pr],
                           task=np.where(task[pr] >= 0, inv_t[np.maximum(task[pr], 0)], -1),
                           assigned=np.where(assigned[pt] >= 0,
                                             inv_r[np.maximum(assigned[pt], 0)], -1),
                           inspected=inspected[pr][:, pt], **kw)


def logits_of(kit, net, perm_r=None, perm_t=None, **kw):
    obs, infos, team = board(kit, perm_r, perm_t, **kw)
    snap = snapshot(team.agents, obs, infos)
    sets = build_sets(snap.board, snap.eligible)
    return sets, net.logits(sets)


def test_shapes_and_what_the_tokens_hold(kit):
    sets, z = logits_of(kit, random_net())
    m, n = len(ROBOTS), len(TASKS)
    assert sets.own.shape == (m, len(OWN_FEATURES))
    assert sets.tasks.shape == (m, n, len(TASK_FEATURES))
    assert sets.mates.shape == (m, m - 1, len(MATE_FEATURES))
    assert z.shape == (m, n + 1) and np.isfinite(z[sets.mask]).all()
    assert (z[~sets.mask] == -np.inf).all()
    # a robot that is not free, or out of play, may only wait; robot 0 never claims task 5
    assert sets.mask[1].tolist() == [True] + [False] * n
    assert sets.mask[4].tolist() == [True] + [False] * n
    assert not sets.mask[0, 1 + 5] and sets.mask[2, 1 + 5]
    assert not sets.mask[:, 1 + 2].any()  # held by robot 1
    assert sets.tasks[0, 2, TASK_FEATURES.index("held")] == 1
    assert not sets.mate_valid[0, 3]  # robot 0's fourth teammate is robot 4, retired


@pytest.mark.parametrize("seed,mix", [(0, 0), (1, 0), (2, 0), (0, 1), (1, 2)])
def test_scores_follow_the_tasks_whatever_their_order(kit, seed, mix):
    net = random_net(seed, mix=mix)
    perm = np.random.default_rng(seed).permutation(len(TASKS))
    _, z = logits_of(kit, net)
    _, zp = logits_of(kit, net, perm_t=perm)
    np.testing.assert_allclose(zp[:, 1:], z[:, 1 + perm], rtol=1e-5, atol=1e-5)
    np.testing.assert_allclose(zp[:, 0], z[:, 0], rtol=1e-5, atol=1e-5)


@pytest.mark.parametrize("seed,mix", [(0, 0), (1, 0), (0, 1)])
def test_a_robots_scores_do_not_depend_on_the_order_of_its_teammates(kit, seed, mix):
    net = random_net(seed, mix=mix)
    perm = np.random.default_rng(seed).permutation(len(ROBOTS))
    _, z = logits_of(kit, net)
    _, zp = logits_of(kit, net, perm_r=perm)
    np.testing.assert_allclose(zp, z[perm], rtol=1e-5, atol=1e-5)


def test_waiting_needs_a_teammate_at_work_or_tasks_to_come(kit):
    obs, infos, team = kit.board_point([[0, 0], [5, 5]], [[1, 1], [-3, 2]])
    sets = build_sets(snapshot(team.agents, obs, infos).board,
                      snapshot(team.agents, obs, infos).eligible)
    assert not sets.mask[:, 0].any()  # all free, nothing to come: waiting would stall
    obs, infos, team = kit.board_point([[0, 0], [5, 5]], [[1, 1], [-3, 2]], more_arrivals=True)
    snap = snapshot(team.agents, obs, infos)
    assert build_sets(snap.board, snap.eligible).mask[:, 0].all()
    obs, infos, team = kit.board_point([[0, 0], [5, 5]], [[1, 1], [-3, 2]],
                                       status=[Status.FREE, Status.ASSIGNED], task=[-1, 1],
                                       assigned=[-1, 1])
    snap = snapshot(team.agents, obs, infos)
    mask = build_sets(snap.board, snap.eligible).mask
    assert mask[0, 0] and mask[0, 1] and not mask[0, 2]  # robot 1 holds task 1


@pytest.mark.parametrize("m,n", [(1, 1), (1, 6), (100, 200), (7, 0)])
def test_any_team_and_task_count(kit, m, n):
    rng = np.random.default_rng(m + n)
    obs, infos, team = kit.board_point(rng.uniform(-9, 9, (m, 2)), rng.uniform(-9, 9, (n, 2)))
    snap = snapshot(team.agents, obs, infos)
    sets = build_sets(snap.board, snap.eligible)
    z = random_net().log_probs(sets)
    assert z.shape == (m, n + 1)
    assert np.isfinite(z[sets.mask]).all() and (z[~sets.mask] == -np.inf).all()
    np.testing.assert_allclose(np.exp(z).sum(axis=1), 1.0, rtol=1e-6)


def test_one_robots_rows_equal_the_teams(kit):
    obs, infos, team = board(kit)
    snap = snapshot(team.agents, obs, infos)
    full = build_sets(snap.board, snap.eligible)
    for i in range(len(ROBOTS)):
        one = build_sets(snap.board, snap.eligible[[i]], np.array([i]))
        for key in ("own", "tasks", "mates", "mask", "task_valid", "mate_valid"):
            assert np.array_equal(getattr(one, key)[0], getattr(full, key)[i]), (i, key)


def test_the_wait_bias_lowers_the_wait_logit_only(kit):
    net = random_net(7)
    obs, infos, team = kit.board_point([[0, 0], [5, 5]], [[1, 1], [-3, 2]], more_arrivals=True)
    snap = snapshot(team.agents, obs, infos)
    sets = build_sets(snap.board, snap.eligible)
    z = net.logits(sets)
    net.wait_bias = 2.5
    zb = net.logits(sets)
    np.testing.assert_allclose(zb[:, 0], z[:, 0] - 2.5, rtol=1e-6)
    np.testing.assert_array_equal(zb[:, 1:], z[:, 1:])


def test_the_wait_bias_by_team_interpolates_in_log_robots():
    from policies.learned.net import SetNet
    net = random_net(3)
    assert net.bias_for(100) == net.wait_bias == 0.0  # no schedule: the one constant
    sched = SetNet(net.cfg, {k: (v.T if k.endswith(".weight") else v)
                             for k, v in net.w.items()},
                   wait_bias=1.0, wait_bias_by_team=[[20, 2.0], [50, 3.5], [100, 4.0]])
    assert sched.bias_for(None) == 1.0  # no team size: the constant
    assert sched.bias_for(5) == sched.bias_for(20) == 2.0  # the end values beyond the points
    assert sched.bias_for(100) == sched.bias_for(1000) == 4.0
    assert sched.bias_for(50) == 3.5
    mid = float(np.sqrt(20 * 50))  # halfway in log robots
    assert sched.bias_for(int(mid)) == pytest.approx(2.0 + 1.5 * (np.log(int(mid)) - np.log(20))
                                                     / (np.log(50) - np.log(20)))
    assert 2.0 < sched.bias_for(31) < 3.5


@pytest.mark.parametrize("bad, why", [
    ([[20, 2.0], [20, 3.0]], "increase"), ([[0, 1.0]], "robots >= 1"),
    ([[5.5, 1.0]], "whole"), ([[5, float("nan")]], "finite"), ([[5, True]], "finite"),
    ([5, 1.0], "pairs"), ("x", "pairs")])
def test_a_bad_wait_bias_schedule_is_refused_naming_it(bad, why):
    from policies.learned import WeightsError
    from policies.learned.net import check_bias_schedule
    with pytest.raises(WeightsError, match=f"model.safetensors: wait_bias_by_team.*{why}"):
        check_bias_schedule(bad, "model.safetensors")
