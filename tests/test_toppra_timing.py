"""Time-optimal timing with TOPP-RA (issue 14 item 5): every velocity and acceleration limit holds at
1 ms sampling, the trajectory passes through its waypoints, and the real simulator executes it."""
import threading
import time

import numpy as np
import pytest

from robot_3r_description.model import JOINT_NAMES, load_robot
from robot_3r_trajectory.conversions import samples_to_joint_trajectory
from robot_3r_trajectory.time_optimal import CHECK_PERIOD, TimeOptimalTrajectory, toppra_trajectory
from robot_3r_trajectory.via_points import lab_via_points, via_point_trajectory

ROBOT = load_robot()
V_MAX, A_MAX = ROBOT.velocity_limit, ROBOT.acceleration_limit
#: A planner-like path: few waypoints, long straight edges, a sharp turn.
SPARSE_PATH = np.array([[0.0, 0.0, 0.0], [0.9, 0.3, -0.2], [1.1, 1.2, 0.6], [0.2, 1.4, 1.5]])


@pytest.fixture(scope="module")
def lab():
    return toppra_trajectory(lab_via_points(), V_MAX, A_MAX)


def dense(trajectory: TimeOptimalTrajectory):
    times = np.arange(0.0, trajectory.duration + CHECK_PERIOD, CHECK_PERIOD)
    return (times,) + trajectory.trajectory.evaluate(times)


@pytest.mark.parametrize("case", ["lab", "sparse path"])
def test_every_limit_holds_at_1_ms(case, lab):
    trajectory = lab if case == "lab" else toppra_trajectory(SPARSE_PATH, V_MAX, A_MAX)
    _t, _q, v, a = dense(trajectory)
    assert np.all(np.abs(v) <= V_MAX), np.abs(v).max(axis=0)
    assert np.all(np.abs(a) <= A_MAX), np.abs(a).max(axis=0)
    # time-optimal: some joint is near its acceleration limit (bang-bang), and the stretch is small
    assert np.abs(a).max() > 0.95 * A_MAX.max()
    assert 1.0 <= trajectory.stretch < 1.2
    assert trajectory.duration == pytest.approx(trajectory.optimal_duration * trajectory.stretch, rel=1e-9)
    # the samples the controller gets are the trajectory (the quintic passes through them)
    q, v_s, a_s = trajectory.trajectory.evaluate(trajectory.samples.times)
    np.testing.assert_allclose(q, trajectory.samples.positions, atol=1e-12)
    np.testing.assert_allclose(v_s, trajectory.samples.velocities, atol=1e-9)


def test_rest_to_rest_through_every_waypoint(lab):
    times, q, v, _a = dense(lab)
    points = lab_via_points()
    np.testing.assert_allclose(q[0], points[0], atol=1e-12)
    np.testing.assert_allclose(q[-1], points[-1], atol=1e-12)
    assert np.abs(v[0]).max() == 0.0 and np.abs(v[-1]).max() < 1e-12
    np.testing.assert_array_equal(lab.samples.velocities[-1], 0.0)
    # the spline passes through every via point (within the 1 ms grid: |v| ≤ 1.25 rad/s · 0.5 ms)
    gaps = [np.min(np.max(np.abs(q - p), axis=1)) for p in points]
    assert max(gaps) < 1.25 * CHECK_PERIOD
    assert np.all(np.diff(lab.samples.times) > 0)
    assert np.max(np.diff(lab.samples.times)) <= 0.01 * lab.stretch + 1e-12  # the sample period, stretched


def test_toppra_beats_both_via_point_timings_on_the_lab_path(lab):
    cubic = via_point_trajectory(lab_via_points(), velocity_limit=V_MAX, acceleration_limit=A_MAX)
    spline = via_point_trajectory(lab_via_points(), smooth="spline", velocity_limit=V_MAX, acceleration_limit=A_MAX)
    assert lab.duration < spline.duration < cubic.duration


