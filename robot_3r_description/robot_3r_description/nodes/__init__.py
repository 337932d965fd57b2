"""ROS 2 nodes that publish what this package describes (each module's ``main`` is a console script).

- ``obstacle_publisher`` (executable ``simple_obstacle_publisher``): the scene on /obstacle_markers,
  and its live edits from /obstacle_updates;
- ``robot_geom_publisher``: /robot_description and the arm's link boxes as markers.

They start through the one node entry point, :func:`robot_3r_description.node_main.run_node`.
"""
