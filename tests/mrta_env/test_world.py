"""World-level behaviour: retirement, clocks, radio counts, metrics."""

from typing import NamedTuple

import numpy as np
import pytest

import mrta_env
from mrta_env import Field, MessageKind, Status
from mrta_env.sim.messages import ACCEPT, PERFORMED

# an allocator's own kind, declared here: the env knows it only by its schema
OFFER = MessageKind("OFFER", (Field("task", "uint16"), Field("value", "float32")),
                    counts_rebids=True)


def _greedy_step(env, obs, infos):
    """Each free robot claims its nearest claimable task (conflicts resolved by the env)."""
    board = infos[env.agents[0]]["board"]
    acts = {}
    for a in env.agents:
        mask = obs[a]["action_mask"][1:].astype(bool)
        if mask.any():
            d = np.hypot(*(board.task_xy - infos[a]["pose"][:2]).T)
            acts[a] = int(np.argmin(np.where(mask, d, np.inf))) + 1
    return env.step(acts)


def test_robots_retire_when_nothing_is_left_for_them(three_tasks):
    env = mrta_env.parallel_env(num_robots=3, tasks=three_tasks)
    obs, infos = env.reset(seed=0)
    while env.agents:
        obs, _, term, _, infos = _greedy_step(env, obs, infos)
    m = env.metrics()
    assert m["all_tasks_complete"]
    assert m["completion_time"] == max(r["sim_time"] for r in m["robots"])
    # a robot's clock stops when it retires, never later than the end
    retire = {e.robot: e.time for e in env.world.events if e.kind == "retire"}
    for i, r in enumerate(m["robots"]):
        assert r["sim_time"] == pytest.approx(retire[i])
        assert r["idle_time"] <= r["sim_time"] + 1e-9
        assert r["energy"] > 0
        assert (r["distance"] > 0) == (r["inspections"] > 0)


def test_explicit_retire_stops_the_clock(three_tasks):
    env = mrta_env.parallel_env(num_robots=3, tasks=three_tasks, decision_mode="fixed")
    env.reset(seed=0)
    env.retire("corobot_2")
    _, _, term, _, _ = env.step({"corobot_0": 1})
    assert term["corobot_2"] and "corobot_2" not in env.agents
    assert env.world.status[2] == Status.RETIRED
    assert env.metrics()["robots"][2]["sim_time"] == 0.0
    with pytest.raises(ValueError, match="cannot retire while it holds task"):
        env.retire("corobot_0")


def test_protocol_broadcasts_are_counted(three_tasks):
    env = mrta_env.parallel_env(num_robots=3, tasks=three_tasks)
    env.reset(seed=0)
    before = env.metrics()["robots"]
    env.broadcast("corobot_1", OFFER, copies=3)
    after = env.metrics()["robots"]
    assert after[1]["messages_sent"] - before[1]["messages_sent"] == 3
    assert after[1]["bytes_sent"] - before[1]["bytes_sent"] == 30  # 4-byte header + 6
    assert after[0]["messages_received"] - before[0]["messages_received"] == 3
    assert after[1]["rebids"] - before[1]["rebids"] == 2  # the copies after the first
    assert env.world.radio.counts.kind("OFFER").tolist() == [0, 3, 0]
    with pytest.raises(ValueError, match="declared MessageKind"):
        env.broadcast("corobot_1", "OFFER")


class Msg(NamedTuple):
    """What broadcast_all reads of a message (policies.Broadcast has these fields)."""

    sender: str
    kind: MessageKind
    copies: int = 1
    payload: tuple | None = None
    seq: int | None = None


def test_broadcast_all_counts_as_one_call_each(three_tasks):
    # rollout sends a decision's counted messages in one pass: the same message, byte,
    # per-kind and re-bid counts as one broadcast() call per message, in every column
    msgs = [Msg("corobot_1", OFFER, 3), Msg("corobot_0", ACCEPT),
            Msg("corobot_2", OFFER, 0), Msg("corobot_1", OFFER, 2),
            Msg("corobot_0", PERFORMED, np.int64(2))]
    one, batch = (mrta_env.parallel_env(num_robots=3, tasks=three_tasks) for _ in range(2))
    for env in (one, batch):
        env.reset(seed=0)
        env.fail("corobot_2")  # a receiver out of play: the mask is read once, still right
    for m in msgs:
        one.broadcast(m.sender, m.kind, m.copies)
    batch.broadcast_all(msgs)
    assert one.metrics()["robots"] == batch.metrics()["robots"]
    assert batch.metrics()["robots"][1]["rebids"] == 3  # 2 + 1: the copies after the first
    for kind in ("OFFER", "ACCEPT", "PERFORMED"):
        assert (one.world.radio.counts.kind(kind).tolist()
                == batch.world.radio.counts.kind(kind).tolist())
    before = batch.metrics()["robots"]
    with pytest.raises(ValueError, match=r"corobot_0.*copies"):
        batch.broadcast_all([Msg("corobot_1", OFFER), Msg("corobot_0", ACCEPT, -1)])
    with pytest.raises(ValueError, match="unknown agent"):
        batch.broadcast_all([Msg("corobot_9", OFFER)])
    assert batch.metrics()["robots"] == before  # a refused batch counts nothing


