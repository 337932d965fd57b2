"""robot_geom_publisher: /robot_description and the arm's link boxes as markers.

- ``/robot_description`` (std_msgs/String, latched): the package URDF, for RViz's RobotModel
  and robot_state_publisher.
- ``/robot_link_markers`` (visualization_msgs/MarkerArray): one CUBE per collision box
  (base_link, link0..link3) posed by forward kinematics at the latest ``/joint_states``
  (matched by joint name), at most ``marker_rate`` Hz and only when the arm moved. Viewers
  without TF, such as an MCAP file opened in Foxglove, show the arm moving from these.

Unlike the lab's node (which piled up timers and only knew the zero configuration, lab5_facts
§3), the geometry follows the arm.
"""
from __future__ import annotations

import sys

import numpy as np
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import JointState
from std_msgs.msg import String
from visualization_msgs.msg import MarkerArray

from robot_3r_description.markers import robot_link_markers
from robot_3r_description.model import RobotModelError, load_robot
from robot_3r_description.node_main import NodeArgumentParser, run_node
from robot_3r_description.parameters import ParamSpec, declare_parameters
from robot_3r_description.ros_conversions.joint_state import MissingJointsError, joint_state_to_q

LATCHED_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=1,
                         reliability=ReliabilityPolicy.RELIABLE,
                         durability=DurabilityPolicy.TRANSIENT_LOCAL)
MARKER_TOPIC = "/robot_link_markers"

#: What the node declares; ``--help`` lists the same rows.
PARAMETERS = (
    ParamSpec("urdf_file", "", "URDF to publish (default: the package's robot_3r.urdf)"),
    ParamSpec("marker_rate", 20.0,
              "maximum Hz of /robot_link_markers (published only when the arm moved)",
              low=0.1, high=1000.0),
    ParamSpec("frame_id", "world", "frame of the link markers"),
)


class RobotGeomPublisher(Node):
    """See the module docstring."""

    def __init__(self, **kwargs):
        super().__init__("robot_geom_publisher", **kwargs)
        values = declare_parameters(self, PARAMETERS)
        urdf = values["urdf_file"].strip()
        self.robot = load_robot(urdf or None)  # RobotModelError propagates to main()
        self._frame = values["frame_id"]
        self._description_pub = self.create_publisher(String, "/robot_description", LATCHED_QOS)
        self._description_pub.publish(String(data=self.robot.urdf_xml))
        self._marker_pub = self.create_publisher(MarkerArray, MARKER_TOPIC, LATCHED_QOS)
        self._q: np.ndarray | None = None
        self._drawn: np.ndarray | None = None
        self._problem = ""
        self.create_subscription(JointState, "/joint_states", self._on_joint_state, 10)
        self.create_timer(1.0 / values["marker_rate"], self._publish_markers)
        links = [box.link for box in self.robot.link_boxes]
        self.get_logger().info(
            f"Publishing robot geometry for {self.robot.name} with {len(links)} links: {links}")

    def _on_joint_state(self, msg: JointState) -> None:
        try:
            self._q = joint_state_to_q(msg, self.robot.joint_names)
        except MissingJointsError as exc:
            problem = f"Ignoring a joint state: {exc}"
            if problem != self._problem:
                self._problem = problem
                self.get_logger().warning(problem)

    def _publish_markers(self) -> None:
        if self._q is None or (self._drawn is not None and np.array_equal(self._q, self._drawn)):
            return
        self._drawn = self._q.copy()
        self._marker_pub.publish(robot_link_markers(
            self.robot, self._drawn, self._frame, self.get_clock().now().to_msg()))


def build_parser() -> NodeArgumentParser:
    return NodeArgumentParser(
        "robot_geom_publisher",
        "Publish /robot_description (latched) and the arm's collision boxes as CUBE markers on "
        "/robot_link_markers at the current /joint_states.",
        PARAMETERS, examples=["robot_geom_publisher --ros-args -p marker_rate:=10.0"],
        ros_args_example="--ros-args -p marker_rate:=10.0")


def main(args=None) -> int:
    return run_node("robot_geom_publisher", RobotGeomPublisher, build_parser(), args=args,
                    user_errors=(RobotModelError,))

if __name__ == "__main__":
    sys.exit(main())
