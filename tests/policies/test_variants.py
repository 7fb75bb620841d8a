"""Allocator variants by name: parsing, building, canonical names."""

from __future__ import annotations

import pytest

import policies
from policies.variants import format_name, parse_name, split_names, variant_suffix


def test_parse_plain_and_variant_names():
    assert parse_name("greedy") == ("greedy", {})
    assert parse_name(" spatial_queue[matrix=own] ") == ("spatial_queue", {"matrix": "own"})
    base, opts = parse_name("auction[epsilon=0.01, retire=at_end]")
    assert base == "auction" and opts == {"epsilon": 0.01, "retire": "at_end"}
    assert parse_name("x[n=3,flag=true]")[1] == {"n": 3, "flag": True}


@pytest.mark.parametrize("bad", ["greedy[", "greedy[retire]", "greedy[=x]", "greedy[]",
                                 "greedy[a=1,a=2]", "gre edy", "greedy[a=1]x"])
def test_malformed_names_are_errors_naming_them(bad):
    with pytest.raises(ValueError, match="allocator name"):
        parse_name(bad)


def test_format_sorts_options_and_round_trips():
    name = format_name("spatial_queue", {"retire": "at_end", "matrix": "own"})
    assert name == "spatial_queue[matrix=own,retire=at_end]"
    assert parse_name(name) == ("spatial_queue", {"matrix": "own", "retire": "at_end"})
    assert format_name("greedy", {}) == "greedy"
    assert variant_suffix(name) == "(own,at_end)" and variant_suffix("greedy") == ""


def test_split_keeps_commas_inside_brackets():
    assert split_names("greedy, spatial_queue[matrix=own,retire=at_end],auction") == (
        "greedy", "spatial_queue[matrix=own,retire=at_end]", "auction")


def test_make_allocator_takes_the_options_of_the_name():
    assert policies.make_allocator("spatial_queue[matrix=own]").matrix == "own"
    assert policies.make_allocator("spatial_queue").matrix == "incomplete"
    assert policies.make_allocator("auction[epsilon=0.05]").epsilon == 0.05
    assert policies.make_allocator("greedy[retire=when_useless]").retire == "when_useless"
    assert policies.make_allocator("spatial_queue", matrix="own").matrix == "own"


def test_bad_variants_are_clear_errors():
    with pytest.raises(TypeError, match="greedy has no option 'matrix'; its options: retire"):
        policies.make_allocator("greedy[matrix=own]")
    with pytest.raises(ValueError, match="unknown allocator 'nope'"):
        policies.make_allocator("nope[matrix=own]")
    with pytest.raises(ValueError, match="'matrix' given both in the name"):
        policies.make_allocator("spatial_queue[matrix=own]", matrix="incomplete")
    with pytest.raises(ValueError, match="unknown matrix 'all' for spatial_queue"):
        policies.make_allocator("spatial_queue[matrix=all]")


def test_canonical_names_are_one_per_configuration():
    assert policies.canonical_name("spatial_queue[matrix=incomplete]") == "spatial_queue"
    assert policies.canonical_name("greedy[retire=at_end]") == "greedy"
    assert policies.canonical_name("greedy") == "greedy"
    assert policies.canonical_name("spatial_queue[retire=at_end,matrix=own]") == \
        "spatial_queue[matrix=own,retire=at_end]"
    assert policies.canonical_name("spatial_queue[min_distance=0.1,matrix=own]") == \
        "spatial_queue[matrix=own]"
    for name in policies.VARIANTS:  # the grid's variants are canonical and all different
        assert policies.canonical_name(name) == name
        allocator = policies.make_allocator(name)  # its options reach the allocator
        for key, value in parse_name(name)[1].items():
            assert getattr(allocator, key) == value
    assert len({policies.canonical_name(n) for n in (*policies.GRID, *policies.VARIANTS)}) \
        == len(policies.GRID) + len(policies.VARIANTS)
