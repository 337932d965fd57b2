"""Scene ⇄ visualization_msgs/MarkerArray, and the robot's link boxes as markers.

The lab's obstacle format on ``/obstacle_markers`` (lab5_facts.md §2): one CUBE marker per box,
namespace ``obstacles``, id = the scene's box id, frame ``world``, pose = box centre with identity
orientation, scale = the full edge lengths, colour orange (1.0, 0.64, 0.0, 1.0). The planners
read the scene back from that message, so both directions live here:

- :func:`scene_to_marker_array` / :func:`scene_from_marker_array`;
- :func:`robot_link_markers`: one CUBE per collision box of the arm at a configuration q, posed
  by forward kinematics (viewers without TF, e.g. an MCAP file in Foxglove, still see the arm).
"""
from __future__ import annotations

from typing import Sequence

import numpy as np
from builtin_interfaces.msg import Time
from geometry_msgs.msg import Point, Pose, Quaternion, Vector3
from std_msgs.msg import ColorRGBA
from visualization_msgs.msg import Marker, MarkerArray

from robot_3r_description.scene import Box, Scene

OBSTACLE_NS = "obstacles"
ROBOT_NS = "robot_links"
WORLD_FRAME = "world"

#: Link colours of the URDF materials (lab5_facts.md §1), used when drawing the arm.
LINK_COLORS = {
    "base_link": (0.2, 0.2, 0.2, 1.0),
    "link0": (0.0, 0.0, 0.0, 1.0),
    "link1": (0.8, 0.0, 0.0, 1.0),
    "link2": (0.0, 0.8, 0.0, 1.0),
    "link3": (0.0, 0.0, 0.8, 1.0),
}


def _color(rgba: Sequence[float]) -> ColorRGBA:
    r, g, b, a = (float(x) for x in rgba)
    return ColorRGBA(r=r, g=g, b=b, a=a)


def quaternion_from_matrix(rotation: np.ndarray) -> Quaternion:
    """Unit quaternion of a 3x3 rotation matrix (Shepperd's method: divide by the largest of
    w, x, y, z to stay accurate near 180°). Returns geometry_msgs/Quaternion (x, y, z, w)."""
    m = np.asarray(rotation, float)
    trace = m[0, 0] + m[1, 1] + m[2, 2]
    if trace > 0.0:
        s = 2.0 * np.sqrt(trace + 1.0)
        w, x, y, z = 0.25 * s, (m[2, 1] - m[1, 2]) / s, (m[0, 2] - m[2, 0]) / s, \
            (m[1, 0] - m[0, 1]) / s
    elif m[0, 0] > m[1, 1] and m[0, 0] > m[2, 2]:
        s = 2.0 * np.sqrt(1.0 + m[0, 0] - m[1, 1] - m[2, 2])
        w, x, y, z = (m[2, 1] - m[1, 2]) / s, 0.25 * s, (m[0, 1] + m[1, 0]) / s, \
            (m[0, 2] + m[2, 0]) / s
    elif m[1, 1] > m[2, 2]:
        s = 2.0 * np.sqrt(1.0 + m[1, 1] - m[0, 0] - m[2, 2])
        w, x, y, z = (m[0, 2] - m[2, 0]) / s, (m[0, 1] + m[1, 0]) / s, 0.25 * s, \
            (m[1, 2] + m[2, 1]) / s
    else:
        s = 2.0 * np.sqrt(1.0 + m[2, 2] - m[0, 0] - m[1, 1])
        w, x, y, z = (m[1, 0] - m[0, 1]) / s, (m[0, 2] + m[2, 0]) / s, (m[1, 2] + m[2, 1]) / s, \
            0.25 * s
    if w < 0.0:  # one canonical sign
        w, x, y, z = -w, -x, -y, -z
    return Quaternion(x=float(x), y=float(y), z=float(z), w=float(w))


def box_marker(box: Box, stamp: Time | None = None, ns: str = OBSTACLE_NS) -> Marker:
    """One obstacle as the lab's CUBE marker."""
    m = Marker()
    m.header.frame_id = box.frame or WORLD_FRAME
    if stamp is not None:
        m.header.stamp = stamp
    m.ns = ns
    m.id = int(box.id)
    m.type = Marker.CUBE
    m.action = Marker.ADD
    cx, cy, cz = (float(v) for v in box.center)
    m.pose = Pose()
    m.pose.position = Point(x=cx, y=cy, z=cz)
    m.pose.orientation = Quaternion(w=1.0)
    sx, sy, sz = (float(v) for v in box.size)
    m.scale = Vector3(x=sx, y=sy, z=sz)
    m.color = _color(box.color)
    return m


