"""The CP-SAT backend (OR-Tools, extra ``[optimal]``).

One circuit per robot over its start node 0 and the tasks 1..n (``AddCircuit``): the arc
0 -> j is the first leg, j -> 0 closes the path at no cost (paths are open), a self-loop on j
means "robot skips task j" and one on 0 means "robot stays home". CP-SAT's circuit constraint
forbids subtours natively, so it is exact even when two tasks coincide with dwell 0.

Times are integers in units of ``1 / scale`` s, each travel time and the dwell rounded DOWN:
the integer model is a relaxation of the real one (every real schedule maps to an integer one
no longer), so its proven bound is a valid bound on the real optimum. The returned paths are
retimed in floating point, so the real makespan exceeds the model's by less than one unit
per rounded term on the critical path (at most ``(2 n + 1) / scale`` s).

Under ``hold="claim"`` the model has start times even with dwell 0: per robot i and task j a
start ``s_ij``, chained along the arcs (``s_ik >= s_ij + dwell + travel_jk`` when i goes j ->
k, ``s_ij >= travel from the start``), a claim ``c_ij = s_ij - in_ij`` with ``in_ij`` the
incoming travel (the arc literals into j times their travel times, a linear sum), and per task
a NoOverlap of the optional intervals ``[c_ij, s_ij + dwell)`` present when i visits j. The
rounding stays a relaxation: map a real schedule to ``s' = floor(scale s)``; chains hold as
``floor(a + b + c) >= floor(a) + floor(b) + floor(c)``, and if robot a's interval ends before
robot b's claim at a task, ``S_b - T_b >= S_a + D`` (real), then ``floor(scale S_b) -
floor(scale T_b) >= floor(scale (S_b - T_b)) >= floor(scale S_a) + floor(scale D)``, i.e. the
integer claim is no earlier than the integer end, so the integer intervals are disjoint too.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from .instance import Instance, Schedule, SolverOutput


def rounding_units(n_tasks: int) -> int:
    """How far a proven bound may lie below the makespan of an optimal schedule of ``n_tasks``
    tasks, in time units of the model (``1 / scale`` s): travel times and the dwell are
    rounded down to whole units, ``2 n + 1`` of them at most. A bound this close to a
    schedule's makespan proves it optimal."""
    return 2 * int(n_tasks) + 1


def available() -> bool:
    """Whether OR-Tools is installed."""
    try:
        import ortools.sat.python.cp_model  # noqa: F401
    except ImportError:
        return False
    return True


def _int_times(instance: Instance, hint: Schedule, cs: np.ndarray, ct: np.ndarray,
               dq: int) -> list[list[int]]:
    """Integer start times of ``hint`` in the rounded model, same orders as ``hint``, never
    before the rounded direct travel time (so the hint obeys every pruning of the model).
    Under ``hold="claim"`` a visit is claimed when its robot and the task are both free and
    starts one (rounded) travel time later, or at the direct travel time if that is later
    (its claim, start - travel, is then later still, so the intervals stay disjoint)."""
    claim_rule = instance.hold == "claim"
    order = sorted((t, p, i, j) for i, visits in enumerate(hint)
                   for p, (j, t) in enumerate(visits))
    ready, free = [0] * instance.n_robots, [0] * instance.n_tasks
    where: list[int | None] = [None] * instance.n_robots
    out: list[list[int]] = [[] for _ in range(instance.n_robots)]
    for _, _, i, j in order:
        travel = int(cs[i, j] if where[i] is None else ct[where[i], j])
        if claim_rule:
            start = max(max(ready[i], free[j]) + travel, int(cs[i, j]))
        else:
            start = max(ready[i] + travel, int(cs[i, j]), free[j] if dq > 0 else 0)
        out[i].append(start)
        ready[i] = free[j] = start + dq
        where[i] = j
    return out


