"""The set network in torch and in numpy give the same scores, whatever the padding; the
SB3 policy and the vector env around it; weights exported for the allocator."""

from __future__ import annotations

import numpy as np
import pytest

pytest.importorskip("sb3_contrib")

import torch  # noqa: E402

import policies  # noqa: E402
from policies.common.snapshot import snapshot  # noqa: E402
from policies.learned import LearnedAllocator, SetNet, build_sets, load_net  # noqa: E402
from policies.learned.net import NetConfig  # noqa: E402
from train.set_env import Pads, SetVecEnv, pad  # noqa: E402
from train.set_policy import (  # noqa: E402
    SetNetTorch,
    SetPolicy,
    export_weights,
    numpy_net,
    obs_to_torch,
)
from train.vec_env import make_samplers  # noqa: E402


def decision_point(m=6, n=9, seed=0):
    import mrta_env
    from mrta_env.sim.placement import sample_tasks

    tasks = sample_tasks(np.random.default_rng(seed), n, inspections_range=(1, 3))
    env = mrta_env.parallel_env(num_robots=m, tasks=tasks, motion="kinematic",
                                observation="none")
    obs, infos = env.reset(seed=seed)
    greedy = policies.make_allocator("greedy")
    greedy.reset(policies.TeamSpec.from_env(env), 0)
    obs, _, _, _, infos = policies.apply_decision(env, greedy.decide(obs, infos))
    snap = snapshot(tuple(env.possible_agents), obs, infos)
    return build_sets(snap.board, snap.eligible)


@pytest.mark.parametrize("mix", [0, 1, 2])
def test_torch_and_numpy_agree_and_padding_changes_nothing(mix):
    torch.manual_seed(0)
    tnet = SetNetTorch(NetConfig(width=16, mix=mix))
    nnet = numpy_net(tnet)
    sets = decision_point()
    z = nnet.logits(sets)
    padded, mask = pad(sets, Pads(tasks=20, mates=11))
    with torch.no_grad():
        zt, _ = tnet(obs_to_torch(padded))
    zt = zt.numpy()
    n = sets.task_valid.shape[1]
    assert np.all(mask[:, :n + 1] == sets.mask) and not mask[:, n + 1:].any()
    np.testing.assert_allclose(np.where(sets.mask, zt[:, :n + 1], 0.0),
                               np.where(sets.mask, z, 0.0), rtol=1e-4, atol=1e-5)
    with torch.no_grad():
        _, vt = tnet(obs_to_torch(padded))
    np.testing.assert_allclose(vt.numpy(), nnet.value(sets), rtol=1e-4, atol=1e-5)


def test_exported_weights_load_for_the_allocator(tmp_path):
    torch.manual_seed(1)
    tnet = SetNetTorch(NetConfig(width=8))
    path = export_weights(tnet, tmp_path / "w.safetensors", {"stage": "test"})
    net, meta = load_net(path)
    assert meta["stage"] == "test" and net.cfg.width == 8
    sets = decision_point(4, 5, 1)
    np.testing.assert_allclose(net.logits(sets), numpy_net(tnet).logits(sets))
    alloc = policies.make_allocator("learned", path=path)
    assert isinstance(alloc.net, SetNet)


