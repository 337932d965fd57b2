"""trajectory_msgs/JointTrajectory(Point) ⇄ arrays of times (s) and joint positions.

Building: :func:`trajectory_point` and :func:`trajectory_to_msg` (times rounded to the nanosecond).
Reading: :func:`joint_trajectory_positions`, columns matched by joint name with one-line errors.
"""
from __future__ import annotations

from typing import Sequence

import numpy as np
from trajectory_msgs.msg import JointTrajectory, JointTrajectoryPoint

from .joint_state import MissingJointsError
from .time import NS, ns_to_duration, ns_to_time

__all__ = ["trajectory_point", "trajectory_to_msg", "joint_trajectory_positions"]


def trajectory_point(positions, velocities=None, accelerations=None,
                     time_from_start_ns: int = 0) -> JointTrajectoryPoint:
    """One JointTrajectoryPoint; velocities/accelerations are left empty unless given."""
    p = JointTrajectoryPoint()
    p.positions = [float(x) for x in positions]
    if velocities is not None:
        p.velocities = [float(x) for x in velocities]
    if accelerations is not None:
        p.accelerations = [float(x) for x in accelerations]
    p.time_from_start = ns_to_duration(time_from_start_ns)
    return p


def trajectory_to_msg(joint_names: Sequence[str], times: Sequence[float], positions,
                      velocities=None, accelerations=None, stamp_ns: int = 0,
                      frame_id: str = "") -> JointTrajectory:
    """A JointTrajectory from arrays: point i at ``times[i]`` s with row i of each array.

    A header stamp of 0 means "start now" to a trajectory controller.
    """
    msg = JointTrajectory()
    msg.header.stamp = ns_to_time(stamp_ns)
    msg.header.frame_id = frame_id
    msg.joint_names = list(joint_names)
    for i, t in enumerate(times):
        msg.points.append(trajectory_point(
            positions[i],
            None if velocities is None else velocities[i],
            None if accelerations is None else accelerations[i],
            int(round(float(t) * NS))))
    return msg


def joint_trajectory_positions(msg: JointTrajectory, joint_names: Sequence[str],
                               what: str = "the trajectory") -> np.ndarray:
    """Positions (N, len(joint_names)) of a JointTrajectory, columns matched by joint name.

    Raises MissingJointsError when one of ``joint_names`` is absent, ValueError (one line, naming
    ``what``) when a joint is listed twice, a point has the wrong number of positions, or a
    position is not finite. Extra joints of the message are ignored.
    """
    names = list(msg.joint_names)
    if len(set(names)) != len(names):
        raise ValueError(f"{what} lists a joint twice: {names}")
    index = {name: i for i, name in enumerate(names)}
    missing = [name for name in joint_names if name not in index]
    if missing:
        raise MissingJointsError(f"{what} has no {', '.join(missing)} (it lists {names})")
    columns = [index[name] for name in joint_names]
    rows = []
    for i, point in enumerate(msg.points):
        if len(point.positions) != len(names):
            raise ValueError(f"point {i} of {what} has {len(point.positions)} positions, "
                             f"expected {len(names)}")
        rows.append([point.positions[c] for c in columns])
    positions = np.array(rows, dtype=float).reshape(len(rows), len(columns))
    if not np.all(np.isfinite(positions)):
        raise ValueError(f"{what} contains non-finite positions")
    return positions
