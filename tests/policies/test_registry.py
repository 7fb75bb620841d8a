"""The registry, the interface and the rollout."""

from __future__ import annotations

import pytest

import mrta_env
import policies
from mrta_env.sim.messages import ACCEPT
from policies import Allocator, Broadcast, Decision, TeamSpec


def test_every_scripted_name_builds_an_allocator():
    assert set(policies.ALLOCATORS) == {"spatial_queue", "greedy", "auction", "hungarian",
                                        "hungarian_online", "random", "lookahead", "cbba",
                                        "dplan", "learned"}
    for name in [s.name for s in policies.specs() if s.kind != "learned"]:
        alloc = policies.make_allocator(name)
        assert isinstance(alloc, Allocator) and alloc.name == name


def test_kwargs_reach_the_constructor():
    assert policies.make_allocator("auction", epsilon=0.05).epsilon == 0.05
    with pytest.raises(TypeError):
        policies.make_allocator("greedy", nonsense=1)


def test_unknown_name_lists_the_known_ones():
    with pytest.raises(ValueError, match="unknown allocator 'nope'.*spatial_queue.*learned"):
        policies.make_allocator("nope")


def test_names_go_to_the_spec_that_builds_them():
    for found in policies.specs():
        assert policies.spec(found.name) is found
        assert policies.spec(f"{found.name}[a=1]") is found  # a variant's base
    assert policies.spec_of(policies.make_allocator("greedy")) is policies.spec("greedy")
    assert policies.spec_of(object()) is None
    with pytest.raises(ValueError, match="unknown allocator 'nope'"):
        policies.spec("nope")


def test_decide_before_reset_is_an_error(kit):
    obs, infos, _ = kit.board_point([[0, 0]], [[1, 1]])
    with pytest.raises(RuntimeError, match="reset"):
        policies.make_allocator("greedy").decide(obs, infos)


def test_no_infos_no_decision(kit):
    _, _, team = kit.board_point([[0, 0]], [[1, 1]])
    for name in [s.name for s in policies.specs() if s.kind != "learned"]:
        assert kit.decide(policies.make_allocator(name), {}, {}, team) == Decision()


def test_team_spec_from_env():
    env = mrta_env.parallel_env(num_robots=3, tasks=[{"x": 1, "y": 1, "inspections": 2}],
                                robot={"max_wheel_speed": 0.4})
    team = TeamSpec.from_env(env)
    assert team.agents == ("corobot_0", "corobot_1", "corobot_2")
    assert team.max_tasks == 1 and team.speed == 0.4


def test_rollout_with_a_duck_typed_allocator():
    """Anything with reset/decide runs; its messages are counted and retirements applied."""

    class FirstClaimable:
        def reset(self, team, seed=None):
            self.team = team

        def decide(self, observations, infos):
            actions, taken = {}, set()
            for agent, obs in observations.items():
                options = [k for k in obs["action_mask"].nonzero()[0] if k and k not in taken]
                if options and infos[agent]["status"] == "free":
                    actions[agent] = int(options[0])
                    taken.add(options[0])
            return Decision(actions=actions,
                            messages=tuple(Broadcast(a, ACCEPT) for a in actions))

    env = mrta_env.parallel_env(num_robots=2, tasks=[{"x": 2, "y": -6, "inspections": 2},
                                                     {"x": -2, "y": -6, "inspections": 1}])
    metrics = policies.rollout(env, FirstClaimable(), seed=1)
    assert metrics["all_tasks_complete"] and metrics["inspections"] == 3
    assert int(env.world.radio.counts.sent_by_kind["ACCEPT"].sum()) == 3


def test_rollout_max_steps_stops_early():
    alloc = policies.make_allocator("greedy")
    env = policies.make_env(alloc, num_robots=2, tasks=[{"x": 2, "y": -6, "inspections": 2},
                                                        {"x": -2, "y": 6, "inspections": 2}])
    metrics = policies.rollout(env, alloc, seed=0, max_steps=1)
    assert not metrics["all_tasks_complete"]
