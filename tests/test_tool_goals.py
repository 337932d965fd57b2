"""Tool goals for the planner nodes (issue 14 item 3), real processes over real DDS.

``goal_position:="[x, y, z]"`` (frame world, m) instead of goal_config: the node plans to the
collision-free IK branches and says which it reached; a PointStamped on ``goal_point`` starts a new
plan to that point; both goals, NaN, unreachable and inside-obstacle targets end with one error line
and exit 2. Every path is checked again here with the URDF forward kinematics and the real
collision checker.
"""
from __future__ import annotations

import re

import numpy as np
import pytest

rclpy = pytest.importorskip("rclpy")

from geometry_msgs.msg import PointStamped  # noqa: E402
from trajectory_msgs.msg import JointTrajectory  # noqa: E402
from visualization_msgs.msg import MarkerArray  # noqa: E402

from ros_fixtures import planner  # noqa: E402
from rosutil import NodeProcess, run  # noqa: E402
from test_live_scene import client_factory  # noqa: E402,F401  (fixture)

from robot_3r_description.ik import tool_ik  # noqa: E402
from robot_3r_description.model import load_robot  # noqa: E402
from robot_3r_description.scene import load_scene  # noqa: E402
from robot_3r_description.collision import ArmCollisionChecker  # noqa: E402

pytestmark = pytest.mark.ros

TARGET = [0.5, 0.0, 1.2]    # dense scene: the two elbow_down branches touch obstacle 1's margin
CLICKED = [-0.2, 0.3, 1.7]  # dense scene: two free branches
PATH_TOPIC = "/smpb_planner/jsp_path"


def path_of(msg: JointTrajectory) -> np.ndarray:
    return np.array([p.positions for p in msg.points], float)


def assert_reaches(path: np.ndarray, target, branch: str, scene) -> None:
    robot = load_robot()
    assert np.linalg.norm(robot.tool_positions(path[-1:])[0] - np.asarray(target)) < 1e-6
    q = tool_ik(target).solution(branch).q
    np.testing.assert_allclose(path[-1], q, atol=1e-9)
    checker = ArmCollisionChecker(scene, robot, clearance=0.1, self_collision=True)
    dense = np.concatenate([np.linspace(a, b, 50) for a, b in zip(path[:-1], path[1:])])
    assert checker.valid(dense).all()


@pytest.fixture
def stack(world):
    """``stack(dense, moves_arm=False)``: the running world (ros_fixtures.world);
    ``stack.planner(*params)``: a sampling_based_planner with those parameters, stopped after the
    test."""
    procs = []

    def start(dense: bool, moves_arm: bool = False):
        world(dense=dense, moves_arm=moves_arm)

    def sampling_planner(*params: str) -> NodeProcess:
        procs.append(planner("sampling_based_planner", *params))
        return procs[-1]

    start.planner = sampling_planner
    yield start
    for proc in reversed(procs):
        proc.stop()


@pytest.mark.slow
def test_goal_position_and_goal_point(stack, client_factory, mcap_recorder, tmp_path):  # noqa: F811
    rec = mcap_recorder(["/joint_states", "/obstacle_markers", "/tool_goal_marker", PATH_TOPIC])
    client = client_factory({PATH_TOPIC: JointTrajectory, "/tool_goal_marker": MarkerArray})
    stack(dense=True)
    rec.wait_for_message("/joint_states", timeout=60)  # the recording has the arm from here on
    node = stack.planner(f"goal_position:={TARGET}", "use_goal_biased_sampling:=true")
    found = node.wait_for(r"Goal position \[0\.5 0\.  1\.2\] m \(frame world\): 4 IK branch\(es\) "
                          r"found: shoulder_left/elbow_up \[", timeout=90)
    assert found
    colliding = node.wait_for(r"IK branches in collision: (.*)", timeout=30).group(1)
    assert re.findall(r"(shoulder_\w+/elbow_\w+) \(", colliding) == [
        "shoulder_left/elbow_down", "shoulder_right/elbow_down"]
    chosen = node.wait_for(r"Chosen IK branch: (shoulder_\w+/elbow_up) ", timeout=120).group(1)
    path = path_of(client.wait(PATH_TOPIC))
    assert_reaches(path, TARGET, chosen, load_scene("dense"))
    marker = client.wait("/tool_goal_marker").markers[0]
    assert (marker.header.frame_id, marker.ns, marker.type) == ("world", "tool_goal", marker.SPHERE)
    assert [marker.pose.position.x, marker.pose.position.y, marker.pose.position.z] == TARGET
    rec.wait_for_message("/tool_goal_marker", timeout=60)  # the recorder has the latched marker

    # a point in another frame is refused with its reason; a world point starts a new plan
    count = client.count(PATH_TOPIC)
    other = PointStamped()
    other.header.frame_id = "map"
    other.point.x, other.point.y, other.point.z = CLICKED
    client.publish("/goal_point", PointStamped, other)
    node.wait_for(r"Ignoring a point on /goal_point in frame 'map': tool goals are in frame 'world'")
    nan = PointStamped()
    nan.header.frame_id = "world"
    nan.point.x, nan.point.y, nan.point.z = float("nan"), 0.3, 1.7
    client.publish("/goal_point", PointStamped, nan)
    node.wait_for(r"Refusing the point on /goal_point: goal_position \[nan, 0\.3, 1\.7\] has non-finite")
    clicked = PointStamped()
    clicked.header.frame_id = "world"
    clicked.point.x, clicked.point.y, clicked.point.z = CLICKED
    client.publish("/goal_point", PointStamped, clicked)
    node.wait_for(r"Goal point on /goal_point: \[-0\.2  0\.3  1\.7\] m \(frame world\)")
    start = len(node.lines)
    chosen = node.wait_for(r"Chosen IK branch: (shoulder_\w+/elbow_up) ", timeout=120, start=start).group(1)
    new = path_of(client.wait(PATH_TOPIC, after=count))
    assert_reaches(new, CLICKED, chosen, load_scene("dense"))
    assert client.count(PATH_TOPIC) == count + 1  # the refused points planned nothing
    client.wait("/tool_goal_marker", lambda m: [m.markers[0].pose.position.x, m.markers[0].pose.position.y,
                                                m.markers[0].pose.position.z] == CLICKED)
    messages = rec.stop()
    assert [m.msg.markers[0].pose.position.x for m in messages["/tool_goal_marker"]][-1] == CLICKED[0]

    # robot_3r_render draws the tool target from the recording (the planner's accepted goal)
    from robot_3r_sim.tools.render import load_recording, render_png
    from PIL import Image

    recording = load_recording(rec.path)
    np.testing.assert_allclose(recording.tool_target, CLICKED)
    png = render_png(recording, load_robot(), tmp_path / "tool_goal.png")
    assert "tool target [-0.200, 0.300, 1.700]" in Image.open(png).info["Title"]


