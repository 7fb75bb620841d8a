"""The PettingZoo API through PettingZoo's own tests, plus what they do not check."""

import numpy as np
import pytest
from pettingzoo.test import api_test, parallel_api_test, parallel_seed_test

import mrta_env


def _random_valid(obs, agents, rng):
    return {a: int(rng.choice(np.flatnonzero(obs[a]["action_mask"]))) for a in agents}


def test_parallel_api(world_file):
    env = mrta_env.parallel_env(num_robots=5, task_file=str(world_file))
    parallel_api_test(env, num_cycles=200)


def test_parallel_seed(world_file):
    # parallel_seed_test samples actions without masks, so masked claims must be ignored
    parallel_seed_test(lambda: mrta_env.parallel_env(num_robots=5, task_file=str(world_file),
                                                     invalid_action="ignore"), num_cycles=50)


# a robot that retires observes zeros (by design), which PettingZoo's AEC test flags
@pytest.mark.filterwarnings("ignore:Observation numpy array is all zeros")
def test_aec_api(world_file):
    env = mrta_env.env(num_robots=5, task_file=str(world_file))
    api_test(env, num_cycles=100)


def test_observations_lie_in_their_spaces_all_episode(world_file):
    env = mrta_env.parallel_env(num_robots=5, task_file=str(world_file), radio={"loss": 0.2},
                                sensors={"gps_noise": 0.05, "ir_noise": 0.02})
    obs, _ = env.reset(seed=3)
    rng = np.random.default_rng(0)
    checked = 0
    while env.agents:
        for a, o in obs.items():
            space = env.observation_space(a)
            assert space.contains(o), f"{a} observation outside its space"
            checked += 1
        obs, *_ = env.step(_random_valid(obs, env.agents, rng))
    assert checked > 20


def _episode(world_file, seed):
    env = mrta_env.parallel_env(num_robots=5, task_file=str(world_file), radio={"loss": 0.1},
                                sensors={"gps_noise": 0.02})
    obs, _ = env.reset(seed=seed)
    rng = np.random.default_rng(seed)
    trace = []
    while env.agents:
        obs, rew, term, trunc, _ = env.step(_random_valid(obs, env.agents, rng))
        trace.append(({a: o["observation"].tobytes() for a, o in obs.items()}, rew, term, trunc))
    return trace, env.metrics()


def test_whole_episode_determinism(world_file):
    t1, m1 = _episode(world_file, 11)
    t2, m2 = _episode(world_file, 11)
    assert t1 == t2
    assert m1 == m2
    t3, m3 = _episode(world_file, 12)
    assert m3 != m1


def test_random_valid_actions_complete_all_tasks(world_file):
    env = mrta_env.parallel_env(num_robots=5, task_file=str(world_file))
    obs, _ = env.reset(seed=0)
    rng = np.random.default_rng(1)
    while env.agents:
        obs, rew, term, trunc, _ = env.step(_random_valid(obs, env.agents, rng))
        assert not any(trunc.values())
    m = env.metrics()
    assert m["all_tasks_complete"] and m["tasks_completed"] == 6
    assert m["inspections"] == sum(int(line.split(",")[2]) for line in
                                   world_file.read_text().splitlines()[1:])
    assert m["completion_time"] == max(r["sim_time"] for r in m["robots"])


def test_inspection_rules_hold_in_the_log(world_file):
    env = mrta_env.parallel_env(num_robots=5, task_file=str(world_file))
    obs, _ = env.reset(seed=5)
    rng = np.random.default_rng(5)
    while env.agents:
        obs, *_ = env.step(_random_valid(obs, env.agents, rng))
    pairs = [(agent, task) for _, agent, task in env.inspections]
    assert len(pairs) == len(set(pairs)), "a robot inspected a task twice"
    holder = {}
    for ev in env.world.events:  # one robot at a time: claims and inspections alternate
        if ev.kind == "claim":
            assert holder.get(ev.task) is None
            holder[ev.task] = ev.robot
        elif ev.kind == "inspection":
            assert holder.pop(ev.task) == ev.robot


class TestBadActions:
    @pytest.fixture
    def env(self, world_file):
        env = mrta_env.parallel_env(num_robots=5, task_file=str(world_file),
                                    decision_mode="fixed", fixed_period=0.1,
                                    invalid_action="raise")
        env.reset(seed=0)
        return env

    def test_masked_claim_names_agent_and_action(self, env):
        env.step({"corobot_0": 1})
        with pytest.raises(ValueError, match=r"masked action 1 .*corobot_1.*robot 0 holds"):
            env.step({"corobot_1": 1})

    def test_outside_the_space(self, env):
        with pytest.raises(ValueError, match="outside Discrete"):
            env.step({"corobot_0": 99})
        with pytest.raises(ValueError, match="must be an integer"):
            env.step({"corobot_0": 1.5})

    def test_unknown_agent(self, env):
        with pytest.raises(ValueError, match="unknown agent"):
            env.step({"robot_7": 0})

    def test_ignore_mode_counts_and_penalises(self, world_file):
        env = mrta_env.parallel_env(num_robots=5, task_file=str(world_file),
                                    decision_mode="fixed", fixed_period=0.1,
                                    invalid_action="ignore")
        env.reset(seed=0)
        env.step({"corobot_0": 1})
        _, rew, _, _, infos = env.step({"corobot_1": 1, "corobot_0": 0})
        assert infos["corobot_1"]["invalid_action"] == 1
        assert infos["corobot_1"]["reward_terms"]["invalid"] == 1


