"""The planner nodes as real processes over real DDS: the lab's commands, lines, topics and exits.

Every test starts the console scripts the way the manual's ``ros2 run`` commands do (pip route:
``<executable> --ros-args ...``), with the real simulator (``robot_3r_sim``, /joint_states) and
obstacle publisher (``simple_obstacle_publisher``, /obstacle_markers). What the planner published
is read back either from an MCAP recording (``mcap_recorder``) or by a listener node in the test
process, and checked against the robot model and the collision checker.
"""
from __future__ import annotations

import re
import statistics

import numpy as np
import pytest
from nav_msgs.msg import Path
from sensor_msgs.msg import JointState
from trajectory_msgs.msg import JointTrajectory
from visualization_msgs.msg import Marker, MarkerArray

from ros_fixtures import planner
from rosutil import run

from robot_3r_description.model import load_robot
from robot_3r_description.scene import load_scene
from robot_3r_description.ros_conversions.trajectory import joint_trajectory_positions
from robot_3r_planners import conversions, path_markers
from robot_3r_description.collision import ArmCollisionChecker

pytestmark = pytest.mark.ros

GOAL = [1.51, 0.61, 1.41]
GOAL_ARG = 'goal_config:=[1.51, 0.61, 1.41]'
COLLIDING_GOAL_ARG = 'goal_config:=[1.38, 1.91, 0.51]'
FLOAT = r"(-?\d+\.\d+)"
#: a finished plan: success, or the failure line (so a failure ends the wait at once)
PLANNED = r"Path cost: \d+\.\d{3}|Planning failed"


# ------------------------------------------------------------------------------ helpers

def waypoint_lines(output: str) -> list[np.ndarray]:
    rows = re.findall(r"Waypoint: \[([^\]]*)\]", output)
    return [np.array([float(v) for v in row.split()]) for row in rows]


def assert_collision_free(path: np.ndarray, checker: ArmCollisionChecker, resolution: float):
    for a, b in zip(path[:-1], path[1:]):
        edge = checker.edge(a, b, resolution)
        ok = checker.valid(edge)
        assert ok.all(), f"edge {a} -> {b} collides at {edge[~ok][0]}: " \
                         f"{checker.why_invalid(edge[~ok][0])}"


# ------------------------------------------------------------------------------ command line

@pytest.mark.parametrize("value, words", [
    ("[1.51, 0.61]", "goal_config must have 3 values [joint1, joint2, joint3], got 2"),
    ("[.nan, 0.61, 1.41]", "non-finite values (NaN or inf) for joint1"),
    ("[1.51, 0.61, 4.0]", "joint3 = 4 rad is outside its joint limits [-3.14, 3.14] rad"),
    ("[1.5, 2, 1.0]", "Sequence should be of same type"),
    ("'1.0, hello, 2.0'", "is not a list of angles"),
])
def test_bad_goal_config_is_one_error_and_exit_2(value, words):
    result = run(["sampling_based_planner", "--ros-args", "-p", f"goal_config:={value}"],
                 timeout=60)
    text = result.stdout + result.stderr
    assert result.returncode == 2, text
    assert words in text
    assert "Traceback" not in text
    errors = [line for line in text.splitlines() if "error" in line.lower()
              and "[rcl]" not in line]
    assert len(errors) == 1, text


def test_unknown_parameter_is_reported_not_silently_ignored():
    with planner("sampling_based_planner", "use_goal_sampling:=True", "rrts_expand_dst:=0.5",
                 "input_timeout:=0.2") as node:
        node.wait_for(r"Parameter rrts_expand_dst given on the command line is not a parameter "
                      r"of sampling_based_planner and is ignored", timeout=60)
        node.wait_for(r"Parameter use_goal_sampling given on the command line", timeout=5)
        node.wait_for(r"Still waiting", timeout=30)


