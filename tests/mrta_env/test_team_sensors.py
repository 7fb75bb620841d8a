"""Heterogeneous teams, their sensors (issue 34): sensor types per robot, inspection
confidence, supplemental inspections, the rules the world enforces and bad input refused by
name."""

from __future__ import annotations

import numpy as np
import pytest

import mrta_env
import policies
from mrta_env import TaskSpec
from mrta_env.config import SENSOR_TYPES, ConfigError
from mrta_env.sim.taskfile import read_task_file, write_task_file
from mrta_env.sim.tasks import AllocationRuleError

SCRIPTED = ["greedy", "auction", "hungarian", "hungarian_online", "spatial_queue", "random"]


def _run(tasks, sensors, poses, name="greedy", motion="kinematic", **kw):
    alloc = policies.make_allocator(name)
    env = policies.make_env(alloc, num_robots=len(sensors), tasks=tasks, motion=motion,
                            start_poses=poses, team={"sensors": sensors, **kw})
    m = policies.rollout(env, alloc, seed=0)
    return env, m


def _inspections(env):
    return [(e.robot, e.task) for e in env.world.events if e.kind == "inspection"]


def test_the_registry_keeps_the_thesis_rule():
    # the Corobot's camera counts 1: k inspections complete a task of k inspections
    assert SENSOR_TYPES["camera"] == 1.0 and SENSOR_TYPES["thermal"] == 0.5


def test_two_weak_inspections_make_one_strong():
    task = [TaskSpec(0.0, 0.0, 1)]
    poses = [(-2.0, 0.0, 0.0), (3.0, 0.0, 3.14)]
    env, m = _run(task, [["thermal"], ["thermal"]], poses)
    assert m["end_reason"] == "complete" and sorted(_inspections(env)) == [(0, 0), (1, 0)]
    # one robot at a time: robot 0 inspects at 4 s (2 m at 0.5 m/s), then robot 1 claims and
    # drives its 3 m (6 s)
    assert m["completion_time"] == pytest.approx(10.0)
    env, m = _run(task, [["camera"], ["thermal"]], poses)
    assert _inspections(env) == [(0, 0)] and m["completion_time"] == pytest.approx(4.0)


def test_a_weak_inspection_calls_for_a_supplemental_one():
    # required confidence 1.5: the camera (1.0) and one thermal (0.5) reach it
    task = [TaskSpec(0.0, 0.0, 1, confidence=1.5)]
    poses = [(-2.0, 0.0, 0.0), (0.0, -3.0, 1.57), (0.0, 4.0, -1.57), (4.0, 4.0, 0.0)]
    env, m = _run(task, [["camera"], ["thermal"], ["thermal"], ["sonar"]], poses)
    got = sorted(r for r, _ in _inspections(env))
    assert m["end_reason"] == "complete" and got == [0, 1]  # 1.0 + 0.5 = 1.5
    board = env.world.board
    assert board.got[0] == pytest.approx(1.5) and board.done[0] == 2


def test_required_is_revised_after_a_weak_inspection():
    env = mrta_env.parallel_env(num_robots=3, motion="kinematic", observation="none",
                                tasks=[TaskSpec(0.0, 0.0, 2)],
                                start_poses=[(-1.0, 0.0, 0.0), (3.0, 0.0, 3.14),
                                             (0.0, 4.0, 0.0)],
                                team={"sensors": [["sonar"], ["camera"], ["camera"]]})
    env.reset(seed=0)
    assert env.world.board.required[0] == 2  # at the best confidence in the team (camera)
    env.step({"corobot_0": 1})
    while not env.world.inspections:
        env.step({})
    assert env.world.board.required[0] == 3  # 0.25 done, 1.75 left: two more cameras


def test_a_robot_without_the_sensor_never_inspects_the_task():
    tasks = [TaskSpec(-1.0, 0.0, 1, sensor="thermal", confidence=1.0),
             TaskSpec(4.0, 2.0, 1), TaskSpec(-3.0, 3.0, 2, sensor="sonar", confidence=0.5)]
    sensors = [["camera"], ["thermal"], ["thermal", "sonar"], ["sonar"]]
    poses = [(0.0, 0.0, 0.0), (5.0, -3.0, 0.0), (-5.0, -3.0, 0.0), (0.0, 5.0, 0.0)]
    for name in SCRIPTED:
        env, m = _run(tasks, sensors, poses, name=name)
        assert m["end_reason"] == "complete", name
        for robot, task in _inspections(env):
            need = tasks[task].sensor
            assert need is None or need in sensors[robot], (name, robot, task)
        claims = [(e.robot, e.task) for e in env.world.events if e.kind == "claim"]
        assert (0, 0) not in claims and (0, 2) not in claims and (1, 2) not in claims, name


