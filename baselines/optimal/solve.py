"""``solve``: the optimal makespan of an instance, or a schedule with a proven lower bound."""

from __future__ import annotations

import time
from collections.abc import Sequence
from dataclasses import dataclass

from . import cpsat
from .bounds import lower_bound_of
from .heuristic import heuristic_schedule
from .instance import Instance, Schedule, SolverOutput, Visit, evaluate_schedule, retime
from .milp import solve_milp

SOLVERS = ("auto", "cpsat", "highs")
CPSAT_SCALE = 1000.0
"""CP-SAT time resolution: units per second (1 ms)."""


def proof_tolerance_s(n_tasks: int) -> float:
    """How far (s) a proven bound may lie below an optimal makespan of ``n_tasks`` tasks
    after CP-SAT's rounding (:func:`~.cpsat.rounding_units` at :data:`CPSAT_SCALE`): a
    bound this close proves a schedule optimal."""
    return cpsat.rounding_units(n_tasks) / CPSAT_SCALE


@dataclass(frozen=True, eq=False)
class OptimalResult:
    """The outcome of :func:`solve`.

    ``status``: ``"optimal"`` (the solver proved it) or ``"feasible"`` (the time limit stopped
    it; ``lower_bound`` is still proven). ``"infeasible"`` never happens: with valid inputs
    every instance has a schedule (robots may wait, there are no deadlines). ``makespan`` (s)
    is that of ``schedule``, re-evaluated in floating point. When optimal, ``makespan -
    lower_bound`` is within the tolerance: CP-SAT rounds travel times and the dwell down to
    whole milliseconds, so at most ``(2 n + 1)`` ms (n tasks), in practice a few ms; HiGHS
    stops at a relative gap of 1e-6. ``schedule[i]``: robot i's visits ``(task, start s)`` in
    order. ``solver``: ``"cpsat"``, ``"highs"`` or ``"heuristic"`` (the solver found nothing
    better than the first incumbent, or there was nothing to solve); ``wall_time_s``: total;
    ``stopped_by``: ``"time_limit"``, ``"work_limit"`` or None (the solver finished).
    """

    status: str
    makespan: float
    lower_bound: float
    schedule: Schedule
    solver: str
    wall_time_s: float
    instance: Instance
    stopped_by: str | None = None

    @property
    def gap(self) -> float:
        """Relative optimality gap ``(makespan - lower_bound) / makespan`` (0 if makespan 0)."""
        return (self.makespan - self.lower_bound) / self.makespan if self.makespan > 0 else 0.0

    def evaluate_schedule(self, schedule: Sequence[Sequence[Visit]] | None = None,
                          tol: float = 1e-6) -> float:
        """Makespan (s) of ``schedule`` (default: this result's) on this instance, after
        checking every rule; raises :class:`ScheduleError` when one is broken."""
        return evaluate_schedule(self.instance, self.schedule if schedule is None else schedule,
                                 tol)


def default_solver() -> str:
    """``"cpsat"`` when OR-Tools is installed, else ``"highs"``."""
    return "cpsat" if cpsat.available() else "highs"


def _run_backend(name: str, instance: Instance, hint: Schedule, upper: float, lower: float,
                 time_limit_s: float, work_limit: float | None, seed: int,
                 linearization: int | None = None) -> SolverOutput:
    if name == "cpsat":
        return cpsat.solve_cpsat(instance, hint, lower, time_limit_s, work_limit=work_limit,
                                 seed=seed, scale=CPSAT_SCALE, linearization=linearization)
    return solve_milp(instance, upper, lower, time_limit_s)


