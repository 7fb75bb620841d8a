"""The MILP backend: ``scipy.optimize.milp`` (HiGHS), no extra dependency.

Variables per robot i: ``y[i,j]`` (i inspects j), ``u[i]`` (i leaves its start), arcs
``x0[i,j]`` (start -> j) and ``x[i,j,l]`` (j -> l), flows ``f0``/``f`` on those arcs, the
makespan ``T``; with dwell > 0 or ``hold="claim"`` also start times ``t[i,j]`` and order
bits ``z[j,i,r]``.
Subtours are cut by a single-commodity flow per robot (the start sends one unit per visit,
each visited task keeps one), which, unlike time-based (MTZ) cuts, stays exact when two tasks
coincide and dwell is 0. See :func:`solve_milp` for the constraint list.
"""

from __future__ import annotations

import math

import numpy as np
from scipy.optimize import Bounds, LinearConstraint, milp
from scipy.sparse import coo_matrix

from .instance import CONFIDENCE_SLACK, Instance, SolverOutput


class _Rows:
    """Sparse rows ``lb <= a . v <= ub`` built one at a time."""

    def __init__(self) -> None:
        self.r: list[int] = []
        self.c: list[int] = []
        self.v: list[float] = []
        self.lb: list[float] = []
        self.ub: list[float] = []

    def add(self, cols: list[int], vals: list[float], lb: float, ub: float) -> None:
        row = len(self.lb)
        self.r += [row] * len(cols)
        self.c += cols
        self.v += vals
        self.lb.append(lb)
        self.ub.append(ub)

    def constraint(self, size: int) -> LinearConstraint:
        a = coo_matrix((self.v, (self.r, self.c)), shape=(len(self.lb), size)).tocsr()
        return LinearConstraint(a, np.array(self.lb), np.array(self.ub))


class _Index:
    """Column numbers of the variables."""

    def __init__(self, m: int, n: int, timed: bool) -> None:
        self.m, self.n = m, n
        size = 0

        def block(*shape: int) -> np.ndarray:
            nonlocal size
            count = int(np.prod(shape))
            out = np.arange(size, size + count).reshape(shape)
            size += count
            return out

        self.y, self.x0, self.x = block(m, n), block(m, n), block(m, n, n)
        self.f0, self.f, self.u, self.T = block(m, n), block(m, n, n), block(m), block(1)[0]
        self.t = block(m, n) if timed else np.zeros((0, 0), dtype=int)
        self.z = block(n, m, m) if timed else np.zeros((0, 0, 0), dtype=int)
        self.size = size


def _routing_rows(rows: _Rows, ix: _Index, inst: Instance) -> None:
    """Degrees, flows (subtour elimination), makespan and the valid inequalities."""
    m, n, dwell = ix.m, ix.n, inst.dwell
    cs = inst.start_time
    for j in range(n):
        if inst.gain is None:
            rows.add(list(ix.y[:, j]), [1.0] * m, inst.inspections[j], inst.inspections[j])
        else:  # the visitors' confidences reach the task's need
            assert inst.need is not None
            rows.add(list(ix.y[:, j]), [float(g) for g in inst.gain[:, j]],
                     float(inst.need[j]) - CONFIDENCE_SLACK, np.inf)
            if inst.part is not None and inst.carries is not None and inst.part[j] > 0:
                # the type's part from the visitors that carry it
                rows.add(list(ix.y[:, j]), [float(g) if c else 0.0 for g, c in
                                            zip(inst.gain[:, j], inst.carries[:, j])],
                         float(inst.part[j]) - CONFIDENCE_SLACK, np.inf)
    for i in range(m):
        ct = inst.legs[i]
        rows.add(list(ix.x0[i]) + [ix.u[i]], [1.0] * n + [-1.0], 0, 0)
        rows.add(list(ix.f0[i]) + list(ix.y[i]), [1.0] * n + [-1.0] * n, 0, 0)
        cols = [ix.T] + list(ix.x0[i]) + list(ix.x[i].ravel()) + list(ix.y[i])
        vals = [1.0] + list(-cs[i]) + list(-ct.ravel()) + [-dwell] * n
        rows.add(cols, vals, 0, np.inf)  # T >= travel + dwell of robot i
        for j in range(n):
            others = [k for k in range(n) if k != j]
            rows.add([ix.x0[i, j]] + [ix.x[i, k, j] for k in others] + [ix.y[i, j]],
                     [1.0] * n + [-1.0], 0, 0)  # in-degree = y
            rows.add([ix.x[i, j, k] for k in others] + [ix.y[i, j]],
                     [1.0] * (n - 1) + [-1.0], -np.inf, 0)  # out-degree <= y
            rows.add([ix.f0[i, j]] + [ix.f[i, k, j] for k in others]
                     + [ix.f[i, j, k] for k in others] + [ix.y[i, j]],
                     [1.0] * n + [-1.0] * (n - 1) + [-1.0], 0, 0)  # task keeps one unit
            rows.add([ix.y[i, j], ix.u[i]], [1.0, -1.0], -np.inf, 0)
            rows.add([ix.T, ix.y[i, j]], [1.0, -(cs[i, j] + dwell)], 0, np.inf)
            rows.add([ix.f0[i, j], ix.x0[i, j]], [1.0, -n], -np.inf, 0)
            rows.add([ix.f0[i, j], ix.x0[i, j]], [1.0, -1.0], 0, np.inf)
            for k in others:
                rows.add([ix.f[i, j, k], ix.x[i, j, k]], [1.0, -(n - 1)], -np.inf, 0)
                rows.add([ix.f[i, j, k], ix.x[i, j, k]], [1.0, -1.0], 0, np.inf)
                if j < k:  # no 2-cycles
                    rows.add([ix.x[i, j, k], ix.x[i, k, j], ix.y[i, j]], [1.0, 1.0, -1.0],
                             -np.inf, 0)


