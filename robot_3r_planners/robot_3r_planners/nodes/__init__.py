"""ROS 2 nodes of robot_3r_planners (each module has a ``main`` used as a console script).

- ``sampling_based_planner``, ``informed_rrts_planner``: the lab's RRT* / Informed RRT* nodes;
- ``obstacle_publisher`` (executable ``simple_obstacle_publisher``): the scene on /obstacle_markers;
- ``robot_geom_publisher``: /robot_description and the arm's link boxes as markers.
"""
