"""simple_obstacle_publisher and robot_geom_publisher as real processes, checked on what the
MCAP recorder captured. Expected numbers are the lab's (shared/reference/lab5_facts.md §2, §3)."""
from __future__ import annotations

import math
import threading
import time

import numpy as np
import pytest

rclpy = pytest.importorskip("rclpy")

from rclpy.node import Node  # noqa: E402
from rclpy.qos import DurabilityPolicy, QoSProfile  # noqa: E402
from visualization_msgs.msg import MarkerArray  # noqa: E402
from sensor_msgs.msg import JointState  # noqa: E402

from rosutil import NodeProcess, run  # noqa: E402

pytestmark = pytest.mark.ros

TRANSIENT_LOCAL = DurabilityPolicy.TRANSIENT_LOCAL
ORANGE = (1.0, 0.64, 0.0, 1.0)
SPARSE = {1: ((0.0, 0.6, 0.5), (0.1, 0.1, 1.0)), 2: ((0.6, 0.0, 0.5), (0.1, 0.1, 1.0))}
FLOOR, PLATFORM = (0.1, 0.1, 1.0), (0.15, 0.15, 0.8)
DENSE = {  # lab5_facts.md §2, 4 decimals
    1: ((0.4500, 0.0000, 0.500), FLOOR), 2: ((0.3641, 0.2645, 1.155), PLATFORM),
    3: ((0.1391, 0.4280, 0.500), FLOOR), 4: ((-0.1391, 0.4280, 1.155), PLATFORM),
    5: ((-0.3641, 0.2645, 0.500), FLOOR), 6: ((-0.4500, 0.0000, 1.155), PLATFORM),
    7: ((-0.3641, -0.2645, 0.500), FLOOR), 8: ((-0.1391, -0.4280, 1.155), PLATFORM),
    9: ((0.1391, -0.4280, 0.500), FLOOR), 10: ((0.3641, -0.2645, 1.155), PLATFORM),
}


def assert_obstacles(marker_array, expected):
    markers = marker_array.markers
    assert [m.id for m in markers] == sorted(expected)
    for m in markers:
        center, size = expected[m.id]
        assert (m.ns, m.type, m.action, m.header.frame_id) == ("obstacles", 1, 0, "world")
        assert [m.pose.position.x, m.pose.position.y, m.pose.position.z] == pytest.approx(
            center, abs=5e-5)
        assert [m.pose.orientation.x, m.pose.orientation.y, m.pose.orientation.z,
                m.pose.orientation.w] == [0.0, 0.0, 0.0, 1.0]
        assert [m.scale.x, m.scale.y, m.scale.z] == pytest.approx(size, abs=1e-12)
        assert [m.color.r, m.color.g, m.color.b, m.color.a] == pytest.approx(ORANGE, abs=1e-6)


def record_obstacles(mcap_recorder, argv, name=None):
    rec = mcap_recorder(["/obstacle_markers"], name=name)
    with NodeProcess(["simple_obstacle_publisher"] + argv) as pub:
        line = pub.wait_for(r"Published (\d+) obstacle markers", timeout=30)
        rec.wait_for_message("/obstacle_markers")
        messages = rec.stop()
    return int(line.group(1)), messages["/obstacle_markers"]


@pytest.mark.parametrize("argv, expected", [
    ([], SPARSE),
    (["--ros-args", "-p", "is_dense:=false"], SPARSE),
    (["--ros-args", "-p", "is_dense:=true"], DENSE),
], ids=["default", "sparse", "dense"])
def test_obstacle_markers_are_the_labs(argv, expected, mcap_recorder):
    count, recorded = record_obstacles(mcap_recorder, argv)
    assert count == len(expected)
    assert len(recorded) >= 1  # latched: the recorder gets it even though it subscribed later
    assert_obstacles(recorded[-1].msg, expected)
    assert recorded[-1].schema == "visualization_msgs/msg/MarkerArray"


