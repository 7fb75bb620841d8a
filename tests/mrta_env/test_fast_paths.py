"""The fast paths give the answers of the plain computations they replace.

The ideal radio writes its (m, m) pose tables only when they are read, the env checks a
claim without building the whole claimable matrix, ``any_claimable`` reads only the free
robots' rows, and task placement checks candidates a few at a time: each is compared here
with the straightforward computation, on states that change along real episodes."""

import numpy as np
import pytest

from mrta_env.config import RadioConfig, make_config
from mrta_env.sim import make_world
from mrta_env.sim.placement import find_position
from mrta_env.sim.radio import Radio
from mrta_env.sim.records import FREE


def _poses(rng: np.random.Generator, m: int) -> np.ndarray:
    poses = rng.normal(size=(m, 6))
    poses[:, 5] = rng.integers(-1, 5, m)
    return poses


def _assert_same_counts(lazy: Radio, eager: Radio) -> None:
    for name in ("sent_messages", "sent_bytes", "received_messages", "received_bytes", "lost"):
        np.testing.assert_array_equal(getattr(lazy.counts, name), getattr(eager.counts, name))
    for kind, sent in eager.counts.sent_by_kind.items():
        np.testing.assert_array_equal(lazy.counts.sent_by_kind[kind], sent)


def test_ideal_radio_tables_equal_those_of_the_per_copy_path():
    """An ideal radio (lazy tables and counts) and one whose range (1 km) never bites, so
    that it takes the per-copy path, end with the same tables and counts after broadcasts
    (some standing for several) by changing teams, read at random moments (reads force the
    writes and the counting in between)."""
    m = 7
    lazy = Radio(RadioConfig(), m, task_beacon=True)
    eager = Radio(RadioConfig(range=1000.0), m, task_beacon=True)
    assert lazy.ideal and not eager.ideal
    rng = np.random.default_rng(3)
    alive = np.ones(m, dtype=bool)
    for k in range(40):
        if k % 9 == 8:
            alive[rng.integers(m)] = False  # a robot leaves play: its row freezes
        senders = np.flatnonzero(alive)
        poses = _poses(rng, m)
        repeats = int(rng.integers(1, 4))
        lazy.broadcast_poses(0.5 * k, senders, poses, alive, repeats)
        for _ in range(repeats):
            eager.broadcast_poses(0.5 * k, senders, poses, alive)
        if rng.random() < 0.3:
            np.testing.assert_array_equal(lazy.known_pose, eager.known_pose)
        if rng.random() < 0.3:
            _assert_same_counts(lazy, eager)
    np.testing.assert_array_equal(lazy.known_pose, eager.known_pose)
    np.testing.assert_array_equal(lazy.known_time, eager.known_time)
    _assert_same_counts(lazy, eager)
    assert lazy.deliveries == eager.deliveries
    assert np.isinf(lazy.known_time[np.arange(m), np.arange(m)]).all()  # never hears itself


def test_repeated_ideal_broadcasts_count_every_copy():
    r = Radio(RadioConfig(), 3)
    poses = np.zeros((3, 6))
    r.broadcast_poses(1.0, np.array([0, 2]), poses, np.array([True, True, True]), repeats=4)
    assert r.counts.sent_messages.tolist() == [4, 0, 4]
    assert r.counts.received_messages.tolist() == [4, 8, 4]
    assert r.known_time[1].tolist() == [1.0, -np.inf, 1.0]


@pytest.mark.parametrize("coordination", ["ideal", "distributed"])
@pytest.mark.parametrize("robots,tasks", [(5, 12), (60, 80)])  # under and over SMALL_BOARD
def test_may_claim_and_any_claimable_match_the_claimable_matrix(coordination, robots, tasks):
    arena = 20.0 if tasks <= 24 else 60.0
    cfg = make_config(num_robots=robots, motion="kinematic", coordination=coordination,
                      arena={"width": arena, "height": arena},
                      arrivals={"mode": "poisson", "rate": 2.0, "max_tasks": tasks,
                                "initial": tasks // 2}, max_time=40.0)
    w = make_world(cfg)
    w.reset(1)
    rng = np.random.default_rng(0)
    checked = 0
    while not (w.finished or w.truncated):
        claimable = w.claimable()
        assert w.any_claimable() == bool(claimable.any())
        for robot in range(w.m):
            for task in rng.choice(w.capacity, size=4, replace=False).tolist():
                assert w.may_claim(robot, task) == bool(claimable[robot, task])
                checked += 1
        claims = {}
        for robot in np.flatnonzero(w.status == FREE).tolist():
            options = np.flatnonzero(claimable[robot])
            options = options[~np.isin(options, list(claims.values()))]
            if len(options) and rng.random() < 0.7:
                claims[robot] = int(rng.choice(options))
        w.resolve_claims(claims)
        w.advance("event")
        w.coordination.collect(w)  # what the env does: hand over the mail and the timers
    assert checked > 100


def _first_passing(rng, half, margin, sep, existing, allowed=None):
    """The answer by the plain rule: every 64 candidates checked at once, the first wins."""
    hx, hy = half[0] - margin, half[1] - margin
    while True:
        cand = np.clip(np.round(rng.uniform((-hx, -hy), (hx, hy), size=(64, 2)), 2),
                       (-hx, -hy), (hx, hy))
        ok = np.ones(64, dtype=bool)
        if len(existing):
            d2 = ((cand[:, None, :] - existing[None]) ** 2).sum(-1).min(axis=1)
            ok &= d2 >= sep**2 - 1e-12
        if allowed is not None:
            ok &= allowed(cand)
        if ok.any():
            return tuple(float(v) for v in cand[np.flatnonzero(ok)[0]])


@pytest.mark.parametrize("count", [0, 5, 60])
def test_placement_in_chunks_picks_the_candidate_the_plain_rule_picks(count):
    existing = np.random.default_rng(9).uniform(-8.5, 8.5, size=(count, 2))
    allowed = lambda xy: xy[:, 0] + xy[:, 1] < 3.0  # noqa: E731  a half-plane, point by point
    for seed in range(25):
        got = find_position(np.random.default_rng(seed), (10.0, 10.0), 1.0, 1.5, existing,
                            allowed)
        want = _first_passing(np.random.default_rng(seed), (10.0, 10.0), 1.0, 1.5, existing,
                              allowed)
        assert got == want


def test_ideal_radio_tables_do_not_depend_on_the_senders_order():
    poses = _poses(np.random.default_rng(1), 4)
    alive = np.ones(4, dtype=bool)
    tables = []
    for order in ([0, 1, 2, 3], [2, 0, 3, 1]):
        r = Radio(RadioConfig(), 4, task_beacon=True)
        r.broadcast_poses(2.0, np.array(order), poses, alive)
        tables.append(r.known_pose.copy())
    np.testing.assert_array_equal(tables[0], tables[1])
    assert tables[0][0, 2].tolist() == poses[2].tolist()
