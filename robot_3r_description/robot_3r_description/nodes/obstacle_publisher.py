"""simple_obstacle_publisher: the scene as CUBE markers on /obstacle_markers.

Same topic, namespace, ids, frame and colour as the lab's node (lab5_facts.md §2), so the lab's
RViz configs and planners work unchanged. The message is latched (transient_local): a planner or
viewer that starts later still receives it.

Which scene: ``scene_file`` (a YAML scene, see robot_3r_description/scenes/README.md) if given,
else ``is_dense`` picks the lab's 10-post ring (true) or its 2 posts (false).

A live scene (as MoveIt's planning scene): boxes are added, moved or removed at run time by
publishing a visualization_msgs/MarkerArray on ``obstacle_updates`` (the same CUBE markers, frame
``world``): ADD/MODIFY adds a box or replaces the one with that id, DELETE removes an id,
DELETEALL removes every box; the markers are applied in array order, all or nothing. The node
then re-publishes the whole scene, latched, on /obstacle_markers with a DELETEALL marker in front
(so RViz and Foxglove drop removed boxes), and logs what changed. The planners replan when the
scene changes under their plan; via_point_trajectory aborts a goal whose rest now collides.

    ros2 topic pub --once /obstacle_updates visualization_msgs/msg/MarkerArray \
      "{markers: [{header: {frame_id: world}, ns: obstacles, id: 3, type: 1, action: 0,
        pose: {position: {x: 0.3, y: 0.3, z: 1.2}, orientation: {w: 1.0}},
        scale: {x: 0.1, y: 0.1, z: 0.1}}]}"
"""
from __future__ import annotations

import sys

from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from visualization_msgs.msg import MarkerArray

from robot_3r_description.markers import apply_marker_updates, scene_to_marker_array
from robot_3r_description.node_main import NodeArgumentParser, run_node
from robot_3r_description.parameters import ParamSpec, declare_parameters
from robot_3r_description.scene import SceneError, load_scene

TOPIC = "/obstacle_markers"
#: Edits of the scene (relative name: /obstacle_updates in the root namespace).
UPDATE_TOPIC = "obstacle_updates"
LATCHED_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=1,
                         reliability=ReliabilityPolicy.RELIABLE,
                         durability=DurabilityPolicy.TRANSIENT_LOCAL)

#: What the node declares; ``--help`` lists the same rows.
PARAMETERS = (
    ParamSpec("is_dense", False, "false: the lab's 2 posts; true: the 10-post ring (ignored if "
                                 "scene_file is set)"),
    ParamSpec("scene_file", "", "path of a YAML scene file (or 'sparse'/'dense'); overrides is_dense"),
    ParamSpec("republish_period", 0.0,
              "seconds between re-publications (0 = publish once; the topic is latched)",
              low=0.0, high=3600.0),
)


class ObstaclePublisher(Node):
    """Publishes the scene once (latched), and again every ``republish_period`` s if > 0."""

    def __init__(self, **kwargs):
        super().__init__("simple_obstacle_publisher", **kwargs)
        values = declare_parameters(self, PARAMETERS)
        scene_file = values["scene_file"].strip()
        dense = values["is_dense"]
        # SceneError (one line, naming the file) propagates to main().
        self.scene = load_scene(scene_file if scene_file else ("dense" if dense else "sparse"))
        self._pub = self.create_publisher(MarkerArray, TOPIC, LATCHED_QOS)
        self._edited = False  # after the first edit every publication starts with DELETEALL
        # volatile + reliable: matches `ros2 topic pub` and latched publishers alike
        self._updates = self.create_subscription(MarkerArray, UPDATE_TOPIC, self._on_update,
                                                 QoSProfile(depth=10,
                                                            reliability=ReliabilityPolicy.RELIABLE))
        self._publish()
        self.get_logger().info(f"Published {len(self.scene)} obstacle markers")
        period = values["republish_period"]
        if period > 0.0:
            self.create_timer(period, self._publish)

    def _publish(self) -> None:
        self._pub.publish(scene_to_marker_array(self.scene, self.get_clock().now().to_msg(),
                                                clear_first=self._edited))

    def _on_update(self, msg: MarkerArray) -> None:
        """Apply one edit message (all or nothing) and re-publish the scene if it changed."""
        topic = self._updates.topic_name
        try:
            scene, changes = apply_marker_updates(self.scene, msg)
        except ValueError as exc:
            self.get_logger().warning(f"Ignoring an update on {topic}: {exc}")
            return
        if scene.ids == self.scene.ids and all(
                (a.center == b.center).all() and (a.size == b.size).all() and (a.color == b.color).all()
                for a, b in zip(scene.boxes, self.scene.boxes)):
            self.get_logger().info(f"Update on {topic} changes nothing"
                                   + (f" ({'; '.join(changes)})" if changes else ""))
            return
        self.scene, self._edited = scene, True
        self._publish()
        self.get_logger().info(f"Scene updated ({'; '.join(changes) or 'colours'}): published "
                               f"{len(scene)} obstacle markers on {TOPIC}")


def build_parser() -> NodeArgumentParser:
    return NodeArgumentParser(
        "simple_obstacle_publisher",
        "Publish the obstacle scene as visualization_msgs/MarkerArray on /obstacle_markers "
        "(CUBE markers, ns 'obstacles', frame 'world', latched).",
        PARAMETERS,
        examples=["simple_obstacle_publisher --ros-args -p is_dense:=true",
                  "simple_obstacle_publisher --ros-args -p scene_file:=my_scene.yaml"],
        notes="live scene: publish MarkerArray edits on /obstacle_updates (CUBE markers, frame "
              "world; ADD/MODIFY adds or moves the box with that id, DELETE removes it, "
              "DELETEALL removes all); the scene is re-published on /obstacle_markers.",
        ros_args_example="--ros-args -p is_dense:=true")


def main(args=None) -> int:
    return run_node("simple_obstacle_publisher", ObstaclePublisher, build_parser(), args=args,
                    user_errors=(SceneError,))

if __name__ == "__main__":
    sys.exit(main())