def test_out_of_range_parameter_and_stray_argument_exit_2():
    result = run(["sampling_based_planner", "--ros-args", "-p", "rrts_expand_dist:=-1.0"],
                 timeout=60)
    assert result.returncode == 2
    assert "rrts_expand_dist = -1.0 is outside its range [0.001, 10.0]" in result.stdout + \
        result.stderr
    stray = run(["sampling_based_planner", "goal_config:=[1, 2, 3]"], timeout=60)
    assert stray.returncode == 2 and "parameters go after --ros-args" in stray.stderr


# ------------------------------------------------------------------------------ waiting, describe

def test_waits_for_missing_inputs_and_describes_parameters():
    with planner("sampling_based_planner", "input_timeout:=0.5") as node:
        node.wait_for(r"Initializing sampling_based_planner node\.\.\.", timeout=60)
        node.wait_for(r"Still waiting after 0\.5 s for /joint_states: no joint state yet",
                      timeout=30)
        node.wait_for(r"Still waiting after 0\.5 s for /obstacle_markers: no obstacle scene",
                      timeout=30)
        described = run(["robot_3r_param", "describe", "/sampling_based_planner",
                         "rrts_expand_dist"], timeout=60)
        assert described.returncode == 0, described.stderr
        assert described.stdout.startswith(
            "Parameter name: rrts_expand_dist\n"
            "  Type: double\n"
            "  Description: Maximum distance (in radians) between nodes in the RRT* tree.\n"
            "Controls how far the tree grows in a single iteration.\n"
            "Recommended value: 0.1 - 0.5 radians.\n"
            "  Constraints:\n"
            "    Min value: 0.001\n"
            "    Max value: 10.0\n")
        dump = run(["robot_3r_param", "dump", "sampling_based_planner"], timeout=60)
        assert dump.returncode == 0
        assert dump.stdout.startswith("/sampling_based_planner:\n  ros__parameters:\n")
        for line in ("    rrts_max_iter: 300", "    stop_if_plan_found: true",
                     "    random_seed: 42", "    collision_checker: proximity",
                     "    - 1.5093"):
            assert line in dump.stdout.splitlines(), line
        got = run(["robot_3r_param", "get", "/sampling_based_planner", "rrts_goal_sample_rate"],
                  timeout=60)
        assert got.stdout.strip() == "Double value is: 0.3"
        unknown = run(["robot_3r_param", "describe", "/sampling_based_planner", "no_such"],
                      timeout=60)
        assert unknown.returncode == 1 and "Parameter not declared" in unknown.stderr
        node.wait_for(r"Still waiting", timeout=30, start=len(node.lines))  # still waiting
    missing = run(["robot_3r_param", "--timeout", "1", "list", "/no_such_node"], timeout=60)
    assert missing.returncode == 1 and "Node not found: /no_such_node" in missing.stderr
    invalid = run(["robot_3r_param", "list", "bad name!"], timeout=60)
    assert invalid.returncode == 1 and "invalid node name 'bad name!'" in invalid.stderr
    assert "Traceback" not in invalid.stderr


# ------------------------------------------------------------------------------ RRT*

