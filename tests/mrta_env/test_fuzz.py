"""Fuzzing task files and configs (issue 11, "Tests").

The contract: building an env from any input either works or raises a
:class:`mrta_env.ConfigError` (task files: :class:`mrta_env.TaskFileError`, a subclass) whose
message names what is wrong (the task file, or the config key); never another exception.
Every world that is accepted completes under ``greedy`` within ``max_time``; every accepted
config runs to its end with ``truncated`` or ``all_tasks_complete`` set.

The default suite runs a fixed (derandomized) set of examples in a few seconds; the ``slow``
variants draw fresh ones.
"""

from __future__ import annotations

import math
import warnings

import numpy as np
import pytest
from hypothesis import HealthCheck, example, given, settings
from hypothesis import strategies as st

import mrta_env
import policies
from mrta_env import ConfigError

ARENA = {"width": 6.0, "height": 6.0}  # small worlds, short episodes
ROBOTS = 3
MAX_TIME = 240.0

# ------------------------------------------------------------------ task files
ODD_CELLS = st.sampled_from(["", "nan", "-inf", "1_0", "abc", "\u0661", "0x1", "1e400", " ",
                             "-", "+.5", "2.", "1e", "3;4", "\u00e9", "None", "True"])
COORD = st.floats(-2.9, 2.9, allow_nan=False).map(lambda v: repr(round(v, 3)))
VALID_ROW = st.tuples(COORD, COORD, st.integers(1, 3).map(str))
ODD_ROW = st.tuples(st.one_of(COORD, ODD_CELLS, st.text(max_size=3)),
                    st.one_of(COORD, ODD_CELLS), st.one_of(st.integers(-1, 5).map(str),
                                                           ODD_CELLS))
HEADERS = st.sampled_from(["x,y,inspections", "x,y,inspections", "\ufeffx,y,inspections",
                           "y,x,inspections", "x,y", "x,y,inspections,colour",
                           "x,y,inspections,inspections", "# a comment\nx,y,inspections"])
ENCODINGS = st.sampled_from(["utf-8", "utf-8", "utf-8-sig", "latin-1", "utf-16"])


@st.composite
def task_files(draw: st.DrawFn) -> bytes:
    header = draw(HEADERS)
    rows = draw(st.lists(st.one_of(VALID_ROW, VALID_ROW, VALID_ROW, ODD_ROW), max_size=4))
    body = "\n".join([header] + [",".join(r) for r in rows]) + "\n"
    return body.encode(draw(ENCODINGS), errors="replace")


def check_task_file(tmp_path, data: bytes) -> None:
    path = tmp_path / "fuzz.csv"
    path.write_bytes(data)
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", UserWarning)  # e.g. arrival_time with 'static'
            env = mrta_env.parallel_env(num_robots=ROBOTS, task_file=str(path), arena=ARENA,
                                        max_time=MAX_TIME)
    except ConfigError as exc:
        assert "fuzz.csv" in str(exc), exc
        return
    m = policies.rollout(env, policies.make_allocator("greedy"), seed=0)
    assert m["all_tasks_complete"] and not m["truncated"], (data, m["completion_time"])
    assert m["completion_time"] <= MAX_TIME


FUZZ = settings(max_examples=30, deadline=None, derandomize=True,
                suppress_health_check=[HealthCheck.too_slow,
                                       HealthCheck.function_scoped_fixture])


@FUZZ
@given(data=task_files())
def test_task_files_fail_with_our_errors_or_complete(tmp_path, data):
    check_task_file(tmp_path, data)


@pytest.mark.slow
@settings(max_examples=300, deadline=None,
          suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture])
@given(data=task_files())
def test_task_files_fail_with_our_errors_or_complete_many(tmp_path, data):
    check_task_file(tmp_path, data)


