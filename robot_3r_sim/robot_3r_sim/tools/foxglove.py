"""Optional live view: a Foxglove WebSocket server streaming our topics (``foxglove-sdk`` extra).

``robot_3r_bringup --foxglove`` starts it on ``ws://localhost:8765``. To watch:

1. open the Foxglove app (desktop, or https://app.foxglove.dev in a browser);
2. "Open connection" → "Foxglove WebSocket" → ``ws://localhost:8765``;
3. add a 3D panel (markers: /obstacle_markers, /robot_link_markers, the planners' paths) and a
   Plot panel for ``/joint_states.position[0]`` etc.

The bridge subscribes (raw) to the same topics the recorder records by default — every
MarkerArray, JointTrajectory and nav_msgs/Path topic plus /joint_states, found while running —
and forwards the CDR bytes with the full ros2msg schema, exactly as they would appear in an MCAP
recording: the schema text comes from the same function
(:func:`robot_3r_sim.tools.msgdefs.message_definition`, rosbag2's format, which Foxglove's own parser reads). A WebSocket server keeps no history, so the last
message of every latched (transient_local) topic — the scene, the planned paths — is sent again
every ``latched_period`` seconds for viewers that connect later.
"""
from __future__ import annotations

import time

from rclpy.node import Node
from rclpy.qos import DurabilityPolicy

from .msgdefs import message_class, message_definition
from .recorder import TopicSelection, subscription_qos


class FoxgloveBridge(Node):
    """ROS topics → Foxglove channels on a local WebSocket server."""

    def __init__(self, port: int = 8765, host: str = "127.0.0.1",
                 selection: TopicSelection | None = None, discovery_period: float = 0.5,
                 latched_period: float = 1.0, **kwargs):
        import foxglove  # the optional extra; ImportError tells the caller to install it

        super().__init__("robot_3r_foxglove", **kwargs)
        self._fox = foxglove
        self._selection = selection or TopicSelection.default()
        self._server = foxglove.start_server(name="robot_3r", host=host, port=port)
        self._bridged: dict[str, object] = {}
        self._channels: dict[str, object] = {}
        self._latched: dict[str, bytes] = {}  # topic -> last message, for late viewers
        self.create_timer(discovery_period, self._discover)
        self.create_timer(latched_period, self._resend_latched)
        self.get_logger().info(
            f"Foxglove live view on ws://{'localhost' if host == '127.0.0.1' else host}:{port} "
            "(Foxglove app: Open connection -> Foxglove WebSocket)")

    def _discover(self) -> None:
        for topic, types in self.get_topic_names_and_types():
            if topic in self._bridged or not types or self.count_publishers(topic) == 0:
                continue
            type_name = types[0]
            if not self._selection.wants(topic, type_name):
                continue
            try:
                schema = self._fox.Schema(name=type_name, encoding="ros2msg",
                                          data=message_definition(type_name).encode("utf-8"))
                self._channels[topic] = self._fox.Channel(topic, schema=schema,
                                                          message_encoding="cdr")
                offered = [i.qos_profile for i in self.get_publishers_info_by_topic(topic)]
                qos = subscription_qos(offered)
                latched = qos.durability == DurabilityPolicy.TRANSIENT_LOCAL
                self.get_logger().debug(f"Streaming {topic} [{type_name}], latched: {latched}")
                self._bridged[topic] = self.create_subscription(
                    message_class(type_name), topic,
                    lambda data, t=topic, keep=latched: self._forward(t, bytes(data), keep),
                    qos, raw=True)
            except (FileNotFoundError, ImportError, AttributeError, ValueError) as exc:
                self.get_logger().warning(f"Not streaming {topic} [{type_name}]: {exc}")
                self._bridged[topic] = None

    def _forward(self, topic: str, data: bytes, keep: bool) -> None:
        if keep:
            self._latched[topic] = data
        self._channels[topic].log(data, log_time=time.time_ns())

    def _resend_latched(self) -> None:
        for topic, data in list(self._latched.items()):
            self._channels[topic].log(data, log_time=time.time_ns())

    def close(self) -> None:
        """Stop the WebSocket server (call after the node is destroyed or before exit)."""
        if self._server is not None:
            self._server.stop()
            self._server = None