def test_rrt_star_plans_publishes_and_keeps_running(world, mcap_recorder, listener):
    robot = load_robot()
    planner_topics = ["/smpb_planner/jsp_path", "/smpb_planner/ee_path",
                      "/planned_jsp_path_markers", "/ee_path_marker"]
    rec = mcap_recorder(planner_topics + ["/joint_states"])
    listen = listener({"/smpb_planner/ee_path": Path, "/ee_path_marker": MarkerArray,
                       "/planned_jsp_path_markers": MarkerArray})
    # the manual's section 3.1 command (+ show_ee_path); the planner waits for its inputs
    with planner("sampling_based_planner", GOAL_ARG, "check_collision:=True",
                 "show_ee_path:=True") as node:
        for topic in planner_topics:  # recorder subscribed before anything is published
            rec.wait_for_topic(topic)
        world()
        rec.wait_for_topic("/joint_states")
        # the recorder's reader matched the broadcaster (discovery lags on a busy machine)
        rec.wait_for_message("/joint_states", timeout=60)
        cost = float(node.wait_for(r"Path cost: (\d+\.\d{3})$", timeout=120).group(1))
        output = node.output
        assert "Planning attempt 1/1" in output and "Found a path on attempt 1!" in output
        waypoints = waypoint_lines(output)
        count = int(re.search(r"Num waypoints: (\d+)", output).group(1))
        assert count == len(waypoints) >= 3
        assert re.search(r"Waypoint: \[0\. 0\. 0\.\]$", output, re.M)  # the sim's zero start
        assert output.count("Waypoint: [1.51 0.61 1.41]") == 1
        assert re.search(r"Waypoint: \[1\.51 0\.61 1\.41\]\n.*Num waypoints", output)
        for topic in ("/smpb_planner/ee_path", "/ee_path_marker", "/planned_jsp_path_markers"):
            listen.wait(topic)
        assert node.proc.poll() is None  # stop_if_plan_found: stops planning, keeps running
        for topic in planner_topics:  # the recorder may lag behind the listener on a busy box
            rec.wait_for_message(topic, timeout=60)
    messages = rec.stop()

    trajectory = messages["/smpb_planner/jsp_path"][-1].msg
    assert list(trajectory.joint_names) == ["joint1", "joint2", "joint3"]
    path = np.array([p.positions for p in trajectory.points])
    assert len(path) == count
    start_state = messages["/joint_states"][0].msg
    np.testing.assert_allclose(path[0], conversions.joint_state_to_q(start_state,
                                                                     robot.joint_names))
    np.testing.assert_allclose(path[-1], GOAL)  # exactly the goal_config parameter
    np.testing.assert_allclose(np.round(path, 2) + 0.0, np.array(waypoints), atol=1e-9)
    assert cost == pytest.approx(np.linalg.norm(np.diff(path, axis=0), axis=1).sum(), abs=5e-4)
    times = [conversions.duration_to_seconds(p.time_from_start) for p in trajectory.points]
    assert times[0] == 0.0 and all(b > a for a, b in zip(times, times[1:]))
    # collision-free when re-checked 10x finer than rrts_path_resolution (0.1 rad)
    assert_collision_free(path, ArmCollisionChecker(load_scene("sparse"), robot, 0.1), 0.01)

    ee = messages["/smpb_planner/ee_path"][-1].msg
    assert ee.header.frame_id == "base_link"
    first, last = ee.poses[0].pose.position, ee.poses[-1].pose.position
    np.testing.assert_allclose([first.x, first.y, first.z], robot.tool_positions(path[0])[0],
                               atol=1e-9)
    np.testing.assert_allclose([last.x, last.y, last.z], robot.tool_positions(path[-1])[0],
                               atol=1e-9)

    markers = messages["/planned_jsp_path_markers"][-1].msg.markers
    assert markers[0].action == Marker.DELETEALL
    cubes = markers[1:]
    assert len(cubes) == 5 * count and all(m.type == Marker.CUBE for m in cubes)
    by_key = {(m.ns, m.id): m for m in cubes}
    rgba = lambda m: (m.color.r, m.color.g, m.color.b, m.color.a)  # noqa: E731
    assert rgba(by_key[("path_wp_0", 3)]) == pytest.approx(path_markers.START_COLOR)
    assert rgba(by_key[(f"path_wp_{count - 1}", 4)]) == pytest.approx(path_markers.GOAL_COLOR)
    assert rgba(by_key[("path_wp_1", 3)]) == pytest.approx((0.0, 0.0, 0.0, 0.16))
    strip = messages["/ee_path_marker"][-1].msg.markers[-1]
    assert strip.type == Marker.LINE_STRIP and strip.scale.x == pytest.approx(0.015)
    assert rgba(strip) == pytest.approx(path_markers.RRT_STAR_EE_COLOR)


