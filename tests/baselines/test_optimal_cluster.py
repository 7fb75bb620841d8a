"""baselines.optimal.cluster: the relaxations R(S) restricted to a few tasks never cut the
claim optimum of the exhaustively enumerated instances, the bound they give stays below it,
``solve(..., clusters=...)`` keeps the optimum, and on a thesis world they prove what the
full model leaves open."""

from __future__ import annotations

import csv
import json
import math
from pathlib import Path

import pytest

from baselines.optimal import Instance, solve
from baselines.optimal.cluster import _infeasible_below, cluster_bound, subsets
from baselines.optimal.grid import GRID_COLUMNS, GridPoint, refine_grid, solve_grid

from .optimal_common import HAS_ORTOOLS
from .optimal_common import world as _world
from .test_optimal_hold import CASES, _case_optimum, _tiny

pytestmark = pytest.mark.skipif(not HAS_ORTOOLS, reason="ortools absent")

SCALE = 1000.0


@pytest.mark.parametrize("dwell", [0.0, 2.5])
@pytest.mark.parametrize("seed,m,n,kmax", CASES)
def test_no_relaxation_cuts_the_enumerated_optimum(dwell: float, seed: int, m: int, n: int,
                                                   kmax: int) -> None:
    xy, k, starts, speed = _tiny(seed, m, n, kmax)
    opt = _case_optimum(seed, m, n, kmax, dwell)
    inst = Instance.create(xy, k, starts, speed, dwell, hold="claim")
    limit = int(math.floor(opt * SCALE))  # the optimum's image fits under this
    for tasks in subsets(n, range(1, n + 1)):
        for pooled, shadows in ((True, True), (True, False), (False, True)):
            status = _infeasible_below(inst, tasks, opt, limit, 20.0, 60.0, SCALE, pooled,
                                       True, shadows=shadows)
            assert status != "INFEASIBLE", (tasks, pooled, shadows)
        res = cluster_bound(inst, tasks, opt, 0.0, work_limit=5.0, resolution_s=0.001)
        assert 0.0 <= res.bound <= opt + 1e-9, (tasks, res)
    # all tasks, robots kept apart: R is the full model up to rounding, so it is tight
    full = cluster_bound(inst, tuple(range(n)), opt, 0.0, work_limit=20.0, pooled=False,
                         resolution_s=0.001)
    assert full.status == "closed" and full.bound >= opt - (2 * n + 1) / SCALE - 1e-9


@pytest.mark.parametrize("seed,m,n,kmax", CASES)
def test_solve_with_clusters_keeps_the_enumerated_optimum(seed: int, m: int, n: int,
                                                          kmax: int) -> None:
    xy, k, starts, speed = _tiny(seed, m, n, kmax)
    opt = _case_optimum(seed, m, n, kmax, 0.0)
    tol = (2 * n + 1) / SCALE + 1e-9
    for work in (None, 1e-4):  # a tiny work limit leaves the gap to the cluster bounds
        res = solve(xy, k, starts, speed, hold="claim", solver="cpsat", time_limit_s=60,
                    work_limit=work, clusters=(1, 2))
        assert res.lower_bound <= opt + 1e-9 and res.makespan >= opt - 1e-9
        if res.status == "optimal":
            assert res.makespan <= opt + tol and res.makespan - res.lower_bound <= tol
    assert res.evaluate_schedule() == pytest.approx(res.makespan, abs=1e-9)


def test_clusters_are_for_the_claim_rule_with_cpsat() -> None:
    xy, k, starts, speed = _tiny(10, 2, 2, 2)
    with pytest.raises(ValueError, match="clusters"):
        solve(xy, k, starts, speed, clusters=(2,))
    with pytest.raises(ValueError, match="clusters"):
        solve(xy, k, starts, speed, hold="claim", solver="highs", clusters=(2,))
    with pytest.raises(ValueError, match="cluster bounds"):
        cluster_bound(Instance.create(xy, k, starts, speed), (0,), 10.0)


def _closes_only_with(inst: Instance, tasks: tuple[int, ...], known: float, proven_ms: int,
                      open_ms: int, **without: bool) -> None:
    """R(tasks) admits no makespan of ``proven_ms`` ms, admits ``open_ms`` ms (the known
    schedule's, rounded), and with the restriction of ``without`` turned off does not even
    rule out 69 s."""
    def status(limit: int, ranks: bool = True, shadows: bool = True) -> str:
        return _infeasible_below(inst, tasks, known, limit, 10.0, 60.0, SCALE, True, ranks,
                                 shadows=shadows)
    assert status(proven_ms) == "INFEASIBLE"
    assert status(open_ms) != "INFEASIBLE"
    assert status(69000, **without) != "INFEASIBLE"


