"""Via-point trajectories and the via_point_trajectory node.

The via points are joined by the cubic and quintic segments of robot_3r_description.polynomial
(shared with the simulator, which interpolates a JointTrajectory with the same maths). This package
imports robot_3r_description only, never the planners or the simulator (tests/test_layering.py).
"""
