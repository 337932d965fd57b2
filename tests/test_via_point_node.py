"""The via_point_trajectory node against the real simulator, over real DDS."""
import contextlib
import re
import threading

import numpy as np
import pytest
import rclpy
from control_msgs.action import FollowJointTrajectory
from rclpy.context import Context
from rclpy.executors import SingleThreadedExecutor
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from trajectory_msgs.msg import JointTrajectory, JointTrajectoryPoint
from visualization_msgs.msg import Marker, MarkerArray

from robot_3r_description.model import JOINT_NAMES, load_robot
from robot_3r_sim.action_client import SafeActionClient as ActionClient
from robot_3r_trajectory.via_points import lab_via_points
from rosutil import NodeProcess, run

pytestmark = pytest.mark.ros

# Fastest segment duration the simulator accepts for the lab's via points: the largest joint step
# is 0.47 rad, and a rest-to-rest cubic peaks at 1.5·Δq/T ≤ 1.25 rad/s → T ≥ 0.564 s.
FAST = "trajectory_duration:=0.6"
LATCHED = QoSProfile(depth=1, durability=DurabilityPolicy.TRANSIENT_LOCAL, reliability=ReliabilityPolicy.RELIABLE)


def via_node(*params):
    argv = ["via_point_trajectory", "--ros-args"]
    for p in params:
        argv += ["-p", p]
    return NodeProcess(argv)


def sim(*params):
    argv = ["robot_3r_sim", "--ros-args"]
    for p in params:
        argv += ["-p", p]
    return NodeProcess(argv)


@contextlib.contextmanager
def scene_then_sim(obstacle_params, *via_params):
    """(simulator, via node): the obstacle publisher and the via node first, the simulator once
    the node has the scene. The node waits 2 s for obstacles only from its first joint state on
    (the lab's behaviour), and discovery on a busy machine once took longer than that."""
    argv = ["simple_obstacle_publisher"]
    for p in obstacle_params:
        argv += (["--ros-args"] if len(argv) == 1 else []) + ["-p", p]
    with NodeProcess(argv) as _obstacles, via_node(*via_params) as node:
        node.wait_for(r"Received \d+ obstacles on /obstacle_markers", timeout=60)
        with sim() as simulator:
            yield simulator, node


@pytest.fixture
def ros_node():
    """A node in this test process with its own context and a spinning executor."""
    context = Context()
    rclpy.init(context=context)
    node = rclpy.create_node("via_point_test_probe", context=context)
    executor = SingleThreadedExecutor(context=context)
    executor.add_node(node)
    thread = threading.Thread(target=executor.spin, daemon=True)
    thread.start()
    try:
        yield node
    finally:
        executor.shutdown()
        node.destroy_node()
        rclpy.try_shutdown(context=context)
        thread.join(timeout=5)


def publish_path(node, topic, waypoints, names=JOINT_NAMES):
    publisher = node.create_publisher(JointTrajectory, topic, LATCHED)
    msg = JointTrajectory()
    msg.joint_names = list(names)
    for i, q in enumerate(waypoints):
        point = JointTrajectoryPoint()
        point.positions = [float(x) for x in q]
        point.time_from_start.sec = i
        msg.points.append(point)
    publisher.publish(msg)
    return publisher


@pytest.mark.parametrize("param, message", [
    ("via_points_source:=rrt", "via_points_source must be one of ['default', 'planner', 'cartesian'], got 'rrt'"),
    ("trajectory_duration:=2", "expecting type 'DOUBLE'"),
    ("points_per_segment:=1", "out of range"),
    ("marker_scale:=-0.1", "out of range"),
    ("planner_path_timeout:=-1.0", "out of range"),
    ("controller_action_topic:=bad topic", "controller_action_topic 'bad topic' is not a valid topic name"),
    ("trajectory_duration", "invalid --ros-args: Couldn't parse parameter override rule"),
])
def test_bad_parameter_is_one_line_and_exit_2(param, message):
    result = run(["via_point_trajectory", "--ros-args", "-p", param], timeout=30)
    assert result.returncode == 2
    # (rcl itself logs "[ERROR] ... Failed to parse global arguments" before a malformed rule.)
    lines = [line for line in result.stderr.strip().splitlines() if "[rcl]" not in line]
    assert len(lines) == 1 and message in lines[0], result.stderr
    assert "Traceback" not in result.stdout + result.stderr