def test_duplicate_waypoints_are_merged():
    doubled = np.repeat(SPARSE_PATH, 2, axis=0)
    a = toppra_trajectory(doubled, V_MAX, A_MAX)
    b = toppra_trajectory(SPARSE_PATH, V_MAX, A_MAX)
    assert a.via_points.shape == SPARSE_PATH.shape
    assert a.duration == pytest.approx(b.duration, rel=1e-12)


@pytest.mark.parametrize("velocity, acceleration, message", [
    (V_MAX, -A_MAX, "acceleration limit"),
    (V_MAX, np.array([0.8, 0.0, 0.8]), "acceleration limit"),
    (V_MAX, np.inf, "acceleration limit"),            # has_acceleration_limits: false
    (np.array([1.25, np.nan, 1.25]), A_MAX, "velocity limit"),
])
def test_bad_limits_are_one_line_errors(velocity, acceleration, message):
    with pytest.raises(ValueError, match=message) as info:
        toppra_trajectory(SPARSE_PATH, velocity, acceleration)
    assert "\n" not in str(info.value) and "finite positive" in str(info.value)


@pytest.mark.parametrize("points, message", [
    ([[0.0, 0.0, 0.0]] * 3, "two distinct waypoints"),
    ([[0.0, 0.0, 0.0], [np.nan, 0.0, 0.0]], "finite"),
    ([0.0, 1.0, 2.0], "2-D"),
])
def test_bad_waypoints_are_one_line_errors(points, message):
    with pytest.raises(ValueError, match=message):
        toppra_trajectory(points, V_MAX, A_MAX)


# ------------------------------------------------------------------ the simulator's acceleration bound
def feasibility(points, dt, limits, enforce=True):
    """check_feasibility (acceleration bound on) of a rest-to-rest cubic through ``points``, ``dt`` s
    per segment."""
    from robot_3r_sim import execution as ex

    raw = ex.RawTrajectory(tuple(JOINT_NAMES), tuple(
        ex.RawPoint(tuple(q), (0.0, 0.0, 0.0), (), (), int(round(i * dt * 1e9))) for i, q in enumerate(points)), 0)
    trajectory = ex.validate_trajectory(raw, JOINT_NAMES, limits, 0)
    state = ex.hold(np.asarray(points[0], float))
    plan = ex.SplineTrajectory(trajectory, 0, 0, state)
    ex.check_feasibility(plan, limits, state, enforce_acceleration_limits=enforce)


def test_the_execution_core_bounds_accelerations_from_the_limits_file():
    from robot_3r_sim import execution as ex

    limits = ex.Limits.from_robot(ROBOT)
    np.testing.assert_array_equal(limits.acceleration, A_MAX)
    # a rest-to-rest cubic peaks at 6 Δ / T² at both ends: Δ = 0.3 rad in 1.5 s is exactly 0.8 rad/s²
    feasibility([[0, 0, 0], [0, 0.3, 0]], 1.5, limits)
    with pytest.raises(ex.GoalRejected, match=r"Trajectory needs 0\.811 rad/s\^2 on joint joint2 \(at t = "
                                              r"(0\.000|1\.490) s\), above its acceleration limit 0\.8 rad/s\^2"):
        feasibility([[0, 0, 0], [0, 0.3, 0]], 1.49, limits)
    # off unless asked for (JTC has no acceleration bound); has_acceleration_limits: false (inf),
    # or Limits without accelerations: no bound either
    feasibility([[0, 0, 0], [0, 0.3, 0]], 0.5, limits, enforce=False)
    unbounded = ex.Limits(limits.lower, limits.upper, limits.velocity, np.array([0.8, np.inf, 0.8]))
    feasibility([[0, 0, 0], [0, 0.3, 0]], 0.5, unbounded)
    feasibility([[0, 0, 0], [0, 0.3, 0]], 0.5, ex.Limits(limits.lower, limits.upper, limits.velocity))
    # the worst joint relative to its limit is named
    with pytest.raises(ex.GoalRejected, match="on joint joint3"):
        feasibility([[0, 0, 0], [0.2, 0, 0.4]], 1.0, limits)


