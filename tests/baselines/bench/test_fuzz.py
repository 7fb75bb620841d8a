"""The invariant fuzz of the distributed mode (issue 35; :mod:`baselines.bench.fuzz`): in the
suite, a bounded hypothesis fuzz over every allocator with a robot protocol (an allocator
registered later, such as CBBA, joins by itself), radio loss, latency and range, failures of
any robot (the master's included) and scheduled arrivals, on small random worlds; under
``-m slow`` the few-thousand-episode fuzz of ``mrta bench fuzz``."""

from __future__ import annotations

import datetime
from types import SimpleNamespace

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import policies
from baselines.bench import fuzz
from mrta_env import Event

ALLOCATORS = tuple(s.name for s in policies.specs() if s.distributed)
HALF = fuzz.ARENA / 2 - 1.0
COORD = st.floats(-HALF, HALF, allow_nan=False).map(lambda v: round(v, 2))
LATER = st.one_of(st.just(0.0), st.floats(0.0, 40.0).map(lambda v: round(v, 1)))


@st.composite
def cases(draw: st.DrawFn) -> fuzz.Case:
    robots = draw(st.integers(2, 6))
    tasks = draw(st.lists(st.tuples(COORD, COORD, st.integers(1, min(3, robots)), LATER),
                          min_size=1, max_size=5))
    failures = draw(st.lists(st.tuples(st.floats(0.0, 40.0).map(lambda v: round(v, 1)),
                                       st.integers(0, robots - 1)),
                             max_size=2, unique_by=lambda f: f[1]))
    return fuzz.Case(
        allocator=draw(st.sampled_from(ALLOCATORS)), robots=robots, tasks=tuple(tasks),
        loss=draw(st.sampled_from(fuzz.LOSSES)), latency=draw(st.sampled_from(fuzz.LATENCIES)),
        range=draw(st.sampled_from(fuzz.RANGES)), failures=tuple(sorted(failures)),
        dwell=draw(st.sampled_from(fuzz.DWELLS)), seed=draw(st.integers(0, 2**16)))


def test_the_allocators_with_a_protocol_are_fuzzed():
    assert set(ALLOCATORS) == set(fuzz.distributed_allocators()) and len(ALLOCATORS) >= 6


@settings(max_examples=300, deadline=datetime.timedelta(seconds=20), derandomize=True,
          suppress_health_check=[HealthCheck.too_slow], database=None)
@given(case=cases())
def test_distributed_episodes_keep_every_invariant(case):
    # each case runs twice (the same seed must give the same episode) and is checked
    # against the world's rules and its own flags (baselines.bench.fuzz.check_episode)
    out = fuzz.run_case(case, wall_s=30)
    assert not out.problems, f"{case}:\n" + "\n".join(out.problems)


def test_the_checks_can_fail():
    # the remains of an episode whose log breaks the rules and whose flags lie: robot 0
    # inspected task 0 twice, the second time after it failed, and "all complete"
    case = fuzz.Case(allocator="greedy", robots=3, tasks=((1.0, 1.0, 2, 0.0),))
    log = [Event(1.0, "inspection", 0, 0), Event(1.5, "failure", 0, -1),
           Event(2.0, "inspection", 0, 0), Event(1.8, "claim", 1, 0)]
    env = SimpleNamespace(agents=[], world=SimpleNamespace(time=2.0, events=log),
                          inspections=[(1.0, "corobot_0", 0), (2.0, "corobot_0", 0)])
    metrics = {"all_tasks_complete": True, "truncated": False, "tasks_completed": 0,
               "inspections": 2, "end_reason": "complete", "time": 2.0}
    found = "\n".join(fuzz.check_episode(env, metrics, case, 4))
    for sentence in ("robot 0 inspected task 0 at 2 s after its failure at 1.5 s",
                     "task 0 inspected twice by one robot", "the event log's clock goes back",
                     "all_tasks_complete is True with 0 of 1 tasks completed",
                     "end_reason 'complete', the log says 'stranded'"):
        assert sentence in found, found
    # and a well-behaved episode passes them
    assert fuzz.run_case(case, twice=False).problems == []


@pytest.mark.slow
def test_the_slow_fuzz_finds_nothing(capsys):
    # `mrta bench fuzz --episodes 3000`: a few thousand distributed episodes (tens of
    # minutes on one core)
    assert fuzz.main(["--episodes", "3000"]) == 0, capsys.readouterr().out[-3000:]
