"""CBBA, the consensus-based bundle algorithm (Choi, Brunet and How, "Consensus-Based
Decentralized Auctions for Robust Task Assignment", IEEE T-RO 2009): the plug-in.

A reference allocator from the literature, not in the thesis. :class:`CBBAAllocator` (the
ideal mode, :mod:`policies.cbba.allocator`) and :class:`CBBARobot` (one robot in the
distributed mode, :mod:`policies.cbba.robot`) share the bundle logic
(:mod:`policies.cbba.bundle`), the scoring model (:mod:`policies.cbba.path`) and the
consensus rules (:mod:`policies.cbba.consensus`); the radio message is
:mod:`policies.cbba.messages`.

**Adapted to tasks that need several inspections by distinct robots.** Each inspection slot
of a task is an item that one robot wins (a task with k inspections left has k items). A
robot wins at most one slot of a task: phase 1 never offers it a task already in its bundle,
and the consensus makes a robot a winner only of what it bid for itself. The slots of one
task are inspected one robot at a time (the env's rule): a robot does not bid for a task
that a teammate holds now (its other slots open again when the holder has inspected it, at
the next decision; ``plan_held=True`` bids for them too, planning to leave at the holder's
estimated release: 1.7% more completion time over the 16 thesis points, 3 worlds each, in
the kinematic model, since the model does not see the queue of co-winners).

**Scoring** (:mod:`policies.cbba.path`): a robot's path in the kinematic planning model
(straight lines at the team's speed, the dwell time at each task, departures after a held
task's release); a slot done at time t is worth ``horizon - t``: the negative completion
time of each inspection, shifted so that every planned slot beats none. The marginal score
of a task is that of inserting it at its best place in the path (the delay it causes the
later items counted). Bids are warped to at most the previous bid of the bundle (Johnson et
al. 2010), which keeps the diminishing marginal gain that the paper's convergence argument
needs.

**Execution**: a free robot claims the first task of its path when the env lets it; bundle
building re-runs when the board changes (a task arrives, a slot completes, a robot is
believed lost, a claim is made). In the ideal mode each decision runs CBBA to convergence
(or a deterministic cap of rounds) on a complete graph; in the distributed mode the robots
exchange ``CBBA`` messages (winning bids, winners and timestamps) over the radio and
resolve them by Table 1.
"""

from ..spec import AllocatorSpec, Style
from .allocator import CBBAAllocator, complete_graph_cbba
from .messages import CBBA
from .robot import CBBARobot, cbba_robot

__all__ = ["CBBA", "SPEC", "CBBAAllocator", "CBBARobot", "complete_graph_cbba"]

SPEC = AllocatorSpec(
    name="cbba", kind="reference",
    summary="consensus-based bundle algorithm (Choi, Brunet and How 2009)",
    build=CBBAAllocator, robot=cbba_robot, messages=(CBBA,), retire="when_useless",
    in_grid=True, style=Style("CBBA", "consensus-based bundle algorithm", "#F0E442", "p"),
)
