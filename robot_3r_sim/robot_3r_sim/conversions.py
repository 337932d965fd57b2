"""Messages ⇄ the plain types of :mod:`robot_3r_sim.execution` (one place for every conversion).

Nothing here touches a node: functions take messages and return dataclasses/numpy arrays, or the
other way round. Times are integer nanoseconds so that stamps round-trip exactly.
"""
from __future__ import annotations

import array
from typing import Sequence

import numpy as np
from builtin_interfaces.msg import Duration, Time
from sensor_msgs.msg import JointState
from trajectory_msgs.msg import JointTrajectory, JointTrajectoryPoint

from .execution import RawPoint, RawTrajectory, Sample, ToleranceEntry

NS = 1_000_000_000


def duration_to_ns(duration: Duration) -> int:
    return int(duration.sec) * NS + int(duration.nanosec)


def ns_to_duration(ns: int) -> Duration:
    """A builtin_interfaces/Duration (nanosec always in [0, 1e9), sec may be negative)."""
    sec, nanosec = divmod(int(ns), NS)
    return Duration(sec=int(sec), nanosec=int(nanosec))


def time_to_ns(stamp: Time) -> int:
    return int(stamp.sec) * NS + int(stamp.nanosec)


def ns_to_time(ns: int) -> Time:
    sec, nanosec = divmod(int(ns), NS)
    return Time(sec=int(sec), nanosec=int(nanosec))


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


def trajectory_to_msg(joint_names: Sequence[str], times: Sequence[float], positions,
                      velocities=None, accelerations=None, stamp_ns: int = 0) -> JointTrajectory:
    """Build a JointTrajectory from arrays (times in s; velocities/accelerations optional)."""
    msg = JointTrajectory()
    msg.header.stamp = ns_to_time(stamp_ns)
    msg.joint_names = list(joint_names)
    for i, t in enumerate(times):
        p = JointTrajectoryPoint()
        p.positions = [float(x) for x in positions[i]]
        if velocities is not None:
            p.velocities = [float(x) for x in velocities[i]]
        if accelerations is not None:
            p.accelerations = [float(x) for x in accelerations[i]]
        p.time_from_start = ns_to_duration(int(round(float(t) * NS)))
        msg.points.append(p)
    return msg


def tolerance_entries(tolerances) -> list[ToleranceEntry]:
    """control_msgs/JointTolerance[] → ToleranceEntry list."""
    return [ToleranceEntry(t.name, float(t.position), float(t.velocity), float(t.acceleration))
            for t in tolerances]


def point_msg(sample: Sample, time_from_start_ns: int) -> JointTrajectoryPoint:
    """A Sample as trajectory_msgs/JointTrajectoryPoint (positions, velocities, accelerations)."""
    p = JointTrajectoryPoint()
    p.positions = [float(x) for x in sample.positions]
    p.velocities = [float(x) for x in sample.velocities]
    p.accelerations = [float(x) for x in sample.accelerations]
    p.time_from_start = ns_to_duration(time_from_start_ns)
    return p


def joint_state_msg(joint_names: Sequence[str], sample: Sample, stamp_ns: int) -> JointState:
    """sensor_msgs/JointState with position and velocity (effort left empty: no dynamics)."""
    msg = JointState()
    msg.header.stamp = ns_to_time(stamp_ns)
    msg.name = list(joint_names)
    msg.position = [float(x) for x in sample.positions]
    msg.velocity = [float(x) for x in sample.velocities]
    return msg


def joint_positions_from_msg(msg: JointState, joint_names: Sequence[str]) -> np.ndarray | None:
    """Positions of ``joint_names`` from a JointState, matched by name; None if any is missing."""
    index = {name: i for i, name in enumerate(msg.name)}
    if any(name not in index or index[name] >= len(msg.position) for name in joint_names):
        return None
    return np.array([msg.position[index[name]] for name in joint_names], float)
