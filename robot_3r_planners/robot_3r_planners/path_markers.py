"""RViz markers of a planned path, with the lab's namespaces and colours.

``planned_jsp_path_markers``: every waypoint drawn as the robot's five collision boxes (base_link,
link0, link1, link2, link3), namespace ``path_wp_<k>``, ids 0..4, frame ``base_link``. Colours follow
the lab (lab5_facts §4.3):

========================  ===========================================  ==========================
waypoint                  link1, link2, link3                          base_link / link0
========================  ===========================================  ==========================
start (k = 0)             purple (0.61624, 0.53967, 0.99264, 1)        grey (0.2, 0.2, 0.2, 1) /
goal (last)               blue (0.122, 0.467, 0.706, 1)                black (0, 0, 0, 1)
intermediate              link1 blue (opaque); link2, link3 black at
                          alpha 0.16 (a faint trail of the arm)
========================  ===========================================  ==========================

``ee_path_marker``: the tool_link path as one LINE_STRIP (namespace ``ee_path``, id 0, width 0.015),
green for RRT*, magenta for Informed RRT*.

Each array starts with a DELETEALL marker, so a new plan never leaves waypoints of an older, longer
path behind in RViz. Markers are persistent (lifetime 0).
"""

from __future__ import annotations

from typing import Sequence

import numpy as np
from geometry_msgs.msg import Point
from std_msgs.msg import ColorRGBA, Header
from visualization_msgs.msg import Marker, MarkerArray

from robot_3r_description.markers import robot_link_markers

__all__ = [
    "START_COLOR",
    "GOAL_COLOR",
    "INTERMEDIATE_COLOR",
    "BASE_COLOR",
    "LINK0_COLOR",
    "RRT_STAR_EE_COLOR",
    "INFORMED_EE_COLOR",
    "EE_LINE_WIDTH",
    "waypoint_colors",
    "planned_jsp_path_markers",
    "ee_path_marker",
    "clear_markers",
]

START_COLOR = (0.61624, 0.53967, 0.99264, 1.0)
GOAL_COLOR = (0.122, 0.467, 0.706, 1.0)
INTERMEDIATE_COLOR = (0.0, 0.0, 0.0, 0.16)
BASE_COLOR = (0.2, 0.2, 0.2, 1.0)
LINK0_COLOR = (0.0, 0.0, 0.0, 1.0)
RRT_STAR_EE_COLOR = (0.0, 1.0, 0.0, 1.0)
INFORMED_EE_COLOR = (1.0, 0.0, 1.0, 1.0)
EE_LINE_WIDTH = 0.015

_FIXED_COLORS = {"base_link": BASE_COLOR, "link0": LINK0_COLOR}


def _rgba(color: Sequence[float]) -> ColorRGBA:
    r, g, b, a = (float(c) for c in color)
    return ColorRGBA(r=r, g=g, b=b, a=a)


def waypoint_colors(index: int, count: int, link_names: Sequence[str]) -> list[tuple]:
    """RGBA of each link box of waypoint ``index`` out of ``count`` (lab colours, see module doc)."""
    colors = []
    for link in link_names:
        if link in _FIXED_COLORS:
            colors.append(_FIXED_COLORS[link])
        elif index == 0:
            colors.append(START_COLOR)
        elif index == count - 1:
            colors.append(GOAL_COLOR)
        elif link == "link1":
            colors.append(GOAL_COLOR)
        else:
            colors.append(INTERMEDIATE_COLOR)
    return colors


def clear_markers(frame_id: str = "base_link", stamp=None) -> Marker:
    """A DELETEALL marker (removes what this topic drew before), stamped like its array."""
    header = Header(frame_id=frame_id)
    if stamp is not None:
        header.stamp = stamp
    return Marker(header=header, action=Marker.DELETEALL)


def planned_jsp_path_markers(robot, path: np.ndarray, frame_id: str = "base_link",
                             stamp=None) -> MarkerArray:
    """Link-box CUBE markers for every waypoint of ``path`` ((N, 3) joint configurations).

    The boxes of one waypoint are the arm's link markers (:func:`robot_3r_description.markers.
    robot_link_markers`, posed by forward kinematics) in namespace ``path_wp_<k>``, recoloured.
    """
    path = np.atleast_2d(np.asarray(path, dtype=float))
    array = MarkerArray(markers=[clear_markers(frame_id, stamp)])
    names = [box.link for box in robot.link_boxes]
    for k, q in enumerate(path):
        boxes = robot_link_markers(robot, q, frame_id, stamp, ns=f"path_wp_{k}")
        for marker, color in zip(boxes.markers, waypoint_colors(k, len(path), names)):
            marker.color = _rgba(color)
            marker.text = ""
            array.markers.append(marker)
    return array


def ee_path_marker(points: np.ndarray, color: Sequence[float] = RRT_STAR_EE_COLOR,
                   frame_id: str = "base_link", stamp=None) -> MarkerArray:
    """LINE_STRIP through the tool positions ``points`` ((N, 3), metres)."""
    header = Header(frame_id=frame_id)
    if stamp is not None:
        header.stamp = stamp
    marker = Marker(header=header, ns="ee_path", id=0, type=Marker.LINE_STRIP, action=Marker.ADD)
    marker.pose.orientation.w = 1.0
    marker.scale.x = EE_LINE_WIDTH
    marker.color = _rgba(color)
    marker.points = [Point(x=float(p[0]), y=float(p[1]), z=float(p[2]))
                     for p in np.asarray(points, dtype=float)]
    return MarkerArray(markers=[clear_markers(frame_id, stamp), marker])
