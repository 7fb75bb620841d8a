"""The distributed online Hungarian against issue 35: robots refused at a task a teammate
is inspecting must not claim it again and again at one instant."""

from __future__ import annotations

from baselines.bench.fuzz import Case, run_case


def test_robots_refused_at_an_occupied_task_do_not_claim_it_again_at_one_instant():
    # the fuzzer's case (dwell 5 s, latency 1 s, loss 0.9): robots 1 and 5 stand at task 0,
    # which robot 0 inspects; robot 0 is silent in their beliefs past the heartbeat timeout,
    # so each refusal's "robot 0 holds it" was released at once and the two claimed and
    # were refused in turn, for ever, at t = 35.9 s (thousands of steps, then a hang)
    case = Case(allocator="hungarian_online", robots=6, tasks=(
        (3.23, 1.23, 3, 12.2), (3.36, 0.73, 2, 39.6), (3.07, -0.39, 3, 7.9),
        (-2.54, -0.14, 1, 0.0), (2.6, 1.61, 3, 0.0), (-1.78, 2.97, 1, 0.0),
        (1.3, 1.87, 3, 0.0)), loss=0.9, latency=1.0, dwell=5.0, seed=56871)
    out = run_case(case, twice=False, wall_s=20)
    assert out.problems == [] and out.steps < 2_000
