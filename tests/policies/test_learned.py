"""The learned allocator: the shipped model loads, finishes episodes within its masks, and acts
the same for the same seed; other models load by path; a clear error without torch."""

from __future__ import annotations

import json
import sys

import numpy as np
import pytest

pytest.importorskip("sb3_contrib")

import mrta_env  # noqa: E402
import policies  # noqa: E402
from policies.learned import DEFAULT_MODEL, LearnedAllocator, load_model  # noqa: E402

WORLDS = mrta_env.worlds.SHIPPED_DIR
MODELS = DEFAULT_MODEL.parent


class Recorder:
    """Wraps an allocator; records every decision's actions and checks them against the
    masks the env gave."""

    def __init__(self, inner):
        self.inner, self.log = inner, []

    def reset(self, team, seed=None):
        self.inner.reset(team, seed)

    def decide(self, observations, infos):
        decision = self.inner.decide(observations, infos)
        for agent, action in decision.actions.items():
            assert observations[agent]["action_mask"][action] == 1, (agent, action)
        self.log.append(sorted(decision.actions.items()))
        return decision


def episode(allocator, robots=5, world="t06_w00.csv", seed=0):
    env = mrta_env.parallel_env(num_robots=robots, task_file=str(WORLDS / world),
                                invalid_action="raise")
    rec = Recorder(allocator)
    return policies.rollout(env, rec, seed=seed), rec.log


def test_shipped_model_finishes_an_episode_within_its_masks():
    alloc = policies.make_allocator("learned")
    assert isinstance(alloc, LearnedAllocator) and alloc.path == DEFAULT_MODEL
    met, log = episode(alloc)  # the env raises on a masked action (invalid_action="raise")
    assert met["all_tasks_complete"] and not met["truncated"]
    assert sum(len(a) for a in log) > 0
    assert met["messages_sent"] > 0  # ACCEPT and PERFORMED broadcasts are counted


def test_same_seed_same_actions():
    a = episode(policies.make_allocator("learned"), robots=10, world="t12_w01.csv")
    b = episode(policies.make_allocator("learned"), robots=10, world="t12_w01.csv")
    assert a[1] == b[1]
    assert a[0]["completion_time"] == b[0]["completion_time"]


def test_shipped_files_describe_the_model():
    meta = json.loads((MODELS / "learned.json").read_text())
    for key in ("command", "wall_s", "seed", "git_commit", "features", "timesteps"):
        assert key in meta, key
    assert meta["command"].startswith("mrta train")
    assert meta["wall_s"] <= 3600
    assert DEFAULT_MODEL.stat().st_size < 3_000_000
    assert (MODELS / "learned_curve.png").read_bytes()[:4] == b"\x89PNG"


def test_other_model_by_path_and_features_from_its_spaces(tmp_path):
    from sb3_contrib import MaskablePPO

    from mrta_env.api.features import FeatureConfig
    from policies.learned.trust import record_digest
    from train.vec_env import MRTAVecEnv, WorldSampler

    cfg = FeatureConfig(k_tasks=2, k_mates=1)
    model = MaskablePPO("MlpPolicy", MRTAVecEnv([WorldSampler(2, (3,))], cfg), n_steps=8,
                        batch_size=16, device="cpu", seed=0)
    model.save(tmp_path / "tiny.zip")
    record_digest(tmp_path / "tiny.zip")  # a model saved by hand needs its hash recorded
    alloc = policies.make_allocator("learned", path=tmp_path / "tiny.zip")
    assert alloc.builder.config == cfg
    env = mrta_env.parallel_env(num_robots=2, tasks=[{"x": 2.0, "y": 0.0, "inspections": 1}])
    met = policies.rollout(env, Recorder(alloc), seed=0, max_steps=50)
    assert met["tasks_arrived"] == 1


def test_sampled_actions_follow_the_seed():
    def run(seed):
        alloc = LearnedAllocator(deterministic=False)
        return episode(alloc, robots=5, world="t06_w01.csv", seed=seed)[1]

    assert run(1) == run(1)


def test_errors(monkeypatch, tmp_path):
    with pytest.raises(FileNotFoundError):
        policies.make_allocator("learned", path=tmp_path / "missing.zip")
    monkeypatch.setitem(sys.modules, "sb3_contrib", None)
    with pytest.raises(ImportError, match=r"torch==2\.13\.0.*pip install 'mrta\[train\]'"):
        load_model(DEFAULT_MODEL)


def test_predict_is_not_called_when_nobody_may_claim():
    class Boom:
        def predict(self, *args, **kwargs):
            raise AssertionError("predict called")

    from mrta_env.api.features import FeatureConfig

    alloc = LearnedAllocator(model=Boom(), features=FeatureConfig())
    team = policies.TeamSpec(agents=("corobot_0",), max_tasks=1)
    alloc.reset(team, seed=0)
    board = mrta_env.BoardView(
        time=0.0, task_xy=np.zeros((1, 2)), required=np.array([1]), remaining=np.array([1]),
        on_board=np.array([True]), complete=np.array([False]), assigned=np.array([-1]),
        inspected=np.zeros((1, 1), bool), poses=np.zeros((1, 3)),
        status=np.array([int(mrta_env.Status.ASSIGNED)]), task=np.array([0]), events=(),
        more_arrivals=False)
    obs = {"corobot_0": {"observation": np.zeros(1), "action_mask": np.array([1, 0], np.int8)}}
    decision = alloc.decide(obs, {"corobot_0": {"board": board, "status": "assigned"}})
    assert decision.actions == {}