def test_the_mask_and_the_board_refuse_a_robot_without_the_sensor():
    env = mrta_env.parallel_env(num_robots=2, motion="kinematic", observation="none",
                                tasks=[TaskSpec(0.0, 0.0, 1, sensor="thermal",
                                                confidence=0.5), TaskSpec(3.0, 0.0, 1)],
                                team={"sensors": [["camera"], ["thermal"]]},
                                invalid_action="raise")
    obs, _ = env.reset(seed=0)
    assert obs["corobot_0"]["action_mask"].tolist() == [1, 0, 1]
    assert obs["corobot_1"]["action_mask"].tolist() == [1, 1, 1]
    with pytest.raises(ValueError, match="lacks the sensor type"):
        env.step({"corobot_0": 1})
    with pytest.raises(AllocationRuleError, match="lacks the sensor type"):
        env.world.claim(0, 0)


def test_a_robot_with_nothing_it_can_inspect_retires():
    env = mrta_env.parallel_env(num_robots=2, motion="kinematic", observation="none",
                                tasks=[TaskSpec(0.0, 0.0, 1, sensor="thermal",
                                                confidence=0.5)],
                                team={"sensors": [["camera"], ["thermal"]]})
    env.reset(seed=0)
    assert env.agents == ["corobot_1"]


def test_the_physics_model_keeps_the_sensor_rules():
    tasks = [TaskSpec(-2.0, 0.0, 1, sensor="thermal", confidence=1.0), TaskSpec(3.0, 1.0, 1)]
    sensors = [["camera"], ["thermal"], ["thermal"]]
    poses = [(0.0, 0.0, 0.0), (0.0, 3.0, 0.0), (0.0, -3.0, 0.0)]
    env, m = _run(tasks, sensors, poses, name="hungarian_online", motion="physics")
    assert m["end_reason"] == "complete"
    assert all(r != 0 for r, t in _inspections(env) if t == 0)


def test_a_thesis_world_uses_no_sensor_feature():
    env = mrta_env.parallel_env(num_robots=2, motion="kinematic",
                                tasks=[TaskSpec(0.0, 0.0, 2)])
    env.reset(seed=0)
    assert "sensors" not in env.scenario_features and env.world.board.gain is None


def test_an_allocator_without_sensors_is_refused_by_name():
    alloc = policies.make_allocator("lookahead")
    env = policies.make_env(alloc, num_robots=2, motion="kinematic",
                            tasks=[TaskSpec(0.0, 0.0, 1, sensor="thermal")],
                            team={"sensors": [["thermal"], ["thermal"]]})
    with pytest.raises(policies.UnsupportedScenarioError, match="lookahead.*'sensors'"):
        policies.rollout(env, alloc, seed=0)


ONE = [TaskSpec(0.0, 0.0, 1)]


@pytest.mark.parametrize("kw, match", [
    ({"team": {"sensors": [["camera"], ["xray"]]}}, r"team\.sensors\[1\].*unknown sensor"),
    ({"team": {"sensors": [["camera"]]}}, "team.sensors has 1 sensor sets for 2 robots"),
    ({"team": {"sensors": [["camera"], []]}}, r"team\.sensors\[1\] is empty"),
    ({"team": {"sensors": [["camera"], ["Camera"]]}}, r"team\.sensors\[1\]"),
    ({"team": {"sensor_types": {"thermal": 1.5}}}, r"team\.sensor_types\['thermal'\]"),
    ({"team": {"sensor_types": {"thermal": 0.0}}}, r"team\.sensor_types\['thermal'\]"),
    ({"tasks": [TaskSpec(0.0, 0.0, 1, sensor="xray")]}, r"task\.sensor = 'xray'"),
    ({"tasks": [TaskSpec(0.0, 0.0, 1, sensor="thermal", confidence=1.5)],
      "team": {"sensors": [["thermal"], ["camera"]]}},
     r"required confidence that no team can reach \(task\.confidence"),
    ({"tasks": [TaskSpec(0.0, 0.0, 2)], "team": {"sensors": [["sonar"], ["camera"]]}},
     r"required confidence that no team can reach \(task\.inspections"),
    ({"team": {"sensors": [["camera"], ["thermal"]]}, "coordination": "distributed"},
     "team.sensors needs coordination='ideal'"),
    ({"tasks": [TaskSpec(0.0, 0.0, 1, sensor="camera")], "coordination": "distributed"},
     r"task\.sensor, task\.confidence\), which needs coordination='ideal'"),
])
def test_bad_sensor_input_is_refused_at_construction_by_name(kw, match):
    kw = {"tasks": ONE, **kw}
    with pytest.raises(ConfigError, match=match):
        mrta_env.parallel_env(num_robots=2, motion="kinematic", **kw)