def test_default_via_points_one_goal_success_and_markers(ros_node):
    received = []
    ready = threading.Event()

    def on_markers(msg):
        received.append(msg)
        ready.set()

    ros_node.create_subscription(MarkerArray, "/via_point_markers", on_markers, LATCHED)
    with via_node(FAST, "marker_frame:=base_link", "marker_scale:=0.08") as node:
        # The lab's first line: the node waits for the arm before it builds anything.
        node.wait_for(r"Waiting for joint states\.\.\.", timeout=30)
        with sim() as simulator:
            node.wait_for(r"Sending 163-point VIA trajectory to controller", timeout=30)
            node.wait_for(r"Trajectory goal accepted", timeout=15)
            node.wait_for(r"Goal successfully reached!", timeout=40)
            assert node.wait_exit(timeout=15) == 0
            assert simulator.output.count("Received new action goal") == 1
        assert "skipping send" not in node.output

    assert ready.wait(timeout=10)
    markers = received[-1].markers
    line = [m for m in markers if m.type == Marker.LINE_STRIP]
    spheres = [m for m in markers if m.type == Marker.SPHERE]
    assert len(line) == 1 and line[0].ns == "ee_path" and line[0].id == 0
    assert line[0].scale.x == pytest.approx(0.3 * 0.08)
    assert (line[0].color.r, line[0].color.g, line[0].color.b, line[0].color.a) == (1.0, 1.0, 1.0, 1.0)
    assert [m.id for m in spheres] == list(range(1, 20))
    assert all((m.color.r, m.color.g, m.color.b) == (1.0, 0.0, 1.0) for m in spheres)
    assert all(m.scale.x == pytest.approx(0.08) for m in spheres)
    assert {m.header.frame_id for m in markers} == {"base_link"}  # marker_frame is used
    expected = load_robot().tool_positions(lab_via_points())
    got = np.array([[m.pose.position.x, m.pose.position.y, m.pose.position.z] for m in spheres])
    np.testing.assert_allclose(got, expected, atol=1e-9)
    # The line starts and ends at the first and last via point's end-effector position.
    ends = np.array([[p.x, p.y, p.z] for p in (line[0].points[0], line[0].points[-1])])
    np.testing.assert_allclose(ends, expected[[0, -1]], atol=1e-9)


def test_rejected_goal_exits_1():
    with sim() as _simulator, via_node("trajectory_duration:=0.2") as node:
        # Peak 1.5·0.47/0.2 = 3.525 rad/s on joint2 (via points 14 → 15).
        node.wait_for(r"\[WARN\].*The trajectory needs 3\.525 rad/s on joint2, above the URDF velocity limit "
                      r"1\.25 rad/s", timeout=30)
        node.wait_for(r"Sending 163-point VIA trajectory", timeout=30)
        node.wait_for(r"Trajectory goal rejected by controller", timeout=15)
        assert node.wait_exit(timeout=15) == 1


def test_preempted_goal_is_an_aborted_execution_exit_1(ros_node):
    """Another client's goal preempts ours: the controller aborts it, the node says why and exits 1."""
    client = ActionClient(ros_node, FollowJointTrajectory,
                          "/threedofbot_joint_trajectory_controller/follow_joint_trajectory")
    with sim() as _simulator, via_node(FAST) as node:
        node.wait_for(r"Trajectory goal accepted", timeout=30)
        goal = FollowJointTrajectory.Goal()
        goal.trajectory.joint_names = list(JOINT_NAMES)
        point = JointTrajectoryPoint(positions=[0.0, 0.0, 0.0], velocities=[0.0, 0.0, 0.0])
        point.time_from_start.sec = 3
        goal.trajectory.points = [point]
        assert client.wait_for_server(timeout_sec=10)
        # wait_for_server sees the server from our side; the server may not have matched our
        # request writer yet, and DDS then drops the request (a fresh client under load). An
        # unanswered request is sent again; a goal that did arrive is answered within ms.
        for _attempt in range(4):
            accepted = client.send_goal_async(goal)
            answered = threading.Event()
            accepted.add_done_callback(lambda _future, done=answered: done.set())
            if answered.wait(5.0):
                break
        node.wait_for(r"\[ERROR\].*Trajectory execution aborted \(error_code -1\): "
                      r"Current goal preempted by new incoming action\.", timeout=15)
        assert node.wait_exit(timeout=15) == 1
        assert accepted.result().accepted
    client.destroy()


