"""Synthetic run rows shaped like the thesis's results, for the claims, report and figures."""

from __future__ import annotations

from baselines.grid import ROBOTS, TASKS

METHODS = ("greedy", "auction", "spatial_queue", "hungarian")
DISTANCE = {"auction": 50.0, "spatial_queue": 53.0, "hungarian": 53.0, "greedy": 65.0}
SIM = {"hungarian": 100.0, "greedy": 147.0, "auction": 125.0, "spatial_queue": 127.0}
IMPROVE = {(5, 12): 0.23, (5, 18): 0.31, (10, 18): 0.14, (5, 24): 0.37, (10, 24): 0.38,
           (15, 24): 0.26}


def thesis_like_ct(a: str, m: int, n: int) -> float:
    """A completion time (s) for which every claim of 4.4 holds."""
    base = 100.0 * (1 + (n - 6) / 36) * (1.0 if m == 5 else 0.65)
    if (m, n) == (5, 24):
        return {"greedy": 300.0, "hungarian": 150.0}.get(a, 170.0)
    if a == "greedy" and (m, n) in IMPROVE:
        return base / (1 - IMPROVE[(m, n)])
    return base


def rows(ct=thesis_like_ct, robots=ROBOTS, tasks=TASKS, methods=METHODS, worlds=2,
         spread=1.0) -> list[dict]:
    """Run rows: per world ``ct`` plus or minus ``spread`` s, constant distances and sim
    times per method."""
    out = []
    for a in methods:
        for m in robots:
            for n in tasks:
                for w in range(worlds):
                    sign = 1 if w % 2 else -1
                    out.append({
                        "key": f"{a}-{m}-{n}-{w}", "allocator": a, "robots": m, "tasks": n,
                        "world": w, "completion_time": ct(a, m, n) + sign * spread,
                        "mean_distance": DISTANCE.get(a, 50.0), "total_distance": 1.0,
                        "mean_idle_time": 10.0, "messages_sent": 1000,
                        "mean_sim_time": SIM.get(a, 110.0), "collisions": 0,
                        "truncated": False, "all_tasks_complete": True, "error": ""})
    return out
