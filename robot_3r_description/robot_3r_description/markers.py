"""Scene ⇄ visualization_msgs/MarkerArray, and the robot's link boxes as markers.

The lab's obstacle format on ``/obstacle_markers`` (lab5_facts.md §2): one CUBE marker per box,
namespace ``obstacles``, id = the scene's box id, frame ``world``, pose = box centre with identity
orientation, scale = the full edge lengths, colour orange (1.0, 0.64, 0.0, 1.0). The planners
read the scene back from that message, so both directions live here:

- :func:`scene_to_marker_array` / :func:`scene_from_marker_array`;
- :func:`apply_marker_updates`: edits (ADD/DELETE/DELETEALL) applied to a scene, the live scene
  that simple_obstacle_publisher takes on ``obstacle_updates``; :func:`describe_scene_change`;
- :func:`tool_goal_marker`: a planner's tool goal (``goal_position``) as a SPHERE;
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

from robot_3r_description.scene import DEFAULT_COLOR, Box, Scene

OBSTACLE_NS = "obstacles"
ROBOT_NS = "robot_links"
WORLD_FRAME = "world"
TOOL_GOAL_NS = "tool_goal"
#: amber, the renderer's goal colour
TOOL_GOAL_COLOR = (1.0, 0.757, 0.027, 1.0)

#: Link colours of the URDF materials (lab5_facts.md §1), used when drawing the arm.
LINK_COLORS = {
    "base_link": (0.2, 0.2, 0.2, 1.0),
    "link0": (0.0, 0.0, 0.0, 1.0),
    "link1": (0.8, 0.0, 0.0, 1.0),
    "link2": (0.0, 0.8, 0.0, 1.0),
    "link3": (0.0, 0.0, 0.8, 1.0),
}


def _color(rgba: Sequence[float] | np.ndarray) -> ColorRGBA:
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


def scene_to_marker_array(scene: Scene, stamp: Time | None = None,
                          clear_first: bool = False) -> MarkerArray:
    """The scene as /obstacle_markers: one CUBE per box, in the scene's order and ids.

    ``clear_first`` puts a DELETEALL marker (ns ``obstacles``) in front: RViz and Foxglove keep
    every marker until it is deleted, so a scene that lost a box must say so to a viewer; readers
    of this module (planners, renderer) apply the DELETEALL and then the boxes.
    """
    boxes = [box_marker(b, stamp) for b in scene.boxes]
    if clear_first:
        clear = Marker(action=Marker.DELETEALL, ns=OBSTACLE_NS)
        clear.header.frame_id = WORLD_FRAME
        if stamp is not None:
            clear.header.stamp = stamp
        boxes.insert(0, clear)
    return MarkerArray(markers=boxes)


def _marker_box(m: Marker, default_color=DEFAULT_COLOR) -> Box:
    """The Box of one ADD/MODIFY marker, or a one-line ValueError saying what is wrong with it."""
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
    if default_color is not None and m.color.a == 0.0:  # an unset colour would be invisible
        color = default_color
    return Box(int(m.id), center, size, np.array(color, float), WORLD_FRAME)


def _fmt(values) -> str:
    return "[" + ", ".join(f"{float(v):.3f}" for v in values) + "]"


def apply_marker_updates(scene: Scene, msg: MarkerArray, ns: str | None = None
                         ) -> tuple[Scene, list[str]]:
    """Apply a MarkerArray of edits to ``scene``: the live-scene protocol of obstacle_updates.

    In array order (as RViz applies a MarkerArray): DELETEALL removes every box, DELETE removes
    the box with that id, ADD (= MODIFY) adds a box or replaces (moves, resizes) the one with its
    id. ``ns`` None accepts any namespace (the id alone names a box). A marker without a colour
    (alpha 0) gets the scene's orange. All or nothing: a ValueError (one line, naming the
    marker) leaves ``scene`` as it was. Returns the new scene (kept boxes in their order, new ones
    appended) and one phrase per change, e.g. ``added obstacle 3 at [0.300, 0.000, 1.200]``.
    """
    boxes = {b.id: b for b in scene.boxes}
    changes: list[str] = []
    for m in msg.markers:
        if m.action == Marker.DELETEALL:
            if boxes:
                changes.append(f"removed all {len(boxes)} obstacles")
            boxes.clear()
            continue
        if ns is not None and m.ns != ns:
            continue
        if m.action == Marker.DELETE:
            if boxes.pop(int(m.id), None) is not None:
                changes.append(f"removed obstacle {m.id}")
            else:
                changes.append(f"obstacle {m.id} to delete does not exist")
            continue
        if m.action != Marker.ADD:
            raise ValueError(f"marker {m.ns}/{m.id}: action {m.action} is none of ADD/MODIFY (0), "
                             f"DELETE (2), DELETEALL (3)")
        box = _marker_box(m)
        old = boxes.get(box.id)
        if old is None:
            changes.append(f"added obstacle {box.id} at {_fmt(box.center)} size {_fmt(box.size)}")
        elif not (np.array_equal(old.center, box.center) and np.array_equal(old.size, box.size)):
            changes.append(f"moved obstacle {box.id} to {_fmt(box.center)} size {_fmt(box.size)}")
        boxes[box.id] = box
    return Scene(scene.name, tuple(boxes.values())), changes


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
        boxes[int(m.id)] = _marker_box(m, default_color=None)
    return Scene(name, tuple(boxes.values()))


def describe_scene_change(old: Scene, new: Scene) -> str:
    """What differs between two scenes, for a log line ('' if the boxes are the same)."""
    before = {b.id: b for b in old.boxes}
    after = {b.id: b for b in new.boxes}
    parts = [f"obstacle {i} added" for i in after if i not in before]
    parts += [f"obstacle {i} removed" for i in before if i not in after]
    parts += [f"obstacle {i} moved" for i in after if i in before and not (
        np.array_equal(before[i].center, after[i].center)
        and np.array_equal(before[i].size, after[i].size))]
    return ", ".join(parts)


def tool_goal_marker(position, stamp: Time | None = None, ns: str = TOOL_GOAL_NS,
                     diameter: float = 0.05) -> MarkerArray:
    """The tool goal (x, y, z in ``world``) as one SPHERE marker (amber, as the renderer's goal)."""
    m = Marker()
    m.header.frame_id = WORLD_FRAME
    if stamp is not None:
        m.header.stamp = stamp
    m.ns = ns
    m.id = 0
    m.type = Marker.SPHERE
    m.action = Marker.ADD
    x, y, z = (float(v) for v in position)
    m.pose.position = Point(x=x, y=y, z=z)
    m.pose.orientation = Quaternion(w=1.0)
    m.scale = Vector3(x=diameter, y=diameter, z=diameter)
    m.color = _color(TOOL_GOAL_COLOR)
    return MarkerArray(markers=[m])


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