def _into(ix: _Index, inst: Instance, i: int, j: int) -> tuple[list[int], list[float]]:
    """Columns and travel times (s) of robot i's arcs into task j: the incoming travel."""
    cols = [int(ix.x0[i, j])] + [int(ix.x[i, k, j]) for k in range(ix.n) if k != j]
    vals = [float(inst.start_time[i, j])] + [float(inst.legs[i, k, j])
                                             for k in range(ix.n) if k != j]
    return cols, vals


def _timing_rows(rows: _Rows, ix: _Index, inst: Instance, horizon: float) -> None:
    """Start times along each path and one inspection at a time per task (dwell > 0), or
    one holder at a time from claim (start - incoming travel) to end (``hold="claim"``)."""
    m, n, d = ix.m, ix.n, inst.dwell
    claim = inst.hold == "claim"
    longest = max(float(inst.legs.max(initial=0.0)), float(inst.start_time.max(initial=0.0)))
    big = horizon + d + longest
    for i in range(m):
        ct = inst.legs[i]
        for j in range(n):
            rows.add([ix.T, ix.t[i, j], ix.y[i, j]], [1.0, -1.0, -big], d - big, np.inf)
            for k in range(n):
                if k != j:  # t_ik >= t_ij + d + travel when i goes j -> k
                    rows.add([ix.t[i, k], ix.t[i, j], ix.x[i, j, k]], [1.0, -1.0, -big],
                             d + ct[j, k] - big, np.inf)
    for j in range(n):
        for i in range(m):
            for r in range(i + 1, m):  # z = 1: i before r at j
                both = [ix.y[i, j], ix.y[r, j]]
                if claim:  # claim of the later one >= end of the earlier one
                    in_i, w_i = _into(ix, inst, i, j)
                    in_r, w_r = _into(ix, inst, r, j)
                    rows.add([ix.t[r, j], ix.t[i, j], ix.z[j, i, r]] + both + in_r,
                             [1.0, -1.0, -big, -big, -big] + [-w for w in w_r],
                             d - 3 * big, np.inf)
                    rows.add([ix.t[i, j], ix.t[r, j], ix.z[j, i, r]] + both + in_i,
                             [1.0, -1.0, big, -big, -big] + [-w for w in w_i],
                             d - 2 * big, np.inf)
                    continue
                rows.add([ix.t[r, j], ix.t[i, j], ix.z[j, i, r]] + both,
                         [1.0, -1.0, -big, -big, -big], d - 3 * big, np.inf)
                rows.add([ix.t[i, j], ix.t[r, j], ix.z[j, i, r]] + both,
                         [1.0, -1.0, big, -big, -big], d - 2 * big, np.inf)


