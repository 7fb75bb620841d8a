"""Episode and per-robot metrics (thesis 4.4), computed from the world's per-robot
accounts and its logs.

All values are plain Python numbers so that the result serialises to JSON as is.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from ..sim.core import World

JOULES_PER_WH = 3600.0


def robot_metrics(world: World, names: list[str]) -> list[dict[str, Any]]:
    """One dict per robot: times (s), distance (m), energy (J), battery left (fraction),
    radio counts, inspections and collisions; ``start``, its start pose ``[x, y, heading]``
    (m, rad), and ``visits``, its inspections in order as ``[task id, time s]`` pairs."""
    r = world.radio.counts
    led = world.accounts
    failed = {robot: t for t, robot, _ in world.failures}
    capacity = world.cfg.robot.battery_capacity * JOULES_PER_WH
    visits: list[list[list[float | int]]] = [[] for _ in names]
    for t, robot, task in world.inspections:
        visits[robot].append([int(task), float(t)])
    wasted = world.wasted_travel
    out = []
    for i, name in enumerate(names):
        coll = {k: int(v[i]) for k, v in led.collisions.items()}
        out.append({
            "agent": name,
            "sim_time": float(led.sim_time[i]),
            "idle_time": float(led.idle_time[i]),
            "distance": float(led.distance[i]),
            "energy": float(led.energy[i]),
            "battery_left": float(max(0.0, 1.0 - led.energy[i] / capacity)),
            "messages_sent": int(r.sent_messages[i]),
            "messages_received": int(r.received_messages[i]),
            "bytes_sent": int(r.sent_bytes[i]),
            "bytes_received": int(r.received_bytes[i]),
            "inspections": int(led.inspections[i]),
            "messages_lost": int(r.lost[i]),
            "conflicts": int(world.conflicts[i]),
            "refusals": int(world.refusals[i]),
            "wasted_travel": float(wasted[i]),
            "rebids": int(world.rebids[i]),
            "given_up": int(world.given_up[i]),
            "failed_at": failed.get(i),
            "collisions": int(sum(coll.values())),
            **{f"collisions_{k}": v for k, v in coll.items()},
            "start": [float(v) for v in world.scenario.start_poses[i]],
            "visits": visits[i],
        })
    return out


def task_metrics(world: World) -> list[dict[str, Any]]:
    """One dict per task that arrived: its id, position ``x``, ``y`` (m), required
    inspections, arrival time (s), completion time (s, None while incomplete), priority,
    absolute deadline (s, None: none) and expiry time (s, None unless it expired). With
    sensor types (the ``"sensors"`` feature) also ``sensor`` (the type it requires, None:
    any), ``confidence`` (the total that completes it), ``confidence_got`` (its inspections'
    sum) and ``inspections_done``; ``inspections`` is then the board's revised count (see
    :class:`~mrta_env.sim.tasks.TaskBoard`). With discovery, ``discovered_at`` (s; the task
    arrived on the board then) and ``discovered_by`` (the robot's index)."""
    b = world.board
    rows = [{"task": int(j), "x": float(b.xy[j, 0]), "y": float(b.xy[j, 1]),
             "inspections": int(b.required[j]),
             "arrival_time": float(b.arrival_time[j]),
             "completion_time": float(b.completion_time[j]) if b.complete[j] else None,
             "priority": float(b.priority[j]),
             "deadline": float(b.deadline[j]) if np.isfinite(b.deadline[j]) else None,
             "expired_at": float(b.expiry_time[j]) if b.expired[j] else None}
            for j in np.flatnonzero(b.arrived)]
    if b.gain is not None:
        names = world.board.sensor_names
        for row in rows:
            j = row["task"]
            row.update(sensor=names[b.sensor[j]] if b.sensor[j] >= 0 else None,
                       confidence=float(b.need[j]), confidence_got=float(b.got[j]),
                       inspections_done=int(b.done[j]))
            if b.partial[j]:
                row.update(sensor_confidence=float(b.need_s[j]),
                           sensor_confidence_got=float(b.got_s[j]))
    d = world.discovery
    if d is not None:
        for row in rows:
            j = row["task"]
            row["discovered_at"] = float(d.discovered_at[j])
            row["discovered_by"] = int(d.discovered_by[j])
    return rows


def discovery_metrics(world: World) -> dict[str, Any]:
    """With discovery (empty without): ``tasks_hidden`` (arrived, never discovered),
    ``mean_time_to_discover`` and ``max_time_to_discover`` (s from a task's arrival to its
    discovery, over the discovered tasks; None: none), ``coverage`` (the fraction of the
    coverage grid's cells visited at least once), ``coverage_series`` (``[t s, fraction]``
    every ``discovery.coverage_period`` s and at the end) and ``sweeps`` (coverage sweeps
    begun)."""
    d = world.discovery
    if d is None:
        return {}
    found = np.isfinite(d.discovered_at)
    waits = d.discovered_at[found] - d.arrived_at[found]
    return {"tasks_hidden": d.n_hidden,
            "mean_time_to_discover": float(waits.mean()) if len(waits) else None,
            "max_time_to_discover": float(waits.max()) if len(waits) else None,
            "coverage": d.coverage(),
            "coverage_series": [[t, c] for t, c in d.coverage_series(float(world.time))],
            "sweeps": d.sweeps}


def objective_metrics(world: World) -> dict[str, Any]:
    """The measures of the objectives (s, priority-weighted): ``weighted_completion_time``
    (the sum over completed tasks of priority x completion time, s), ``tasks_missed`` (tasks
    not completed by their deadline: expired, completed late, or left without completion
    past it), ``missed_weighted`` (their priorities summed), ``weighted_lateness`` (over the
    tasks that did not expire, the sum of priority x max(0, completion time or, if not
    completed, the episode's time - deadline), s: the measure of ``deadlines.expired=
    "penalty"``) and
    ``objective_value``: the selected objective's measure (the makespan is
    ``completion_time``)."""
    b, now = world.board, world.time
    arrived = b.arrived
    done = arrived & b.complete
    finish = np.where(done, b.completion_time, now)
    late = arrived & np.isfinite(b.deadline) & (b.expired | (finish > b.deadline + 1e-9))
    lateness = np.where(late & ~b.expired, np.maximum(finish - b.deadline, 0.0), 0.0)
    wct = float(np.dot(b.priority[done], b.completion_time[done]))
    missed = float(b.priority[late].sum())
    out = {"weighted_completion_time": wct, "tasks_missed": int(np.count_nonzero(late)),
           "tasks_expired": int(np.count_nonzero(b.expired)), "missed_weighted": missed,
           "weighted_lateness": float(np.dot(b.priority, np.where(arrived, lateness, 0.0)))}
    objective = world.cfg.objective
    out["objective"] = objective
    out["objective_value"] = (float(np.max(world.accounts.sim_time)) if objective == "makespan"
                              else wct if objective == "weighted_completion" else missed)
    return out


def episode_metrics(world: World, names: list[str]) -> dict[str, Any]:
    """Completion time (the largest robot simulation time, s) and team totals, plus the
    per-robot list under ``"robots"`` and the per-task list under ``"tasks"``.

    ``truncated`` is the env's truncation: the clock reached ``max_time`` before the episode
    finished (work left on the board, or tasks still to arrive). ``all_tasks_complete``:
    the episode finished with every task arrived and complete. ``end_reason``: how it ended
    (:meth:`~mrta_env.sim.core.World.end_reason`): ``"complete"``, ``"stranded"`` (over
    with tasks left that the robots in play can never do, or no robot left in play),
    ``"truncated"``, ``"undiscovered"`` (discovery: tasks that exploring never found) or,
    mid-episode, ``"running"``; ``stranded_by`` says why tasks were
    left (``["failures"]``, ``["retirements"]`` or both; empty unless stranded).
    ``arrivals_deferred``: Poisson arrivals that waited for room on a full board. The
    objectives' measures: :func:`objective_metrics`."""
    robots = robot_metrics(world, names)
    board = world.board
    reason = world.end_reason()

    def total(key: str) -> float:
        return float(sum(rm[key] for rm in robots))

    m = len(robots)
    return {
        "completion_time": float(np.max(world.accounts.sim_time)) if m else 0.0,
        "all_tasks_complete": reason == "complete",
        "truncated": reason == "truncated",
        "end_reason": reason,
        "stranded_by": list(world.stranded_by()),
        "arrivals_deferred": int(getattr(world.arrivals, "deferred", 0)),
        "time": float(world.time),
        "tasks_arrived": int(board.arrived.sum()),
        "tasks_completed": int(board.complete.sum()),
        "tasks_stranded": int(world.stranded.sum()),
        "inspections": len(world.inspections),
        "mean_sim_time": total("sim_time") / m,
        "total_distance": total("distance"),
        "mean_distance": total("distance") / m,
        "total_idle_time": total("idle_time"),
        "mean_idle_time": total("idle_time") / m,
        "total_energy": total("energy"),
        "messages_sent": int(total("messages_sent")),
        "messages_received": int(total("messages_received")),
        "bytes_sent": int(total("bytes_sent")),
        "bytes_received": int(total("bytes_received")),
        "collisions": int(total("collisions")),
        "messages_lost": int(total("messages_lost")),
        "conflicts": int(total("conflicts")),
        "refusals": int(total("refusals")),
        "wasted_travel": total("wasted_travel"),
        "rebids": int(total("rebids")),
        "tasks_given_up": int(total("given_up")),
        "failure_events": [{"robot": names[r], "time": float(t), "reason": why}
                     for t, r, why in world.failures],
        "tasks_released": [{"task": int(j), "holder": names[h], "time": float(t)}
                           for t, j, h in world.releases],
        **objective_metrics(world),
        **discovery_metrics(world),
        "robots": robots,
        "tasks": task_metrics(world),
    }