def test_rebid_settles_collisions_nearest_keeps_the_task():
    from policies.learned import rebid

    probs = np.array([[0.1, 0.6, 0.3, 0.0],   # robot 0: task 0, then task 2
                      [0.2, 0.7, 0.1, 0.0],   # robot 1: task 0, then task 1
                      [0.5, 0.0, 0.0, 0.5]])  # robot 2: slot 3 (task 1) ties with waiting
    slot_tasks = np.array([[0, 2, -1], [0, 1, -1], [-1, -1, 1]])
    dist = np.array([[3.0, 9.0, 4.0], [1.0, 2.0, 9.0], [9.0, 1.0, 9.0]])
    choice, bids = rebid(probs, slot_tasks, dist, np.arange(3))
    assert choice.tolist() == [2, 1, 0]  # robot 1 is nearer to task 0; robot 0 takes task 2
    assert bids.tolist() == [2, 1, 0]
    # everything taken: the loser waits
    choice, _ = rebid(np.array([[0.0, 1.0], [0.0, 1.0]]), np.array([[5], [5]]),
                      np.array([[0, 0, 0, 0, 0, 2.0], [0, 0, 0, 0, 0, 2.0]]), np.array([4, 3]))
    assert choice.tolist() == [0, 1]  # equal distances: the lower robot index (3) keeps it


class _Waits:
    """A model that always waits."""

    def predict(self, obs, state=None, episode_start=None, deterministic=True,
                action_masks=None):
        return np.zeros(len(obs), dtype=np.int64), None


@pytest.mark.parametrize("guard", [True, False])
def test_the_stall_guard_claims_when_the_policy_waits_for_good(guard):
    """A policy that waits everywhere: with the guard the nearest pair claims whenever nobody
    holds a task (the episode completes, claims nearest first); without it the episode
    stands until max_time."""
    from mrta_env.api.features import FeatureConfig

    alloc = LearnedAllocator(model=_Waits(), features=FeatureConfig(), stall_guard=guard)
    tasks = [{"x": 0.0, "y": -7.0, "inspections": 2}, {"x": 4.0, "y": 2.0, "inspections": 1}]
    env = policies.make_env(alloc, num_robots=2, tasks=tasks, motion="kinematic",
                            max_time=300.0)
    metrics = policies.rollout(env, alloc, seed=0)
    if guard:
        assert metrics["all_tasks_complete"] and metrics["completion_time"] < 100.0
        assert [task for _, _, task in env.inspections][:2] == [0, 0]
    else:
        assert metrics["truncated"] and metrics["inspections"] == 0


def test_the_stall_guard_waits_for_tasks_still_to_arrive():
    """With a task still to arrive the board will change: the guard leaves the policy be
    until then (the task on the board from the start is claimed only after the arrival)."""
    from mrta_env.api.features import FeatureConfig

    alloc = LearnedAllocator(model=_Waits(), features=FeatureConfig())
    tasks = [{"x": 0.0, "y": -7.0, "inspections": 1},
             {"x": 4.0, "y": 2.0, "inspections": 1, "arrival_time": 20.0}]
    env = policies.make_env(alloc, num_robots=2, tasks=tasks, motion="kinematic",
                            arrivals="scheduled", max_time=300.0)
    metrics = policies.rollout(env, alloc, seed=0)
    assert metrics["all_tasks_complete"]
    assert min(t for t, _, _ in env.inspections) > 20.0


def test_the_stall_guard_claims_nothing_when_no_pair_is_claimable():
    """Nobody holds a task and none is to arrive, but no robot may claim any (a distributed
    robot's belief can say so): the guard must not invent a masked claim."""
    from types import SimpleNamespace

    from mrta_env.api.features import FeatureConfig
    from mrta_env.sim.records import Status

    alloc = LearnedAllocator(model=_Waits(), features=FeatureConfig())
    board = SimpleNamespace(more_arrivals=False, status=np.full(2, int(Status.FREE)),
                            poses=np.zeros((2, 3)), task_xy=np.ones((3, 2)))
    snap = SimpleNamespace(board=board, reported=np.ones(2, bool),
                           eligible=np.zeros((2, 3), bool), agents=["corobot_0", "corobot_1"],
                           actions=lambda a: {f"corobot_{r}": int(a[r]) + 1
                                              for r in np.flatnonzero(a >= 0)})
    assert alloc._unstall(snap, np.ones(2, bool)) == {}
    snap.eligible[1, 2] = True  # one claimable pair: that robot claims it
    assert alloc._unstall(snap, np.ones(2, bool)) == {"corobot_1": 3}


@pytest.mark.parametrize("bad", [None, 1, "yes"])
def test_stall_guard_must_be_a_bool(bad):
    from mrta_env.api.features import FeatureConfig

    with pytest.raises(ValueError, match="stall_guard"):
        LearnedAllocator(model=_Waits(), features=FeatureConfig(), stall_guard=bad)
