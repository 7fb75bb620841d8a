"""One inspection of a task at a time, and with a dwell time of 0 one per instant, in every
mode (issue 35): the world checks it where every inspection begins."""

from __future__ import annotations

import numpy as np
import pytest

import mrta_env
import policies
from policies import DistributedTeam, RobotAct, RobotProtocol, RobotView


class ClaimAt(RobotProtocol):
    """Claims ``task`` whenever it is free and may claim it, from ``after`` s on (no
    messages of its own)."""

    def __init__(self, index: int, m: int, rng: np.random.Generator, task: int,
                 after: float = 0.0) -> None:
        super().__init__(index, m, rng)
        self.task, self.after = task, after

    def act(self, view: RobotView) -> RobotAct:
        if view.free and view.mask[self.task] and view.time >= self.after:
            return RobotAct(claim=self.task)
        return RobotAct()


def _team(*plans: tuple[int, float]) -> DistributedTeam:
    """Robot i claims task ``plans[i][0]`` from ``plans[i][1]`` s on."""
    return DistributedTeam(lambda i, team, rng: ClaimAt(i, len(team.agents), rng, *plans[i]),
                           name="claim_at")


def _symmetric_env(**kw):
    # robots 0 and 1 stand 2 m either side of task 0, which needs both: they arrive at 5 s,
    # the same instant; robot 2 stands on task 1
    return mrta_env.parallel_env(
        num_robots=3, motion="kinematic", coordination="distributed", observation="none",
        tasks=[{"x": 0.0, "y": 0.0, "inspections": 2}, {"x": 0.0, "y": 3.0, "inspections": 1}],
        start_poses=[(-2.0, 0.0, 0.0), (2.0, 0.0, np.pi), (0.0, 3.0, 0.0)], **kw)


def test_a_refused_robot_standing_at_the_task_does_not_inspect_in_the_same_instant():
    # at 5 s robot 0 inspects task 0 and robot 1 is refused there; robot 2 claims task 1
    # at that instant (it stands on it: it inspects in the same instant), so robot 0's
    # task-performed signal reaches robot 1 in the same instant too: task 0 is open in its
    # belief and it claimed it again, at the task already, and inspected it in the same
    # instant as robot 0 (the rule "one inspection per instant" was kept per event)
    env = _symmetric_env()
    m = policies.rollout(env, _team((0, 0.0), (0, 0.0), (1, 5.0)), seed=0, max_steps=2_000)
    times = sorted(t for t, _, task in env.inspections if task == 0)
    assert m["all_tasks_complete"] and len(times) == 2 and times[0] == 5.0
    assert times[1] > times[0]
    assert m["refusals"] >= 1


def test_a_coordination_that_forgets_the_rule_is_an_invariant_error(monkeypatch):
    # the distributed mode's refusal lets everyone in: the world itself must refuse to
    # begin a second inspection of the task at that instant, and say so
    from mrta_env.sim.coordination import DistributedCoordination
    from mrta_env.sim.guards import InvariantError

    monkeypatch.setattr(DistributedCoordination, "refusal", lambda *args: "")
    env = _symmetric_env()
    with pytest.raises(InvariantError, match=r"robot 1 cannot begin inspecting task 0 .*"
                                             r"robot 0 began inspecting it at this instant"):
        policies.rollout(env, _team((0, 0.0), (0, 0.0), (1, 5.0)), seed=0, max_steps=2_000)


@pytest.mark.parametrize("dwell", [0.0, 1.0])
def test_the_ideal_mode_keeps_one_inspection_of_a_task_per_instant(dwell):
    # two tasks at one point: robot 1 inspects task 1 there, waits, and claims task 0 the
    # instant robot 0 inspects it (a leg of length 0): with a dwell of 0 both inspections
    # of task 0 fell in one instant
    env = mrta_env.parallel_env(
        num_robots=2, motion="kinematic", observation="none", auto_retire=False,
        tasks=[{"x": 0.0, "y": 0.0, "inspections": 2}, {"x": 0.0, "y": 0.0, "inspections": 1}],
        start_poses=[(-2.0, 0.0, 0.0), (0.0, 1.0, 0.0)], inspection={"dwell_time": dwell})
    env.reset(seed=0)
    env.step({"corobot_0": 1, "corobot_1": 2})
    while env.agents and not env.world.board.complete[0]:
        free = [a for a in env.agents if env.world.may_claim(env.agent_index[a], 0)]
        env.step({a: 1 for a in free[:1]})
    ends = sorted(t for t, _, task in env.inspections if task == 0)
    assert len(ends) == 2
    assert ends[1] - dwell >= ends[0] and ends[1] > ends[0]  # one after the other
    spans = sorted((b, e) for b, e, _, task in env.world.inspection_spans if task == 0)
    assert [e for _, e in spans] == ends and spans[1][0] >= spans[0][1]