def test_render_draws_a_straight_ee_line_as_the_cartesian_line(tmp_path):
    """Recording.cartesian_line: the via-point node's EE line when it is straight, else None."""
    from robot_3r_sim.tools.render import Recording, describe_recording

    line = np.linspace([0.3, 0.2, 1.5], [0.0, 0.4, 1.3], 61)
    recording = Recording(tmp_path / "x.mcap", joint_times=np.array([0.0, 1.0]),
                          joint_positions=np.zeros((2, 3)), via_ee_path=line)
    np.testing.assert_array_equal(recording.cartesian_line, line)
    assert "Cartesian line of 0.412 m" in describe_recording(recording)
    bent = line.copy()
    bent[30] += [0.0, 0.0, 0.01]
    recording.via_ee_path = bent
    assert recording.cartesian_line is None
    assert "Cartesian" not in describe_recording(recording)


def _error_lines(output: str) -> list[str]:
    return [line for line in output.splitlines() if "ERROR" in line or "error:" in line]


@pytest.mark.parametrize("params, message", [
    (["goal_position:=[0.3, 0.4, 1.5]", "goal_config:=[1.51, 0.61, 1.41]"],
     "give either goal_config (joints, rad) or goal_position"),
    (["goal_position:=[.nan, 0.4, 1.5]"], "goal_position [nan, 0.4, 1.5] has non-finite values"),
    (["goal_position:=[3.0, 0.4, 1.5]"], "goal_position [3, 0.4, 1.5] m is unreachable: out of reach by 2.3284 m"),
    (["goal_position:=[0.0, 0.0, 1.5]"], "unreachable: out of reach: the target is on joint1's axis"),
    (["goal_position:=[0.3, 0.4]"], "goal_position must have 3 values [x, y, z]"),
], ids=["both", "nan", "far", "on_axis", "two_values"])
def test_bad_goal_position_is_one_line_and_exit_2(params, message):
    argv = ["sampling_based_planner", "--ros-args"]
    for item in params:
        argv += ["-p", item]
    proc = run(argv, timeout=120)
    errors = _error_lines(proc.stdout + proc.stderr)
    assert proc.returncode == 2, proc.stdout + proc.stderr
    assert len(errors) == 1 and message in errors[0], errors
    assert "Traceback" not in proc.stderr


def test_goal_position_inside_an_obstacle_exits_2(stack):
    stack(dense=False)
    node = stack.planner("goal_position:=[0.0, 0.6, 0.99]")  # inside post 1 (top at z = 1.0)
    assert node.wait_exit(timeout=120) == 2
    errors = _error_lines(node.output)
    assert errors == [e for e in errors if "Goal position [0.   0.6  0.99] m is unusable: it lies inside "
                      "obstacle 1." in e] and len(errors) == 1, node.output


@pytest.mark.slow
def test_render_draws_the_recorded_cartesian_line(stack, mcap_recorder, tmp_path):
    """A real Cartesian motion (via_point_trajectory, via_points_source:=cartesian) recorded and
    drawn: the renderer finds the straight tool line in /via_point_markers."""
    from PIL import Image

    from robot_3r_sim.tools.render import load_recording, render_png

    rec = mcap_recorder(["/joint_states", "/obstacle_markers", "/via_point_markers"])
    stack(dense=False, moves_arm=True)
    rec.wait_for_message("/joint_states", timeout=60)
    target = [0.4, 0.3, 1.5]
    with NodeProcess(["via_point_trajectory", "--ros-args", "-p", "via_points_source:=cartesian",
                      "-p", f"cartesian_target:={target}", "-p", "time_parameterization:=toppra"]) as via:
        via.wait_for(r"Goal successfully reached!", timeout=180)
        assert via.wait_exit(timeout=60) == 0
    rec.wait_for_message("/via_point_markers")
    rec.stop()
    recording = load_recording(rec.path)
    line = recording.cartesian_line
    assert line is not None
    robot = load_robot()
    np.testing.assert_allclose(line[0], robot.tool_positions(np.zeros((1, 3)))[0], atol=1e-6)
    np.testing.assert_allclose(line[-1], target, atol=1e-6)
    length = np.linalg.norm(np.asarray(target) - line[0])
    png = render_png(recording, robot, tmp_path / "cartesian.png")
    assert f"Cartesian line of {length:.3f} m" in Image.open(png).info["Title"]
