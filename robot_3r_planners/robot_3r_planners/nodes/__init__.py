"""ROS 2 nodes of robot_3r_planners (each module has a ``main`` used as a console script).

- ``sampling_based_planner``, ``informed_rrts_planner``: the lab's RRT* / Informed RRT* nodes.

The obstacle and geometry publishers live with what they publish, in
``robot_3r_description.nodes``.
"""