class _Model:
    """The CP-SAT model of one instance, with a hint and bounds on the makespan."""

    def __init__(self, instance: Instance, hint: Schedule, lower: float, scale: float) -> None:
        from ortools.sat.python import cp_model

        self.instance, self.m = instance, cp_model.CpModel()
        self.cs = np.floor(instance.start_time * scale).astype(np.int64)
        self.ct = np.floor(instance.task_time * scale).astype(np.int64)
        self.dq = int(math.floor(instance.dwell * scale))
        self.claim = instance.hold == "claim"
        self.timed = self.dq > 0 or self.claim  # start-time variables in the model
        self.hint = self._sorted_hint(hint)
        self.hint_t = _int_times(instance, self.hint, self.cs, self.ct, self.dq)
        self.horizon = max([t[-1] + self.dq for t in self.hint_t if t] + [0])
        self.T = self.m.NewIntVar(min(int(math.floor(lower * scale)), self.horizon),
                                  self.horizon, "T")
        self.travel: list = []
        self.first: dict = {}
        self.arcs: dict = {}
        self.visit: dict = {}
        self.start: dict = {}
        self.claim_at: dict = {}
        self.size_of: dict = {}
        self.into: dict = {}
        self.min_into: dict = {}
        for i in range(instance.n_robots):
            self._robot(i)
        self._tasks()
        self._symmetry()
        self.m.Minimize(self.T)

    def _hint_travel(self, i: int, visits: Sequence[tuple[int, float]]) -> int:
        seq = [j for j, _ in visits]
        if not seq:
            return 0
        legs = sum(int(self.ct[a, b]) for a, b in zip(seq[:-1], seq[1:]))
        return int(self.cs[i, seq[0]]) + legs + self.dq * len(seq)

    def _sorted_hint(self, hint: Schedule) -> Schedule:
        """The hint with each run of robots sharing a start sorted by travel, descending (as
        :meth:`_symmetry` demands); such robots are interchangeable, so it stays feasible."""
        xy, out, i = self.instance.start_xy, list(hint), 0
        while i < len(out):
            end = i + 1
            while end < len(out) and np.array_equal(xy[end], xy[i]):
                end += 1
            first = i
            out[i:end] = sorted(out[i:end], key=lambda v: -self._hint_travel(first, v))
            i = end
        return tuple(out)

    def _robot(self, i: int) -> None:
        n, m, dq = self.instance.n_tasks, self.m, self.dq
        used = m.NewBoolVar(f"u{i}")
        arcs = [(0, 0, used.Not())]
        for j in range(n):
            y = self.visit[i, j] = m.NewBoolVar(f"y{i}_{j}")
            if self.cs[i, j] + dq > self.horizon:
                m.Add(y == 0)  # cannot finish within the incumbent's makespan
            m.AddImplication(y, used)
            self.first[i, j] = m.NewBoolVar(f"f{i}_{j}")
            arcs += [(0, j + 1, self.first[i, j]), (j + 1, 0, m.NewBoolVar(f"e{i}_{j}")),
                     (j + 1, j + 1, y.Not())]
            m.Add(int(self.cs[i, j]) + dq <= self.T).OnlyEnforceIf(y)
            for k in range(n):
                if k != j and self.cs[i, j] + self.ct[j, k] + 2 * dq <= self.horizon:
                    self.arcs[i, j, k] = m.NewBoolVar(f"x{i}_{j}_{k}")
                    arcs.append((j + 1, k + 1, self.arcs[i, j, k]))
        m.AddCircuit(arcs)
        m.Add(sum(self.first[i, j] for j in range(n)) == used)
        legs = [(self.first[i, j], int(self.cs[i, j])) for j in range(n)]
        legs += [(lit, int(self.ct[j, k])) for (r, j, k), lit in self.arcs.items() if r == i]
        travel = sum(c * lit for lit, c in legs) + dq * sum(self.visit[i, j] for j in range(n))
        self.travel.append(travel)
        m.Add(travel <= self.T)
        if self.timed:
            self._timing(i)

    def _timing(self, i: int) -> None:
        """Start times (dwell > 0 or ``hold="claim"``): chained along the path, bounded by
        the makespan; under the claim rule also the claim ``start - incoming travel``."""
        m, dq, n = self.m, self.dq, self.instance.n_tasks
        for j in range(n):
            t = self.start[i, j] = m.NewIntVar(int(min(self.cs[i, j], self.horizon)),
                                              self.horizon, f"t{i}_{j}")
            m.Add(t + dq <= self.T).OnlyEnforceIf(self.visit[i, j])
        for (r, j, k), lit in self.arcs.items():
            if r == i:
                m.Add(self.start[i, k] >= self.start[i, j] + dq + int(self.ct[j, k])
                      ).OnlyEnforceIf(lit)
        if not self.claim:
            return
        for j in range(n):
            into = [(self.first[i, j], int(self.cs[i, j]))]
            into += [(lit, int(self.ct[k, j])) for (r, k, to), lit in self.arcs.items()
                     if r == i and to == j]
            c = self.claim_at[i, j] = m.NewIntVar(0, self.horizon, f"c{i}_{j}")
            self.into[i, j] = sum(w * lit for lit, w in into)
            self.min_into[i, j] = min(w for _, w in into)
            m.Add(c == self.start[i, j] - self.into[i, j]).OnlyEnforceIf(self.visit[i, j])

    def _tasks(self) -> None:
        """Distinct visitors per task; one inspection at a time (dwell > 0), or one holder
        at a time from claim to end of inspection (``hold="claim"``)."""
        inst, m = self.instance, self.m
        for j in range(inst.n_tasks):
            m.Add(sum(self.visit[i, j] for i in range(inst.n_robots))
                  == int(inst.inspections[j]))
            if self.claim:
                held = []
                for i in range(inst.n_robots):
                    low = min(self.min_into[i, j] + self.dq, self.horizon)  # shortest way in
                    size = self.size_of[i, j] = m.NewIntVar(low, self.horizon, f"h{i}_{j}")
                    held.append(m.NewOptionalIntervalVar(
                        self.claim_at[i, j], size, self.start[i, j] + self.dq,
                        self.visit[i, j], f"hold{i}_{j}"))
                m.AddNoOverlap(held)
                # redundant, for the LP: the disjoint intervals fit in [0, T]
                m.Add(sum(self.into[i, j] + self.dq * self.visit[i, j]
                          for i in range(inst.n_robots)) <= self.T)
            elif self.dq > 0:
                m.AddNoOverlap([m.NewOptionalFixedSizeIntervalVar(
                    self.start[i, j], self.dq, self.visit[i, j], f"iv{i}_{j}")
                    for i in range(inst.n_robots)])

    def _symmetry(self) -> None:
        """Robots with the same start are interchangeable: order them by travel."""
        xy = self.instance.start_xy
        for i in range(1, self.instance.n_robots):
            if np.array_equal(xy[i], xy[i - 1]):
                self.m.Add(self.travel[i - 1] >= self.travel[i])

    def add_hint(self) -> None:
        """The heuristic schedule as a complete solution hint."""
        m = self.m
        for i, visits in enumerate(self.hint):
            seq = [j for j, _ in visits]
            on = set(seq)
            pairs = set(zip(seq[:-1], seq[1:]))
            for j in range(self.instance.n_tasks):
                m.AddHint(self.visit[i, j], j in on)
                m.AddHint(self.first[i, j], bool(seq) and seq[0] == j)
                for k in range(self.instance.n_tasks):
                    if (i, j, k) in self.arcs:
                        m.AddHint(self.arcs[i, j, k], (j, k) in pairs)
            if self.timed:
                where: int | None = None
                for (j, _), t in zip(visits, self.hint_t[i]):
                    m.AddHint(self.start[i, j], t)
                    if self.claim:
                        into = int(self.cs[i, j] if where is None else self.ct[where, j])
                        m.AddHint(self.claim_at[i, j], t - into)
                        m.AddHint(self.size_of[i, j], t + self.dq - (t - into))
                    where = j
        m.AddHint(self.T, self.horizon)


