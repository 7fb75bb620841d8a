"""The optimum of a heterogeneous team (issue 34): per-robot speeds and sensor terms
(eligibility, confidence totals), against brute force on small hand cases."""

from __future__ import annotations

import argparse
import itertools
import json

import numpy as np
import pytest

from baselines.cli_optimal import add_optimal
from baselines.optimal import ScheduleError, evaluate_schedule, load_instance, solve
from baselines.optimal.instance import Instance


def _orders(n: int):
    """Every ordered sequence of distinct tasks out of n (the empty one too)."""
    for k in range(n + 1):
        yield from itertools.permutations(range(n), k)


def brute_force(task_xy, start_xy, speeds, gain, need, part=None, carries=None) -> float:
    """The optimal makespan under hold='inspection' with dwell 0 (robots do not interact:
    each robot's finish is its path time), by trying every robot's every task order."""
    task_xy, start_xy = np.asarray(task_xy, float), np.asarray(start_xy, float)
    m, n = len(start_xy), len(task_xy)
    best = np.inf
    for seqs in itertools.product(list(_orders(n)), repeat=m):
        got, by_type = np.zeros(n), np.zeros(n)
        ok = True
        finish = 0.0
        for i, seq in enumerate(seqs):
            t, at = 0.0, start_xy[i]
            for j in seq:
                if gain[i][j] <= 0:
                    ok = False
                    break
                t += float(np.hypot(*(task_xy[j] - at))) / speeds[i]
                at = task_xy[j]
                got[j] += gain[i][j]
                if carries is not None and carries[i][j]:
                    by_type[j] += gain[i][j]
            finish = max(finish, t)
        if part is not None and (by_type < np.asarray(part) - 1e-9).any():
            continue
        if ok and (got >= np.asarray(need) - 1e-9).all():
            best = min(best, finish)
    return best


CASES = [
    # two tasks, one needs a sensor only robot 1 has; robot 0 is fast
    ([(2.0, 0.0), (-3.0, 1.0)], [(0.0, 0.0), (1.0, 2.0)], [1.0, 0.25],
     [[1.0, 0.0], [1.0, 1.0]], [1.0, 1.0]),
    # one task that two weak robots or one strong can complete
    ([(4.0, 0.0)], [(0.0, 0.0), (5.0, 0.0), (4.0, 3.0)], [0.2, 0.5, 0.5],
     [[1.0], [0.5], [0.5]], [1.0]),
    # three tasks, mixed needs and speeds
    ([(1.0, 1.0), (-2.0, 0.0), (0.0, -3.0)], [(0.0, 0.0), (3.0, 3.0), (-3.0, -3.0)],
     [0.5, 0.3, 0.4], [[1.0, 0.5, 0.0], [0.5, 0.5, 1.0], [0.0, 1.0, 0.5]], [1.5, 1.0, 1.0]),
]


@pytest.mark.parametrize("task_xy, start_xy, speeds, gain, need", CASES)
def test_the_optimum_matches_brute_force(task_xy, start_xy, speeds, gain, need):
    res = solve(task_xy, [1] * len(task_xy), start_xy, 0.5, speeds=speeds, gain=gain,
                need=need, solver="auto")
    assert res.status == "optimal" and res.solver in ("highs", "heuristic")
    assert res.makespan == pytest.approx(brute_force(task_xy, start_xy, speeds, gain, need),
                                         abs=1e-5)
    assert res.lower_bound <= res.makespan + 1e-9
    assert res.evaluate_schedule() == pytest.approx(res.makespan)


# a sensor type for part of a task: robots 0 and 1 (cameras, fast, near) could complete task 0
# alone, but 0.5 of it must come from robot 2's thermal (slow, far)
PART = ([(2.0, 0.0), (-2.0, 1.0)], [(0.0, 0.0), (1.0, 1.0), (6.0, 0.0)], [0.5, 0.5, 0.2],
        [[1.0, 1.0], [1.0, 1.0], [0.5, 0.0]], [1.5, 1.0], [0.5, 0.0],
        [[False, False], [False, False], [True, False]])


def test_the_optimum_takes_a_sensor_type_for_part_of_a_task():
    task_xy, start_xy, speeds, gain, need, part, carries = PART
    res = solve(task_xy, [1, 1], start_xy, 0.5, speeds=speeds, gain=gain, need=need,
                part=part, carries=carries)
    best = brute_force(task_xy, start_xy, speeds, gain, need, part, carries)
    assert res.status == "optimal" and res.makespan == pytest.approx(best, abs=1e-5)
    assert any(j == 0 for j, _ in res.schedule[2])  # the thermal robot goes
    # without the part the cameras alone do it, sooner
    blind = solve(task_xy, [1, 1], start_xy, 0.5, speeds=speeds, gain=gain, need=need)
    assert blind.makespan < res.makespan - 1.0
    assert res.evaluate_schedule() == pytest.approx(res.makespan)
    inst = Instance.create(task_xy, [1, 1], start_xy, 0.5, speeds=speeds, gain=gain,
                           need=need, part=part, carries=carries)
    with pytest.raises(ScheduleError, match="0.5 of it from its sensor type's carriers"):
        evaluate_schedule(inst, (((0, 4.0),), ((1, 6.0),), ()))
    with pytest.raises(ValueError, match=r"part\[0\] = 0.5 cannot be reached"):
        Instance.create(task_xy, [1, 1], start_xy, 0.5, gain=gain, need=need, part=part,
                        carries=[[False, False]] * 3)


