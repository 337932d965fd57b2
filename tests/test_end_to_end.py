"""Plan → trajectory → execution with the real processes, checked on the MCAP they recorded.

Each test runs the pip-route bringup (kinematic simulator + obstacle and geometry publishers),
optionally the Informed RRT* planner, and via_point_trajectory, records with robot_3r_record and
asserts on what the recording holds:

* the goal succeeded ("Goal successfully reached!", exit 0);
* the recorded joint states end at the last via point (the planned goal) to 1e-6 rad;
* the recorded end-effector path passes within 2 mm of every via point's end-effector position
  (rest-to-rest segments stop at each one);
* every recorded configuration is collision-free under the exact checker with the planners'
  0.1 m clearance (the lab's default via points in the dense scene excepted: they pass 0.054 m
  from a post, which the node reports).
"""
import numpy as np
import pytest
from visualization_msgs.msg import Marker

from robot_3r_description.model import load_robot
from robot_3r_description.collision import ArmCollisionChecker
from robot_3r_description.markers import scene_from_marker_array
from robot_3r_trajectory.via_points import lab_via_points
from rosutil import NodeProcess

pytestmark = pytest.mark.ros

CLEARANCE = 0.1          # the planners' min_obs_dist
VIA_POINT_DISTANCE = 0.002
DENSE_GOAL = [-1.5, 0.6, 1.4]   # free with 0.1 m clearance in the ring (arm_ready is inside post 4)


#: recordings on a busy machine: a deep /joint_states history so no sample is overwritten
DEEP_HISTORY = ["-p", "joint_states_depth:=200"]


def bringup(*args):
    process = NodeProcess(["robot_3r_bringup", *args, "--ros-args", *DEEP_HISTORY])
    process.wait_for(r"robot_3r_sim ready", timeout=60)
    return process


def recorded_joint_positions(messages):
    names = list(load_robot().joint_names)
    rows = []
    for item in messages["/joint_states"]:
        positions = dict(zip(item.msg.name, item.msg.position))
        rows.append([positions[n] for n in names])
    return np.array(rows)


def recorded_planned_path(messages, topic):
    msg = messages[topic][-1].msg
    index = [list(msg.joint_names).index(n) for n in load_robot().joint_names]
    return np.array([[p.positions[i] for i in index] for p in msg.points])


def check_execution(messages, via_points, clearance=CLEARANCE):
    robot = load_robot()
    q = recorded_joint_positions(messages)
    assert q.shape[0] > 100
    np.testing.assert_allclose(q[-1], via_points[-1], atol=1e-6, rtol=0)
    executed = robot.tool_positions(q)
    targets = robot.tool_positions(via_points)
    gaps = np.linalg.norm(executed[None, :, :] - targets[:, None, :], axis=2).min(axis=1)
    assert gaps.max() <= VIA_POINT_DISTANCE, f"via point {int(gaps.argmax())} missed by {gaps.max():.4f} m"
    scene = scene_from_marker_array(messages["/obstacle_markers"][-1].msg)
    assert len(scene.boxes) > 0
    if clearance is not None:
        checker = ArmCollisionChecker(scene, robot, clearance=clearance)
        valid = checker.valid(q)
        assert valid.all(), checker.why_invalid(q[int(np.argmin(valid))])
    return scene


# The dense scene only: scripts/demo runs the same chain in the sparse scene, and test_demo checks
# its recording alike (waypoints, clearance).
@pytest.mark.parametrize("dense, goal", [(True, DENSE_GOAL)], ids=["dense"])
def test_informed_plan_is_executed_through_every_waypoint(mcap_recorder, dense, goal):
    rec = mcap_recorder()
    with bringup("--is_dense", "true" if dense else "false") as _stack:
        rec.wait_for_topic("/joint_states")
        rec.wait_for_message("/joint_states")  # matched the broadcaster, not only subscribed
        planner_argv = ["informed_rrts_planner"]
        if goal is not None:
            planner_argv += ["--ros-args", "-p", f"goal_config:={goal}"]
        with NodeProcess(planner_argv) as planner, \
                NodeProcess(["via_point_trajectory", "--ros-args", "-p", "via_points_source:=planner",
                             "-p", "time_from_limits:=true"]) as via:
            count = int(planner.wait_for(r"Publishing final path with (\d+) waypoints", timeout=90).group(1))
            via.wait_for(rf"Received a planned path with {count} waypoints", timeout=30)
            # Rest-to-rest segments: 10 points for the first, 9 more for each later one.
            via.wait_for(rf"Sending {10 + 9 * (count - 2)}-point VIA trajectory to controller", timeout=30)
            via.wait_for(r"Goal successfully reached!", timeout=90)
            assert via.wait_exit(timeout=15) == 0
            rec.wait_for_topic("/inf_smpb_planner/jsp_path", timeout=5)
        messages = rec.stop()
    path = recorded_planned_path(messages, "/inf_smpb_planner/jsp_path")
    assert path.shape == (count, 3)
    expected_goal = load_robot().named_states["arm_ready"] if goal is None else np.array(goal)
    np.testing.assert_allclose(path[-1], expected_goal, atol=1e-9)
    check_execution(messages, path)