def test_pose_broadcasts_feed_teammate_observations(three_tasks):
    env = mrta_env.parallel_env(num_robots=3, tasks=three_tasks, radio={"pose_period": 0.5})
    obs, _ = env.reset(seed=0)
    lay = env.observation_layout
    mate = obs["corobot_0"]["observation"][lay["mate_offset"]:]
    assert mate[3] == 1.0 and mate[7] == 1.0  # both teammates known from t = 0
    poses = env.world.gps
    np.testing.assert_allclose(mate[0:2], poses[1, :2] - poses[0, :2], atol=1e-5)
    sent = env.metrics()["robots"][0]["messages_sent"]
    env.step({"corobot_0": 1})
    t = env.world.time
    assert env.metrics()["robots"][0]["messages_sent"] - sent == pytest.approx(t / 0.5, abs=1)


def test_dwell_time_delays_the_inspection(three_tasks):
    times = {}
    for dwell in (0.0, 2.0):
        env = mrta_env.parallel_env(num_robots=3, tasks=three_tasks,
                                    inspection={"dwell_time": dwell})
        env.reset(seed=0)
        env.step({"corobot_0": 1})
        while not env.inspections:
            env.step({})
        times[dwell] = env.inspections[0][0]
    assert times[2.0] - times[0.0] == pytest.approx(2.0, abs=0.25)


def test_scheduled_arrivals(three_tasks):
    tasks = [dict(t, arrival_time=10.0 * i) for i, t in enumerate(three_tasks)]
    env = mrta_env.parallel_env(num_robots=3, tasks=tasks, arrivals="scheduled")
    obs, infos = env.reset(seed=0)
    assert infos["corobot_0"]["board"].on_board.tolist() == [True, False, False]
    arrivals = []
    while env.agents:
        obs, _, _, _, infos = _greedy_step(env, obs, infos)
        arrivals += [e.time for e in infos[next(iter(infos))]["board"].events
                     if e.kind == "arrival"]
    assert arrivals == pytest.approx([10.0, 20.0])


def test_a_parked_robot_gives_way():
    # robot 1 stands still on robot 0's straight path to the task; collision prediction is
    # switched off, so robot 0 drives into it, and robot 1 must get out of the way
    env = mrta_env.parallel_env(num_robots=2, tasks=[{"x": 4.0, "y": 0.0, "inspections": 1}],
                                start_poses=[(0.0, 0.0, 0.0), (2.0, 0.0, np.pi / 2)],
                                controller={"predict_radius": 0.01},
                                decision_mode="fixed", fixed_period=0.5, max_time=60.0)
    env.reset(seed=0)
    env.step({"corobot_0": 1})
    start = env.world.team.pos[1].copy()
    while env.agents and not env.inspections:
        env.step({})
    assert env.inspections and env.inspections[0][1] == "corobot_0"
    assert env.inspections[0][0] < 30.0
    assert env.world.accounts.collisions["robot"][1] >= 1
    assert np.hypot(*(env.world.team.pos[1] - start)) > 0.3


def test_staying_robots_back_off_before_they_retire(three_tasks):
    env = mrta_env.parallel_env(num_robots=3, tasks=three_tasks, retired_robots="stay")
    obs, infos = env.reset(seed=0)
    while env.agents:
        obs, _, _, _, infos = _greedy_step(env, obs, infos)
    w = env.world
    assert env.metrics()["all_tasks_complete"]
    end = max(e.time for e in w.events if e.kind == "completion")
    early = [e.robot for e in w.events if e.kind == "retire" and e.time < end]
    assert early, "this world should retire a robot before the end"
    for robot in early:  # parked clear of every task, not on the one it inspected last
        d = np.hypot(*(w.board.xy - w.team.pos[robot]).T)
        assert d.min() > env.config.inspection.radius
