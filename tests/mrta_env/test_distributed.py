"""The distributed coordination mode: beliefs from messages only, the physical rules whatever
the beliefs, invariants under loss, latency and failures, determinism."""

from __future__ import annotations

import numpy as np
import pytest

import mrta_env
import policies
from mrta_env import Field, Message, MessageKind
from mrta_env.config import ConfigError
from mrta_env.sim.messages import ACCEPT, PERFORMED
from mrta_env.sim.placement import sample_tasks

# an allocator's own kind, declared here: the env knows it only by its schema
OFFER = MessageKind("OFFER", (Field("task", "uint16"), Field("value", "float32")),
                    frees_sender=True, counts_rebids=True)

ONLINE = ("spatial_queue", "greedy", "auction", "hungarian_online")


def _env(num_robots=3, tasks=None, **kw):
    tasks = tasks or [{"x": 0.0, "y": 0.0, "inspections": 2},
                      {"x": 4.0, "y": 3.0, "inspections": 1}]
    kw.setdefault("motion", "kinematic")
    return mrta_env.parallel_env(num_robots=num_robots, tasks=tasks,
                                 coordination="distributed", **kw)


def test_start_up_hello_and_the_master_task_list_then_allocation():
    env = _env()
    obs, infos = env.reset(seed=0)
    sent = env.world.radio.counts.sent_by_kind
    assert sent["HELLO"].tolist() == [1, 1, 1]
    assert sent["TASK"].tolist() == [2, 0, 0]  # the master announces the file's two tasks
    # nobody may claim during the initialisation phase
    assert not any(o["action_mask"][1:].any() for o in obs.values())
    board = infos["corobot_1"]["board"]
    assert board.on_board.tolist() == [True, True]  # robot 1 learned both from TASK
    assert {m.kind for m in infos["corobot_1"]["inbox"]} == {"HELLO", "TASK"}


def test_a_robot_that_missed_the_task_list_knows_nothing_and_learns_later():
    env = _env(radio={"loss": 0.999999})
    _, infos = env.reset(seed=0)
    assert not infos["corobot_2"]["board"].on_board.any()
    assert infos["corobot_0"]["board"].on_board.all()  # the master read the file itself
    assert env.world.radio.counts.lost.sum() > 0


def test_infos_carry_each_robots_belief_not_the_truth():
    env = _env()
    obs, infos = env.reset(seed=0)
    while env.world.time < 1.0:  # through the start-up
        obs, _, _, _, infos = env.step({})
    env.step({"corobot_0": 1})  # robot 0 claims task 0; its ACCEPT reaches the others
    _, _, _, _, infos = env.step({})
    assert infos["corobot_1"]["board"].assigned[0] == 0
    beliefs = env.world.coordination.beliefs
    beliefs.holder[2, 0] = beliefs.mate_task[2, 0] = -1  # pretend robot 2 missed that ACCEPT
    assert env.world.task[0] == 0  # the truth
    # robot 2 still believes task 0 open: its claim mask (the next observation's) allows it
    assert env.world.claimable()[2, 0] and not env.world.claimable()[1, 0]


def test_claims_by_stale_beliefs_conflict_and_the_late_robot_is_refused():
    tasks = [{"x": 0.0, "y": -5.0, "inspections": 1}]
    env = _env(num_robots=2, tasks=tasks, start_poses=[(-1.0, -9.0, 0.0), (3.0, -9.0, 0.0)])
    env.reset(seed=0)
    while env.world.time < 1.0:
        env.step({})
    env.step({"corobot_0": 1, "corobot_1": 1})  # both claim in one step: nobody arbitrates
    while env.agents:
        env.step({})
    m = env.metrics()
    assert m["conflicts"] == 1 and m["all_tasks_complete"]
    assert [r["inspections"] for r in m["robots"]] == [1, 0]  # robot 0 was nearer
    robot1 = m["robots"][1]
    # the episode ended with the completion, robot 1 still on its way: 8.25 s of driving
    # at 0.5 m/s toward a complete task
    assert robot1["distance"] > 4.0
    assert robot1["wasted_travel"] == pytest.approx(robot1["distance"])