@pytest.mark.parametrize("kw, match", [
    ({"sensor": "Thermal"}, "task.sensor"), ({"confidence": 0.0}, "task.confidence"),
    ({"confidence": float("inf")}, "task.confidence"),
])
def test_bad_task_sensor_fields_are_refused(kw, match):
    with pytest.raises(ConfigError, match=match):
        TaskSpec(0.0, 0.0, 1, **kw)


def test_a_custom_sensor_type_counts_its_confidence():
    env, m = _run([TaskSpec(0.0, 0.0, 1, sensor="gas", confidence=0.9)],
                  [["gas"], ["gas"], ["gas", "camera"]],
                  [(-2.0, 0.0, 0.0), (3.0, 0.0, 3.14), (0.0, 3.0, 0.0)],
                  sensor_types={"gas": 0.3})
    assert m["end_reason"] == "complete" and len(_inspections(env)) == 3
    with pytest.raises(ConfigError, match="no team can reach"):
        _run([TaskSpec(0.0, 0.0, 1, sensor="gas", confidence=0.9)], [["gas"], ["gas"]],
             [(-2.0, 0.0, 0.0), (3.0, 0.0, 3.14)], sensor_types={"gas": 0.3})


@pytest.mark.parametrize("first, header", [
    (TaskSpec(1.0, 2.0, 1, sensor="thermal", confidence=1.5), "sensor,confidence"),
    (TaskSpec(1.0, 2.0, 2, sensor="thermal", sensor_confidence=1.0), "sensor,sensor_confidence"),
])
def test_task_files_carry_the_sensor_columns(tmp_path, first, header):
    tasks = [first, TaskSpec(0.0, 0.0, 3)]
    path = tmp_path / "t.csv"
    write_task_file(path, tasks)
    assert path.read_text().splitlines()[0] == f"x,y,inspections,{header}"
    assert read_task_file(path) == tasks
    path.write_text("x,y,inspections,sensor\n0,0,1,xray\n")
    with pytest.raises(ConfigError, match=r"t\.csv:2.*task\.sensor = 'xray'"):
        mrta_env.parallel_env(num_robots=2, motion="kinematic", task_file=str(path))
    path.write_text("x,y,inspections,confidence\n0,0,1,-1\n")
    with pytest.raises(ConfigError, match=r"t\.csv:2.*task\.confidence"):
        read_task_file(path)


def test_a_task_whose_able_robots_failed_is_stranded():
    # only robot 1 carries thermal; it fails before it gets there: the task cannot complete
    tasks = [TaskSpec(8.0, 0.0, 1, sensor="thermal", confidence=0.5), TaskSpec(-2.0, 0.0, 1)]
    alloc = policies.make_allocator("greedy")
    env = policies.make_env(alloc, num_robots=2, tasks=tasks, motion="kinematic",
                            start_poses=[(0.0, 0.0, 0.0), (0.0, 1.0, 0.0)],
                            team={"sensors": [["camera"], ["thermal"]]},
                            faults={"schedule": [[2.0, 1]]})
    m = policies.rollout(env, alloc, seed=0)
    assert m["end_reason"] == "stranded" and env.world.board.complete.tolist() == [False, True]


@pytest.mark.parametrize("motion", ["kinematic", "physics"])
def test_a_sensor_world_is_deterministic(motion):
    from mrta_env.worlds import scenario_dir, scenario_team

    world = str(scenario_dir("heterogeneous") / "t06_w03.csv")

    def episode():
        alloc = policies.make_allocator("spatial_queue")
        env = policies.make_env(alloc, num_robots=5, task_file=world, motion=motion,
                                team=scenario_team("heterogeneous", 5))
        m = policies.rollout(env, alloc, seed=3)
        return m["completion_time"], [(e.time, e.kind, e.robot, e.task)
                                      for e in env.world.events]

    first, second = episode(), episode()
    assert first == second and first[0] > 0


