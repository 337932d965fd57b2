"""simple_obstacle_publisher: the planners' scene as CUBE markers on /obstacle_markers.

Same topic, namespace, ids, frame and colour as the lab's node (lab5_facts.md §2), so the lab's
RViz configs and planners work unchanged. The message is latched (transient_local): a planner or
viewer that starts later still receives it.

Which scene: ``scene_file`` (a YAML scene, see robot_3r_description/scenes/README.md) if given,
else ``is_dense`` picks the lab's 10-post ring (true) or its 2 posts (false).
"""
from __future__ import annotations

import argparse
import sys

from rcl_interfaces.msg import FloatingPointRange, ParameterDescriptor
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from visualization_msgs.msg import MarkerArray

from robot_3r_description.scene import SceneError, load_scene
from robot_3r_planners.nodes._entry import run_single_node
from robot_3r_planners.markers import scene_to_marker_array

TOPIC = "/obstacle_markers"
LATCHED_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=1,
                         reliability=ReliabilityPolicy.RELIABLE,
                         durability=DurabilityPolicy.TRANSIENT_LOCAL)


class ObstaclePublisher(Node):
    """Publishes the scene once (latched), and again every ``republish_period`` s if > 0."""

    def __init__(self, **kwargs):
        super().__init__("simple_obstacle_publisher", **kwargs)
        self.declare_parameter("is_dense", False, ParameterDescriptor(
            description="false: the lab's 2 posts; true: the 10-post ring (ignored if "
                        "scene_file is set)"))
        self.declare_parameter("scene_file", "", ParameterDescriptor(
            description="path of a YAML scene file (or 'sparse'/'dense'); overrides is_dense"))
        self.declare_parameter("republish_period", 0.0, ParameterDescriptor(
            description="seconds between re-publications (0 = publish once; the topic is latched)",
            floating_point_range=[FloatingPointRange(from_value=0.0, to_value=3600.0)]))
        scene_file = self.get_parameter("scene_file").value.strip()
        dense = self.get_parameter("is_dense").value
        # SceneError (one line, naming the file) propagates to main().
        self.scene = load_scene(scene_file if scene_file else ("dense" if dense else "sparse"))
        self._pub = self.create_publisher(MarkerArray, TOPIC, LATCHED_QOS)
        self._publish()
        self.get_logger().info(f"Published {len(self.scene)} obstacle markers")
        period = self.get_parameter("republish_period").value
        if period > 0.0:
            self.create_timer(period, self._publish)

    def _publish(self) -> None:
        self._pub.publish(scene_to_marker_array(self.scene, self.get_clock().now().to_msg()))


def build_parser() -> argparse.ArgumentParser:
    return argparse.ArgumentParser(
        prog="simple_obstacle_publisher",
        description="Publish the obstacle scene as visualization_msgs/MarkerArray on "
                    "/obstacle_markers (CUBE markers, ns 'obstacles', frame 'world', latched).",
        epilog="ROS parameters (--ros-args -p name:=value):\n"
               "  is_dense          false: 2 posts (default); true: the 10-post ring\n"
               "  scene_file        YAML scene file; overrides is_dense (default: '')\n"
               "  republish_period  s between re-publications, 0 = once (default: 0.0)\n\n"
               "examples:\n"
               "  simple_obstacle_publisher --ros-args -p is_dense:=true\n"
               "  simple_obstacle_publisher --ros-args -p scene_file:=my_scene.yaml",
        formatter_class=argparse.RawDescriptionHelpFormatter)


def main(args=None) -> int:
    return run_single_node("simple_obstacle_publisher", ObstaclePublisher, build_parser(), (SceneError,), args)

if __name__ == "__main__":
    sys.exit(main())
