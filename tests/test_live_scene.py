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
from robot_3r_description.collision import ArmCollisionChecker  # noqa: E402
from robot_3r_description.motion import densify_path  # noqa: E402
from robot_3r_description.markers import box_marker, scene_from_marker_array  # noqa: E402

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
        self._publishers: dict = {}
        self.executor = SingleThreadedExecutor(context=self.context)
        self.executor.add_node(self.node)
        self._thread = threading.Thread(target=self._spin, daemon=True)
        self._thread.start()

    def _spin(self):
        try:
            self.executor.spin()
        except Exception:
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
        """One edit message on /obstacle_updates."""
        self.publish("/obstacle_updates", MarkerArray, MarkerArray(markers=list(markers)), timeout)

    def publish(self, topic: str, msg_type, msg, timeout: float = 30.0) -> None:
        """Publish one message (reliable, volatile) once ``topic`` has a subscriber."""
        if topic not in self._publishers:
            self._publishers[topic] = self.node.create_publisher(msg_type, topic, 10)
        publisher = self._publishers[topic]
        deadline = time.monotonic() + timeout
        while publisher.get_subscription_count() == 0:
            assert time.monotonic() < deadline, f"nobody subscribed to {topic}"
            time.sleep(0.05)
        publisher.publish(msg)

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


@pytest.mark.slow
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


@pytest.fixture
def procs():
    started = []

    def start(argv, ready=None, timeout=60.0, env=None):
        proc = NodeProcess(argv, env=env)
        started.append(proc)
        if ready:
            proc.wait_for(ready, timeout=timeout)
        return proc
    yield start
    for proc in reversed(started):
        proc.stop()


def blocking_box(path, keep_free, scene: Scene, box_id: int, size: float = 0.12,
                 clearance: float = 0.1):
    """A cube on the tool's way along ``path`` (densified) that makes the path collide while every
    configuration of ``keep_free`` stays free: found with the real checker, searched from the
    middle of the path outwards. Returns (box, the scene with it)."""
    robot = load_robot()
    dense = densify_path(np.asarray(path, float), 0.05)
    tool = robot.tool_positions(dense)
    middle = len(dense) // 2
    for i in sorted(range(len(dense)), key=lambda i: abs(i - middle)):
        box = Box(box_id, tool[i], np.full(3, size))
        edited = Scene(scene.name, scene.boxes + (box,))
        checker = ArmCollisionChecker(edited, robot, clearance=clearance, self_collision=True)
        if checker.valid(np.atleast_2d(keep_free)).all() and not checker.valid(dense).all():
            return box, edited
    raise AssertionError("no box position blocks the path without touching the kept configurations")


def assert_free(path, scene: Scene) -> None:
    checker = ArmCollisionChecker(scene, load_robot(), clearance=0.1, self_collision=True)
    assert checker.valid(densify_path(np.asarray(path, float), 0.01)).all()


@pytest.mark.slow
def test_planner_replans_when_a_box_lands_on_its_path(client_factory, procs):
    topic = "/smpb_planner/jsp_path"
    client = client_factory({topic: JointTrajectory})
    procs(["robot_3r_sim"], r"robot_3r_sim ready")
    procs(["simple_obstacle_publisher"], r"Published 2 obstacle markers")
    planner = procs(["sampling_based_planner", "--ros-args", "-p", GOAL_ARG,
                     "-p", "use_goal_biased_sampling:=true"], r"Path cost: \d", timeout=120)
    first = np.array([p.positions for p in client.wait(topic).points])
    box, edited = blocking_box(first, [first[0], first[-1]], load_scene("sparse"), 3)
    client.send(box_marker(box))
    line = planner.wait_for(r"Scene changed \(obstacle 3 added\): the published path now collides "
                            r"between waypoints (\d+) and (\d+), at \[.*\] \((.+)\); planning again",
                            timeout=60)
    assert "obstacle 3" in line.group(3)
    second = np.array([p.positions for p in client.wait(topic, after=1, timeout=120).points])
    assert_free(second, edited)
    np.testing.assert_allclose(second[-1], [1.51, 0.61, 1.41])

    # a box far from the new path changes the scene but keeps the path
    client.send(box_marker(Box(4, np.array([-0.6, -0.6, 0.2]), np.full(3, 0.1))))
    planner.wait_for(r"Scene changed \(obstacle 4 added\): the published path is still "
                     r"collision-free; keeping it", timeout=60)


@pytest.mark.slow
def test_planner_restarts_a_pending_plan_when_the_scene_changes(client_factory, procs):
    client = client_factory()
    procs(["robot_3r_sim"], r"robot_3r_sim ready")
    procs(["simple_obstacle_publisher"], r"Published 2 obstacle markers")
    # the real checker slowed down (test hook), so the plan is still running when the box comes
    planner = procs(["sampling_based_planner", "--ros-args", "-p", GOAL_ARG],
                    r"Planning attempt 1/1", timeout=120, env={"ROBOT_3R_TEST_CHECK_DELAY": "0.02"})
    client.send(cube(3, (-0.5, -0.5, 0.3)))
    planner.wait_for(r"Scene changed \(obstacle 3 added\) while planning: cancelling the running "
                     r"plan and planning again in the new scene", timeout=60)
    planner.wait_for(r"Planning attempt 1/1", timeout=60, start=len(planner.lines) - 1)


@pytest.mark.slow
def test_via_point_node_cancels_a_goal_whose_rest_collides(client_factory, procs):
    client = client_factory()
    procs(["robot_3r_sim"], r"robot_3r_sim ready")
    procs(["simple_obstacle_publisher", "--ros-args", "-p", "is_dense:=true"],
          r"Published 10 obstacle markers")
    via = procs(["via_point_trajectory"], r"Trajectory goal accepted", timeout=120)
    from robot_3r_trajectory.via_points import lab_via_points

    points = lab_via_points()
    late = points[len(points) * 3 // 4:]  # the last quarter: the arm is not there for seconds
    box, _ = blocking_box(late, points[: len(points) // 2], load_scene("dense"), 11, size=0.1,
                          clearance=0.0)  # the via-point node checks collisions, not margins
    client.send(box_marker(box))
    line = via.wait_for(r"Cancelling the trajectory goal: the scene changed \(obstacle 11 added\) and "
                        r"the remaining trajectory collides at t = (\d+\.\d+) s", timeout=60)
    assert float(line.group(1)) > 0.0
    via.wait_for(r"Trajectory execution aborted by via_point_trajectory_node: the scene changed", timeout=60)
    assert via.wait_exit(timeout=60) == 1
