"""A scene that changes while the nodes run (issue 14 item 6), real processes over real DDS.

simple_obstacle_publisher takes edits on /obstacle_updates (MarkerArray ADD/DELETE/DELETEALL)
and re-publishes the latched scene on /obstacle_markers; a planner replans when a box lands on its
published path; via_point_trajectory cancels a goal whose remaining path collides after a box is
added. Boxes are placed from the robot model (forward kinematics of the path), and every claim
is re-checked with the real collision checker.
"""
from __future__ import annotations

import threading
import time

import numpy as np
import pytest

rclpy = pytest.importorskip("rclpy")

from rclpy.executors import SingleThreadedExecutor  # noqa: E402
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy  # noqa: E402
from trajectory_msgs.msg import JointTrajectory  # noqa: E402
from visualization_msgs.msg import Marker, MarkerArray  # noqa: E402

from rosutil import NodeProcess  # noqa: E402

from robot_3r_description.model import load_robot  # noqa: E402
from robot_3r_description.scene import Box, Scene, load_scene  # noqa: E402
from robot_3r_planners.collision import ArmCollisionChecker  # noqa: E402
from robot_3r_planners.conversions import densify_path  # noqa: E402
from robot_3r_planners.markers import box_marker, scene_from_marker_array  # noqa: E402

pytestmark = pytest.mark.ros

LATCHED = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=1,
                     reliability=ReliabilityPolicy.RELIABLE,
                     durability=DurabilityPolicy.TRANSIENT_LOCAL)
GOAL_ARG = "goal_config:=[1.51, 0.61, 1.41]"


class SceneClient:
    """A node in the test process: publishes edits on /obstacle_updates, keeps /obstacle_markers
    and any other latched topics it is asked to watch."""

    def __init__(self, watch: dict | None = None):
        self.context = rclpy.Context()
        rclpy.init(context=self.context)
        self.node = rclpy.create_node("live_scene_test", context=self.context)
        self._cond = threading.Condition()
        self.messages: dict[str, list] = {"/obstacle_markers": []}
        self.node.create_subscription(MarkerArray, "/obstacle_markers",
                                      self._store("/obstacle_markers"), LATCHED)
        for topic, msg_type in (watch or {}).items():
            self.messages[topic] = []
            self.node.create_subscription(msg_type, topic, self._store(topic), LATCHED)
        self.updates = self.node.create_publisher(MarkerArray, "/obstacle_updates", 10)
        self.executor = SingleThreadedExecutor(context=self.context)
        self.executor.add_node(self.node)
        self._thread = threading.Thread(target=self._spin, daemon=True)
        self._thread.start()

    def _spin(self):
        try:
            self.executor.spin()
        except Exception:  # noqa: BLE001  (shut down from close())
            pass

    def _store(self, topic):
        def callback(msg):
            with self._cond:
                self.messages[topic].append(msg)
                self._cond.notify_all()
        return callback

    def wait(self, topic: str, predicate=lambda msg: True, timeout: float = 60.0, after: int = 0):
        """The first message on ``topic`` (from index ``after``) that satisfies ``predicate``."""
        deadline = time.monotonic() + timeout
        with self._cond:
            while True:
                for msg in self.messages[topic][after:]:
                    if predicate(msg):
                        return msg
                remaining = deadline - time.monotonic()
                assert remaining > 0, f"no matching message on {topic} within {timeout:.0f} s"
                self._cond.wait(min(remaining, 0.2))

    def count(self, topic: str) -> int:
        with self._cond:
            return len(self.messages[topic])

    def send(self, *markers: Marker, timeout: float = 30.0) -> None:
        deadline = time.monotonic() + timeout
        while self.updates.get_subscription_count() == 0:
            assert time.monotonic() < deadline, "simple_obstacle_publisher never subscribed"
            time.sleep(0.05)
        self.updates.publish(MarkerArray(markers=list(markers)))

    def close(self):
        self.executor.shutdown()
        self.node.destroy_node()
        rclpy.try_shutdown(context=self.context)


@pytest.fixture
def client_factory():
    made = []

    def make(watch=None):
        made.append(SceneClient(watch))
        return made[-1]
    yield make
    for client in made:
        client.close()


def cube(box_id: int, center, size=(0.1, 0.1, 0.1), action=Marker.ADD) -> Marker:
    marker = box_marker(Box(box_id, np.asarray(center, float), np.asarray(size, float)))
    marker.action = action
    return marker


def boxes_of(msg: MarkerArray) -> dict:
    return {b.id: (tuple(np.round(b.center, 6)), tuple(np.round(b.size, 6)))
            for b in scene_from_marker_array(msg).boxes}


def test_updates_add_move_and_remove_boxes(client_factory):
    client = client_factory()
    with NodeProcess(["simple_obstacle_publisher"]) as pub:
        pub.wait_for(r"Published 2 obstacle markers", timeout=60)
        first = client.wait("/obstacle_markers")
        assert sorted(boxes_of(first)) == [1, 2]

        client.send(cube(3, (0.3, 0.3, 1.2)))
        msg = client.wait("/obstacle_markers", lambda m: 3 in boxes_of(m))
        assert boxes_of(msg)[3] == ((0.3, 0.3, 1.2), (0.1, 0.1, 0.1))
        assert sorted(boxes_of(msg)) == [1, 2, 3]
        assert msg.markers[0].action == Marker.DELETEALL  # viewers drop what was removed
        pub.wait_for(r"Scene updated \(added obstacle 3 at \[0\.300, 0\.300, 1\.200\]")

        client.send(cube(1, (0.0, -0.6, 0.5), (0.1, 0.1, 1.0)), cube(2, (0, 0, 0), action=Marker.DELETE))
        msg = client.wait("/obstacle_markers", lambda m: 2 not in boxes_of(m))
        assert boxes_of(msg) == {1: ((0.0, -0.6, 0.5), (0.1, 0.1, 1.0)), 3: ((0.3, 0.3, 1.2), (0.1, 0.1, 0.1))}
        pub.wait_for(r"moved obstacle 1 to \[0\.000, -0\.600, 0\.500\].*; removed obstacle 2")

        bad = cube(4, (0.5, 0.5, 0.5))
        bad.pose.orientation.z, bad.pose.orientation.w = 0.3826834, 0.9238795
        count = client.count("/obstacle_markers")
        client.send(cube(5, (0.1, 0.1, 0.1)), bad)  # all or nothing: box 5 is not added either
        pub.wait_for(r"Ignoring an update on /obstacle_updates: marker obstacles/4: rotated boxes")

        client.send(Marker(action=Marker.DELETEALL), cube(6, (-0.4, 0.0, 0.3)))
        msg = client.wait("/obstacle_markers", lambda m: 6 in boxes_of(m), after=count)
        assert boxes_of(msg) == {6: ((-0.4, 0.0, 0.3), (0.1, 0.1, 0.1))}
        assert all(5 not in boxes_of(m) for m in client.messages["/obstacle_markers"])
