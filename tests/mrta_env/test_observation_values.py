"""The flat observation, checked number by number against a plain per-robot computation from
the world's state (the builder computes whole blocks at once; this computes one robot, one
slot at a time, from the layout documented in the env's docstring)."""

from __future__ import annotations

import numpy as np
import pytest

import mrta_env
from baselines.bench.env import nearest_claims
from mrta_env.sim.records import Status


def expected_row(env, i: int) -> np.ndarray:
    """Robot ``i``'s observation, computed slot by slot in float64, clipped, as float32."""
    w, lay = env.world, env.observation_layout
    b, gps = w.board, w.gps
    row = [gps[i, 0], gps[i, 1], np.cos(gps[i, 2]), np.sin(gps[i, 2]), w.speed[i], w.omega[i]]
    row += list(w.ir_readings[i]) + list(w.bumpers[i].astype(float))
    row += [float(w.status[i] == s) for s in (Status.FREE, Status.ASSIGNED, Status.INSPECTING)]
    held = int(w.task[i])
    row += [b.xy[held, 0] - gps[i, 0], b.xy[held, 1] - gps[i, 1]] if held >= 0 else [0.0, 0.0]
    row.append(w.time)
    claimable = w.claimable()
    if not w.coordination.distributed:
        holders, on_board, left = b.assigned, b.active, b.remaining
    else:  # the robot's own belief
        beliefs = w.coordination.beliefs
        holders = beliefs.live_holders(w.time)[i]
        on_board = beliefs.known[i] & (beliefs.left[i] > 0)
        left = np.where(beliefs.known[i], beliefs.left[i], 0)
    for j in range(lay["n_task_slots"]):
        dx, dy = (b.xy[j] - gps[i, :2]) if on_board[j] else (0.0, 0.0)
        mine = held == j if w.coordination.distributed else holders[j] == i
        row += [dx, dy, np.hypot(dx, dy), left[j], float(on_board[j]), float(claimable[i, j]),
                float(mine), float(holders[j] >= 0 and not mine), float(b.inspected[i, j])]
    if lay["mate_offset"] < lay["size"]:
        for r in (r for r in range(w.m) if r != i):
            sent = w.radio.known_time[i, r]
            if np.isfinite(sent):
                pose = w.radio.known_pose[i, r]
                row += [pose[0] - gps[i, 0], pose[1] - gps[i, 1], w.time - sent, 1.0]
            else:
                row += [0.0, 0.0, 0.0, 0.0]
    space = env.observation_space(env.possible_agents[i])["observation"]
    return np.clip(np.array(row), space.low, space.high).astype(np.float32)


@pytest.mark.parametrize("extra", [
    {"motion": "kinematic"},
    {"motion": "physics", "max_time": 30.0},
    {"motion": "kinematic", "coordination": "distributed"},
    {"motion": "kinematic", "coordination": "distributed",  # teammates out of range
     "radio": {"range": 4.0, "loss": 0.3}},
    {"motion": "kinematic", "sensors": {"gps_noise": 0.5}},
    {"motion": "kinematic", "observation": "own"},
], ids=["kinematic", "physics", "distributed", "short-range", "gps-noise", "own"])
def test_every_number_of_the_observation_matches_the_layout(world_file, extra):
    env = mrta_env.parallel_env(num_robots=5, task_file=world_file, **extra)
    obs, infos = env.reset(seed=1)
    checked = 0
    for _ in range(12):
        for a in env.agents:
            i = env.agent_index[a]
            if env.world.alive[i]:
                np.testing.assert_array_equal(obs[a]["observation"], expected_row(env, i),
                                              err_msg=f"{a} at t = {env.world.time:.2f} s")
                checked += 1
        if not env.agents:
            break
        obs, _, _, _, infos = env.step(nearest_claims(obs, infos))
        if not env.agents:
            break
    assert checked >= 20