def test_planned_path_from_the_sampling_planner_topic(ros_node):
    waypoints = [[0.0, 0.0, 0.0], [0.2, 0.3, 0.1], [0.4, 0.5, 0.3], [0.5, 0.6, 0.4]]
    keep = publish_path(ros_node, "/smpb_planner/jsp_path", waypoints)
    with scene_then_sim((), "via_points_source:=planner", "planner_path_topic:=smpb_planner/jsp_path") \
            as (_simulator, node):
        node.wait_for(r"Received a planned path with 4 waypoints", timeout=30)
        # 10 + 2·9 points; rest-to-rest cubics keep to the planned straight edges.
        node.wait_for(r"Sending 28-point VIA trajectory to controller", timeout=30)
        node.wait_for(r"Goal successfully reached!", timeout=30)
        assert node.wait_exit(timeout=15) == 0
        clearance = node.wait_for(r"Minimum obstacle clearance along the trajectory: ([0-9.]+) m", timeout=1)
        assert float(clearance.group(1)) >= 0.1
        # no clearance or path warning; the lab's wait for the action server is one (discovery
        # of the simulator's server can take a moment on a busy machine)
        warnings = [line for line in node.output.splitlines() if "[WARN]" in line
                    and "Trajectory controller action server not available" not in line]
        assert not warnings, warnings
    del keep


def test_dense_scene_warns_about_the_post_at_0_054_m():
    with scene_then_sim(["is_dense:=true"], FAST) as (_simulator, node):
        warning = node.wait_for(r"\[WARN\].*Minimum obstacle clearance along the trajectory: ([0-9.]+) m "
                                r"\(link3 to obstacle 2.*closer than the planners' 0\.100 m clearance", timeout=40)
        assert float(warning.group(1)) == pytest.approx(0.054, abs=0.0005)
        node.wait_for(r"Goal successfully reached!", timeout=40)
        assert node.wait_exit(timeout=15) == 0


def test_colliding_planned_path_is_not_sent(ros_node):
    keep = publish_path(ros_node, "/inf_smpb_planner/jsp_path", [[0.0, 0.0, 0.0], [0.2, 1.2, 0.0]])
    with scene_then_sim(["is_dense:=true"], "via_points_source:=planner") as (simulator, node):
        node.wait_for(r"The trajectory collides at t = .*link3 is 0\.\d+ m inside obstacle 2", timeout=40)
        node.wait_for(r"Not sending a trajectory that collides with an obstacle", timeout=5)
        assert node.wait_exit(timeout=15) == 1
        assert "Received new action goal" not in simulator.output
    del keep


def test_malformed_planned_path_exits_1(ros_node):
    keep = publish_path(ros_node, "/inf_smpb_planner/jsp_path", [[0.0, 0.0], [0.1, 0.1]], names=("a", "b"))
    with sim() as _simulator, via_node("via_points_source:=planner") as node:
        node.wait_for(r"The planned path on /inf_smpb_planner/jsp_path is unusable: the planned path's joint "
                      r"names \['a', 'b'\] do not match", timeout=30)
        assert node.wait_exit(timeout=15) == 1
    del keep


def test_no_planned_path_times_out_with_the_reason_and_exit_1():
    """planner_path_timeout: a line that names the topic while waiting, then exit 1 with why."""
    with sim() as _simulator, via_node("via_points_source:=planner", "planner_path_timeout:=2.0") as node:
        node.wait_for(r"Waiting for a planned path on /inf_smpb_planner/jsp_path \(\d+ s of 2 s\): no node "
                      r"publishes it yet: start informed_rrts_planner", timeout=30)
        assert node.wait_exit(timeout=30) == 1
        line = node.wait_for(r"\[ERROR\].*No planned path on /inf_smpb_planner/jsp_path within "
                             r"planner_path_timeout = 2 s: no node publishes it yet", timeout=1)
        assert "raise planner_path_timeout (0 waits forever)" in line.string
        assert "Sending" not in node.output and "Traceback" not in node.output


