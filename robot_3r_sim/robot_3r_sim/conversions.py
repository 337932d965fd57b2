"""Messages ⇄ the plain types of :mod:`robot_3r_sim.execution` (one place for every conversion).

Nothing here touches a node: functions take messages and return dataclasses/numpy arrays, or the
other way round. Times are integer nanoseconds so that stamps round-trip exactly.
"""
from __future__ import annotations

import array
from typing import Sequence

from sensor_msgs.msg import JointState
from trajectory_msgs.msg import JointTrajectory, JointTrajectoryPoint

# The message-family conversions every package shares (named in __all__ so the simulator's modules
# keep one ``conv`` namespace).
from robot_3r_description.ros_conversions.joint_state import q_to_joint_state
from robot_3r_description.ros_conversions.time import (
    NS, duration_to_ns, ns_to_duration, ns_to_time, time_to_ns)
from robot_3r_description.ros_conversions.trajectory import trajectory_point, trajectory_to_msg

from .execution import RawPoint, RawTrajectory, Sample, ToleranceEntry

__all__ = [
    # shared, from robot_3r_description.ros_conversions
    "NS", "duration_to_ns", "ns_to_duration", "time_to_ns", "ns_to_time", "trajectory_to_msg",
    # the simulator's own
    "trajectory_from_msg", "tolerance_entries", "point_msg", "joint_state_msg",
]


def trajectory_from_msg(msg: JointTrajectory) -> RawTrajectory:
    """trajectory_msgs/JointTrajectory → RawTrajectory, keeping ragged arrays for validation.

    rclpy holds float64[] fields as ``array.array('d')``, whose items already are Python
    floats, so a plain ``tuple()`` copies them (a per-item ``float()`` took seconds for a
    100 000-point goal). A plain loop, no numpy: it releases the GIL between points, and the
    simulator's update timer runs in another thread.
    """
    points = []
    for p in msg.points:
        d = p.time_from_start
        points.append(RawPoint(_floats(p.positions), _floats(p.velocities),
                               _floats(p.accelerations), _floats(p.effort),
                               int(d.sec) * NS + int(d.nanosec)))
    return RawTrajectory(tuple(msg.joint_names), tuple(points), time_to_ns(msg.header.stamp))


def _floats(values) -> tuple[float, ...]:
    """A float64[] field as a tuple of floats (``array('d')`` as is, anything else converted)."""
    if isinstance(values, array.array) and values.typecode == "d":
        return tuple(values)
    return tuple(float(x) for x in values)


def tolerance_entries(tolerances) -> list[ToleranceEntry]:
    """control_msgs/JointTolerance[] → ToleranceEntry list."""
    return [ToleranceEntry(t.name, float(t.position), float(t.velocity), float(t.acceleration))
            for t in tolerances]


def point_msg(sample: Sample, time_from_start_ns: int) -> JointTrajectoryPoint:
    """A Sample as trajectory_msgs/JointTrajectoryPoint (positions, velocities, accelerations)."""
    return trajectory_point(sample.positions, sample.velocities, sample.accelerations,
                            time_from_start_ns)


def joint_state_msg(joint_names: Sequence[str], sample: Sample, stamp_ns: int) -> JointState:
    """sensor_msgs/JointState with position and velocity (effort left empty: no dynamics)."""
    return q_to_joint_state(joint_names, sample.positions, sample.velocities, stamp_ns)
