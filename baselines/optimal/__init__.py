"""The optimal makespan of a task-allocation instance, and proven lower bounds.

``solve`` minimises the makespan of the thesis's planning model (see
:mod:`baselines.optimal.instance`; ``hold="claim"`` for the simulator's one-holder rule)
with CP-SAT (extra ``[optimal]``) or, without OR-Tools, HiGHS through
``scipy.optimize.milp``; ``lower_bound`` is a cheap proven bound; ``solve_grid`` runs the
thesis grid (40 worlds x 5, 10, 15, 20 robots) into a CSV.
"""

from .bounds import lower_bound
from .grid import GRID_COLUMNS, load_instance, solve_grid, thesis_instances
from .instance import HOLDS, Instance, Schedule, ScheduleError, Visit, evaluate_schedule
from .solve import SOLVERS, OptimalResult, default_solver, solve

__all__ = ["GRID_COLUMNS", "HOLDS", "SOLVERS", "Instance", "OptimalResult", "Schedule",
           "ScheduleError", "Visit", "default_solver", "evaluate_schedule", "load_instance",
           "lower_bound", "solve", "solve_grid", "thesis_instances"]