def test_waiting_line_names_the_publisher_that_has_not_sent_a_path(ros_node):
    """A publisher on the topic but no message yet (a planner still planning): the wait says who,
    keeps going every 10 s with 0 = no limit, and the path is taken as soon as it comes."""
    publisher = ros_node.create_publisher(JointTrajectory, "/inf_smpb_planner/jsp_path", LATCHED)
    with sim() as _simulator, via_node("via_points_source:=planner", "planner_path_timeout:=0.0", FAST) as node:
        node.wait_for(r"Waiting for a planned path on /inf_smpb_planner/jsp_path \(\d+ s, no limit\): "
                      r"via_point_test_probe publishes it but has sent no path yet", timeout=30)
        del publisher
        keep = publish_path(ros_node, "/inf_smpb_planner/jsp_path", [[0.0, 0.0, 0.0], [0.2, 0.3, 0.1]])
        node.wait_for(r"Received a planned path with 2 waypoints", timeout=30)
        node.wait_for(r"Goal successfully reached!", timeout=30)
        assert node.wait_exit(timeout=15) == 0
    del keep


def test_arm_away_from_the_first_via_point_gets_a_lead_in_segment():
    with sim("initial_positions:=[0.3, -0.2, 0.1]") as _simulator, via_node(FAST) as node:
        node.wait_for(r"The robot is at \[0\.3, -0\.2, 0\.1\], not at the first via point", timeout=30)
        node.wait_for(r"Sending 172-point VIA trajectory to controller", timeout=15)
        node.wait_for(r"Goal successfully reached!", timeout=40)
        assert node.wait_exit(timeout=15) == 0


def test_smooth_trajectory_moves_through_the_via_points(mcap_recorder):
    rec = mcap_recorder(["/joint_states"])
    with sim() as _simulator:
        rec.wait_for_topic("/joint_states")
        with via_node("smooth:=true", "time_from_limits:=true") as node:
            node.wait_for(r"Built a smooth spline trajectory through 19 via points: 163 points over 1\d\.\d\d s",
                          timeout=30)
            node.wait_for(r"Goal successfully reached!", timeout=40)
            assert node.wait_exit(timeout=15) == 0
        messages = rec.stop()
    robot = load_robot()
    q = np.array([m.msg.position for m in messages["/joint_states"]])
    speed = np.array([np.abs(m.msg.velocity).max() for m in messages["/joint_states"]])
    executed = robot.tool_positions(q)
    for target in robot.tool_positions(lab_via_points()[1:-1]):
        nearest = int(np.argmin(np.linalg.norm(executed - target, axis=1)))
        assert np.linalg.norm(executed[nearest] - target) < 0.005
        assert speed[nearest] > 0.02  # no stop at the via point
    np.testing.assert_allclose(q[-1], lab_via_points()[-1], atol=1e-6)
    assert speed.max() <= 1.25 + 1e-9


def test_conversions_round_trip_and_reorder():
    from robot_3r_description.ros_conversions.time import duration_msg, duration_to_seconds
    from robot_3r_trajectory.conversions import joint_trajectory_to_via_points, samples_to_joint_trajectory
    from robot_3r_trajectory.via_points import via_point_trajectory

    plan = via_point_trajectory(lab_via_points()[:4], duration=0.7, points_per_segment=5)
    msg = samples_to_joint_trajectory(plan.samples, JOINT_NAMES)
    assert len(msg.points) == 5 + 2 * 4
    assert [duration_to_seconds(p.time_from_start) for p in msg.points] == pytest.approx(plan.samples.times, abs=1e-9)
    assert list(msg.points[-1].velocities) == [0.0, 0.0, 0.0]  # exactly zero: a controller checks it
    assert duration_msg(1.9999999999).sec == 2 and duration_msg(1.9999999999).nanosec == 0
    # A planner may list the joints in another order: positions are matched by name.
    msg.joint_names = ["joint3", "joint1", "joint2"]
    for point in msg.points:
        q1, q2, q3 = point.positions
        point.positions = [q3, q1, q2]
    np.testing.assert_allclose(joint_trajectory_to_via_points(msg, JOINT_NAMES), plan.samples.positions)
    msg.points[2].positions = [0.0, float("nan"), 0.0]
    with pytest.raises(ValueError, match="non-finite"):
        joint_trajectory_to_via_points(msg, JOINT_NAMES)
    msg.points[2].positions = [0.0, 0.0]
    with pytest.raises(ValueError, match="point 2 of the planned path has 2 positions, expected 3"):
        joint_trajectory_to_via_points(msg, JOINT_NAMES)
    with pytest.raises(ValueError, match="no points"):
        joint_trajectory_to_via_points(JointTrajectory(joint_names=list(JOINT_NAMES)), JOINT_NAMES)


