"""ROS messages ⇄ plain values (ints, numpy arrays), one module per message family.

* :mod:`.time`: builtin_interfaces Duration/Time ⇄ integer nanoseconds or seconds.
* :mod:`.joint_state`: sensor_msgs/JointState ⇄ a configuration q, matched by joint name.
* :mod:`.trajectory`: trajectory_msgs/JointTrajectory(Point) ⇄ arrays of times and positions.

Every package calls these instead of keeping its own copy; what only one package needs (the
planners' velocity-limited timing, the simulator's raw trajectories for validation, the via-point
markers) stays in that package's ``conversions`` module. The scene and the arm's boxes as
MarkerArray live in :mod:`robot_3r_description.markers`.
"""