def test_a_lost_performed_sends_a_robot_to_a_complete_task_which_refuses_it():
    tasks = [{"x": 0.0, "y": -5.0, "inspections": 1}, {"x": 5.0, "y": -5.0, "inspections": 1}]
    env = _env(num_robots=2, tasks=tasks, start_poses=[(0.0, -7.0, 0.0), (0.0, -9.0, 0.0)])
    env.reset(seed=0)
    while env.world.time < 1.0:
        env.step({})
    env.step({"corobot_0": 1})  # robot 0 takes task 0 (2 m away)
    world = env.world
    while not world.board.complete[0]:
        env.step({})
    # robot 1 missed both the ACCEPT and the PERFORMED: it still believes task 0 open
    beliefs = world.coordination.beliefs
    beliefs.holder[1, 0], beliefs.left[1, 0], beliefs.mate_task[1, 0] = -1, 1, -1
    beliefs.done_by[1, 0, :] = False
    world.radio.inbox[1] = []  # the PERFORMED in its inbox is lost too
    env.step({"corobot_1": 1})
    while world.status[1] != mrta_env.Status.FREE or world.task[1] >= 0 or world.time < 9:
        env.step({})
        if world.refusals[1]:
            break
    assert world.refusals[1] == 1 and world.board.done[0] == 1
    assert beliefs.left[1, 0] == 0  # it learned the task is complete
    assert world.wasted[1] == pytest.approx(4.0, abs=1e-6)  # it drove 4 m for nothing


@pytest.mark.parametrize("name", ONLINE + ("hungarian", "random"))
def test_every_allocator_completes_a_thesis_world_at_loss_zero(name):
    env = mrta_env.parallel_env(num_robots=5, task_file=mrta_env.worlds.path("t12_w01"),
                                coordination="distributed", motion="kinematic")
    metrics = policies.rollout(env, policies.make_allocator(name), seed=2)
    assert metrics["all_tasks_complete"] and not metrics["truncated"]
    assert metrics["conflicts"] == 0 or name == "random"


def _invariants(env):
    """The physical rules held, whatever the beliefs said."""
    world = env.world
    log = world.inspections
    per_task = {}
    for t, robot, task in log:
        per_task.setdefault(task, []).append((t, robot))
    for task, visits in per_task.items():
        robots = [r for _, r in visits]
        assert len(robots) == len(set(robots)), f"task {task} inspected twice by one robot"
        assert len(visits) <= world.board.required[task]
        times = [t for t, _ in visits]
        assert len(times) == len(set(times)), f"two inspections of task {task} at once"
    failed_at = {robot: t for t, robot, _ in world.failures}
    for t, robot, _ in log:
        assert robot not in failed_at or t <= failed_at[robot]
    done = world.board.done
    assert (done == np.bincount([k for _, _, k in log], minlength=len(done))).all()
    assert (done[world.board.complete] == world.board.required[world.board.complete]).all()


@pytest.mark.parametrize("seed", range(6))
def test_rules_hold_under_loss_latency_and_failures(seed):
    rng = np.random.default_rng(seed)
    m = int(rng.integers(3, 7))
    tasks = sample_tasks(rng, int(rng.integers(3, 9)), inspections_range=(1, 3))
    name = ONLINE[seed % len(ONLINE)]
    env = mrta_env.parallel_env(
        num_robots=m, tasks=tasks, coordination="distributed", motion="kinematic",
        radio={"loss": float(rng.uniform(0.0, 0.6)), "latency": float(rng.uniform(0, 0.3)),
               "range": float(rng.uniform(8.0, 30.0))},
        faults={"schedule": [(float(rng.uniform(5, 40)), int(rng.integers(m)))]},
        max_time=600.0)
    metrics = policies.rollout(env, policies.make_allocator(name), seed=seed)
    _invariants(env)
    assert len(metrics["failure_events"]) == 1
    assert metrics["all_tasks_complete"] or metrics["tasks_stranded"] or metrics["truncated"]


def test_same_seed_same_episode_with_loss_and_failures():
    def run():
        env = mrta_env.parallel_env(num_robots=5, task_file=mrta_env.worlds.path("t12_w02"),
                                    coordination="distributed", motion="kinematic",
                                    radio={"loss": 0.3, "latency": 0.1},
                                    faults={"schedule": [(20.0, 2)], "rate": 20.0})
        metrics = policies.rollout(env, policies.make_allocator("auction"), seed=4)
        return env.inspections, metrics
    assert run() == run()


def test_physics_and_distributed_together():
    env = mrta_env.parallel_env(num_robots=5, task_file=mrta_env.worlds.path("t06_w04"),
                                coordination="distributed", radio={"loss": 0.2})
    metrics = policies.rollout(env, policies.make_allocator("greedy"), seed=0)
    _invariants(env)
    assert metrics["all_tasks_complete"]


@pytest.mark.parametrize("config, message", [
    ({"coordination": "gossip"}, "coordination must be one of"),
    ({"radio": {"range": 0.0}}, "radio.range"),
    ({"radio": {"range": -3.0}}, "radio.range"),
    ({"distributed": {"bid_window": 0.0}}, "distributed.bid_window"),
    ({"distributed": {"heartbeat_timeout": float("nan")}}, "heartbeat_timeout"),
])
def test_bad_coordination_configs_name_the_problem(config, message):
    with pytest.raises(ConfigError, match=message):
        mrta_env.parallel_env(num_robots=2, tasks=[{"x": 0, "y": 0, "inspections": 1}],
                              **config)


