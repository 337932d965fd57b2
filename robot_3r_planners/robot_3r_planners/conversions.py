"""Conversions between ROS messages and the planners' plain values (numpy arrays).

All message building and reading of the planner nodes lives here, so callbacks stay short and the
conversions can be tested on their own:

* :func:`joint_state_to_q`: sensor_msgs/JointState → start configuration, matched **by joint name**
  (the lab's node took ``msg.position`` in message order, which breaks as soon as a publisher lists
  the joints in another order or adds a gripper joint).
* :func:`path_to_joint_trajectory`: joint-space path → trajectory_msgs/JointTrajectory, one point per
  waypoint, timed so that no joint exceeds a fraction of its velocity limit.
* :func:`joint_trajectory_to_path`: the inverse (joint order taken from the message's names).
* :func:`ee_path_msg`: tool poses (4×4 transforms) → nav_msgs/Path.
"""

from __future__ import annotations

from typing import Sequence

import numpy as np
from builtin_interfaces.msg import Duration, Time
from geometry_msgs.msg import Pose, PoseStamped
from nav_msgs.msg import Path
from sensor_msgs.msg import JointState
from std_msgs.msg import Header
from trajectory_msgs.msg import JointTrajectory, JointTrajectoryPoint

from robot_3r_description.markers import quaternion_from_matrix

__all__ = [
    "MissingJointsError",
    "joint_state_to_q",
    "segment_durations",
    "duration_msg",
    "duration_to_seconds",
    "path_to_joint_trajectory",
    "joint_trajectory_to_path",
    "ee_path_msg",
]

#: Shortest duration given to a segment (s), so time_from_start strictly increases even when two
#: consecutive waypoints coincide (a trajectory controller rejects equal times).
MIN_SEGMENT_DURATION = 0.01


class MissingJointsError(ValueError):
    """A JointState lacks one of the arm's joints (or its position)."""


def joint_state_to_q(msg: JointState, joint_names: Sequence[str]) -> np.ndarray:
    """Positions of ``joint_names`` (in that order) from a JointState, matched by name."""
    index = {name: i for i, name in enumerate(msg.name)}
    missing = [name for name in joint_names if name not in index]
    if missing:
        raise MissingJointsError(
            f"joint_states has no {', '.join(missing)} (it lists {list(msg.name)})")
    if len(msg.position) < len(msg.name):
        raise MissingJointsError(
            f"joint_states lists {len(msg.name)} joints but only {len(msg.position)} positions")
    q = np.array([msg.position[index[name]] for name in joint_names], dtype=float)
    if not np.all(np.isfinite(q)):
        raise MissingJointsError(f"joint_states has non-finite positions {q.tolist()}")
    return q


def duration_msg(seconds: float) -> Duration:
    """builtin_interfaces/Duration from seconds (nanoseconds rounded, carried into sec)."""
    total_ns = int(round(float(seconds) * 1e9))
    return Duration(sec=total_ns // 1_000_000_000, nanosec=total_ns % 1_000_000_000)


def duration_to_seconds(duration: Duration) -> float:
    return duration.sec + duration.nanosec * 1e-9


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
    msg = JointTrajectory()
    msg.header = Header(frame_id=frame_id)
    if stamp is not None:
        msg.header.stamp = stamp
    msg.joint_names = list(joint_names)
    for q, t in zip(path, times):
        msg.points.append(JointTrajectoryPoint(positions=[float(v) for v in q],
                                               time_from_start=duration_msg(t)))
    return msg


def joint_trajectory_to_path(msg: JointTrajectory, joint_names: Sequence[str]) -> np.ndarray:
    """Waypoints (N, len(joint_names)) of a JointTrajectory, columns matched by joint name."""
    index = {name: i for i, name in enumerate(msg.joint_names)}
    missing = [name for name in joint_names if name not in index]
    if missing:
        raise MissingJointsError(f"trajectory has no {', '.join(missing)}")
    columns = [index[name] for name in joint_names]
    return np.array([[point.positions[c] for c in columns] for point in msg.points], dtype=float)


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