def test_pair_of_tasks_proves_a_thesis_row_the_full_model_leaves_open() -> None:
    """15 robots x t06_w02 (claim rule): the full model's bound stays at the hold bound,
    59.49 s, at work limit 100 and linearization 2; R({3, 5}) proves 69.96 s against the
    schedule of 69.972 s (closing the gap), and only with the rank constraints on."""
    from baselines.optimal.grid import WORLDS_DIR, load_instance

    inst = load_instance(WORLDS_DIR / "t06_w02.csv", 15, hold="claim")
    known = 69.971889
    _closes_only_with(inst, (3, 5), known, 69960, 69972, ranks=False)
    res = cluster_bound(inst, (3, 5), known, 69.0, work_limit=10.0, top_only=True)
    assert res.status == "closed" and known - (2 * 6 + 1) / SCALE <= res.bound <= known


def test_shadow_holds_prove_a_row_that_ranks_alone_leave_open() -> None:
    """20 robots x t06_w07: R({0, 1}) proves 69.961 s against the schedule of 69.974 s with
    the shadow holds at the outside tasks, not even 69 s without them."""
    from baselines.optimal.grid import WORLDS_DIR, load_instance

    inst = load_instance(WORLDS_DIR / "t06_w07.csv", 20, hold="claim")
    known = 69.974186
    _closes_only_with(inst, (0, 1), known, 69961, 69974, shadows=False)


def test_refine_with_clusters_records_them(tmp_path: Path) -> None:
    folder = tmp_path / "w"
    b = _world(folder, "t03_w00.csv", [(1.0, 0.0, 2), (-2.0, 1.0, 1), (0.0, 3.0, 2)])
    out = tmp_path / "g.csv"
    rows = solve_grid(out, time_limit_s=5, points=[GridPoint(2, 3, 0, b)], hold="claim")
    table = [dict(r) for r in rows]
    true_makespan = float(table[0]["makespan_s"])
    table[0].update(status="feasible", lower_bound_s=1.0, stopped_by="work_limit")
    with out.open("w", newline="") as fh:
        writer = csv.DictWriter(fh, fieldnames=GRID_COLUMNS)
        writer.writeheader()
        writer.writerows(table)
    refined = refine_grid(out, time_limit_s=30, work_limit=1e-4, worlds_dir=folder,
                          clusters=(1, 2))
    assert float(refined[0]["makespan_s"]) == pytest.approx(true_makespan, abs=1e-6)
    assert 1.0 <= float(refined[0]["lower_bound_s"]) <= true_makespan
    meta = json.loads(out.with_suffix(".json").read_text())
    assert meta["refinements"][-1]["clusters"] == [1, 2]


@pytest.mark.parametrize("seed,m,n,kmax", CASES[:4])
def test_a_known_makespan_starts_the_cluster_search_lower_and_keeps_the_bound_valid(
        seed: int, m: int, n: int, kmax: int) -> None:
    """``known_makespan`` (an earlier solve's schedule): the bound stays below the enumerated
    optimum, and the status is optimal only where this solve's own makespan is proven."""
    xy, k, starts, speed = _tiny(seed, m, n, kmax)
    opt = _case_optimum(seed, m, n, kmax, 0.0)
    tol = (2 * n + 1) / SCALE + 1e-9
    res = solve(xy, k, starts, speed, hold="claim", solver="cpsat", time_limit_s=60,
                work_limit=1e-4, clusters=(1, 2), known_makespan=opt)
    assert res.lower_bound <= opt + 1e-9 and res.makespan >= opt - 1e-9
    assert (res.status == "optimal") == (res.makespan - res.lower_bound <= tol)


def test_a_known_makespan_must_be_positive() -> None:
    xy, k, starts, speed = _tiny(10, 2, 2, 2)
    for bad in (0.0, -1.0, math.nan):
        with pytest.raises(ValueError, match="known_makespan must be a makespan > 0 s"):
            solve(xy, k, starts, speed, hold="claim", solver="cpsat", clusters=(2,),
                  known_makespan=bad)
