"""Tasks found by exploring (issue 34, discovery): hidden tasks, the detection radius, the
coverage grid and exploration in both motion models, the end rule, the metrics, and bad input
refused by name."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest

import mrta_env
import policies
from mrta_env.config import ConfigError, Obstacle, TaskSpec, make_config
from mrta_env.sim.discovery import Discovery, grid_centroids
from mrta_env.sim.motion import make_world
from mrta_env.sim.reach import Reachability

DISCOVERY = {"enabled": True}
ONE = {"num_robots": 1, "start_poses": [(0.0, 0.0, 0.0)], "observation": "none",
       "max_time": 600.0}
DECLARING = ("greedy", "auction", "hungarian", "hungarian_online", "spatial_queue", "random")


def _world(tasks, motion="kinematic", **kw) -> mrta_env.sim.core.World:
    cfg = make_config(motion=motion, tasks=tasks, discovery=kw.pop("discovery", DISCOVERY),
                      **{**ONE, **kw})
    world = make_world(cfg)
    world.reset(seed=0)
    return world


def _rollout(name: str, motion: str = "kinematic", seed: int = 0, **kw) -> tuple[dict, list]:
    alloc = policies.make_allocator(name)
    kw.setdefault("num_robots", 3)
    env = policies.make_env(alloc, motion=motion, discovery=kw.pop("discovery", DISCOVERY),
                            **kw)
    m = policies.rollout(env, alloc, seed=seed)
    return m, list(env.world.events)


# ----------------------------------------------------------------- the detection radius
@pytest.mark.parametrize("motion", ["kinematic", "physics"])
@pytest.mark.parametrize("offset, found", [(-1e-3, True), (1e-3, False)])
def test_a_robot_discovers_a_task_within_the_radius_and_not_beyond(motion, offset, found):
    world = _world([TaskSpec(2.0 + offset, 0.0, 1)], motion=motion)
    kinds = [(e.kind, e.robot, e.task, e.time) for e in world.events]
    assert (("discovery", 0, 0, 0.0) in kinds) is found
    assert bool(world.board.arrived[0]) is found  # on the board only once discovered
    assert world.discovery.n_hidden == (0 if found else 1)


@pytest.mark.parametrize("motion", ["kinematic", "physics"])
@pytest.mark.parametrize("kit, distance, found", [
    (("thermal",), 3.4, True), (("thermal",), 3.6, False),  # thermal's own range, 3.5 m
    (("camera",), 2.1, False),  # the camera keeps discovery.radius, 2 m
    (("camera", "thermal"), 3.4, True),  # a robot sees with its longest range
    (("sonar",), 1.9, True), (("sonar",), 2.1, False),  # a type not in ranges: the radius
])
def test_the_detection_radius_is_the_range_of_the_robots_sensor_types(motion, kit, distance,
                                                                      found):
    ranges = {"thermal": 3.5}
    task = TaskSpec(distance, 0.0, 1, confidence=0.25)  # within reach of any one sensor
    world = _world([task], motion=motion, team={"sensors": [kit]},
                   discovery={"enabled": True, "ranges": ranges})
    assert world.discovery.radii.tolist() == [3.5 if "thermal" in kit else 2.0]
    assert bool(world.board.arrived[0]) is found


def test_cells_follow_the_teams_shortest_range_and_each_robot_its_own_tolerance():
    cfg = make_config(motion="kinematic", tasks=[TaskSpec(5.0, 5.0, 1)], num_robots=2,
                      start_poses=[(-9.0, -9.0, 0.0), (9.0, -9.0, 0.0)],
                      team={"sensors": [("camera",), ("thermal",)]},
                      discovery={"enabled": True, "ranges": {"camera": 1.5, "thermal": 4.0}})
    assert cfg.detection_radii == (1.5, 4.0)
    d = Discovery(cfg, 1, Reachability(cfg.arena, 0.3, [(0.0, 0.0)]))
    side = math.hypot(20.0 / math.ceil(20.0 / 1.5), 20.0 / math.ceil(20.0 / 1.5))
    assert d.tolerance.tolist() == pytest.approx([1.5 - side / 2, 4.0 - side / 2])
    # robot 1 standing still at the origin visits the cells its own tolerance reaches
    still = np.zeros((2, 2))
    d.visit(still, still, np.array([False, True]), 1.0)
    near = np.hypot(*d.centroids.T) <= d.tolerance[1] + 1e-9
    assert np.array_equal(d.visited, near) and near.sum() > 4


def test_a_hidden_task_is_not_on_the_board_masks_or_infos():
    env = mrta_env.parallel_env(motion="kinematic", tasks=[TaskSpec(8.0, 8.0, 1)],
                                discovery=DISCOVERY, **{**ONE, "observation": "full"})
    obs, infos = env.reset(seed=0)
    assert obs["corobot_0"]["action_mask"][1:].sum() == 0  # only "no new assignment"
    assert not env.world.board.arrived.any()
    assert env.metrics()["tasks"] == []


def test_the_kinematic_model_discovers_at_the_exact_entry_into_the_disc():
    """One robot at the origin; the task lies 9 m east: the robot explores until its leg
    enters the 2 m disc, and the discovery is logged at that instant, the robot exactly 2 m
    away."""
    world = _world([TaskSpec(9.0, 0.0, 1)])
    for _ in range(200):
        if world.discovery.n_hidden == 0 or world.finished:
            break
        world.advance("event")
    (ev,) = [e for e in world.events if e.kind == "discovery"]
    assert ev.time == world.time and ev.robot == 0
    pos, _ = world.true_pose()
    assert math.hypot(*(pos[0] - (9.0, 0.0))) == pytest.approx(2.0, abs=1e-6)


def test_first_contact_is_where_a_leg_enters_the_disc():
    cfg = make_config(motion="kinematic", tasks=[TaskSpec(5.0, 0.0, 1)], discovery=DISCOVERY,
                      **ONE)
    d = Discovery(cfg, 1, Reachability(cfg.arena, cfg.robot.radius, [(0.0, 0.0)]))
    d.hide(0, cfg.tasks[0], 0.0)
    t = d.first_contact(np.zeros((1, 2)), np.array([[0.5, 0.0]]), np.zeros(1),
                        np.array([20.0]), 0.0)
    assert t == pytest.approx(6.0)  # 3 m at 0.5 m/s to be 2 m from (5, 0)
    # a leg that ends before the disc, or passes beside it, finds nothing
    assert d.first_contact(np.zeros((1, 2)), np.array([[0.5, 0.0]]), np.zeros(1),
                           np.array([5.0]), 0.0) == math.inf
    assert d.first_contact(np.array([[0.0, 3.0]]), np.array([[0.5, 0.0]]), np.zeros(1),
                           np.array([40.0]), 0.0) == math.inf


# ----------------------------------------------------------------- the rules, on the event log
@pytest.mark.parametrize("name", DECLARING)
def test_no_hidden_task_is_claimed_before_its_discovery(name):
    m, events = _rollout(name, num_robots=5, task_file=str(mrta_env.worlds.path("t12_w03")))
    assert m["end_reason"] == "complete"
    seen: dict[int, float] = {}
    for i, e in enumerate(events):
        if e.kind == "discovery":
            assert e.task not in seen
            seen[e.task] = e.time
            assert events[i + 1].kind == "arrival" and events[i + 1].task == e.task
        if e.kind in ("claim", "inspection"):
            assert e.task in seen and seen[e.task] <= e.time
    assert len(seen) == 12
    rows = {r["task"]: r for r in m["tasks"]}
    assert {j: rows[j]["discovered_at"] for j in seen} == seen


def test_the_physics_model_explores_and_completes_a_world():
    m, events = _rollout("greedy", motion="physics", num_robots=5,
                         task_file=str(mrta_env.worlds.path("t06_w00")))
    assert m["end_reason"] == "complete" and m["tasks_hidden"] == 0
    first = {}
    for e in events:
        first.setdefault((e.kind, e.task), e.time)
    for j in range(6):
        assert first[("discovery", j)] <= first[("claim", j)]


@pytest.mark.parametrize("motion", ["kinematic", "physics"])
def test_discovery_episodes_are_deterministic(motion):
    world = str(mrta_env.worlds.path("t06_w01"))
    a = _rollout("auction", motion=motion, num_robots=5, task_file=world, seed=3)
    b = _rollout("auction", motion=motion, num_robots=5, task_file=world, seed=3)
    assert a[1] == b[1]
    assert a[0]["coverage_series"] == b[0]["coverage_series"]
    assert a[0]["completion_time"] == b[0]["completion_time"]


def test_free_robots_explore_and_retirement_waits_for_the_search():
    """Three robots, one task in a corner: while it is hidden no robot retires (the
    allocator's retire requests are declined) and the free robots drive."""
    m, events = _rollout("hungarian_online", tasks=[TaskSpec(-8.5, -8.5, 3)],
                         max_time=900.0)
    assert m["end_reason"] == "complete"
    (found,) = [e.time for e in events if e.kind == "discovery"]
    assert found > 0
    assert all(e.time >= found for e in events if e.kind == "retire")
    assert m["total_distance"] > 0


# ----------------------------------------------------------------- the distributed mode
def _run_until(world, done, steps: int = 5000) -> None:
    """Step a distributed world in 0.1 s steps (reading the mail, as the env does) until
    ``done()``."""
    for _ in range(steps):
        if done() or world.finished:
            return
        world.coordination.collect(world)
        world.advance("duration", 0.1)
    raise AssertionError("not done")


@pytest.mark.parametrize("name", DECLARING)
def test_distributed_robots_claim_only_tasks_found_or_heard_of(name):
    """Each robot's claim goes through its own belief (the world refuses a claim of a task
    the robot does not know); every claim follows the task's discovery on the log."""
    m, events = _rollout(name, num_robots=5, coordination="distributed",
                         task_file=str(mrta_env.worlds.path("t12_w03")))
    assert m["end_reason"] == "complete"
    seen = {}
    for e in events:
        if e.kind == "discovery":
            seen[e.task] = e.time
        if e.kind == "claim":
            assert e.task in seen and seen[e.task] <= e.time


def test_a_discovered_task_is_known_to_its_finder_at_once_and_to_others_by_radio():
    cfg = make_config(motion="kinematic", tasks=[TaskSpec(9.0, 0.0, 1)], discovery=DISCOVERY,
                      coordination="distributed", num_robots=2, observation="none",
                      start_poses=[(0.0, 0.0, 0.0), (-8.0, -8.0, 0.0)], max_time=600.0,
                      radio={"latency": 1.0})
    world = make_world(cfg)
    world.reset(seed=0)
    known = world.coordination.beliefs.known
    _run_until(world, lambda: not world.discovery.n_hidden)
    finder = int(world.discovery.discovered_by[0])
    found_at = float(world.discovery.discovered_at[0])
    assert known[finder, 0] and not known[1 - finder, 0]  # the TASK message is on its way
    _run_until(world, lambda: world.time >= found_at + 1.0 + 1e-6)
    assert known[1 - finder, 0]


def test_distributed_explorers_read_only_their_own_grid():
    """A robot's own grid holds the cells it passed and those near the poses it heard: with
    a radio whose range is shorter than the robots ever come, it knows only its own path."""
    cfg = make_config(motion="kinematic", tasks=[TaskSpec(9.0, 9.0, 1)], discovery=DISCOVERY,
                      coordination="distributed", num_robots=2, observation="none",
                      start_poses=[(-9.0, -9.0, 0.0), (9.0, -9.0, 0.0)], max_time=600.0,
                      radio={"range": 0.5})
    world = make_world(cfg)
    world.reset(seed=0)
    _run_until(world, lambda: world.time >= 30.0)
    d = world.discovery
    assert d.known.any(axis=1).all()
    assert not (d.known[0] & d.known[1]).any()  # nothing heard, no cell in common
    assert (d.known[0] | d.known[1]).tolist() == d.ever.tolist()


# ----------------------------------------------------------------- deadlines and metrics
def test_deadlines_may_count_from_the_discovery():
    world = _world([TaskSpec(9.0, 0.0, 1, deadline=5.0)],
                   deadlines={"reference": "discovery"})
    for _ in range(200):
        if world.discovery.n_hidden == 0:
            break
        world.advance("event")
    assert world.board.deadline[0] == pytest.approx(world.discovery.discovered_at[0] + 5.0)


def test_the_metrics_report_time_to_discover_and_coverage():
    m, _ = _rollout("greedy", num_robots=5, task_file=str(mrta_env.worlds.path("t12_w00")))
    found = [r["discovered_at"] for r in m["tasks"]]
    assert m["mean_time_to_discover"] == pytest.approx(np.mean(found))  # all arrive at t = 0
    assert m["max_time_to_discover"] == pytest.approx(max(found))
    series = m["coverage_series"]
    times = [t for t, _ in series]
    assert times[:3] == [0.0, 10.0, 20.0] and times[-1] == pytest.approx(m["time"])
    fractions = [c for _, c in series]
    assert fractions == sorted(fractions) and 0.0 <= fractions[0] <= fractions[-1] <= 1.0
    assert fractions[-1] == m["coverage"] > 0


def test_the_thesis_world_has_no_discovery_metrics():
    m, _ = _rollout("greedy", discovery={"enabled": False}, num_robots=5,
                    task_file=str(mrta_env.worlds.path("t06_w00")))
    assert "coverage" not in m and "discovered_at" not in m["tasks"][0]


# ----------------------------------------------------------------- the search's end rule
def test_a_search_is_exhausted_after_a_sweep_begun_after_the_last_arrival():
    cfg = make_config(motion="kinematic", tasks=[TaskSpec(5.0, 0.0, 1)], discovery=DISCOVERY,
                      **ONE)
    d = Discovery(cfg, 2, Reachability(cfg.arena, cfg.robot.radius, [(0.0, 0.0)]))
    d.hide(0, cfg.tasks[0], 0.0)
    for cell in d.centroids:  # the robot stands at every cell's centroid in turn
        assert not d.exhausted
        d.visit(cell[None], cell[None], np.ones(1, dtype=bool), 50.0)
    assert d.exhausted and d.n_hidden == 1 and d.coverage() == 1.0
    d.hide(1, cfg.tasks[0], 60.0)  # a later arrival begins a new sweep
    assert not d.exhausted and d.sweeps == 2 and not d.visited.any()


def test_the_grid_covers_the_arena_with_cells_no_larger_than_asked():
    cells, sx, sy = grid_centroids(20.0, 15.0, 2.0)
    assert len(cells) == 10 * 8 and sx == 2.0 and sy == pytest.approx(15.0 / 8)
    assert cells[0].tolist() == [-9.0, -7.5 + sy / 2]


FUZZ = ([(case, "kinematic", "ideal") for case in range(12)]
        + [(case, "kinematic", "distributed") for case in range(12, 16)]
        + [(case, "physics", "ideal") for case in range(16, 18)]
        + [(case, "kinematic", "ideal") for case in range(18, 22)])  # ranges per sensor type


@pytest.mark.parametrize("case, motion, coordination", FUZZ)
def test_fuzz_every_discovery_episode_ends(case, motion, coordination):
    """Random teams, radii, cells, obstacles and tasks: the episode always ends (complete,
    or with tasks never found; in the physics model a jam may leave it to ``max_time``), in
    bounded time, in both coordination modes."""
    rng = np.random.default_rng(case)
    radius = float(rng.uniform(0.6, 4.0))
    cell = float(rng.uniform(0.3, 1.4)) * radius
    obstacles = tuple(Obstacle(float(rng.uniform(-6, 6)), float(rng.uniform(-6, 6)),
                               float(rng.uniform(0.5, 4)), float(rng.uniform(0.5, 4)))
                      for _ in range(int(rng.integers(0, 3))))
    arena = mrta_env.config.ArenaConfig(obstacles=obstacles)
    robots = int(rng.integers(1, 5))
    poses = [(-9.0 + 1.5 * i, -9.0, 0.0) for i in range(robots)]
    reach = Reachability(arena, 0.3, [p[:2] for p in poses])
    tasks = []
    while len(tasks) < int(rng.integers(1, 6)):
        x, y = (float(v) for v in rng.uniform(-9.0, 9.0, 2))
        if reach.why_not(x, y) is None:
            tasks.append(TaskSpec(x, y, int(rng.integers(1, robots + 1))))
    name = DECLARING[case % len(DECLARING)]
    limit = 5000.0 if motion == "kinematic" else 900.0
    discovery, team = {"enabled": True, "radius": radius, "cell": cell}, {}
    if case >= 18:  # each robot a random kit, each type a range of its own
        types = ["camera", "thermal", "sonar"]
        ranges = {t: float(rng.uniform(0.6, 4.0)) for t in types}
        kits = [tuple(t for t in types if rng.random() < 0.5) or ("sonar",)
                for _ in range(robots)]
        near = min(max(ranges[t] for t in kit) for kit in kits)
        discovery = {"enabled": True, "ranges": ranges, "cell": 0.9 * near}
        team = {"sensors": kits}
        # reachable by any kits: each distinct robot adds at least sonar's 0.25
        tasks = [replace(t, confidence=0.25 * t.inspections) for t in tasks]
    m, _ = _rollout(name, num_robots=robots, tasks=tasks, start_poses=poses,
                    arena=arena, max_time=limit, motion=motion, coordination=coordination,
                    discovery=discovery, team=team)
    ends = ("complete", "undiscovered") + (("truncated",) if motion == "physics" else ())
    assert m["end_reason"] in ends, (m["end_reason"], name)
    assert m["time"] <= limit


# ----------------------------------------------------------------- bad input
@pytest.mark.parametrize("settings, field", [
    ({"discovery": {"enabled": True, "radius": -1.0}}, "discovery.radius"),
    ({"discovery": {"enabled": True, "radius": 0.0}}, "discovery.radius"),
    ({"discovery": {"enabled": True, "radius": float("nan")}}, "discovery.radius"),
    ({"discovery": {"enabled": True, "cell": 3.0}}, "discovery.cell"),
    ({"discovery": {"enabled": True, "coverage_period": 0.0}}, "discovery.coverage_period"),
    ({"discovery": {"enabled": "yes"}}, "discovery.enabled"),
    ({"deadlines": {"reference": "discovery"}}, "deadlines.reference"),
    ({"discovery": {"enabled": True, "ranges": {"thermal": 0.0}}}, "discovery.ranges"),
    ({"discovery": {"enabled": True, "ranges": {"thermal": "far"}}}, "discovery.ranges"),
    ({"discovery": {"enabled": True, "ranges": {"Thermal": 3.0}}}, "discovery.ranges"),
    ({"discovery": {"enabled": True, "ranges": {"lidar": 3.0}}}, "discovery.ranges"),
    ({"discovery": {"enabled": True, "ranges": [3.0]}}, "discovery.ranges"),
    # the camera's range 1 m: cells of 2 m are not seen whole
    ({"discovery": {"enabled": True, "cell": 2.0, "ranges": {"camera": 1.0}}},
     "discovery.cell"),
])
def test_bad_discovery_settings_are_refused_naming_the_field(settings, field):
    with pytest.raises(ConfigError, match=field.replace(".", r"\.")):
        make_config(motion="kinematic", tasks=[TaskSpec(1.0, 1.0, 1)], **settings)


@pytest.mark.parametrize("name", ["lookahead", "learned", "cbba", "dplan"])
def test_allocators_that_cannot_explore_are_refused_by_name(name):
    if name not in {s.name for s in policies.registry.specs()}:
        pytest.skip(f"{name} is not registered")
    alloc = policies.make_allocator(name)
    env = policies.make_env(alloc, num_robots=5, motion="kinematic", discovery=DISCOVERY,
                            task_file=str(mrta_env.worlds.path("t06_w00")))
    with pytest.raises(policies.UnsupportedScenarioError, match="discovery"):
        policies.rollout(env, alloc, seed=0)


@pytest.mark.filterwarnings("ignore::mrta_env.api.env.ResetOptionWarning")
@pytest.mark.parametrize("motion", ["kinematic", "physics"])
def test_a_discovery_env_passes_pettingzoo_api_test(motion):
    from pettingzoo.test import parallel_api_test

    env = mrta_env.parallel_env(motion=motion, discovery=DISCOVERY, max_time=60.0,
                                task_file=str(mrta_env.worlds.path("t06_w00")))
    parallel_api_test(env, num_cycles=30)


def test_poisson_arrivals_keep_their_separation_from_hidden_tasks():
    """Each Poisson arrival is placed at least min_separation (2 m) from every task on the
    board or hidden at that time (a hidden task takes room too)."""
    alloc = policies.make_allocator("greedy")
    env = policies.make_env(alloc, num_robots=2, motion="kinematic", discovery=DISCOVERY,
                            max_time=300.0, start_poses=[(-9.0, -9.0, 0.0), (-8.0, -9.0, 0.0)],
                            arrivals={"mode": "poisson", "rate": 0.5, "max_tasks": 20,
                                      "initial": 10, "inspections_range": (1, 2)})
    policies.rollout(env, alloc, seed=1)
    w = env.world
    d, b = w.discovery, w.board
    came = np.flatnonzero(np.isfinite(d.arrived_at))
    xy = {int(j): (b.xy[j] if b.arrived[j] else (d.hidden[j].x, d.hidden[j].y)) for j in came}
    left = np.where(b.complete, b.completion_time, np.inf)
    checked = 0
    for j in came.tolist():
        t = d.arrived_at[j]
        for i in came.tolist():
            if i != j and d.arrived_at[i] <= t and left[i] > t and (i < j or d.arrived_at[i] < t):
                assert math.hypot(*(np.asarray(xy[i]) - xy[j])) >= 2.0 - 1e-9, (i, j)
                checked += 1
    assert checked > 50 and d.n_hidden + np.count_nonzero(b.arrived) == len(came)