def test_conflicting_claims_nearest_wins(three_tasks):
    env = mrta_env.parallel_env(num_robots=3, tasks=three_tasks)
    _, infos = env.reset(seed=0)
    poses = infos["corobot_0"]["board"].poses
    d = np.hypot(*(poses[:, :2] - [0.0, -5.0]).T)
    _, _, _, _, infos = env.step({a: 1 for a in env.agents})
    winner = int(np.argmin(d))
    assert [infos[a]["claim_lost"] for a in env.possible_agents] == [
        i != winner for i in range(3)]


def test_wheels_mode_validates_commands(world_file):
    env = mrta_env.parallel_env(num_robots=5, task_file=str(world_file), action_mode="wheels")
    obs, _ = env.reset(seed=0)
    assert "claimable" in obs["corobot_0"]
    assert env.action_space("corobot_0").shape == (2,)
    before = env.world.team.pos.copy()
    for _ in range(20):
        env.step({"corobot_0": np.array([0.5, 0.5]), "corobot_1": np.array([-0.2, 0.2])})
    moved = np.hypot(*(env.world.team.pos - before).T)
    assert moved[0] > 0.5 and moved[1] < 0.05
    with pytest.raises(ValueError, match="not finite"):
        env.step({"corobot_0": np.array([np.nan, 0.1])})
    with pytest.raises(ValueError, match="exceeds the wheel speed limit"):
        env.step({"corobot_0": np.array([2.0, 0.1])})


def test_fixed_decision_mode_steps_fixed_time(world_file):
    env = mrta_env.parallel_env(num_robots=5, task_file=str(world_file),
                                decision_mode="fixed", fixed_period=2.0)
    env.reset(seed=0)
    env.step({})
    assert env.world.time == pytest.approx(2.0)
    _, rew, *_ = env.step({})
    assert rew["corobot_0"] == pytest.approx(-2.0)  # time term only


def test_event_mode_stops_at_arrivals():
    env = mrta_env.parallel_env(num_robots=3, arrivals={"mode": "poisson", "rate": 0.05,
                                                       "max_tasks": 3, "inspections_range":
                                                       (1, 2)})
    obs, infos = env.reset(seed=2)
    assert not infos["corobot_0"]["board"].on_board.any()
    obs, _, _, _, infos = env.step({})
    board = infos["corobot_0"]["board"]
    assert board.on_board.sum() == 1
    assert [e.kind for e in board.events] == ["arrival"]
    assert obs["corobot_0"]["action_mask"][1:].sum() == 1


def test_bad_worlds_are_refused_at_construction(tmp_path):
    with pytest.raises(mrta_env.ConfigError, match="task 1 needs 5 inspections but there "
                                                   "are only 3 robots"):
        mrta_env.parallel_env(num_robots=3, tasks=[{"x": 0, "y": 0, "inspections": 1},
                                                   {"x": 1, "y": 1, "inspections": 5}])
    with pytest.raises(mrta_env.ConfigError, match="task 0 at .* outside"):
        mrta_env.parallel_env(num_robots=3, tasks=[{"x": 12, "y": 0, "inspections": 1}])
    bad = tmp_path / "bad.csv"
    bad.write_text("x,y,inspections\n1,2,3\n1,2,x\n")
    with pytest.raises(mrta_env.TaskFileError, match="bad.csv:3"):
        mrta_env.parallel_env(num_robots=3, task_file=str(bad))
    with pytest.raises(mrta_env.ConfigError, match="'speed'"):
        mrta_env.parallel_env(num_robots=3, task_file=str(bad), speed=2)


def test_own_observations_for_large_teams(world_file):
    full = mrta_env.parallel_env(num_robots=5, task_file=str(world_file))
    own = mrta_env.parallel_env(num_robots=5, task_file=str(world_file), observation="own")
    o_full, _ = full.reset(seed=0)
    o_own, _ = own.reset(seed=0)
    size = own.observation_layout["size"]
    assert size == len(own.observation_layout["own"]) == 14 + 4
    assert o_own["corobot_0"]["observation"].shape == (size,)
    np.testing.assert_array_equal(o_own["corobot_0"]["observation"],
                                  o_full["corobot_0"]["observation"][:size])
    assert own.observation_space("corobot_0").contains(o_own["corobot_0"])


def test_observation_size_matches_the_documented_formula(world_file):
    env = mrta_env.parallel_env(num_robots=5, task_file=str(world_file))
    n_ir = len(env.config.sensors.ir_angles)
    expected = 14 + n_ir + 9 * env.max_tasks + 4 * (5 - 1)
    assert env.observation_space("corobot_0")["observation"].shape == (expected,)
    assert env.observation_layout["size"] == expected