def test_colliding_goal_prints_lab_lines_and_exits_1(world):
    world()
    node = planner("sampling_based_planner", COLLIDING_GOAL_ARG, "check_collision:=True")
    code = node.wait_exit(timeout=120)
    lines = node.output
    assert code == 1, lines
    expected = ["Goal configuration [1.38 1.91 0.51] is in collision!",
                "Could not find a path. Goal configuration in collision.",
                "Planning failed on single attempt. Stopping further planning.",
                "Stopping node due to planning failure."]
    positions = [lines.index(text) for text in expected]
    assert positions == sorted(positions)
    assert "link3 is 0.020 m inside obstacle 1" in lines  # the checker says why
    assert "default goal" not in lines  # the user chose this goal
    assert "Traceback" not in lines


def test_colliding_start_prints_lab_lines_and_exits_1(world):
    world(initial=[1.38, 1.91, 0.51])  # the simulator starts inside obstacle 1
    node = planner("sampling_based_planner", GOAL_ARG)
    assert node.wait_exit(timeout=120) == 1, node.output
    out = node.output
    assert out.index("Start configuration [1.38 1.91 0.51] is in collision!") < out.index(
        "Could not find a path. Start configuration in collision.") < out.index(
        "Planning failed on single attempt. Stopping further planning.")
    assert "Goal configuration" not in out


def test_start_is_matched_by_joint_name(world, listener):
    world(sim=False)
    helper = listener({"/smpb_planner/jsp_path": JointTrajectory})
    foreign = JointState(name=["gripper", "joint3", "joint1", "joint2"],
                         position=[0.9, 0.3, 0.1, 0.2])  # another order, an extra joint
    helper.publish_periodically("/joint_states", JointState, foreign)
    with planner("sampling_based_planner", GOAL_ARG, "use_goal_biased_sampling:=True") as node:
        node.wait_for(PLANNED, timeout=120)
        assert "Waypoint: [0.1 0.2 0.3]" in node.output, node.output
        path = helper.wait("/smpb_planner/jsp_path")
        np.testing.assert_allclose(path.points[0].positions, [0.1, 0.2, 0.3])


def test_joint_state_conversion_by_name_and_its_errors():
    msg = JointState(name=["joint2", "joint1", "joint3"], position=[2.0, 1.0, 3.0])
    np.testing.assert_array_equal(conversions.joint_state_to_q(msg, ("joint1", "joint2", "joint3")),
                                  [1.0, 2.0, 3.0])
    with pytest.raises(conversions.MissingJointsError, match="has no joint3"):
        conversions.joint_state_to_q(JointState(name=["joint1", "joint2"], position=[0.0, 0.0]),
                                     ("joint1", "joint2", "joint3"))
    with pytest.raises(conversions.MissingJointsError, match="only 1 positions"):
        conversions.joint_state_to_q(JointState(name=["joint1", "joint2", "joint3"],
                                                position=[0.0]), ("joint1", "joint2", "joint3"))


def test_trajectory_timing_respects_the_scaled_velocity_limit():
    path = np.array([[0.0, 0.0, 0.0], [0.5, 0.1, 0.0], [0.5, 0.1, 0.0], [0.5, 0.1, -1.0]])
    msg = conversions.path_to_joint_trajectory(path, ("joint1", "joint2", "joint3"),
                                               [1.25] * 3, scaling=0.5)
    times = [conversions.duration_to_seconds(p.time_from_start) for p in msg.points]
    # slowest joint at 0.625 rad/s: 0.5 rad -> 0.8 s, repeated point -> 0.01 s, 1 rad -> 1.6 s
    assert times == pytest.approx([0.0, 0.8, 0.81, 2.41])
    np.testing.assert_array_equal(joint_trajectory_positions(
        msg, ("joint1", "joint2", "joint3")), path)


