"""Spatial queuing with a transition matrix (thesis chapter 3, Algorithm 1): the plug-in.

:class:`SpatialQueueAllocator` and the matrix arithmetic of equations 3.1-3.2 (ideal mode,
:mod:`policies.spatial_queue.allocator`); :class:`SpatialQueueRobot` (one robot in the
distributed mode, :mod:`policies.spatial_queue.robot`).
"""

from ..common.messages import BID
from ..spec import AllocatorSpec, Style
from .allocator import (
    MATRICES,
    SpatialQueueAllocator,
    spatial_queue_assign,
    state_vector,
    task_inverse_distances,
    task_scores,
    transition_matrix,
)
from .robot import SpatialQueueRobot, spatial_queue_robot

__all__ = ["MATRICES", "SPEC", "SpatialQueueAllocator", "SpatialQueueRobot",
           "spatial_queue_assign", "state_vector", "task_inverse_distances", "task_scores",
           "transition_matrix"]

SPEC = AllocatorSpec(
    name="spatial_queue", kind="thesis",
    summary="Algorithm 1: transition-matrix look-ahead (TM)",
    build=SpatialQueueAllocator, robot=spatial_queue_robot, messages=(BID,),
    retire="when_useless",
    variants=("spatial_queue[matrix=own]", "spatial_queue[retire=at_end]"), in_grid=True,
    style=Style("TM", "spatial queue (transition matrix)", "#009E73", "^"),
    handles=frozenset({"priorities", "deadlines", "speeds", "sensors", "discovery"}),
)