def test_speeds_alone_time_each_robot_at_its_speed():
    # robot 0 at 0.5 m/s is 4 m away (8 s), robot 1 at 0.1 m/s 2 m away (20 s)
    res = solve([(0.0, 0.0)], [1], [(-4.0, 0.0), (2.0, 0.0)], 0.5, speeds=[0.5, 0.1])
    assert res.makespan == pytest.approx(8.0) and res.schedule[0] == ((0, 8.0),)


def test_the_claim_rule_with_a_heterogeneous_team_is_feasible_and_no_lower():
    task_xy, start_xy, speeds, gain, need = CASES[2]
    free = solve(task_xy, [1, 1, 1], start_xy, 0.5, speeds=speeds, gain=gain, need=need)
    held = solve(task_xy, [1, 1, 1], start_xy, 0.5, speeds=speeds, gain=gain, need=need,
                 hold="claim", dwell=1.0)
    assert held.status == "optimal" and held.makespan >= free.makespan - 1e-6
    assert held.evaluate_schedule() == pytest.approx(held.makespan)


def test_a_schedule_with_an_ineligible_visit_or_too_little_confidence_is_refused():
    inst = Instance.create([(1.0, 0.0)], [1], [(0.0, 0.0), (0.0, 1.0)], 0.5,
                           gain=[[0.0], [0.5]], need=[0.5])
    with pytest.raises(ScheduleError, match="may not inspect"):
        evaluate_schedule(inst, (((0, 2.0),), ()))
    inst = Instance.create([(1.0, 0.0)], [1], [(0.0, 0.0), (0.0, 1.0)], 0.5,
                           gain=[[0.5], [0.5]], need=[1.0])
    with pytest.raises(ScheduleError, match="confidence of 0.5, needs 1"):
        evaluate_schedule(inst, (((0, 2.0),), ()))


@pytest.mark.parametrize("kw, match", [
    ({"speeds": [0.5, -1.0]}, r"speeds\[1\]"), ({"speeds": [0.5]}, "one speed per robot"),
    ({"gain": [[0.5], [0.2]], "need": [1.0]}, "no team can reach"),
    ({"gain": [[1.5], [0.2]]}, "gain must be"), ({"need": [1.0]}, "need .* needs gain"),
    ({"gain": [[1.0], [1.0]], "solver": "cpsat"}, "solver 'cpsat' .* heterogeneous"),
])
def test_bad_heterogeneous_input_is_refused_by_name(kw, match):
    with pytest.raises(ValueError, match=match):
        solve([(1.0, 0.0)], [1], [(0.0, 0.0), (0.0, 1.0)], 0.5, **kw)


def _cli(argv: list[str]) -> int:
    parser = argparse.ArgumentParser(prog="mrta")
    add_optimal(parser.add_subparsers(dest="command"))
    args = parser.parse_args(argv)
    return args.handler(args)


def test_mrta_optimal_reads_the_team_and_the_sensor_columns(tmp_path, capsys):
    path = tmp_path / "het.csv"
    path.write_text("x,y,inspections,sensor,confidence\n2,1,1,thermal,1\n-3,2,2,,\n"
                    "0,-4,1,,1.5\n")
    team = {"speeds": [0.5, 0.3, 0.4], "sensors": [["camera"], ["thermal"],
                                                    ["thermal", "camera"]]}
    assert _cli(["optimal", "--task-file", str(path), "--robots", "3", "--team",
                 json.dumps(team), "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    inst = load_instance(path, 3, team=team)
    assert inst.need.tolist() == [1.0, 2.0, 1.5] and inst.gain[0, 0] == 0.0
    assert evaluate_schedule(inst, [[tuple(v) for v in r] for r in out["schedule"]]) \
        == pytest.approx(out["makespan_s"])
    assert out["status"] == "optimal"
    team["sensors"] = [["camera"], ["thermal"], ["camera"]]  # one thermal robot: 0.5 < 1
    assert _cli(["optimal", "--task-file", str(path), "--robots", "3", "--team",
                 json.dumps(team)]) == 2
    assert "required confidence that no team can reach" in capsys.readouterr().err