def test_the_task_metrics_carry_the_confidences():
    tasks = [TaskSpec(0.0, 0.0, 1, sensor="thermal", confidence=1.0), TaskSpec(3.0, 0.0, 1)]
    env, m = _run(tasks, [["thermal"], ["thermal", "camera"]],
                  [(-2.0, 0.0, 0.0), (2.0, 2.0, 0.0)])
    rows = {r["task"]: r for r in m["tasks"]}
    assert rows[0]["sensor"] == "thermal" and rows[0]["confidence"] == 1.0
    assert rows[0]["confidence_got"] == 1.0 and rows[0]["inspections_done"] == 2
    assert rows[1]["sensor"] is None and rows[1]["inspections_done"] == 1


# ----------------------------------------------------------------- a type for some inspections
# task 0 needs 2 in all, 1.0 of it from thermal (two thermal inspections); cameras may add the
# rest (one camera inspection), then no more
SOME = [TaskSpec(0.0, 0.0, 2, sensor="thermal", sensor_confidence=1.0)]
# three cameras beside the task, the two thermal robots far off
SOME_TEAM = [["camera"], ["camera"], ["camera"], ["thermal"], ["thermal"]]
SOME_POSES = [(-1.0, 0.0, 0.0), (1.0, 0.0, 3.14), (0.0, 1.0, -1.57), (-8.0, -8.0, 0.0),
              (8.0, -8.0, 3.14)]


@pytest.mark.parametrize("name, motion", [(n, "kinematic") for n in SCRIPTED]
                         + [("greedy", "physics"), ("hungarian", "physics")])
def test_a_type_required_for_part_leaves_the_rest_to_anyone_and_no_more(name, motion):
    env, m = _run(SOME, SOME_TEAM, SOME_POSES, name=name, motion=motion)
    got = _inspections(env)
    cameras = [r for r, _ in got if r < 3]
    thermal = [r for r, _ in got if r >= 3]
    assert m["end_reason"] == "complete", name
    assert len(cameras) == 1 and sorted(thermal) == [3, 4]  # 1.0 + 0.5 + 0.5
    b = env.world.board
    assert b.got[0] == pytest.approx(2.0) and b.got_s[0] == pytest.approx(1.0)
    # the task completed at the second thermal inspection, not at the camera's
    done = [e for e in env.world.events if e.kind == "completion"]
    last = [e for e in env.world.events if e.kind == "inspection"][-1]
    assert done[0].time == last.time and last.robot >= 3


def test_robots_without_the_type_become_unable_once_the_rest_is_covered():
    env = mrta_env.parallel_env(num_robots=5, motion="kinematic", observation="none",
                                tasks=SOME, start_poses=SOME_POSES,
                                team={"sensors": SOME_TEAM})
    env.reset(seed=0)
    b = env.world.board
    assert b.partial[0] and b.carries[:, 0].tolist() == [False] * 3 + [True] * 2
    assert b.able[:, 0].all() and b.todo.tolist() == [1] * 5 and b.required[0] == 2
    b.assign(0, 0)
    assert not b.record_inspection(0, 0, 1.0)  # the camera's 1.0 covers the rest
    assert b.able[:, 0].tolist() == [False] * 3 + [True] * 2
    assert b.todo.tolist() == [0, 0, 0, 1, 1] and b.required[0] == 3  # two thermal to come
    with pytest.raises(AllocationRuleError, match="beyond its 'thermal' part is covered"):
        b.assign(1, 0)
    view = mrta_env.sim.views.board_view(env.world)
    assert view.sensor_left[0] == pytest.approx(1.0) and view.confidence_left[0] == 1.0
    # the thermal robots are the only ones left to complete it: without them it is stranded
    alive = np.array([True, True, True, False, True])
    assert b.short_of(alive)[0] and not b.short_of(np.ones(5, dtype=bool))[0]
    b.assign(3, 0)
    assert not b.record_inspection(3, 0, 2.0)
    b.assign(4, 0)
    assert b.record_inspection(4, 0, 3.0) and b.complete[0]


def test_the_offline_hungarian_plans_the_types_part_for_its_carriers():
    from policies.hungarian.schedule import plan_schedule

    xy = np.array([p[:2] for p in SOME_POSES])
    gain = np.array([[1.0], [1.0], [1.0], [0.5], [0.5]])
    carries = np.array([[False], [False], [False], [True], [True]])
    plan = plan_schedule(xy, np.zeros((1, 2)), np.array([3]), gain=gain,
                         confidence_left=np.array([2.0]), sensor_left=np.array([1.0]),
                         carries=carries)
    visitors = sorted(r for r, visits in enumerate(plan.visits) for _ in visits)
    assert len([r for r in visitors if r < 3]) == 1 and [r for r in visitors if r >= 3] == [3, 4]
    # without the part the cameras alone would do it
    blind = plan_schedule(xy, np.zeros((1, 2)), np.array([2]), gain=gain,
                          confidence_left=np.array([2.0]))
    assert all(r < 3 for r, visits in enumerate(blind.visits) for _ in visits)