def _solver_name(solver: str, time_limit_s: float, work_limit: float | None,
                 linearization: int | None, hold: str, clusters: Sequence[int],
                 cluster_work: float, heterogeneous: bool = False) -> str:
    """The backend that :func:`solve`'s options name, once they are checked (ValueError,
    or ImportError for CP-SAT without OR-Tools)."""
    if solver not in SOLVERS:
        raise ValueError(f"solver must be one of {SOLVERS}, got {solver!r}")
    if not time_limit_s > 0:
        raise ValueError(f"time_limit_s must be > 0, got {time_limit_s!r}")
    if work_limit is not None and not work_limit > 0:
        raise ValueError(f"work_limit must be > 0 or None, got {work_limit!r}")
    if linearization is not None and linearization not in (0, 1, 2):
        raise ValueError(f"linearization must be 0, 1, 2 or None, got {linearization!r}")
    name = default_solver() if solver == "auto" else solver
    if heterogeneous:
        if solver == "cpsat" or clusters:
            raise ValueError("solver 'cpsat' and clusters do not take a heterogeneous team "
                             "(speeds, gain, need: per-robot speeds or sensor terms): use "
                             "solver='highs' or 'auto'")
        name = "highs"
    if name == "cpsat" and not cpsat.available():
        raise ImportError("solver 'cpsat' needs OR-Tools: pip install 'mrta[optimal]'")
    if clusters and (name != "cpsat" or hold != "claim" or min(clusters) < 1
                     or not cluster_work > 0):
        raise ValueError(f"clusters (sizes >= 1, cluster_work > 0) are for hold='claim' "
                         f"with the cpsat solver, got {tuple(clusters)}, {cluster_work!r}")
    return name


def solve(task_xy: object, inspections: object, start_xy: object, speed: float,
          dwell: float = 0.0, time_limit_s: float = 60.0, solver: str = "auto",
          work_limit: float | None = None, seed: int = 0,
          hold: str = "inspection", linearization: int | None = None,
          clusters: Sequence[int] = (), cluster_work: float = 5.0,
          known_makespan: float | None = None, speeds: object = None,
          gain: object = None, need: object = None, part: object = None,
          carries: object = None) -> OptimalResult:
    """Minimise the makespan (s) of an instance (metres, m/s, seconds).

    ``task_xy`` (n, 2) m, ``inspections`` (n,) distinct robots per task, ``start_xy`` (m, 2) m,
    ``speed`` m/s, ``dwell`` s per inspection. ``solver``: ``"auto"`` (CP-SAT if OR-Tools is
    installed, else HiGHS), ``"cpsat"`` or ``"highs"``; one thread, ``seed`` fixed, so a
    solve that finishes is reproducible. ``time_limit_s`` is wall-clock time for the whole
    call (model building adds a little), so where it stops the solver the result depends on
    the machine and its load; ``work_limit`` (CP-SAT only, ignored by HiGHS) stops CP-SAT
    after that much deterministic work instead, which gives the same result on any load.
    ``hold``: ``"inspection"`` (default; one robot inspects a task at a time) or ``"claim"``
    (the simulator's rule: one holder per task from its claim to the end of its inspection,
    robots wait where they stand until they claim; the optimum is then a lower bound on the
    simulator's completion time). See :mod:`baselines.optimal.instance`.
    ``linearization``: CP-SAT's ``linearization_level`` (0, 1 or 2; ignored by HiGHS);
    default 2 under ``"inspection"`` and 0 under ``"claim"``, which is fast on most thesis
    instances, while level 2 proves some that level 0 leaves open (20 robots x t06_w09: level
    2 in 11 s at work limit 30, level 0 not at work limit 100).
    ``clusters`` (``hold="claim"``, CP-SAT only; default none, the old behaviour): when the
    solve leaves a gap, raise the bound with the relaxations ``R(S)`` of
    :mod:`baselines.optimal.cluster` over every task subset S of these sizes (e.g. ``(2,)``),
    ``cluster_work`` CP-SAT work units per feasibility test; the status is then
    ``"optimal"`` when the bound comes within the rounding tolerance ``(2 n + 1)`` ms of the
    makespan (as for a CP-SAT proof). On the thesis grid, pairs (``(2,)``) proved all 7
    six-task rows that the full model left open at work limit 100 and at level 2.
    ``known_makespan`` (s; with ``clusters``): the makespan of a schedule of this instance
    found before (an earlier solve's, as in a refinement): the cluster bounds then search
    below the lower of it and this solve's makespan (a tighter start: their first test, at
    that makespan less the tolerance, closes the gap when it holds); the status stays
    ``"feasible"`` unless the bound meets this solve's own makespan.
    A heterogeneous team (issue 34; :class:`~.instance.Instance`): ``speeds`` (m,) each
    robot's speed (m/s), ``gain`` (m, n) the confidence each robot's inspection of each task
    adds (0: it lacks the sensor type the task requires) and ``need`` (n,) each task's
    required total confidence, with ``part`` (n,) and ``carries`` (m, n) for tasks that need
    part of it from one sensor type (:class:`~.instance.Instance`); solved by HiGHS only
    (``"auto"`` picks it; ``"cpsat"`` and ``clusters`` are refused by name), with the bound of
    :func:`~.bounds.reach_bound`.
    Raises ``ValueError`` on bad input, ``ImportError`` for ``"cpsat"`` without OR-Tools.
    """
    began = time.perf_counter()
    if known_makespan is not None and not known_makespan > 0:
        raise ValueError(f"known_makespan must be a makespan > 0 s, got {known_makespan!r}")
    instance = Instance.create(task_xy, inspections, start_xy, speed, dwell, hold,
                               speeds=speeds, gain=gain, need=need, part=part,
                               carries=carries)
    name = _solver_name(solver, time_limit_s, work_limit, linearization, hold, clusters,
                        cluster_work, instance.heterogeneous)
    lower = lower_bound_of(instance)
    hint, upper = heuristic_schedule(instance)
    status, used, schedule, makespan, stopped = "feasible", "heuristic", hint, upper, None
    if instance.n_tasks == 0 or upper <= lower:
        status = "optimal"
    else:
        left = max(time_limit_s - (time.perf_counter() - began), 1e-3)
        out = _run_backend(name, instance, hint, upper, lower, left, work_limit, seed,
                           linearization)
        lower, stopped = max(lower, out.bound), out.stopped_by
        if out.sequences is not None:
            found = retime(instance, out.sequences, out.keys)
            found_makespan = evaluate_schedule(instance, found)
            if found_makespan < makespan:
                schedule, makespan, used = found, found_makespan, name
            if out.status == "optimal":
                status, used = "optimal", name
    if clusters and status != "optimal":
        left = max(time_limit_s - (time.perf_counter() - began), 1e-3)
        lower, proven = _cluster_raise(instance, makespan, known_makespan, lower, clusters,
                                       cluster_work, left)
        status = "optimal" if proven else status
    return OptimalResult(status, makespan, _checked_bound(lower, makespan), schedule, used,
                         time.perf_counter() - began, instance,
                         None if status == "optimal" else stopped)