# -- issue 14: via_points_source:=cartesian and time_parameterization:=toppra ---------------------
CARTESIAN_TARGET = "cartesian_target:=[0.4, 0.3, 1.5]"


def test_cartesian_line_timed_by_toppra_reaches_the_goal_on_the_line():
    with scene_then_sim((), "via_points_source:=cartesian", CARTESIAN_TARGET, "time_parameterization:=toppra") \
            as (simulator, node):
        line = node.wait_for(r"Cartesian path to \[0\.4000, 0\.3000, 1\.5000\] \((\d+) steps of 0\.01 m on "
                             r"shoulder_left/elbow_up\): fraction 1\.000$", timeout=60)
        assert int(line.group(1)) == 72
        built = node.wait_for(r"Built a time-optimal \(TOPP-RA\) trajectory through 73 via points: (\d+) points "
                              r"over ([0-9.]+) s", timeout=30)
        off = node.wait_for(r"keeps the tool within ([0-9.]+) mm of the line \(IK branch shoulder_left/elbow_up\)",
                            timeout=5)
        assert float(off.group(1)) < 2.0
        node.wait_for(r"Goal successfully reached!", timeout=60)
        assert node.wait_exit(timeout=15) == 0
        assert simulator.output.count("Received new action goal") == 1
    # the TOPP-RA line peaks within the limits, and the duration is what the points say (10 ms apart)
    peaks = re.search(r"peaks \[([^\]]*)\] rad/s .*, \[([^\]]*)\] rad/s\^2", node.output)
    assert max(float(v) for v in peaks.group(1).split(",")) <= 1.25
    assert max(float(v) for v in peaks.group(2).split(",")) <= 0.8
    assert float(built.group(2)) == pytest.approx((int(built.group(1)) - 1) * 0.01, rel=0.2)


@pytest.mark.parametrize("target, scene, message", [
    ("[2.0, 0.0, 1.0]", None, r"Cartesian target \[2\.0, 0\.0, 1\.0\] is unreachable: out of reach by 1\.3288 m"),
    ("[0.6, 0.0, 0.99]", None, r"Cartesian target \[0\.6, 0\.0, 0\.99\] is inside an obstacle: every IK branch "
                               r"collides \(shoulder_left/elbow_up: link3 is 0\.029 m inside obstacle 2"),
    ("[0.4, 0.3, 1.5]", "block", r"Cartesian path achieved only fraction 0\.389 of the line \(collision\): collision "
                                 r"at sample 29 of 72 .*link3 is 0\.003 m inside obstacle 5; not sending a partial path"),
])
def test_a_cartesian_line_that_cannot_be_followed_is_one_line_and_exit_1(target, scene, message, tmp_path):
    params = []
    if scene == "block":
        path = tmp_path / "block.yaml"
        path.write_text("name: block\nboxes:\n  - id: 5\n    center: [0.2, 0.2, 1.78]\n"
                        "    size: [0.06, 0.06, 0.06]\n")
        params = [f"scene_file:={path}"]
    with scene_then_sim(params, "via_points_source:=cartesian", f"cartesian_target:={target}") \
            as (simulator, node):
        node.wait_for(r"\[ERROR\].*" + message, timeout=60)
        assert node.wait_exit(timeout=15) == 1
        assert "Sending" not in node.output and "Received new action goal" not in simulator.output
        assert len([line for line in node.output.splitlines() if "[ERROR]" in line]) == 1