def test_default_via_points_in_the_sparse_scene(mcap_recorder):
    rec = mcap_recorder()
    with bringup() as _stack:
        rec.wait_for_topic("/joint_states")
        rec.wait_for_message("/joint_states")  # matched the broadcaster, not only subscribed
        with NodeProcess(["via_point_trajectory", "--ros-args", "-p", "time_from_limits:=true"]) as via:
            via.wait_for(r"Sending 163-point VIA trajectory to controller", timeout=30)
            via.wait_for(r"Goal successfully reached!", timeout=60)
            assert via.wait_exit(timeout=15) == 0
            # no clearance warning (0.148 m from the nearest post); the lab's wait for the action
            # server is the only warning a busy machine may add
            assert not [line for line in via.output.splitlines() if "[WARN]" in line
                        and "Trajectory controller action server not available" not in line]
        messages = rec.stop()
    check_execution(messages, lab_via_points())
    # The node's via-point markers were recorded: 19 spheres at the via points' end-effector positions.
    markers = messages["/via_point_markers"][-1].msg.markers
    spheres = np.array([[m.pose.position.x, m.pose.position.y, m.pose.position.z]
                        for m in markers if m.type == Marker.SPHERE])
    np.testing.assert_allclose(spheres, load_robot().tool_positions(lab_via_points()), atol=1e-9)


@pytest.mark.slow  # the lab's timing: 18 segments × 2 s of motion
def test_exercise_2_sequence_as_printed_in_the_manual(mcap_recorder):
    """bringup is_dense:=true exercise:=true, then `via_point_trajectory` with no arguments."""
    rec = mcap_recorder()
    with NodeProcess(["robot_3r_bringup", "--ros-args", "-p", "launch_planning_nodes:=true",
                      "-p", "run_headless:=true", "-p", "is_dense:=true", "-p", "exercise:=true",
                      *DEEP_HISTORY]) as stack:
        stack.wait_for(r"robot_3r_sim ready", timeout=60)
        rec.wait_for_topic("/joint_states")
        rec.wait_for_message("/joint_states")  # matched the broadcaster, not only subscribed
        with NodeProcess(["via_point_trajectory"]) as via:
            warning = via.wait_for(r"\[WARN\].*Minimum obstacle clearance along the trajectory: ([0-9.]+) m",
                                   timeout=30)
            assert float(warning.group(1)) == pytest.approx(0.054, abs=0.0005)
            via.wait_for(r"Sending 163-point VIA trajectory to controller", timeout=15)
            via.wait_for(r"Trajectory goal accepted", timeout=15)
            via.wait_for(r"Goal successfully reached!", timeout=60)
            assert via.wait_exit(timeout=15) == 0
        messages = rec.stop()
    scene = check_execution(messages, lab_via_points(), clearance=None)
    assert len(scene.boxes) == 10
    # Collision-free (no contact) all the way, but closer than the planners' 0.1 m to a post.
    q = recorded_joint_positions(messages)
    touching = ArmCollisionChecker(scene, clearance=0.0)
    assert touching.valid(q).all()
    assert touching.clearances(q).min() == pytest.approx(0.054, abs=0.001)
    stamps = [item.log_time for item in messages["/joint_states"]]
    assert (stamps[-1] - stamps[0]) * 1e-9 >= 36.0  # 18 segments × 2 s
