"""Planning states and worlds for the look-ahead tests: a small one by hand on a line, random
ones with robots busy, idle and out of play, random task lists for whole episodes, and an
episode run by hand with every decision checked."""

from __future__ import annotations

import math

import numpy as np

import policies
from mrta_env.sim.placement import sample_tasks
from policies.lookahead.plan import PlanState
from policies.rollout import apply_decision, with_boards


def checked_episode(env, allocator, seed: int) -> tuple[dict, list]:
    """Run ``allocator``'s episode in ``env`` by hand from ``seed``, asserting at every
    decision that no two robots claim one task and that no action is masked; returns the
    metrics and every decision."""
    obs, infos = env.reset(seed=seed)
    allocator.reset(policies.TeamSpec.from_env(env), seed=seed)
    decisions = []
    while env.agents:
        infos = with_boards(env, infos)
        decision = allocator.decide(obs, infos)
        claimed = [a - 1 for a in decision.actions.values() if a > 0]
        assert len(claimed) == len(set(claimed)), "two robots claimed one task"
        for agent, action in decision.actions.items():
            assert obs[agent]["action_mask"][action] == 1, f"{agent} took masked {action}"
        decisions.append(decision)
        obs, _, _, _, infos = apply_decision(env, decision)
    return env.metrics(), decisions


def line_state(need: list[int] | None = None) -> PlanState:
    """Three robots at x = 0, 10, 20 m and four tasks at x = 1, 2, 11, 30 m on one line
    (speed 1 m/s, dwell 1 s); ``need`` inspections per task (default one each)."""
    xs = [1.0, 2.0, 11.0, 30.0]
    robots = [0.0, 10.0, 20.0]
    places = xs + robots
    dist = [[abs(p - x) for x in xs] for p in places]
    n = len(xs)
    return PlanState(now=0.0, speed=1.0, dwell=1.0, dist=dist, place=[n, n + 1, n + 2],
                     ready=[0.0, 0.0, 0.0], holding=[-1, -1, -1],
                     need=need if need is not None else [1] * n,
                     banned=[set(), set(), set()])


def random_state(rng: np.random.Generator, m: int, n: int, grid: bool = False,
                 dwell: float = 0.0) -> PlanState:
    """A planning state of ``m`` robots and ``n`` tasks in a 20 m square: a third of the
    robots hold a task (some on their way), one robot in ten is out of play, robots have
    inspected some tasks; with ``grid`` every position is on a 1 m grid (many equal
    distances and simultaneous events, to test the ties)."""
    if grid:
        task_xy = rng.integers(-10, 11, (n, 2)).astype(float)
        robot_xy = rng.integers(-10, 11, (m, 2)).astype(float)
    else:
        task_xy = rng.uniform(-10, 10, (n, 2))
        robot_xy = rng.uniform(-10, 10, (m, 2))
    places = np.concatenate([task_xy, robot_xy])
    dist = np.hypot(places[:, None, 0] - task_xy[None, :, 0],
                    places[:, None, 1] - task_xy[None, :, 1]).tolist()
    speed = 0.5
    holding, ready, place, banned = [], [], [], []
    held: set[int] = set()
    for r in range(m):
        inspected = set(rng.choice(n, size=int(rng.integers(0, 3)), replace=False).tolist())
        if rng.random() < 0.1:
            holding.append(-1)
            ready.append(math.inf)
            place.append(n + r)
            banned.append(set(range(n)))
            continue
        j = int(rng.integers(n))
        if rng.random() < 0.33 and j not in held and j not in inspected:
            held.add(j)
            holding.append(j)
            ready.append(float(dist[n + r][j]) / speed + dwell if rng.random() < 0.7
                         else dwell)
            place.append(j)
            banned.append(inspected | {j})
        else:
            holding.append(-1)
            ready.append(0.0)
            place.append(n + r)
            banned.append(inspected)
    able = [sum(1 for r in range(m) if ready[r] < math.inf and j not in banned[r])
            for j in range(n)]
    need = [min(int(rng.integers(0, 5)), able[j]) for j in range(n)]
    return PlanState(now=0.0, speed=speed, dwell=dwell, dist=dist, place=place, ready=ready,
                     holding=holding, need=need, banned=banned, task_xy=task_xy,
                     robot_xy=robot_xy)


def random_tasks(n: int, arena: float, seed: int) -> list[dict[str, float]]:
    """``n`` tasks at t = 0 placed by the thesis's rules in an ``arena`` m square (1 m
    apart), as the env's ``tasks=`` list."""
    rng = np.random.default_rng(seed)
    return [{"x": t.x, "y": t.y, "inspections": t.inspections}
            for t in sample_tasks(rng, n, (arena / 2, arena / 2), min_separation=1.0)]
