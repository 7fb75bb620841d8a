"""Training runs on the env's features mode: the same observations, masks, rewards and the
shipped model's actions as the features built from the flat env (the path before the env had
the mode), step for step."""

from __future__ import annotations

import numpy as np
import pytest

pytest.importorskip("sb3_contrib")

from mrta_env.api.features import FeatureBuilder, FeatureConfig, observe  # noqa: E402
from policies.learned import DEFAULT_MODEL, load_model  # noqa: E402
from train.vec_env import TeamRunner, WorldSampler  # noqa: E402


def _reference_episode(sampler, seed, model, builder):
    """One episode the old way: a flat env, features built from its infos' board and masks,
    robots out of play (not in ``env.agents``) as zeros; the last step's robots as in play."""
    rng = np.random.default_rng(seed)
    env = sampler.make(rng)
    obs, infos = env.reset(seed=int(rng.integers(2**31 - 1)))
    feats = observe(builder, env.possible_agents, env.max_tasks, obs, infos)
    trace = [(feats.obs, feats.masks, None, None)]
    while env.agents:
        slots, _ = model.predict(feats.obs, deterministic=True, action_masks=feats.masks)
        actions = builder.to_env_actions(slots, feats)
        acting = list(env.agents)
        obs, rew, _, _, infos = env.step({a: int(actions[env.agent_index[a]]) for a in acting})
        r = np.array([rew.get(a, 0.0) if a in acting else 0.0 for a in env.possible_agents])
        feats = observe(builder, env.possible_agents, env.max_tasks, obs, infos,
                        acting if not env.agents else env.agents)
        trace.append((feats.obs, feats.masks, r, slots))
    return trace, env.metrics()


def _runner_episode(sampler, seed, model, config):
    runner = TeamRunner(sampler, config)
    runner.seed(seed)
    obs = runner.reset()
    trace = [(obs, runner.masks, None, None)]
    done = False
    while not done:
        slots, _ = model.predict(obs, deterministic=True, action_masks=runner.masks)
        obs, r, done, _ = runner.step(slots)
        trace.append((obs, runner.masks, r, slots))
    return trace, runner.metrics()


@pytest.mark.parametrize("robots,tasks,seed", [(5, (6,), 3), (3, (6, 12), 8)])
def test_shipped_model_sees_and_does_the_same_in_the_features_mode(robots, tasks, seed):
    model = load_model(DEFAULT_MODEL)
    config = FeatureConfig()
    sampler = WorldSampler(robots, tasks)
    ref, ref_metrics = _reference_episode(sampler, seed, model, FeatureBuilder(config))
    new, new_metrics = _runner_episode(sampler, seed, model, config)
    assert len(ref) == len(new) > 3
    for (o1, m1, r1, a1), (o2, m2, r2, a2) in zip(ref, new):
        np.testing.assert_array_equal(o1, o2)
        np.testing.assert_array_equal(m1, m2)
        if r1 is not None:
            np.testing.assert_array_equal(r1.astype(np.float32), r2)
            np.testing.assert_array_equal(a1, a2)
    assert ref_metrics == new_metrics