@pytest.mark.parametrize("params, message", [
    (["via_points_source:=cartesian"], "via_points_source 'cartesian' needs cartesian_target"),
    (["via_points_source:=cartesian", "cartesian_target:=[.nan, 0.0, 1.0]"],
     "cartesian_target must be three finite numbers [x, y, z] in metres (frame world), got [nan, 0.0, 1.0]"),
    (["via_points_source:=cartesian", "cartesian_target:=[1.0, 2.0]"], "cartesian_target must be three finite"),
    (["via_points_source:=cartesian", "cartesian_target:='0.4, abc, 1'"], "cartesian_target must be three finite"),
    (["time_parameterization:=fastest"], "time_parameterization must be one of ['cubic', 'spline', 'toppra']"),
    (["time_parameterization:=toppra", "smooth:=true"], "cannot be combined with time_parameterization:=toppra"),
    (["cartesian_step:=0.0"], "out of range"),
])
def test_bad_cartesian_and_timing_parameters_are_one_line_and_exit_2(params, message):
    argv = ["via_point_trajectory", "--ros-args"]
    for p in params:
        argv += ["-p", p]
    result = run(argv, timeout=30)
    assert result.returncode == 2
    lines = [line for line in result.stderr.strip().splitlines() if "[rcl]" not in line]
    assert len(lines) == 1 and message in lines[0], result.stderr
    assert "Traceback" not in result.stdout + result.stderr


@pytest.mark.slow
def test_lab_via_points_timed_by_toppra_are_executed():
    with sim() as _simulator, via_node("time_parameterization:=toppra") as node:
        built = node.wait_for(r"Built a time-optimal \(TOPP-RA\) trajectory through 19 via points: (\d+) points "
                              r"over ([0-9.]+) s", timeout=60)
        # shorter than the smooth spline from the limits (14.13 s) and the rest-to-rest cubics (21.91 s)
        assert float(built.group(2)) < 14.1
        node.wait_for(r"Goal successfully reached!", timeout=90)
        assert node.wait_exit(timeout=15) == 0


def test_a_late_obstacle_message_is_waited_for_while_a_publisher_exists(ros_node):
    """The scene is latched: while a node publishes /obstacle_markers, the Cartesian source waits for
    its message (OBSTACLE_PUBLISHER_WAIT_TICKS) instead of checking the line against no obstacles
    after OBSTACLE_WAIT_TICKS (what a busy machine showed: a target inside a post accepted)."""
    import time

    from robot_3r_description.markers import scene_to_marker_array
    from robot_3r_description.scene import load_scene
    from robot_3r_trajectory.via_point_node import OBSTACLE_WAIT_TICKS

    publisher = ros_node.create_publisher(MarkerArray, "/obstacle_markers", LATCHED)
    with sim() as _simulator, \
            via_node("via_points_source:=cartesian", "cartesian_target:=[0.6, 0.0, 0.99]") as node:
        node.wait_for(r"Waiting for obstacles on /obstacle_markers", timeout=60)
        time.sleep(OBSTACLE_WAIT_TICKS + 2.0)  # longer than the wait without a publisher
        assert "Sending" not in node.output and "Cartesian path" not in node.output
        publisher.publish(scene_to_marker_array(load_scene("sparse")))
        node.wait_for(r"\[ERROR\].*Cartesian target \[0\.6, 0\.0, 0\.99\] is inside an obstacle", timeout=60)
        assert node.wait_exit(timeout=15) == 1
    ros_node.destroy_publisher(publisher)


def test_waiting_lines_at_two_levels_do_not_crash_the_node(ros_node):
    """The node logs its waits from one helper: "Waiting for obstacles..." (info) and then "action
    server not available" (warning). rclpy caches each call site's severity and raised
    "Logger severity cannot be changed between calls" when one line logged both (seen in CI)."""
    from sensor_msgs.msg import JointState

    publisher = ros_node.create_publisher(JointState, "/joint_states", 10)
    timer = ros_node.create_timer(0.05, lambda: publisher.publish(
        JointState(name=list(JOINT_NAMES), position=[0.0, 0.0, 0.0])))
    with via_node() as node:  # no simulator: joint states from this test, no action server
        node.wait_for(r"\[INFO\].*Waiting for obstacles on /obstacle_markers", timeout=60)
        node.wait_for(r"\[WARN\].*Trajectory controller action server not available", timeout=60)
        node.wait_for(r"Updated q0 with joint states", timeout=5)
        assert node.proc.poll() is None, node.output
        assert "Traceback" not in node.output
    ros_node.destroy_timer(timer)
    ros_node.destroy_publisher(publisher)
