"""The grid: what runs, with which seeds, keys and worlds."""

from __future__ import annotations

import pytest

from baselines.grid import (
    GridSpec,
    episode_seed,
    expand,
    named_grid,
    parse_int_list,
    parse_name_list,
)
from baselines.worlds import SHIPPED_DIR, generate_worlds
from policies import GRID as SCRIPTED
from policies import VARIANTS


def test_thesis_grid_is_1760_runs_of_the_grid_allocators_lookahead_and_four_variants():
    runs = expand(named_grid("thesis"))
    assert len(runs) == 1760  # (5 thesis-grid + CBBA + lookahead + 4 variants) x 160
    assert {r.allocator for r in runs} == set(SCRIPTED) | {"lookahead"} | set(VARIANTS)
    assert {"spatial_queue[matrix=own]", "greedy[retire=when_useless]",
            "auction[retire=when_useless]", "spatial_queue[retire=at_end]"} <= set(VARIANTS)
    assert {(r.robots, r.tasks) for r in runs} == {(m, n) for m in (5, 10, 15, 20)
                                                    for n in (6, 12, 18, 24)}
    assert len({r.key for r in runs}) == 1760
    # the same 40 shipped worlds serve every allocator and robot count
    files = {r.world_file for r in runs}
    assert len(files) == 40 and all(f.startswith(str(SHIPPED_DIR)) for f in files)


def test_variant_names_are_canonical_and_keys_distinct_and_stable(fixed_code):
    spec = GridSpec(policies=("spatial_queue", "spatial_queue[retire=at_end,matrix=own]",
                              "greedy[retire=when_useless]", "greedy[retire=at_end]"),
                    robots=(5,), tasks=(6,), worlds=1)
    assert spec.policies == ("spatial_queue", "spatial_queue[matrix=own,retire=at_end]",
                             "greedy[retire=when_useless]", "greedy")
    keys = [r.key for r in expand(spec)]
    assert len(set(keys)) == 4
    assert keys == [r.key for r in expand(spec)]  # stable
    assert keys[1].startswith("spatial_queue~matrix=own~retire=at_end-r05-t06-w00-s")
    assert keys[3].startswith("greedy-r05-t06-w00-s")  # a plain name keeps its old key
    assert not any(c in k for k in keys for c in "[],")
    with pytest.raises(ValueError, match="listed twice"):
        GridSpec(policies=("greedy", "greedy[retire=at_end]"))
    # a name that cannot be built stays as given: its runs become error rows
    assert GridSpec(policies=("greedy[matrix=own]",)).policies == ("greedy[matrix=own]",)
    with pytest.raises(ValueError, match="greedy has no option 'matrix'"):
        parse_name_list("greedy[matrix=own]", SCRIPTED)


def test_every_allocator_sees_the_same_episode_seed_and_world():
    runs = expand(GridSpec(robots=(5, 10), tasks=(6, 12), worlds=2, seed=3))
    by_point: dict = {}
    for r in runs:
        by_point.setdefault((r.robots, r.tasks, r.world), set()).add((r.seed, r.world_hash))
    assert all(len(v) == 1 for v in by_point.values())
    assert len({next(iter(v))[0] for v in by_point.values()}) == len(by_point)
    assert episode_seed(3, 5, 6, 0) == episode_seed(3, 5, 6, 0) != episode_seed(4, 5, 6, 0)


def test_no_run_sets_start_poses_so_every_team_starts_at_the_default_deployment():
    runs = expand(named_grid("small"))
    assert all("start_poses" not in r.env for r in runs)


def test_key_changes_with_world_content(tmp_path):
    a, b = tmp_path / "a", tmp_path / "b"
    generate_worlds(a, seed=1, tiers=(6,), per_tier=1)
    generate_worlds(b, seed=2, tiers=(6,), per_tier=1)
    ka = expand(GridSpec(policies=("greedy",), robots=(5,), tasks=(6,), worlds=1,
                         worlds_dir=str(a)))[0].key
    kb = expand(GridSpec(policies=("greedy",), robots=(5,), tasks=(6,), worlds=1,
                         worlds_dir=str(b)))[0].key
    assert ka != kb


def test_too_few_worlds_and_bad_values_are_refused(tmp_path):
    generate_worlds(tmp_path, seed=1, tiers=(6,), per_tier=1)
    with pytest.raises(FileNotFoundError, match="1 worlds with 6 tasks, 2 asked"):
        expand(GridSpec(robots=(5,), tasks=(6,), worlds=2, worlds_dir=str(tmp_path)))
    with pytest.raises(ValueError, match="robots must be"):
        GridSpec(robots=())
    with pytest.raises(ValueError, match="set by the grid"):
        GridSpec(env={"num_robots": 3})
    with pytest.raises(ValueError, match="unknown grid"):
        named_grid("huge")


def test_list_parsers_say_what_they_expect():
    assert parse_int_list("5, 10") == (5, 10)
    for bad in ("5,x", "", "0,5"):
        with pytest.raises(ValueError, match="expected comma-separated positive integers"):
            parse_int_list(bad)
    assert parse_name_list("greedy,auction", SCRIPTED) == ("greedy", "auction")
    with pytest.raises(ValueError, match="expected comma-separated policy names"):
        parse_name_list("greedy,nope", SCRIPTED)
    assert parse_name_list("spatial_queue[matrix=own,retire=at_end],greedy[retire=at_end]",
                           SCRIPTED) == ("spatial_queue[matrix=own,retire=at_end]", "greedy")
    with pytest.raises(ValueError, match="unknown matrix 'x'"):
        parse_name_list("spatial_queue[matrix=x]", SCRIPTED)