# ---------------------------------------------------------------------------------- real simulator
@pytest.fixture(scope="module")
def simulator_client():
    """The real robot_3r_sim process and an action client in this process (own context)."""
    import rclpy
    from control_msgs.action import FollowJointTrajectory
    from rclpy.context import Context
    from rclpy.executors import SingleThreadedExecutor

    from robot_3r_sim.action_client import SafeActionClient as ActionClient
    from rosutil import NodeProcess

    context = Context()
    rclpy.init(context=context)
    node = rclpy.create_node("toppra_test_client", context=context)
    executor = SingleThreadedExecutor(context=context)
    executor.add_node(node)
    thread = threading.Thread(target=executor.spin, daemon=True)
    thread.start()
    try:
        # The acceleration bound on (off by default, as in JTC): what TOPP-RA times must pass it.
        with NodeProcess(["robot_3r_sim", "--ros-args", "-p", "enforce_acceleration_limits:=true"]) as simulator:
            simulator.wait_for("robot_3r_sim ready", timeout=60)
            client = ActionClient(node, FollowJointTrajectory,
                                  "/threedofbot_joint_trajectory_controller/follow_joint_trajectory")
            assert client.wait_for_server(timeout_sec=60)
            yield simulator, client
            client.destroy()
    finally:
        executor.shutdown()
        node.destroy_node()
        rclpy.try_shutdown(context=context)
        thread.join(timeout=5)


def wait_future(future, timeout):
    done = threading.Event()
    future.add_done_callback(lambda _f: done.set())
    assert done.wait(timeout), "no answer in time"
    return future.result()


def send(client, msg):
    from control_msgs.action import FollowJointTrajectory

    return wait_future(client.send_goal_async(FollowJointTrajectory.Goal(trajectory=msg)), 60)


@pytest.mark.ros
def test_the_real_simulator_executes_it_to_goal_successfully_reached(simulator_client):
    simulator, client = simulator_client
    trajectory = toppra_trajectory(SPARSE_PATH[:2], V_MAX, A_MAX)  # 0.97 rad: a few seconds
    msg = samples_to_joint_trajectory(trajectory.samples, JOINT_NAMES)
    assert all(len(p.accelerations) == 3 for p in msg.points)
    handle = send(client, msg)
    assert handle.accepted, simulator.output
    result = wait_future(handle.get_result_async(), 60 + trajectory.duration).result
    assert result.error_code == result.SUCCESSFUL
    assert result.error_string == "Goal successfully reached!"


@pytest.mark.ros
def test_the_real_simulator_rejects_an_over_acceleration_with_joint_and_value(simulator_client):
    """A rest-to-rest cubic of 0.3 rad in 0.5 s: 0.9 rad/s (under the velocity limit), but
    6 * 0.3 / 0.5^2 = 7.2 rad/s^2, nine times joint_limits.yaml's 0.8."""
    from builtin_interfaces.msg import Duration
    from trajectory_msgs.msg import JointTrajectory, JointTrajectoryPoint

    from sensor_msgs.msg import JointState

    simulator, client = simulator_client
    # Start from wherever the arm is now (an earlier test may have moved it).
    node, states = client._node, []
    subscription = node.create_subscription(JointState, "/joint_states", states.append, 10)
    deadline = time.monotonic() + 30
    while not states and time.monotonic() < deadline:
        time.sleep(0.05)
    node.destroy_subscription(subscription)
    assert states, "no /joint_states from the simulator"
    here = dict(zip(states[-1].name, states[-1].position))
    q = [here[name] for name in JOINT_NAMES]
    target = [q[0], q[1] + 0.3 if q[1] < 2.5 else q[1] - 0.3, q[2]]
    msg = JointTrajectory(joint_names=list(JOINT_NAMES), points=[JointTrajectoryPoint(
        positions=target, velocities=[0.0, 0.0, 0.0], time_from_start=Duration(sec=0, nanosec=500_000_000))])
    handle = send(client, msg)
    assert not handle.accepted
    simulator.wait_for(r"Trajectory needs 7\.2\d\d rad/s\^2 on joint joint2 .*acceleration limit 0\.8", timeout=30)