def test_scene_file_overrides_is_dense(tmp_path, mcap_recorder):
    scene = tmp_path / "one_box.yaml"
    scene.write_text("name: one\nboxes:\n  - id: 7\n    center: [0.3, -0.2, 0.25]\n"
                     "    size: [0.2, 0.1, 0.5]\n")
    count, recorded = record_obstacles(
        mcap_recorder, ["--ros-args", "-p", "is_dense:=true", "-p", f"scene_file:={scene}"])
    assert count == 1
    assert_obstacles(recorded[-1].msg, {7: ((0.3, -0.2, 0.25), (0.2, 0.1, 0.5))})


@pytest.mark.parametrize("content, message", [
    (None, "no such scene file"),
    ("boxes: [\n", "YAML syntax error"),
])
def test_bad_scene_file_is_one_line_error(content, message, tmp_path):
    path = tmp_path / "bad.yaml"
    if content is not None:
        path.write_text(content)
    proc = run(["simple_obstacle_publisher", "--ros-args", "-p", f"scene_file:={path}"],
               timeout=60)
    assert proc.returncode == 2
    lines = [line for line in proc.stderr.splitlines() if line.strip()]
    assert len(lines) == 1 and lines[0].startswith("simple_obstacle_publisher: error: ")
    assert message in lines[0]


@pytest.fixture(scope="module")
def ros_context():
    rclpy.init()
    yield
    rclpy.try_shutdown()


def test_nodes_spin_on_the_events_executor_unless_told_otherwise(ros_context, monkeypatch):
    from rclpy.executors import SingleThreadedExecutor

    from robot_3r_description.node_main import EXECUTOR_ENV, single_threaded_executor

    experimental = pytest.importorskip("rclpy.experimental")
    monkeypatch.delenv(EXECUTOR_ENV, raising=False)
    executor = single_threaded_executor()
    # EventsExecutor is a factory function; what it returns is the C++ class of that name
    assert type(executor).__name__ == "EventsExecutor" and hasattr(experimental, "EventsExecutor")
    executor.shutdown()
    monkeypatch.setenv(EXECUTOR_ENV, " Single_Threaded ")
    executor = single_threaded_executor()
    assert type(executor) is SingleThreadedExecutor
    executor.shutdown()


def test_no_module_that_subscribes_to_joint_states_builds_a_multithreaded_executor():
    """rclpy 7's MultiThreadedExecutor spins its wait loop while a pool thread takes each message:
    at the 100 Hz of /joint_states it kept a core busy and fell behind (bench_sim's client lost a
    quarter of the samples). Read from the source: a module that creates a JointState
    subscription never constructs one (the simulator, which has none, keeps its own)."""
    import ast
    import pathlib

    def named(call, name):  # name(...) or anything.name(...)
        f = call.func
        return (isinstance(f, ast.Attribute) and f.attr == name) or (isinstance(f, ast.Name) and f.id == name)

    root = pathlib.Path(__file__).resolve().parent.parent
    offenders, subscribers = [], 0
    for path in sorted(root.glob("robot_3r_*/robot_3r_*/**/*.py")):
        calls = [node for node in ast.walk(ast.parse(path.read_text())) if isinstance(node, ast.Call)]
        subscribes = any(named(c, "create_subscription") and c.args and isinstance(c.args[0], ast.Name)
                         and c.args[0].id == "JointState" for c in calls)
        subscribers += subscribes
        if subscribes and any(named(c, "MultiThreadedExecutor") for c in calls):
            offenders.append(str(path.relative_to(root)))
    assert subscribers >= 3  # robot_geom_publisher, via_point_node, bench_sim at least: the scan sees them
    assert not offenders, offenders


def test_a_node_with_stderr_closed_still_runs_and_stops_with_status_0():
    """rclpy's events executor enables faulthandler, which raises without a stderr (``2>&-``):
    the node then spins on the classic executor instead of exiting 1 without a word."""
    import shlex
    import signal

    from rosutil import executable

    command = f"exec 2>&-; exec {shlex.quote(executable('simple_obstacle_publisher'))}"
    with NodeProcess(["bash", "-c", command], env={"RCUTILS_LOGGING_USE_STDOUT": "1"}) as pub:
        pub.wait_for(r"Published 2 obstacle markers", timeout=30)
        pub.proc.send_signal(signal.SIGINT)
        assert pub.wait_exit(timeout=15) == 0, pub.output