def test_colliding_goal_without_stop_on_failure_keeps_running_and_replans(world):
    world()
    with planner("sampling_based_planner", COLLIDING_GOAL_ARG, "stop_on_failure:=False",
                 "use_goal_biased_sampling:=True") as node:
        node.wait_for(r"Planning failed on single attempt", timeout=120)
        node.wait_for(r"stop_on_failure is false: the node keeps running", timeout=10)
        status = run(["robot_3r_param", "get", "/sampling_based_planner",
                      "start_goal_collision"], timeout=60)
        assert status.stdout.strip() == "String value is: goal"
        mark = len(node.lines)
        changed = run(["robot_3r_param", "set", "/sampling_based_planner", "goal_config",
                       "[1, 0, 1]"], timeout=60)  # integers, as a user types them
        assert changed.returncode == 0 and "Set parameter successful" in changed.stdout
        node.wait_for(r"Parameters changed \(goal_config=\[1\. 0\. 1\.\]\): planning again\.",
                      timeout=30, start=mark)
        node.wait_for(PLANNED, timeout=120, start=mark)
        assert "Waypoint: [1. 0. 1.]" in node.output, node.output
        assert node.proc.poll() is None


def test_check_collision_false_warns_then_plans_through_obstacles(world):
    world()
    with planner("sampling_based_planner", COLLIDING_GOAL_ARG, "check_collision:=False") as node:
        node.wait_for(r"check_collision set to False: planning without collision checks",
                      timeout=60)
        node.wait_for(PLANNED, timeout=120)
        assert "Waypoint: [1.38 1.91 0.51]" in node.output, node.output
        assert "is in collision" not in node.output


def test_runtime_goal_change_replans_from_current_state(world, listener):
    world()
    listen = listener({"/smpb_planner/jsp_path": JointTrajectory, "/ee_path_marker": MarkerArray})
    with planner("sampling_based_planner", "goal_config:=[1, 0, 1]",  # integers
                 "use_goal_biased_sampling:=True") as node:
        node.wait_for(PLANNED, timeout=120)
        first = listen.wait("/smpb_planner/jsp_path", 1)
        np.testing.assert_allclose(first.points[-1].positions, [1.0, 0.0, 1.0])
        refused = run(["robot_3r_param", "set", "/sampling_based_planner", "goal_config",
                       "[1.0, 2.0]"], timeout=60)
        assert refused.returncode == 1
        assert "Setting parameter failed: goal_config must have 3 values" in refused.stderr
        refused = run(["robot_3r_param", "set", "/sampling_based_planner", "goal_config",
                       "[0.0, 0.0, 9.0]"], timeout=60)
        assert refused.returncode == 1 and "outside its joint limits" in refused.stderr
        mark = len(node.lines)
        accepted = run(["robot_3r_param", "set", "/sampling_based_planner", "goal_config",
                        "[-1.0, 0.3, 0.8]"], timeout=60)
        assert accepted.returncode == 0, accepted.stderr
        node.wait_for(re.escape("Parameters changed (goal_config=[-1.   0.3  0.8])"), timeout=30,
                      start=mark)
        node.wait_for(PLANNED, timeout=120, start=mark)
        second = listen.wait("/smpb_planner/jsp_path", 2)
        np.testing.assert_allclose(second.points[0].positions, [0.0, 0.0, 0.0])
        np.testing.assert_allclose(second.points[-1].positions, [-1.0, 0.3, 0.8])
        assert node.output.count("Parameters changed") == 1  # the refused ones did nothing
        # a display parameter redraws the current path without planning again
        shown = run(["robot_3r_param", "set", "/sampling_based_planner", "show_ee_path", "true"],
                    timeout=60)
        assert shown.returncode == 0, shown.stderr
        strip = listen.wait("/ee_path_marker").markers[-1]
        assert strip.type == Marker.LINE_STRIP and len(strip.points) > len(second.points)
        assert node.output.count("Planning attempt") == 2


