"""Messages ⇄ plain values for the via-point trajectory node (the one place rclpy types meet numpy).

* :func:`samples_to_joint_trajectory`: sampled trajectory → trajectory_msgs/JointTrajectory
  (positions, velocities and accelerations, so a joint trajectory controller interpolates each
  gap with a quintic that reproduces our cubic exactly).
* :func:`joint_trajectory_to_via_points`: a planner's JointTrajectory (its ``jsp_path``) → a
  (K+1, 3) array of via points in our joint order, with a clear ValueError for malformed input.
* :func:`via_point_marker_array`: the end-effector path (white LINE_STRIP) and the via points'
  end-effector positions (magenta spheres) as visualization_msgs/MarkerArray.

The message-family conversions they build on (Duration, JointState, JointTrajectory ⇄ arrays)
are robot_3r_description.ros_conversions, shared with the planners and the simulator.
"""
from __future__ import annotations

import math
from typing import Sequence

import numpy as np
from geometry_msgs.msg import Point
from std_msgs.msg import ColorRGBA
from trajectory_msgs.msg import JointTrajectory
from visualization_msgs.msg import Marker, MarkerArray

from robot_3r_description.polynomial import TrajectorySamples
from robot_3r_description.ros_conversions.time import NS
from robot_3r_description.ros_conversions.trajectory import joint_trajectory_positions, trajectory_to_msg

__all__ = [
    "samples_to_joint_trajectory",
    "joint_trajectory_to_via_points",
    "via_point_marker_array",
    "EE_PATH_NS",
    "VIA_SPHERES_NS",
]

EE_PATH_NS = "ee_path"
VIA_SPHERES_NS = "ee_path_spheres"
WHITE = (1.0, 1.0, 1.0, 1.0)
MAGENTA = (1.0, 0.0, 1.0, 1.0)


def samples_to_joint_trajectory(samples: TrajectorySamples, joint_names: Sequence[str],
                                frame_id: str = "") -> JointTrajectory:
    """A JointTrajectory with one point per sample; header stamp 0 means "start now" to the controller.

    The last point's velocity is written as exact zeros (a controller rejects a goal whose last
    velocity is not zero; round-off of the cubic could leave ~1e-17 there).
    """
    times = np.asarray(samples.times, dtype=float) - samples.times[0]
    if times.size and round(float(times.min()) * NS) < 0:
        raise ValueError(f"a trajectory time cannot be negative, got {float(times.min())}")
    velocities = np.array(samples.velocities, dtype=float)
    if len(velocities):
        velocities[-1] = 0.0
    return trajectory_to_msg(joint_names, times, samples.positions, velocities,
                             samples.accelerations, frame_id=frame_id)


def joint_trajectory_to_via_points(msg: JointTrajectory, joint_names: Sequence[str]) -> np.ndarray:
    """Positions of a planned JointTrajectory as via points, reordered to ``joint_names``.

    Raises ValueError (one line) for: no points, joint names that are not exactly ours (in any
    order), a point with the wrong number of positions, or non-finite positions.
    """
    names = list(msg.joint_names)
    if not msg.points:
        raise ValueError("the planned path has no points")
    if sorted(names) != sorted(joint_names) or len(set(names)) != len(names):
        raise ValueError(f"the planned path's joint names {names} do not match {list(joint_names)}")
    return joint_trajectory_positions(msg, joint_names, what="the planned path")


def _color(rgba) -> ColorRGBA:
    return ColorRGBA(r=float(rgba[0]), g=float(rgba[1]), b=float(rgba[2]), a=float(rgba[3]))


def _point(xyz) -> Point:
    return Point(x=float(xyz[0]), y=float(xyz[1]), z=float(xyz[2]))


def via_point_marker_array(ee_path, via_ee, frame_id: str, scale: float, stamp=None) -> MarkerArray:
    """The lab's via-point markers: ns ``ee_path`` id 0, a white LINE_STRIP through ``ee_path``
    (width 0.3·scale), and ns ``ee_path_spheres`` ids 1..K+1, magenta spheres of diameter
    ``scale`` at ``via_ee``. All in ``frame_id`` (the node's marker_frame).
    """
    if not (math.isfinite(scale) and scale > 0):
        raise ValueError(f"marker scale must be positive, got {scale}")
    markers = MarkerArray()
    line = Marker()
    line.header.frame_id = frame_id
    if stamp is not None:
        line.header.stamp = stamp
    line.ns, line.id = EE_PATH_NS, 0
    line.type, line.action = Marker.LINE_STRIP, Marker.ADD
    line.pose.orientation.w = 1.0
    line.scale.x = 0.3 * scale
    line.color = _color(WHITE)
    line.points = [_point(p) for p in np.asarray(ee_path)]
    markers.markers.append(line)
    for k, position in enumerate(np.asarray(via_ee), start=1):
        sphere = Marker()
        sphere.header = line.header
        sphere.ns, sphere.id = VIA_SPHERES_NS, k
        sphere.type, sphere.action = Marker.SPHERE, Marker.ADD
        sphere.pose.position = _point(position)
        sphere.pose.orientation.w = 1.0
        sphere.scale.x = sphere.scale.y = sphere.scale.z = float(scale)
        sphere.color = _color(MAGENTA)
        markers.markers.append(sphere)
    return markers
