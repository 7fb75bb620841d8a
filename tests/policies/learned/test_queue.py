"""Queue actions: a network that may pick a held task ("my next task, after its holder"),
carried out as waiting, in both coordination modes; what may be queued for; the chain's
stop rule; the metadata that says which kind a weights file is."""

from __future__ import annotations

import numpy as np
import pytest

from mrta_env import Status
from policies.common.protocol import RobotView
from policies.common.snapshot import snapshot
from policies.learned import LearnedAllocator, SetNet, WeightsError, build_sets, chain_claims
from policies.learned.robot import FLOOR, learned_robot
from policies.learned.sets import queueable

from .helpers import random_net
from .test_allocator import run, tasks_of


def held_board(kit):
    """Robot 1 drives to task 1 (its last inspection), robot 2 inspects task 2 (3 left, robot
    0 inspected it), robots 0 and 3 free; task 0 open."""
    status = [Status.FREE, Status.ASSIGNED, Status.INSPECTING, Status.FREE]
    inspected = np.zeros((4, 3), bool)
    inspected[0, 2] = True
    return kit.board_point([[0, 0], [5, 0], [0, 5], [6, 6]], [[1, 0], [4, 0], [0, 4]],
                           [2, 1, 3], status=status, task=[-1, 1, 2, -1], assigned=[-1, 1, 2],
                           inspected=inspected, more_arrivals=False)


def test_what_may_be_queued_for(kit):
    obs, infos, team = held_board(kit)
    snap = snapshot(team.agents, obs, infos)
    q = queueable(snap.board, np.arange(4))
    # only robot 3 may queue, for task 2 (held, an inspection left after the holder's);
    # task 1's holder makes its last inspection; robot 0 inspected task 2; 1 and 2 are busy
    assert q.tolist() == [[False] * 3, [False] * 3, [False] * 3, [False, False, True]]
    plain = build_sets(snap.board, snap.eligible)
    queued = build_sets(snap.board, snap.eligible, queue=True)
    assert plain.mask[3].tolist() == [True, True, False, False]
    assert queued.mask[3].tolist() == [True, True, False, True]
    assert (queued.mask[:3] == plain.mask[:3]).all()
    for key in ("own", "tasks", "mates"):  # the observation itself is the same
        assert np.array_equal(getattr(plain, key), getattr(queued, key))


def test_the_chain_stops_at_a_queue_action():
    ninf = -np.inf
    # robot 0 prefers task 1 (a queue action) to task 0; robot 1 wants task 0
    logp = np.log(np.array([[0.1, 0.3, 0.6], [0.1, 0.9, 1e-9]]))
    stop = np.array([[False, False, True], [False, False, True]])
    assert chain_claims(logp, stop)[0].tolist() == [0, 1]
    assert chain_claims(logp)[0].tolist() == [2, 1]
    # both want task 0; robot 1 loses it and its next preference is a queue action: it waits
    logp = np.log(np.array([[0.05, 0.9, 0.05], [0.1, 0.6, 0.3]]))
    act, bids = chain_claims(logp, stop)
    assert act.tolist() == [1, 0] and bids.tolist() == [1, 1]
    assert chain_claims(logp)[0].tolist() == [1, 2]
    assert chain_claims(np.array([[0.0, ninf, ninf]]), np.zeros((1, 3), bool))[0].tolist() \
        == [0]


def designed(net, prefer):
    """``net`` with its log-probabilities replaced: each valid action's score is
    ``prefer[action]`` (then normalized), whatever the observation."""
    def log_probs(obs, wait_bias=None):
        z = np.where(obs.mask, np.asarray(prefer, float)[None, :obs.mask.shape[1]], -np.inf)
        return z - np.log(np.exp(z).sum(axis=1, keepdims=True))

    net.log_probs = log_probs
    return net


def test_a_picked_held_task_is_carried_out_as_waiting(kit):
    obs, infos, team = held_board(kit)
    net = designed(random_net(0, actions="queue"), [0.0, 1.0, 2.0, 3.0])  # task 2 first
    alloc = LearnedAllocator(model=net)
    alloc.reset(team, seed=0)
    got = alloc.decide(obs, infos).actions
    # robot 3 queues for task 2 (it waits); robot 0 may not (it inspected task 2; task 1's
    # holder makes its last inspection), so its best valid action is task 0
    assert got.get("corobot_3", 0) == 0
    assert got.get("corobot_0", 0) == 1
    # the same preferences without queue actions: both robots' best is task 0, which goes to
    # one of them, the other waits
    claim = LearnedAllocator(model=designed(random_net(0), [0.0, 1.0, 2.0, 3.0]))
    claim.reset(team, seed=0)
    got = claim.decide(obs, infos).actions
    assert sorted([got.get("corobot_0", 0), got.get("corobot_3", 0)]) == [0, 1]


def test_the_distributed_robot_stops_its_bids_at_a_queue_action(kit):
    obs, infos, team = held_board(kit)
    net = designed(random_net(1, actions="queue"), [0.0, 1.0, 2.0, 3.0])
    robot = learned_robot(LearnedAllocator(model=net), 3, team, np.random.default_rng(0))
    board = infos["corobot_3"]["board"]
    mask = obs["corobot_3"]["action_mask"][1:].astype(bool)
    view = RobotView(agent="corobot_3", index=3, time=1.0, mask=mask, board=board, inbox=(),
                     timer=False, bid_window=0.5)
    # its queue action (task 2) ranks above task 0: waiting is its most likely action, and
    # it bids nothing
    assert int(np.argmax(robot.log_probs(view))) == 0
    assert (robot.values(view) == FLOOR).all()
    act = robot.act(view)
    assert not any(kind.name == "BID" for kind, _, _ in act.messages)
    # with task 0 first it bids task 0
    designed(net, [0.0, 4.0, 2.0, 3.0])
    robot._seen = None
    assert robot.values(view)[0] > FLOOR
    assert int(np.argmax(robot.log_probs(view))) == 1


@pytest.mark.parametrize("robots,n", [(1, 3), (6, 12), (27, 9)])
def test_a_queue_network_finishes_within_the_masks(robots, n):
    met, log = run(LearnedAllocator(model=random_net(2, actions="queue")), robots,
                   tasks_of(n, most=robots))
    assert met["all_tasks_complete"] and not met["truncated"]


def test_a_queue_network_in_the_distributed_mode_with_loss_and_a_failure():
    alloc = LearnedAllocator(model=random_net(3, actions="queue"))
    met, _ = run(alloc, 8, tasks_of(10, 6, most=4), coordination="distributed",
                 radio={"loss": 0.4}, faults={"schedule": [(20.0, 1)]})
    assert met["all_tasks_complete"] and not met["truncated"]


def test_the_actions_kind_is_read_from_the_metadata_and_checked(tmp_path):
    from policies.learned.weights import save_weights

    net = random_net(4, actions="queue")
    params = {k: (v.T if k.endswith(".weight") else v) for k, v in net.w.items()}
    meta = {"format": "mrta-learned-sets-1", "net": '{"width": 16}'}
    save_weights(tmp_path / "q.safetensors", params, {**meta, "actions": '"queue"'})
    save_weights(tmp_path / "c.safetensors", params, meta)
    save_weights(tmp_path / "bad.safetensors", params, {**meta, "actions": '"plan"'})
    assert SetNet.load(tmp_path / "q.safetensors")[0].queue
    assert not SetNet.load(tmp_path / "c.safetensors")[0].queue  # older files: claims
    with pytest.raises(WeightsError, match="bad.safetensors.*actions"):
        SetNet.load(tmp_path / "bad.safetensors")
