"""sampling_based_planner: the lab's RRT* joint-space planner node for the 3R arm.

Run (pip route, as the manual's ``ros2 run robot_3r_planners sampling_based_planner ...``)::

    sampling_based_planner --ros-args -p goal_config:="[1.51, 0.61, 1.41]" -p check_collision:=True

It plans from the current /joint_states to ``goal_config`` around the obstacles of
/obstacle_markers with RRT* (Karaman & Frazzoli 2011), prints the lab's lines (``Found a path on
attempt 1!``, one ``Waypoint: [..]`` per waypoint, ``Num waypoints: N``, ``Path cost: X.XXX``) and
publishes the path on ``smpb_planner/jsp_path`` with markers on ``planned_jsp_path_markers`` and
``ee_path_marker`` (green). All behaviour lives in :mod:`robot_3r_planners.nodes.planner_node`.

``connect_start_to_goal`` (default false, the lab's behaviour) first checks the straight
joint-space line start → goal and, when it is free, returns it at once: the optimal path, found in
milliseconds (e.g. start [0, 0, 0] → arm_ready in the sparse scene, cost 2.150).

``planning_algorithm:=rrt_connect`` runs RRT-Connect (Kuffner & LaValle 2000) instead, and
``planning_preset:=auto`` (``-p planning_time:=1.0``) needs no tuning for any goal: RRT-Connect's
first path, simplified, then refined by RRT* until planning_time (:mod:`robot_3r_planners.core.anytime`).
"""

from __future__ import annotations

import sys

from robot_3r_planners.nodes.planner_node import (SAMPLING_VARIANT, PlannerNode,
                                                  run_planner_node)

DESCRIPTION = ("RRT* joint-space path planner for the 3R arm (lab 5, section 3): plans from the "
               "current joint state to goal_config around the obstacles on /obstacle_markers. "
               "Like the lab's planner it always grows a tree; with connect_start_to_goal:=true a "
               "collision-free straight line from start to goal is returned at once (the shortest "
               "path). planning_preset:=auto: no tuning for any goal (RRT-Connect first path, "
               "simplified, RRT* refinement until planning_time).")


class SamplingBasedPlanner(PlannerNode):
    """The RRT* planner node (node name ``sampling_based_planner``)."""

    def __init__(self, **node_kwargs):
        super().__init__(SAMPLING_VARIANT, **node_kwargs)


def main(args=None) -> int:
    return run_planner_node(SamplingBasedPlanner, SAMPLING_VARIANT, DESCRIPTION, args)


if __name__ == "__main__":
    sys.exit(main())