@pytest.mark.parametrize("executor", ["events", "single_threaded"])
def test_robot_geometry_follows_joint_states(ros_context, mcap_recorder, executor):
    """/robot_description is the URDF; link boxes sit where the lab's zero-configuration table
    puts them, rotated about z by joint1. The same with either executor a node may spin on."""
    from robot_3r_description.model import load_robot
    from robot_3r_description.node_main import EXECUTOR_ENV

    rec = mcap_recorder(["/robot_description", "/robot_link_markers"], name=f"geometry_{executor}")
    node = Node("geom_test_joint_states")
    pub = node.create_publisher(JointState, "/joint_states", 10)
    with NodeProcess(["robot_geom_publisher"], env={EXECUTOR_ENV: executor}) as geom:
        geom.wait_for(r"Publishing robot geometry for robot_3r with 5 links: \['base_link', "
                      r"'link0', 'link1', 'link2', 'link3'\]", timeout=30)
        rec.wait_for_message("/robot_description")
        deadline = time.monotonic() + 20
        while pub.get_subscription_count() == 0:
            assert time.monotonic() < deadline, "robot_geom_publisher never subscribed"
            rclpy.spin_once(node, timeout_sec=0.05)
        for q in ([0.0, 0.0, 0.0], [math.pi / 2, 0.0, 0.0]):
            # joint names out of order on purpose: the publisher matches by name
            pub.publish(JointState(name=["joint3", "joint1", "joint2"], position=[q[2], q[0], q[1]]))
            rec.wait_for_topic("/robot_link_markers")
            # Wait until the markers show this configuration (link2's box x is -0.05 at 90°).
            done = threading.Event()

            def on_markers(msg, q=q, done=done):
                if abs(msg.markers[3].pose.position.x - (-0.05 if q[0] else 0.0)) < 1e-9:
                    done.set()

            sub = node.create_subscription(MarkerArray, "/robot_link_markers", on_markers,
                                           QoSProfile(depth=1, durability=TRANSIENT_LOCAL))
            deadline = time.monotonic() + 20
            while not done.is_set():
                assert time.monotonic() < deadline, "no markers for the configuration"
                rclpy.spin_once(node, timeout_sec=0.05)
            node.destroy_subscription(sub)
        messages = rec.stop()
    node.destroy_node()
    assert messages["/robot_description"][-1].msg.data == load_robot().urdf_xml
    arrays = [m.msg for m in messages["/robot_link_markers"]]
    zero = {  # lab5_facts.md §3: link geometry poses at q = 0
        "base_link": (0, 0, 0.3775), "link0": (0, 0, 0.855), "link1": (0, 0, 1.155),
        "link2": (0, 0.05, 1.555), "link3": (0, 0.10, 1.880)}
    first, last = arrays[0], arrays[-1]
    for m in first.markers:
        assert (m.ns, m.type, m.header.frame_id) == ("robot_links", 1, "world")
        assert [m.pose.position.x, m.pose.position.y, m.pose.position.z] == pytest.approx(
            zero[m.text], abs=1e-9)
    for m in last.markers:  # rotated by +90° about z: (x, y) -> (-y, x)
        x, y, z = zero[m.text]
        assert [m.pose.position.x, m.pose.position.y, m.pose.position.z] == pytest.approx(
            (-y, x, z), abs=1e-9)
        qz = math.sin(math.pi / 4) if m.text not in ("base_link", "link0") else 0.0
        assert m.pose.orientation.z == pytest.approx(qz, abs=1e-9)
    sizes = {m.text: (m.scale.x, m.scale.y, m.scale.z) for m in last.markers}
    assert sizes == {"base_link": (1.0, 1.0, 0.755), "link0": (0.35, 0.35, 0.2),
                     "link1": (0.05, 0.05, 0.5), "link2": (0.05, 0.05, 0.5),
                     "link3": (0.05, 0.05, 0.35)}


