"""The layer that starts everything: the pip route's stand-ins for ``ros2 launch`` and the demo.

- :mod:`.stack` — ``robot_3r_bringup``: the launch file's nodes in one process;
- :mod:`.demo` — ``scripts/demo``: bringup, recorder, planner and via-point node as processes,
  then the drawing of the recording;
- :mod:`.bench_sim` — ``scripts/bench_sim``: the simulator's rate and action latency over DDS.

What it may import: everything — the simulator (``robot_3r_sim.*``), the tools
(``robot_3r_sim.tools``), the description and, here only (with ``launch/``), the trajectory
package and the planners. Nothing below imports this layer (tests/test_layering.py).
"""
