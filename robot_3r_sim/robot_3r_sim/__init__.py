"""Kinematic 3R simulator serving FollowJointTrajectory, plus two layers on top of it.

The modules here are the simulator: :mod:`.execution` (JTC-style validation, interpolation and
tolerances, no rclpy), :mod:`.sim_node` (the node and its action server), :mod:`.joint_state_clock`
(the /joint_states child process), :mod:`.conversions`, :mod:`.action_client` and :mod:`._cli`.
They import robot_3r_description (its :mod:`~robot_3r_description.polynomial` is the spline
maths), never robot_3r_trajectory, the planners or the two subpackages:

- :mod:`.tools` — recorder, renderer, MCAP checks, live view (``ros2 bag`` / RViz stand-ins);
- :mod:`.bringup` — the layer that starts everything (``robot_3r_bringup``, the demo, the bench).

tests/test_layering.py pins the three layers.
"""