def test_plain_rrt_is_available_as_planning_algorithm(world):
    world()
    with planner("sampling_based_planner", GOAL_ARG, "planning_algorithm:=rrt",
                 "use_goal_biased_sampling:=True") as node:
        node.wait_for(PLANNED, timeout=120)
        assert "Found a path on attempt 1!" in node.output, node.output
        # RRT never rewires (the metrics line follows the lab's lines)
        node.wait_for(r"Planning metrics: \d+ iterations, \d+ tree nodes, 0 rewires", timeout=30)


def test_tiny_expand_dist_fails_and_says_why(world):
    world()
    node = planner("sampling_based_planner", GOAL_ARG, "check_collision:=True",
                   "use_goal_biased_sampling:=True", "rrts_expand_dist:=0.01")
    code = node.wait_exit(timeout=180)
    out = node.output
    assert code == 1, out
    assert "rrts_expand_dist 0.01 rad is below rrts_path_resolution 0.1 rad" in out
    assert "Could not find a path (attempt 1/1)" in out
    assert re.search(r"only a node within 0\.010 rad of the goal may connect to it, so the goal "
                     r"2\.154 rad away needs at least 216 iterations", out)
    assert "Planning failed on single attempt. Stopping further planning." in out


def test_epsilon_one_is_allowed_with_a_warning(world):
    world()
    with planner("sampling_based_planner", "goal_config:=[1.01, 1.1, 1.41]",
                 "use_goal_biased_sampling:=True", "rrts_goal_sample_rate:=1.0") as node:
        node.wait_for(r"rrts_goal_sample_rate is 1\.0: every sample is drawn near the goal",
                      timeout=60)
        node.wait_for(r"Path cost: \d+\.\d{3}|Planning failed", timeout=120)


# ------------------------------------------------------------------------------ Informed RRT*

def test_informed_planner_refines_and_prints_the_comparison(world, listener):
    robot = load_robot()
    world()
    listen = listener({"/inf_smpb_planner/jsp_path": JointTrajectory,
                       "/inf_smpb_planner/ee_path": Path, "/ee_path_marker": MarkerArray})
    # the manual's Exercise 1 command, use_goal_sampling alias included
    with planner("informed_rrts_planner", GOAL_ARG, "check_collision:=True",
                 "show_ee_path:=True", "use_goal_sampling:=True") as node:
        node.wait_for(r"Initializing informed_rrt_star node", timeout=60)
        count = int(node.wait_for(r"Publishing final path with (\d+) waypoints",
                                  timeout=240).group(1))
        out = node.output
        for k in range(1, 11):
            assert f"Planning attempt {k}/10" in out
        assert "Planning attempt 11/10" not in out
        assert re.search(r"Informed sampling initialized: c_min=2\.154, b=\d", out)
        first = float(re.search(r"First RRT\* solution cost: " + FLOAT, out).group(1))
        final, improvement = map(float, re.search(
            r"Final Informed RRT\* solution cost: " + FLOAT + r" \(improvement: " + FLOAT + r"\)",
            out).groups())
        assert final <= first and improvement == pytest.approx(first - final, abs=1.5e-3)
        assert final >= 2.154 - 1e-3  # never below the straight-line lower bound c_min
        block = out[out.index("PLANNING COMPLETE - SOLUTION COMPARISON"):]
        assert "=" * 80 in block and "-" * 80 in block
        assert f"Final Informed RRT* waypoint count: ({count}):" in block
        rows = re.findall(r"  \[(\d+)\] \[([^\]]*)\]", block)
        assert [int(i) for i, _ in rows] == list(range(count))
        assert rows[-1][1].split() == ["1.51", "0.61", "1.41"]
        costs = [float(c) for c in re.findall(r"Current best Informed RRT\* cost: " + FLOAT, out)]
        assert costs == sorted(costs, reverse=True)  # never gets worse between attempts

        trajectory = listen.wait("/inf_smpb_planner/jsp_path")
        path = np.array([p.positions for p in trajectory.points])
        assert len(path) == count
        np.testing.assert_allclose(path[0], [0.0, 0.0, 0.0])
        np.testing.assert_allclose(path[-1], GOAL)
        assert final == pytest.approx(np.linalg.norm(np.diff(path, axis=0), axis=1).sum(),
                                      abs=5e-4)
        assert_collision_free(path, ArmCollisionChecker(load_scene("sparse"), robot, 0.1), 0.01)
        strip = listen.wait("/ee_path_marker").markers[-1]
        assert (strip.color.r, strip.color.g, strip.color.b) == (1.0, 0.0, 1.0)  # magenta
        assert len(listen.wait("/inf_smpb_planner/ee_path").poses) > count
        assert node.proc.poll() is None  # stop_if_plan_found false: still running