def test_bad_messages_name_the_agent_and_field():
    env = _env()
    env.reset(seed=0)
    with pytest.raises(ValueError, match="corobot_0 may send only its allocator's own kinds"):
        env.broadcast("corobot_0", ACCEPT, payload=(0,))
    with pytest.raises(ValueError, match="OFFER from corobot_1: value must be finite"):
        env.broadcast("corobot_1", OFFER, payload=(0, float("nan")))
    with pytest.raises(ValueError, match="OFFER from corobot_1: task must be an integer"):
        env.broadcast("corobot_1", OFFER, payload=(-1, 1.0))
    with pytest.raises(ValueError, match=r"OFFER from corobot_1: payload is \(task, value\)"):
        env.broadcast("corobot_1", OFFER, payload=(1,))
    with pytest.raises(ValueError, match="seq must be a whole number"):
        env.broadcast("corobot_1", OFFER, payload=(0, 1.0), seq=-2)
    with pytest.raises(ValueError, match="set_timer is for coordination='distributed'"):
        mrta_env.parallel_env(num_robots=1, tasks=[{"x": 0, "y": 0, "inspections": 1}]
                              ).set_timer("corobot_0", 3.0)


def test_without_latency_a_bidding_round_resolves_in_the_instant_it_opens():
    # messages sent at t arrive at t: the first round (when the start-up ends, at 1 s) and
    # its re-bids resolve at 1 s, not one bid window later
    alloc = policies.make_allocator("greedy")
    env = policies.make_env(alloc, num_robots=3, tasks=[
        {"x": 0.0, "y": -5.0, "inspections": 1}, {"x": 5.0, "y": -5.0, "inspections": 1},
        {"x": -5.0, "y": -5.0, "inspections": 1}], motion="kinematic",
        coordination="distributed")
    policies.rollout(env, alloc, seed=0)
    claims = [e for e in env.world.events if e.kind == "claim"]
    assert len(claims) == 3 and {e.time for e in claims} == {1.0}
    assert env.metrics()["conflicts"] == 0


def test_a_protocol_that_answers_every_message_for_ever_is_a_clear_error(monkeypatch):
    # every robot bids at every step, so some robot always has mail and the clock never moves
    monkeypatch.setattr("mrta_env.api.env.MAX_STILL_STEPS", 50)
    env = _env(num_robots=2)
    env.reset(seed=0)
    while env.world.time < 1.0:
        env.step({})
    with pytest.raises(RuntimeError, match="livelock"):
        for _ in range(200):
            for agent in env.agents:
                env.broadcast(agent, OFFER, payload=(0, 1.0))
            env.step({})


def test_a_teammate_seen_inspecting_is_alive_and_keeps_its_task():
    # robot 1 had not heard robot 0 for longer than the heartbeat timeout (loss); it arrives
    # at task 0 and finds robot 0 inspecting it: that sighting is a heartbeat, so the task is
    # not released (and claimed, and refused, again) at the next instant
    from mrta_env.sim.beliefs import Beliefs

    b = Beliefs(2, 1, heartbeat_timeout=5.0)
    b.learn_task(1, 0, 2)
    b.learn_holder(1, 0, 0, 30.0)
    b.expire(30.1, np.array([True, True]))
    assert b.holder[1, 0] == 0 and not b.believed_lost(30.1)[1, 0]
    assert not b.claimable(np.array([True, True]), np.zeros((2, 1), bool), 30.1)[1, 0]


def test_a_holder_seen_at_work_is_not_forgotten_when_another_claim_comes_and_goes():
    # robot 0 found robot 2 inspecting task 0; robot 1 then claimed task 0 too (its ACCEPT
    # took the task's one holder entry) and, refused there, bid again (which frees it):
    # the task looked open to robot 0 although robot 2 was still at work on it, and robots
    # 0 and 1, both standing at the task, claimed and were refused in turn
    from mrta_env.sim.beliefs import Beliefs

    b = Beliefs(3, 1, heartbeat_timeout=5.0)
    b.learn_task(0, 0, 3)
    b.learn_holder(0, 0, 2, 10.0)
    b.receive(0, Message("ACCEPT", 1, 10.0, (0,), schema=ACCEPT))
    b.receive(0, Message("OFFER", 1, 10.0, (0, 1.0), 0, schema=OFFER))
    free, inspected = np.ones(3, bool), np.zeros((3, 1), bool)
    assert not b.claimable(free, inspected, 10.0)[0, 0]
    assert not b.may_claim(0, 0, False, 10.0)
    assert b.live_holders(10.0)[0, 0] == 2
    # until robot 2's task-performed signal says it is done
    b.receive(0, Message("PERFORMED", 2, 12.0, (0, 1), schema=PERFORMED))
    assert b.claimable(free, inspected, 12.0)[0, 0] and b.may_claim(0, 0, False, 12.0)