def _bounds(ix: _Index, inst: Instance, lower: float, horizon: float) -> tuple[Bounds, list]:
    lb, ub = np.zeros(ix.size), np.ones(ix.size)
    integral = np.ones(ix.size)
    for block in (ix.f0, ix.f):
        ub[block.ravel()] = inst.n_tasks
        integral[block.ravel()] = 0
    for i in range(ix.m):
        ub[np.diag(ix.x[i])] = ub[np.diag(ix.f[i])] = 0
        late = inst.start_time[i] + inst.dwell > horizon * (1 + 1e-9) + 1e-9
        ub[ix.y[i, late]] = 0  # cannot finish within the incumbent's makespan
        if inst.gain is not None:
            ub[ix.y[i, inst.gain[i] <= 0]] = 0  # it may not inspect the task
        reach = inst.start_time[i][:, None] + inst.legs[i] + 2 * inst.dwell
        ub[ix.x[i][reach > horizon * (1 + 1e-9) + 1e-9]] = 0  # nor go j -> l in time
    lb[ix.T], ub[ix.T], integral[ix.T] = min(lower, horizon), horizon, 0
    if ix.t.size:
        lb[ix.t.ravel()] = np.minimum(inst.start_time.ravel(), horizon)
        ub[ix.t.ravel()] = horizon
        integral[ix.t.ravel()] = 0
        tri = np.array([[r <= i for r in range(ix.m)] for i in range(ix.m)])
        ub[ix.z[:, tri]] = 0
    return Bounds(lb, ub), list(integral)


def solve_milp(instance: Instance, upper: float, lower: float,
               time_limit_s: float) -> SolverOutput:
    """Solve with HiGHS within ``[lower, upper]`` (s); ``upper`` is a known makespan.

    Constraints: ``sum_i y_ij = k_j`` (a heterogeneous team: ``sum_i g_ij y_ij >= need_j``
    and ``y_ij = 0`` where ``g_ij = 0``, each robot's legs at its own speed); in-degree of j
    on robot i = ``y_ij``, out-degree <= ``y_ij``; ``sum_j x0_ij = u_i >= y_ij``; flow out
    of the start = visits, each visit keeps one unit, ``x <= f <= n x``;
    ``T >= travel_i + dwell * visits_i``. Strengthening:
    ``T >= (a_ij + dwell) y_ij``, no 2-cycles ``x_ijl + x_ilj <= y_ij``, ``lower <= T <=
    upper``, and ``y_ij = 0`` / ``x_ijl = 0`` where robot i cannot finish j (go from j to l)
    by ``upper`` even on the straight line from its start. With dwell > 0:
    big-M chains of start times along arcs, ``T >= t_ij + dwell`` for visits, and a pair of
    big-M disjunctions per task and robot pair for one inspection at a time. Under
    ``hold="claim"`` (even with dwell 0) the same chains, and the disjunctions say that the
    later robot's claim ``t - (incoming travel, linear in x0 and x)`` is no earlier than the
    earlier robot's end ``t + dwell``.
    """
    timed = instance.dwell > 0 or instance.hold == "claim"
    ix = _Index(instance.n_robots, instance.n_tasks, timed)
    rows = _Rows()
    _routing_rows(rows, ix, instance)
    if timed:
        _timing_rows(rows, ix, instance, upper)
    bounds, integrality = _bounds(ix, instance, lower, upper)
    cost = np.zeros(ix.size)
    cost[ix.T] = 1.0
    res = milp(cost, integrality=integrality, bounds=bounds,
               constraints=rows.constraint(ix.size),
               options={"time_limit": float(time_limit_s), "mip_rel_gap": 1e-6,
                        "disp": False, "presolve": True})
    dual = getattr(res, "mip_dual_bound", None)
    bound = float(dual) if dual is not None and math.isfinite(dual) else lower
    if res.x is None:
        return SolverOutput("none", None, None, bound, "time_limit")
    x = res.x
    seqs, keys = [], []
    for i in range(ix.m):
        seq = [j for j in range(ix.n) if x[ix.x0[i, j]] > 0.5][:1]
        while seq and len(seq) <= ix.n:
            nxt = [k for k in range(ix.n) if k != seq[-1] and x[ix.x[i, seq[-1], k]] > 0.5]
            if not nxt:
                break
            seq.append(nxt[0])
        seqs.append(tuple(seq))
        keys.append(tuple(float(x[ix.t[i, j]]) if timed else float(p)
                          for p, j in enumerate(seq)))
    status = "optimal" if res.status == 0 else "feasible"
    return SolverOutput(status, tuple(seqs), tuple(keys), bound,
                        None if res.status == 0 else "time_limit")