def test_connect_start_to_goal_takes_the_free_straight_line_and_stops_refining(world, listener):
    world()
    listen = listener({"/inf_smpb_planner/jsp_path": JointTrajectory})
    with planner("informed_rrts_planner", GOAL_ARG, "use_goal_sampling:=True",
                 "connect_start_to_goal:=True") as node:
        node.wait_for(r"Publishing final path with 2 waypoints", timeout=120)
        out = node.output
        assert "Planning attempt 1/10" in out and "Planning attempt 2/10" not in out
        assert "equals the straight-line lower bound c_min = 2.154" in out
        assert "Final Informed RRT* solution cost: 2.154 (improvement: 0.000)" in out
        path = np.array([p.positions for p in listen.wait("/inf_smpb_planner/jsp_path").points])
        np.testing.assert_allclose(path, [[0.0, 0.0, 0.0], GOAL])


# ------------------------------------------------------------------------------ goal bias study

def goal_bias_study(rates=(0.1, 0.3, 0.5, 0.7), seeds=range(10)):
    """Median waypoints and cost of the node's RRT* (lab parameters) over seeds, per epsilon.

    Runs the node's own planner construction (``make_sampling_planner`` with the node's parameters)
    without ROS, on the manual's query: sparse scene, start 0, goal [1.51, 0.61, 1.41].
    """
    from robot_3r_planners.arm_problem import arm_primitives
    from robot_3r_planners.core.termination import iteration_limit
    from robot_3r_planners.nodes.planner_node import make_sampling_planner
    from robot_3r_planners.params import default_params

    robot = load_robot()
    checker = ArmCollisionChecker(load_scene("sparse"), robot, clearance=0.1)
    table = {}
    for rate in rates:
        params = default_params(use_goal_biased_sampling=True, rrts_goal_sample_rate=rate)
        waypoints, costs = [], []
        for seed in seeds:
            planner = make_sampling_planner(np.zeros(3), np.array(GOAL), robot.lower, robot.upper,
                                    arm_primitives(checker, params.rrts_path_resolution, robot),
                                    params, np.random.default_rng(seed))
            result = planner.solve(iteration_limit(params.rrts_max_iter))
            if result.solved:
                waypoints.append(result.num_waypoints)
                costs.append(result.cost)
        table[rate] = (len(waypoints), statistics.median(waypoints), statistics.median(costs))
    return table


def test_goal_bias_gives_fewer_waypoints_as_epsilon_grows(capsys):
    table = goal_bias_study()
    with capsys.disabled():
        print("\nepsilon  solved  median waypoints  median cost")
        for rate, (solved, waypoints, cost) in table.items():
            print(f"{rate:7.1f}  {solved:6d}  {waypoints:16.1f}  {cost:11.3f}")
    medians = [table[r][1] for r in (0.1, 0.3, 0.5, 0.7)]
    assert all(table[r][0] == 10 for r in table)  # every seed solves
    assert medians == sorted(medians, reverse=True) and medians[0] > medians[-1]
    costs = [table[r][2] for r in (0.1, 0.3, 0.5, 0.7)]
    assert costs[0] > costs[-1]