def scene_to_marker_array(scene: Scene, stamp: Time | None = None) -> MarkerArray:
    """The scene as /obstacle_markers: one CUBE per box, in the scene's order and ids."""
    return MarkerArray(markers=[box_marker(b, stamp) for b in scene.boxes])


def scene_from_marker_array(msg: MarkerArray, name: str = "obstacle_markers",
                            ns: str | None = OBSTACLE_NS) -> Scene:
    """Read a scene back from CUBE markers (namespace ``ns``; None = any namespace).

    DELETEALL clears what came before it in the array, DELETE removes one id, ADD/MODIFY adds
    or replaces. Markers must be axis-aligned CUBEs in frame ``world`` with positive sizes; a
    ValueError (one line) says which marker is not.
    """
    boxes: dict[int, Box] = {}
    for m in msg.markers:
        if m.action == Marker.DELETEALL:
            boxes.clear()
            continue
        if ns is not None and m.ns != ns:
            continue
        if m.action == Marker.DELETE:
            boxes.pop(m.id, None)
            continue
        where = f"marker {m.ns}/{m.id}"
        if m.type != Marker.CUBE:
            raise ValueError(f"{where}: only CUBE markers describe obstacles (type {m.type})")
        frame = m.header.frame_id or WORLD_FRAME
        if frame.lstrip("/") != WORLD_FRAME:
            raise ValueError(f"{where}: frame {frame!r}, expected {WORLD_FRAME!r}")
        q = m.pose.orientation
        norm = np.sqrt(q.x ** 2 + q.y ** 2 + q.z ** 2 + q.w ** 2)
        if norm == 0.0 or max(abs(q.x), abs(q.y), abs(q.z)) / norm > 1e-6:
            raise ValueError(f"{where}: rotated boxes are not supported (orientation "
                             f"{q.x:g}, {q.y:g}, {q.z:g}, {q.w:g})")
        size = np.array([m.scale.x, m.scale.y, m.scale.z], float)
        center = np.array([m.pose.position.x, m.pose.position.y, m.pose.position.z], float)
        if not (np.all(np.isfinite(size)) and np.all(size > 0) and np.all(np.isfinite(center))):
            raise ValueError(f"{where}: needs finite centre and positive size, got centre "
                             f"{center.tolist()} size {size.tolist()}")
        color = (m.color.r, m.color.g, m.color.b, m.color.a)
        boxes[int(m.id)] = Box(int(m.id), center, size, np.array(color, float), WORLD_FRAME)
    return Scene(name, tuple(boxes.values()))


def robot_link_markers(robot, q, frame_id: str = WORLD_FRAME, stamp: Time | None = None,
                       ns: str = ROBOT_NS, alpha: float = 1.0) -> MarkerArray:
    """The arm's collision boxes at configuration ``q`` as CUBE markers (ids 0.. in
    ``robot.link_boxes`` order, URDF colours). Pose of box k: T_world_link(q) · T_origin(k)."""
    poses = robot.link_box_poses(np.asarray(q, float))[0]  # (n_boxes, 4, 4)
    out = MarkerArray()
    for k, (box, pose) in enumerate(zip(robot.link_boxes, poses)):
        m = Marker()
        m.header.frame_id = frame_id
        if stamp is not None:
            m.header.stamp = stamp
        m.ns = ns
        m.id = k
        m.type = Marker.CUBE
        m.action = Marker.ADD
        px, py, pz = (float(v) for v in pose[:3, 3])
        m.pose.position = Point(x=px, y=py, z=pz)
        m.pose.orientation = quaternion_from_matrix(pose[:3, :3])
        sx, sy, sz = (float(v) for v in box.size)
        m.scale = Vector3(x=sx, y=sy, z=sz)
        rgba = list(LINK_COLORS.get(box.link, (0.6, 0.6, 0.6, 1.0)))
        rgba[3] = alpha
        m.color = _color(rgba)
        m.text = box.link
        out.markers.append(m)
    return out
