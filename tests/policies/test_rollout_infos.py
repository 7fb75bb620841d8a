"""The scripted allocators through policies.rollout in both infos modes (and with the
constant agent set): the board comes from env.board_view when the infos carry none."""

from __future__ import annotations

import pytest

import mrta_env
import policies
from policies.common.snapshot import snapshot
from policies.rollout import with_boards


@pytest.mark.parametrize("name", ["spatial_queue", "greedy", "hungarian_online"])
def test_same_episode_whatever_the_infos(name, world_file):
    runs = []
    for kw in ({}, {"infos": "numeric"}, {"infos": "numeric", "agent_set": "constant"}):
        alloc = policies.make_allocator(name)
        env = policies.make_env(alloc, num_robots=5, task_file=str(world_file), **kw)
        met = policies.rollout(env, alloc, seed=2)
        runs.append((met["completion_time"], met["messages_sent"], env.inspections))
    assert runs[0] == runs[1] == runs[2]
    assert runs[0][0] > 0


def test_snapshot_without_a_board_says_where_to_get_it(world_file):
    env = mrta_env.parallel_env(num_robots=5, task_file=str(world_file), infos="numeric")
    obs, infos = env.reset(seed=0)
    with pytest.raises(KeyError, match=r"board_view\(agent\)"):
        snapshot(env.possible_agents, obs, infos)
    snap = snapshot(env.possible_agents, obs, with_boards(env, infos))
    assert snap is not None and snap.eligible.any()


def test_features_mode_is_refused_by_name(world_file):
    # the allocators claim task ids; the features mode reads an action as a slot, so running
    # them there would silently claim other tasks
    env = mrta_env.parallel_env(num_robots=5, task_file=str(world_file),
                                observation="features")
    with pytest.raises(ValueError, match="observation='features'"):
        policies.rollout(env, policies.make_allocator("greedy"))