def test_marker_round_trip_of_a_scene():
    from robot_3r_description.scene import load_scene
    from robot_3r_description.markers import scene_from_marker_array, scene_to_marker_array

    scene = load_scene("dense")
    back = scene_from_marker_array(scene_to_marker_array(scene))
    assert back.ids == scene.ids
    np.testing.assert_array_equal(back.centers, scene.centers)
    np.testing.assert_array_equal(back.half_sizes, scene.half_sizes)


def test_scene_from_markers_rejects_rotated_boxes():
    from robot_3r_description.scene import load_scene
    from robot_3r_description.markers import scene_from_marker_array, scene_to_marker_array

    msg = scene_to_marker_array(load_scene("sparse"))
    msg.markers[1].pose.orientation.z = 0.3826834
    msg.markers[1].pose.orientation.w = 0.9238795
    with pytest.raises(ValueError, match="marker obstacles/2: rotated boxes are not supported"):
        scene_from_marker_array(msg)


def test_marker_updates_add_move_delete_and_all_or_nothing():
    """markers.apply_marker_updates, the protocol of simple_obstacle_publisher's obstacle_updates."""
    from visualization_msgs.msg import Marker

    from robot_3r_description.scene import DEFAULT_COLOR, Box, load_scene
    from robot_3r_description.markers import apply_marker_updates, box_marker, describe_scene_change

    sparse = load_scene("sparse")
    new = box_marker(Box(3, np.array([0.3, 0.3, 1.2]), np.array([0.1, 0.2, 0.3])))
    new.color.a = 0.0  # a marker typed by hand often has no colour: it gets the scene's orange
    moved = box_marker(sparse.boxes[0])
    moved.pose.position.x = -0.25
    gone = Marker(action=Marker.DELETE, id=2)
    scene, changes = apply_marker_updates(sparse, MarkerArray(markers=[new, moved, gone]))
    assert scene.ids == (1, 3)
    assert changes == ["added obstacle 3 at [0.300, 0.300, 1.200] size [0.100, 0.200, 0.300]",
                       "moved obstacle 1 to [-0.250, 0.600, 0.500] size [0.100, 0.100, 1.000]",
                       "removed obstacle 2"]
    assert tuple(scene.boxes[1].color) == DEFAULT_COLOR
    assert describe_scene_change(sparse, scene) == "obstacle 3 added, obstacle 2 removed, obstacle 1 moved"
    assert describe_scene_change(scene, scene) == ""

    cleared, changes = apply_marker_updates(scene, MarkerArray(markers=[Marker(action=Marker.DELETEALL), new]))
    assert cleared.ids == (3,) and changes[0] == "removed all 2 obstacles"

    bad = box_marker(Box(4, np.array([0.0, 0.0, 0.0]), np.array([0.1, 0.1, 0.1])))
    bad.header.frame_id = "map"
    with pytest.raises(ValueError, match="marker obstacles/4: frame 'map', expected 'world'"):
        apply_marker_updates(sparse, MarkerArray(markers=[new, bad]))
    arrow = box_marker(Box(5, np.array([0.0, 0.0, 0.0]), np.array([0.1, 0.1, 0.1])))
    arrow.action = 1  # DEPRECATED in visualization_msgs
    with pytest.raises(ValueError, match="action 1 is none of ADD/MODIFY"):
        apply_marker_updates(sparse, MarkerArray(markers=[arrow]))
    assert sparse.ids == (1, 2)  # the input scene is never changed


def test_scene_with_clear_first_reads_back_the_same():
    from visualization_msgs.msg import Marker

    from robot_3r_description.scene import load_scene
    from robot_3r_description.markers import scene_from_marker_array, scene_to_marker_array

    scene = load_scene("dense")
    msg = scene_to_marker_array(scene, clear_first=True)
    assert msg.markers[0].action == Marker.DELETEALL and len(msg.markers) == len(scene) + 1
    assert scene_from_marker_array(msg).ids == scene.ids