# ------------------------------------------------------------------ configs
ODD_VALUES = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True, width=32),
    st.integers(-3, 30),
    st.booleans(), st.none(), st.text(max_size=3),
    st.complex_numbers(max_magnitude=3, allow_nan=False),
    st.sampled_from([np.int64(2), np.float32(0.5), np.float64(1.0), np.bool_(True)]),
    st.lists(st.integers(0, 3), max_size=3),
    st.dictionaries(st.sampled_from(["a", "x"]), st.integers(0, 2), max_size=1),
)
# key path -> values that are plausible for it (mixed with ODD_VALUES)
FIELDS: dict[str, st.SearchStrategy] = {
    "max_time": st.floats(-5, 60),
    "num_robots": st.integers(-1, 6),
    "physics_dt": st.sampled_from([1 / 60, 0.02, 0.05, 0.1, 0.25, 1.0, 0.0]),
    "control_period": st.sampled_from([0.1, 0.2, 0.05, 0.3]),
    "decision_mode": st.sampled_from(["event", "fixed", "later"]),
    "fixed_period": st.sampled_from([1.0, 0.5, 2.0, 0.15]),
    "arena.width": st.floats(0.5, 12),
    "arena.obstacles": st.lists(st.fixed_dictionaries({
        "x": st.floats(-3, 3), "y": st.floats(-3, 3), "width": st.floats(0.1, 4),
        "height": st.floats(0.1, 4), "angle": st.floats(-3.2, 3.2)}), max_size=2),
    "robot.max_wheel_speed": st.floats(0.05, 30),
    "robot.lateral_friction": st.floats(0, 2),
    "robot.length": st.floats(0.1, 3),
    "inspection.radius": st.floats(0.01, 2),
    "sensors.ir_range": st.floats(0.1, 3),
    "sensors.ir_angles": st.lists(st.floats(-4, 4), max_size=3),
    "radio.pose_period": st.floats(0.05, 30),
    "arrivals.rate": st.floats(0.01, 5),
    "arrivals.max_tasks": st.integers(0, 30),
    "arrivals.initial": st.integers(0, 30),
    "arrivals.inspections_range": st.lists(st.integers(0, 4), max_size=3),
    "arrivals.min_separation": st.floats(0, 5),
    "arrivals.wall_margin": st.floats(0, 4),
    "start_poses": st.lists(st.tuples(st.floats(-3, 3), st.floats(-3, 3), st.floats(-4, 4)),
                            min_size=3, max_size=3),
}
BASE = {"num_robots": ROBOTS, "arena": ARENA, "max_time": 40.0,
        "arrivals": {"mode": "poisson", "rate": 0.5, "max_tasks": 3, "initial": 2,
                     "inspections_range": (1, 2)}}


def _with(key: str, value: object) -> dict:
    cfg = {k: dict(v) if isinstance(v, dict) else v for k, v in BASE.items()}
    section, _, leaf = key.rpartition(".")
    if section:
        cfg[section] = {**cfg.get(section, {}), leaf: value}
    else:
        cfg[key] = value
    return cfg


def check_config(key: str, value: object) -> None:
    cfg = _with(key, value)
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", UserWarning)  # physics warnings are allowed
            env = mrta_env.parallel_env(**cfg)
    except ConfigError as exc:
        named = {key, key.rpartition(".")[2], key.partition(".")[0]}
        assert any(n in str(exc) for n in named), (key, value, str(exc))
        return
    m = policies.rollout(env, policies.make_allocator("greedy"), seed=1, max_steps=5000)
    assert m["truncated"] != m["all_tasks_complete"], (key, value, m)
    assert m["time"] <= env.config.max_time + env.config.control_period + 1e-9
    assert math.isfinite(m["completion_time"])


@st.composite
def perturbations(draw: st.DrawFn) -> tuple[str, object]:
    key = draw(st.sampled_from(sorted(FIELDS)))
    return key, draw(st.one_of(FIELDS[key], FIELDS[key], ODD_VALUES))


@FUZZ
@given(case=perturbations())
@example(case=("arrivals.min_separation", 5e-324))  # found by the fuzz: a division by zero
@example(case=("start_poses", [(0.0, 0.0, 0.0)] * 3))  # messages name start_poses
@example(case=("num_robots", 26))  # ... and num_robots
@example(case=("arena.obstacles", None))  # None for a section: a ConfigError, not TypeError
@example(case=("robot.lateral_friction", 0.0))
def test_configs_fail_with_errors_naming_the_key_or_run_to_their_end(case):
    check_config(*case)


@pytest.mark.slow
@settings(max_examples=400, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(case=perturbations())
def test_configs_fail_with_errors_naming_the_key_or_run_to_their_end_many(case):
    check_config(*case)
