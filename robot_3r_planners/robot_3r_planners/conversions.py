"""Conversions between ROS messages and the planners' plain values (numpy arrays).

All message building and reading of the planner nodes lives here, so callbacks stay short and the
conversions can be tested on their own:

* :func:`path_to_joint_trajectory`: joint-space path → trajectory_msgs/JointTrajectory, one point per
  waypoint, timed so that no joint exceeds a fraction of its velocity limit (the inverse is
  :func:`robot_3r_description.ros_conversions.trajectory.joint_trajectory_positions`).
* :func:`ee_path_msg`: tool poses (4×4 transforms) → nav_msgs/Path.

The start configuration comes from :func:`joint_state_to_q` (sensor_msgs/JointState matched **by
joint name**: the lab's node took ``msg.position`` in message order, which breaks as soon as a
publisher lists the joints in another order or adds a gripper joint); it and the Duration helpers
are robot_3r_description.ros_conversions, named here for the planner node.
"""

from __future__ import annotations

from typing import Sequence

import numpy as np
from builtin_interfaces.msg import Time
from geometry_msgs.msg import Pose, PoseStamped
from nav_msgs.msg import Path
from std_msgs.msg import Header
from trajectory_msgs.msg import JointTrajectory

from robot_3r_description.markers import quaternion_from_matrix
from robot_3r_description.ros_conversions.joint_state import MissingJointsError, joint_state_to_q
from robot_3r_description.ros_conversions.time import duration_to_seconds, time_to_ns
from robot_3r_description.ros_conversions.trajectory import trajectory_to_msg

__all__ = [
    "MissingJointsError",
    "joint_state_to_q",
    "segment_durations",
    "duration_to_seconds",
    "path_to_joint_trajectory",
    "ee_path_msg",
]

#: Shortest duration given to a segment (s), so time_from_start strictly increases even when two
#: consecutive waypoints coincide (a trajectory controller rejects equal times).
MIN_SEGMENT_DURATION = 0.01


def segment_durations(path: np.ndarray, velocity_limit: Sequence[float],
                      scaling: float) -> np.ndarray:
    """Duration of each path segment when every joint moves at most ``scaling · v_max``.

    For segment k: T_k = max_j |q_{k+1,j} − q_{k,j}| / (scaling · v_max,j), at least
    :data:`MIN_SEGMENT_DURATION`. Returns an array of ``len(path) − 1`` durations (s).
    """
    path = np.asarray(path, dtype=float)
    speed = float(scaling) * np.asarray(velocity_limit, dtype=float)
    if path.shape[0] < 2:
        return np.zeros(0)
    per_joint = np.abs(np.diff(path, axis=0)) / speed
    return np.maximum(per_joint.max(axis=1), MIN_SEGMENT_DURATION)


def path_to_joint_trajectory(path: np.ndarray, joint_names: Sequence[str],
                             velocity_limit: Sequence[float], scaling: float = 0.5,
                             stamp: Time | None = None,
                             frame_id: str = "base_link") -> JointTrajectory:
    """JointTrajectory with one point per waypoint; ``time_from_start`` from :func:`segment_durations`.

    Only positions are filled in: a trajectory controller interpolates between the points. The
    header stamp stays zero unless given (zero means "start now" to a controller).
    """
    path = np.asarray(path, dtype=float)
    times = np.concatenate([[0.0], np.cumsum(segment_durations(path, velocity_limit, scaling))])
    return trajectory_to_msg(joint_names, times, path,
                             stamp_ns=0 if stamp is None else time_to_ns(stamp), frame_id=frame_id)


def ee_path_msg(transforms: np.ndarray, frame_id: str = "base_link",
                stamp: Time | None = None) -> Path:
    """nav_msgs/Path of tool poses given as (N, 4, 4) homogeneous transforms."""
    header = Header(frame_id=frame_id)
    if stamp is not None:
        header.stamp = stamp
    msg = Path(header=header)
    for transform in np.asarray(transforms, dtype=float):
        pose = Pose()
        pose.position.x, pose.position.y, pose.position.z = (float(v) for v in transform[:3, 3])
        pose.orientation = quaternion_from_matrix(transform[:3, :3])
        msg.poses.append(PoseStamped(header=header, pose=pose))
    return msg