def solve_cpsat(instance: Instance, hint: Schedule, lower: float, time_limit_s: float,
                work_limit: float | None = None, seed: int = 0, workers: int = 1,
                scale: float = 1000.0, linearization: int | None = None) -> SolverOutput:
    """Solve with CP-SAT from the feasible ``hint``; ``lower`` (s) is a known lower bound.

    ``work_limit``: CP-SAT's deterministic time limit (its own work units, independent of
    the machine's load); with one worker a solve it stops is reproducible.
    ``linearization``: CP-SAT's ``linearization_level``; default 2 under
    ``hold="inspection"`` (circuit cuts: much stronger bounds) and 0 under ``"claim"``, where
    the LP barely helps (the claim intervals are disjunctive) and slows the search: on
    t06_w00 with 5 robots level 0 proved the claim optimum in 7 s, level 1 in 103 s and
    level 2 in 195 s (one worker, work limit 80)."""
    from ortools.sat.python import cp_model

    model = _Model(instance, hint, lower, scale)
    model.add_hint()
    solver = cp_model.CpSolver()
    solver.parameters.max_time_in_seconds = float(time_limit_s)
    solver.parameters.num_workers = int(workers)
    solver.parameters.random_seed = int(seed)
    solver.parameters.linearization_level = (2 if instance.hold == "inspection" else 0
                                             if linearization is None else int(linearization))
    if work_limit is not None:
        solver.parameters.max_deterministic_time = float(work_limit)
    code = solver.Solve(model.m)
    stopped_by = None
    if code != cp_model.OPTIMAL:
        worked = solver.response_proto.deterministic_time
        stopped_by = ("work_limit" if work_limit is not None and worked >= 0.999 * work_limit
                      else "time_limit")
    if code == cp_model.INFEASIBLE or code == cp_model.MODEL_INVALID:
        raise RuntimeError(f"CP-SAT says {solver.StatusName(code)} for a model with a "
                           "feasible hint: a bug in baselines.optimal.cpsat")
    bound = solver.BestObjectiveBound() / scale
    if code not in (cp_model.OPTIMAL, cp_model.FEASIBLE):
        return SolverOutput("none", None, None, bound, stopped_by)
    sequences, keys = [], []
    n = instance.n_tasks
    for i in range(instance.n_robots):
        seq = [j for j in range(n) if solver.BooleanValue(model.first[i, j])]
        while seq:
            nxt = [k for k in range(n) if (i, seq[-1], k) in model.arcs
                   and solver.BooleanValue(model.arcs[i, seq[-1], k])]
            if not nxt:
                break
            seq.append(nxt[0])
        sequences.append(tuple(seq))
        keys.append(tuple(float(solver.Value(model.start[i, j])) if model.timed
                          else float(p) for p, j in enumerate(seq)))
    status = "optimal" if code == cp_model.OPTIMAL else "feasible"
    return SolverOutput(status, tuple(sequences), tuple(keys), bound, stopped_by)