def _checked_bound(lower: float, makespan: float) -> float:
    """The lower bound (s) as reported: at most the makespan (s), which it may pass only by
    rounding (RuntimeError beyond a relative 1e-6: a bug)."""
    if lower > makespan + 1e-6 * max(1.0, makespan):
        raise RuntimeError(f"lower bound {lower} s above the makespan {makespan} s: a bug")
    return min(lower, makespan)


def _cluster_raise(instance: Instance, makespan: float, known_makespan: float | None,
                   lower: float, clusters: Sequence[int], cluster_work: float, left: float
                   ) -> tuple[float, bool]:
    """``lower`` (s) raised by the cluster bounds (:func:`~.cluster.best_cluster_bound`,
    searched below the lower of ``makespan`` and ``known_makespan`` (s), with ``left`` s of
    wall-clock time) and whether it then proves ``makespan`` optimal (within
    :func:`proof_tolerance_s`, as a CP-SAT proof)."""
    from .cluster import best_cluster_bound

    upper = makespan if known_makespan is None else min(makespan, float(known_makespan))
    raised, _ = best_cluster_bound(instance, upper, lower, clusters, cluster_work, left,
                                   CPSAT_SCALE)
    lower = max(lower, raised)
    return lower, makespan - lower <= proof_tolerance_s(instance.n_tasks)
