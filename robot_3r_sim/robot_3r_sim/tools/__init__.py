"""The recording and rendering tools: the pip route's stand-ins for ``ros2 bag`` and RViz.

- :mod:`.recorder` — ``robot_3r_record``: MCAP recorder (profile ros2), ``--recover``, ``--check``;
- :mod:`.mcap_io` — the MCAP scan/rebuild both the recorder and the renderer read files through;
- :mod:`.mcap_check` (with ``mcap_check.cjs``) — decodes a recording with three independent readers;
- :mod:`.msgdefs` — message definitions as rosbag2 writes them into schemas;
- :mod:`.render` — ``robot_3r_render``: PNG and GIF/MP4 of a recording;
- :mod:`.foxglove` — the optional live view (``robot_3r_bringup --foxglove``).

What it may import: robot_3r_description, the ROS message packages, rclpy, and its own modules.
Not the simulator (a recording is read from the topics, not from the simulator's objects), not the
trajectory package, not the planners (tests/test_layering.py).
"""