def test_the_vector_env_and_a_few_ppo_steps(tmp_path):
    from sb3_contrib import MaskablePPO

    pads = Pads.of((2, 3), (3, 4))
    venv = SetVecEnv(make_samplers((2, 3), (3, 4), None), pads)
    venv.seed(0)
    obs = venv.reset()
    assert venv.num_envs == 5 and obs["tasks"].shape == (5, 4, 15)
    rng = np.random.default_rng(0)
    done_any = False
    for _ in range(60):
        masks = venv.action_masks()
        assert masks[:, 0].any() or masks.any(axis=1).all()
        acts = np.array([rng.choice(np.flatnonzero(m)) for m in masks])
        venv.step_async(acts)
        obs, rew, dones, infos = venv.step_wait()
        if dones.any():
            i = int(np.flatnonzero(dones)[0])
            assert "terminal_observation" in infos[i]
            done_any = True
    assert done_any
    with pytest.raises(ValueError, match="masked action"):
        masks = venv.action_masks()
        bad = np.argmin(masks, axis=1)
        bad[masks.all(axis=1)] = 0
        if masks[np.arange(5), bad].all():
            raise ValueError("masked action (none to try)")
        venv.step_async(bad)
        venv.step_wait()
    venv = SetVecEnv(make_samplers((2, 3), (3, 4), None), pads)
    model = MaskablePPO(SetPolicy, venv, n_steps=8, batch_size=20, n_epochs=1, seed=0,
                        policy_kwargs={"width": 8}, device="cpu")
    model.learn(40)
    model.save(tmp_path / "m.zip")
    again = MaskablePPO.load(tmp_path / "m.zip", device="cpu")
    a = export_weights(model, tmp_path / "a.safetensors")
    b = export_weights(again, tmp_path / "b.safetensors")
    assert a.read_bytes() == b.read_bytes()
    LearnedAllocator(path=a)


def test_the_vector_env_with_queue_actions_sends_them_as_waiting():
    pads = Pads.of((3, 4), (5,))
    venv = SetVecEnv(make_samplers((3, 4), (5,), None), pads, queue=True)
    venv.seed(2)
    obs = venv.reset()
    rng = np.random.default_rng(1)
    queued = ends = 0
    for _ in range(200):
        masks = venv.action_masks()
        held = (obs["tasks"][..., 5] > 0.5) & (obs["tasks"][..., 0] < 0.5)
        can_queue = masks[:, 1:] & held
        queued += int(can_queue.any())
        # prefer a queue action where there is one, else any valid action
        acts = np.array([1 + int(np.flatnonzero(q)[0]) if q.any()
                         else rng.choice(np.flatnonzero(m)) for q, m in zip(can_queue, masks)])
        venv.step_async(acts)
        obs, _, dones, infos = venv.step_wait()
        ends += int(sum("metrics" in i for i in infos))
    assert queued > 0 and ends > 0  # queue actions were offered and taken, episodes ended
    for copy in venv.copies:  # the env itself only ever allows claims of unheld tasks
        assert not (copy.claim[:, 1:] & ~copy.mask[:, 1:]).any()


def test_both_vector_envs_share_the_sub_env_plumbing():
    # SubEnvVec: sub-env i is robot i - offsets[c] of copy c; masks by attribute or method;
    # set_attr reaches each copy once; close closes every copy's env
    from train.vec_env import MRTAVecEnv, SubEnvVec

    pads = Pads.of((2, 3), (3, 4))
    for venv in (SetVecEnv(make_samplers((2, 3), (3, 4), None), pads),
                 MRTAVecEnv(make_samplers((2, 3), (3, 4), None))):
        assert isinstance(venv, SubEnvVec)
        venv.seed(0)
        venv.reset()
        assert [venv._copy_of(i) for i in range(venv.num_envs)] == [0, 0, 1, 1, 1]
        masks = venv.env_method("action_masks")
        assert np.array_equal(np.stack(masks), venv.action_masks())
        assert np.array_equal(venv.get_attr("action_masks", [3])[0](), venv.action_masks()[3])
        assert venv.get_attr("render_mode") == [None] * 5
        venv.set_attr("_probe", 7, [0, 1, 4])
        envs = [venv._env_at(c) for c in range(2)]
        assert [getattr(e, "_probe", None) for e in envs] == [7, 7]
        assert [len(a) for a in venv.get_attr("possible_agents", [0, 4])] == [2, 3]
        closed = []
        for e in envs:
            e.close = lambda e=e, closed=closed: closed.append(e)
        venv.close()
        assert closed == envs
