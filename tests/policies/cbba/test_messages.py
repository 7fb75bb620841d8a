"""The CBBA message: sizes from its declared schema, parts, the round trip, and what the
radio counts."""

from __future__ import annotations

import numpy as np
import pytest

import mrta_env
import policies
from policies.cbba import CBBA, CBBARobot
from policies.cbba.bundle import NOBODY
from policies.cbba.messages import MAX_TEAM, capacity, decode, encode, part_size


def belief(m, n, won, seed=0):
    """y, z over n tasks x m slots with ``won`` items given winners and bids."""
    rng = np.random.default_rng(seed)
    y, z = np.zeros(n * m), np.full(n * m, NOBODY)
    items = rng.choice(n * m, won, replace=False)
    y[items] = rng.uniform(1e4, 1e5, won).astype(np.float32)
    z[items] = rng.integers(0, m, won)
    return y, z


def test_part_size_is_header_fields_count_and_float32_values():
    # 4 header + 2 first + 2 last + 1 tail count + 4 per value (m stamps, 3 per item)
    for m, e in ((5, 0), (10, 20), (20, 3)):
        assert part_size(m, e) == 4 + 2 + 2 + 1 + 4 * (m + 3 * e)
    assert part_size(10, 20) == 289  # the docstring's example


def test_a_belief_goes_out_in_parts_that_cover_every_task_once():
    m, n = 60, 5
    y, z = belief(m, n, 0)
    for t in range(3):  # three tasks with every slot won: 60 items each, 65 fit a part
        z[t * m:(t + 1) * m] = np.arange(m)
        y[t * m:(t + 1) * m] = 5.0e4
    stamps = np.linspace(0.0, 9.0, m)
    stamps[3] = -np.inf  # never heard
    payloads = encode(stamps, y, z, m, n)
    assert capacity(m) == 65 and len(payloads) == 3
    ranges = [(p[0], p[1]) for p in payloads]
    assert ranges[0][0] == 0 and ranges[-1][1] == n - 1
    assert all(a[1] + 1 == b[0] for a, b in zip(ranges, ranges[1:]))
    got_y, got_z = np.zeros(n * m), np.full(n * m, NOBODY)
    for payload in payloads:
        checked = CBBA.check("corobot_0", payload)  # what the env checks before sending
        assert len(checked[2]) <= 255
        part = decode(checked, m)
        assert part.s[3] == -np.inf and part.s[5] == pytest.approx(stamps[5])
        got_y[part.items], got_z[part.items] = part.bids, part.winners
        assert CBBA.size(checked) == part_size(m, len(part.items))
    assert np.array_equal(got_z, z) and np.array_equal(got_y, y)


def test_small_beliefs_fit_one_part():
    y, z = belief(10, 24, 30)
    (payload,) = encode(np.zeros(10), y, z, 10, 24)
    assert (payload[0], payload[1]) == (0, 23)
    assert CBBA.size(payload) == part_size(10, 30) == 9 + 4 * (10 + 90)


def test_decode_refuses_a_payload_of_the_wrong_shape():
    with pytest.raises(ValueError, match="m \\+ 3 e values"):
        decode((0, 1, (0.0,) * 7), m=5)


def test_the_radio_counts_the_schema_size():
    env = mrta_env.parallel_env(num_robots=5, task_file=mrta_env.worlds.path("t06_w00"),
                                motion="kinematic", coordination="distributed",
                                observation="none")
    env.reset(seed=0)
    y, z = belief(5, env.max_tasks, 4)
    (payload,) = encode(np.zeros(5), y, z, 5, env.max_tasks)
    before = env.metrics()
    env.broadcast("corobot_0", CBBA, payload=payload)
    after = env.metrics()
    assert after["messages_sent"] - before["messages_sent"] == 1
    assert after["bytes_sent"] - before["bytes_sent"] == part_size(5, 4)


def test_a_team_too_large_for_a_part_is_refused():
    with pytest.raises(ValueError, match=f"up to {MAX_TEAM} robots"):
        CBBARobot(0, MAX_TEAM + 1, np.random.default_rng(0), tasks=4, speed=0.5)


def test_the_spec_declares_the_kind():
    assert CBBA in policies.spec("cbba").messages