@pytest.mark.parametrize("case", range(8))
def test_fuzz_partial_types_every_declaring_allocator_completes(case):
    rng = np.random.default_rng(case)
    types = ["camera", "thermal", "sonar"]
    m_robots = int(rng.integers(3, 7))
    kits = [[t for t in types if rng.random() < 0.5] or ["camera"] for _ in range(m_robots)]
    conf = {"camera": 1.0, "thermal": 0.5, "sonar": 0.25}
    tasks = []
    for _ in range(int(rng.integers(2, 6))):
        x, y = (float(v) for v in rng.uniform(-8, 8, 2))
        sensor = types[int(rng.integers(3))]
        carriers = [max(conf[t] for t in k if t == sensor) for k in kits if sensor in k]
        best = sum(max(conf[t] for t in k) if sensor not in k else conf[sensor] for k in kits)
        if not carriers:
            tasks.append(TaskSpec(x, y, 1, confidence=0.25))
            continue
        part = float(rng.uniform(0.1, 1.0)) * sum(carriers)
        total = part + float(rng.uniform(0.0, 1.0)) * (best - sum(carriers))
        tasks.append(TaskSpec(x, y, 1, sensor=sensor, confidence=max(total, part),
                              sensor_confidence=part))
    poses = [(-9.0 + 2.0 * i, -9.0, 0.0) for i in range(m_robots)]
    for name in SCRIPTED:
        alloc = policies.make_allocator(name)
        env = policies.make_env(alloc, num_robots=m_robots, tasks=tasks, motion="kinematic",
                                start_poses=poses, team={"sensors": kits}, max_time=3000.0)
        m = policies.rollout(env, alloc, seed=0)
        assert m["end_reason"] == "complete", (case, name, m["end_reason"])
        b = env.world.board
        assert (b.got_s[b.partial] >= b.need_s[b.partial] - 1e-9).all()
        assert (b.got >= b.need - 1e-9).all()


@pytest.mark.parametrize("kw, match", [
    ({"sensor_confidence": 0.5}, "task.sensor_confidence needs task.sensor"),
    ({"sensor": "thermal", "sensor_confidence": 2.5}, r"task\.sensor_confidence \(2\.5\) exceeds"),
    ({"sensor": "thermal", "sensor_confidence": 0.0}, "task.sensor_confidence"),
    ({"sensor": "thermal", "sensor_confidence": float("nan")}, "task.sensor_confidence"),
])
def test_bad_partial_type_fields_are_refused(kw, match):
    with pytest.raises(ConfigError, match=match):
        TaskSpec(0.0, 0.0, 2, **kw)


def test_a_part_the_carriers_cannot_reach_is_refused_at_construction():
    tasks = [TaskSpec(0.0, 0.0, 2, sensor="thermal", sensor_confidence=1.0)]
    with pytest.raises(ConfigError, match=r"needs 1 of its confidence from 'thermal' "
                                          r"\(task\.sensor_confidence\)"):
        mrta_env.parallel_env(num_robots=3, motion="kinematic", tasks=tasks,
                              team={"sensors": [["camera"], ["camera"], ["thermal"]]})


def test_the_optimum_of_a_type_for_part_is_never_beaten(tmp_path):
    from baselines.optimal import load_instance, solve

    path = tmp_path / "t.csv"
    tasks = [*SOME, TaskSpec(3.0, 3.0, 1)]
    write_task_file(path, tasks)
    inst = load_instance(path, 5, team={"sensors": SOME_TEAM}, hold="claim")
    assert inst.part.tolist() == [1.0, 0.0] and inst.carries[:, 0].tolist() == [False] * 3 + \
        [True] * 2
    res = solve(inst.task_xy, inst.inspections, inst.start_xy, inst.speed, hold="claim",
                speeds=inst.speeds, gain=inst.gain, need=inst.need, part=inst.part,
                carries=inst.carries)
    assert res.status == "optimal"
    for name in SCRIPTED:
        alloc = policies.make_allocator(name)
        env = policies.make_env(alloc, num_robots=5, task_file=str(path), motion="kinematic",
                                team={"sensors": SOME_TEAM})
        m = policies.rollout(env, alloc, seed=0)
        assert m["completion_time"] >= res.makespan - 1e-6, name
