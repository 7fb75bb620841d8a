"""Random valid claims: seeded, valid, no double claims."""

from __future__ import annotations

import numpy as np

from policies.random_claims import RandomAllocator, random_assign


def test_random_assign_is_a_maximal_matching():
    rng = np.random.default_rng(3)
    for _ in range(50):
        eligible = rng.random((6, 5)) < 0.4
        a = random_assign(eligible, rng)
        got = [(r, t) for r, t in enumerate(a) if t >= 0]
        assert all(eligible[r, t] for r, t in got)
        assert len({t for _, t in got}) == len(got)
        free_r = a < 0
        free_t = np.ones(5, bool)
        free_t[[t for _, t in got]] = False
        assert not (eligible[free_r][:, free_t]).any()  # nothing left to add


def test_seeded(kit):
    obs, infos, team = kit.board_point(np.zeros((4, 2)) + [[0, 0], [1, 0], [2, 0], [3, 0]],
                                       np.arange(12.0).reshape(6, 2) - 5)
    runs = [kit.decide(RandomAllocator(), obs, infos, team, seed=s).actions
            for s in (1, 1, 2, 3, 4)]
    assert runs[0] == runs[1]
    assert any(r != runs[0] for r in runs[2:])
    assert all(len(set(r.values())) == 4 for r in runs)
