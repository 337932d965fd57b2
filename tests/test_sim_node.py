"""robot_3r_sim over real DDS: a real ActionClient sends FollowJointTrajectory goals to the
simulator running as its own process; the MCAP recorder (another process) records
/joint_states, and the assertions are made on the recorded file.

The expected motion is computed independently of the simulator with scipy's
``BPoly.from_derivatives`` (the same Hermite/quintic pieces JTC builds).
"""
from __future__ import annotations

import os
import re
import threading
import time

import numpy as np
import pytest

rclpy = pytest.importorskip("rclpy")
FollowJointTrajectory = pytest.importorskip("control_msgs.action").FollowJointTrajectory

from action_msgs.msg import GoalStatus  # noqa: E402
from control_msgs.msg import JointTolerance  # noqa: E402
from robot_3r_sim.action_client import SafeActionClient as ActionClient  # noqa: E402
from rclpy.node import Node  # noqa: E402
from sensor_msgs.msg import JointState  # noqa: E402
from trajectory_msgs.msg import JointTrajectory  # noqa: E402

from robot_3r_sim._cli import single_threaded_executor, spin_until, stop_executor  # noqa: E402
from robot_3r_description.ros_conversions.time import duration_to_ns, ns_to_time, time_to_ns  # noqa: E402
from robot_3r_description.ros_conversions.trajectory import trajectory_to_msg  # noqa: E402
from rosutil import NodeProcess, run  # noqa: E402

pytestmark = pytest.mark.ros

ACTION = "/threedofbot_joint_trajectory_controller/follow_joint_trajectory"
JOINTS = ["joint1", "joint2", "joint3"]
S = 1_000_000_000


class Client:
    """Test-side node: an ActionClient and the latest /joint_states, spun in a thread."""

    def __init__(self):
        self.node = Node("sim_test_client")
        self.action = ActionClient(self.node, FollowJointTrajectory, ACTION)
        self.states: list[JointState] = []
        self._cond = threading.Condition()
        self.node.create_subscription(JointState, "/joint_states", self._on_state, 50)
        # The action's feedback topic itself, deep: rclpy's ActionClient drops the feedback it has
        # not yet handed to the goal's callback once the result is in (it forgets the callback),
        # so on a starved test process the callback may see only a few of the messages sent.
        self.feedback: list = []
        self.node.create_subscription(FollowJointTrajectory.Impl.FeedbackMessage,
                                      ACTION + "/_action/feedback", self._on_feedback, 200)
        self.topic = self.node.create_publisher(
            JointTrajectory, "/threedofbot_joint_trajectory_controller/joint_trajectory", 10)
        # The nodes' own executor (rclpy's events executor), not a MultiThreadedExecutor: with
        # 100 /joint_states a second, rclpy 7's MultiThreadedExecutor spins its wait loop while a
        # pool thread takes each message and kept a core busy for the module's whole life
        # (6.5-8.9 CPU-s per 10 s, against 0.3 here); every callback here is short, so one
        # thread serves them all.
        self.executor = single_threaded_executor()
        self.executor.add_node(self.node)
        # spin_until / stop_executor (the product's own teardown order): stop the spin thread,
        # then shut the executor down, so that no queued handler meets a destroyed guard condition
        self._stop = threading.Event()
        self.thread = threading.Thread(target=spin_until, args=(self.executor, self._stop), daemon=True)
        self.thread.start()

    def _on_state(self, msg):
        with self._cond:
            self.states.append(msg)
            self._cond.notify_all()

    def _on_feedback(self, msg):
        with self._cond:
            self.feedback.append(msg)
            self._cond.notify_all()

    def feedback_of(self, handle, count: int, timeout=10.0) -> list:
        """The feedback messages of a goal (``handle``) on the action's topic, once at least
        ``count`` have arrived."""
        uuid = bytes(handle.goal_id.uuid)

        def mine():
            return [m for m in self.feedback if bytes(m.goal_id.uuid) == uuid]

        with self._cond:
            self._cond.wait_for(lambda: len(mine()) >= count, timeout)
            return mine()

    def latest(self, timeout=10.0) -> JointState:
        """The arm's current state: the first joint state stamped from now on (a backlog of older
        samples may still be arriving; see wait_states)."""
        return self.wait_states(1, timeout)[0]

    def wait_states(self, count: int, timeout=10.0) -> list[JointState]:
        """The next ``count`` joint states stamped from now on.

        Selected by stamp, not by arrival: DDS orders nothing across topics, so states published
        before an action result may still be arriving after it.
        """
        after = self.now_ns()
        found: list[JointState] = []

        def enough() -> bool:
            # Only what arrived since the last look: the list holds every state of the module's
            # life (100 per second), and this runs at each arrival (a scan of all of them made
            # the wait cost more CPU the longer the module ran, most on a slow host).
            nonlocal index
            for js in self.states[index:]:
                if js.header.stamp.sec * 1_000_000_000 + js.header.stamp.nanosec >= after:
                    found.append(js)
            index = len(self.states)
            return len(found) >= count

        with self._cond:
            # One publisher stamps at publish time, so a state stamped from now on cannot be
            # far back in the list; the last second's are looked at all the same.
            index = max(0, len(self.states) - 100)
            assert self._cond.wait_for(enough, timeout)
            return found[:count]

    def now_ns(self) -> int:
        return self.node.get_clock().now().nanoseconds

    def send(self, trajectory: JointTrajectory, feedback=None, **goal_fields):
        goal = FollowJointTrajectory.Goal(trajectory=trajectory, **goal_fields)
        future = self.action.send_goal_async(goal, feedback_callback=feedback)
        return wait(future)

    def shutdown(self):
        self._stop.set()
        self.thread.join(timeout=2.0)
        stop_executor(self.executor, [self.node])
        self.node.destroy_node()


def wait(future, timeout=15.0):
    done = threading.Event()
    future.add_done_callback(lambda _: done.set())
    assert done.wait(timeout), "future timed out"
    return future.result()


def result_of(handle, timeout=15.0):
    return wait(handle.get_result_async(), timeout)


@pytest.fixture(scope="module")
def sim():
    proc = NodeProcess(["robot_3r_sim"])
    proc.wait_for("robot_3r_sim ready", timeout=30)
    yield proc
    proc.stop()


@pytest.fixture(scope="module")
def client(sim):
    rclpy.init()
    c = Client()
    assert c.action.wait_for_server(timeout_sec=30), "action server not discovered"
    c.latest(timeout=30)
    # Our results are only meaningful with our own simulator alone on this ROS domain.
    assert c.node.count_publishers("/joint_states") == 1, \
        f"another /joint_states publisher shares ROS_DOMAIN_ID={os.environ.get('ROS_DOMAIN_ID')}"
    yield c
    c.shutdown()
    rclpy.try_shutdown()


def current_q(client) -> np.ndarray:
    return np.array(client.latest().position)


def expected_spline(times, positions, velocities=None, accelerations=None):
    """scipy piecewise polynomials (one per joint) through the given derivatives."""
    from scipy.interpolate import BPoly  # here: only this file's worker pays the import

    cols = [np.asarray(positions, float)] + [np.asarray(d, float) for d in (velocities, accelerations)
                                            if d is not None]
    stacked = np.stack(cols, axis=-1)
    return [BPoly.from_derivatives(times, stacked[:, j, :]) for j in range(stacked.shape[1])]


def assert_follows(states, start_ns, times, splines, hold_before, final):
    """Every recorded state matches the spline at its stamp (≤ 1e-6 rad), holds outside.

    The one exception is the documented one (robot_3r_sim.joint_state_clock): on a machine that
    stalls the broadcaster child for longer than the take-up lead, the plan reaches it after its
    take-up, and the samples it stamped in between are still the exact hold. Never after the
    child's first sample of the plan.
    """
    checked, arrived = 0, False
    for js in states:
        stamp = time_to_ns(js.header.stamp)
        t = (stamp - start_ns) * 1e-9
        q = np.array(js.position)
        if t < times[0]:
            np.testing.assert_allclose(q, hold_before, atol=1e-9)
        elif t >= times[-1]:
            np.testing.assert_allclose(q, final, atol=1e-9)
            np.testing.assert_allclose(js.velocity, 0.0, atol=1e-12)
        elif not arrived and np.array_equal(q, hold_before) and not np.any(js.velocity):
            continue  # the plan had not reached the child yet
        else:
            arrived = True
            expected = np.array([s(t) for s in splines])
            assert np.max(np.abs(q - expected)) <= 1e-6, (t, q, expected)
            velocity = np.array([s(t, 1) for s in splines])
            assert np.max(np.abs(np.array(js.velocity) - velocity)) <= 1e-6
            checked += 1
    return checked


def test_joint_states_start_at_zero_with_position_and_velocity(client):
    js = client.latest()
    assert list(js.name) == JOINTS
    assert list(js.position) == [0.0, 0.0, 0.0]
    assert list(js.velocity) == [0.0, 0.0, 0.0]


def test_cubic_trajectory_is_followed_exactly(client, sim, mcap_recorder):
    rec = mcap_recorder(["/joint_states"])
    rec.wait_for_topic("/joint_states")
    rec.wait_for_message("/joint_states")  # matched the broadcaster, not only subscribed
    q0 = current_q(client)
    times = [0.0, 0.5, 1.1]
    positions = [q0, q0 + [0.3, -0.2, 0.25], q0 + [0.45, -0.1, 0.4]]
    velocities = [[0, 0, 0], [0.4, 0.1, 0.3], [0, 0, 0]]
    start = client.now_ns() + S // 4  # a stamped start: the test knows exactly when it begins
    handle = client.send(trajectory_to_msg(JOINTS, times, positions, velocities, stamp_ns=start))
    assert handle.accepted
    result = result_of(handle)
    assert result.status == GoalStatus.STATUS_SUCCEEDED
    assert (result.result.error_code, result.result.error_string) == (0, "Goal successfully reached!")
    client.wait_states(3)
    recorded = [m.msg for m in rec.stop()["/joint_states"]]
    splines = expected_spline(times, positions, velocities)
    checked = assert_follows(recorded, start, times, splines, q0, positions[-1])
    assert checked >= 50  # ~1.1 s at 100 Hz recorded inside the trajectory
    np.testing.assert_allclose(recorded[-1].position, positions[-1], atol=1e-12)
    sim.wait_for("Accepted new action goal")


def test_quintic_blend_from_current_state_and_feedback(client, mcap_recorder):
    """First point later than 0 and no stamp: JTC blends from the current state at take-up;
    the take-up time is read from the feedback (stamp − desired.time_from_start)."""
    rec = mcap_recorder(["/joint_states"])
    rec.wait_for_topic("/joint_states")
    rec.wait_for_message("/joint_states")  # matched the broadcaster, not only subscribed
    q0 = current_q(client)
    times = [0.4, 1.0]
    positions = [q0 + [-0.2, 0.1, 0.1], q0 + [-0.3, 0.3, 0.0]]
    velocities = [[-0.3, 0.3, 0.0], [0, 0, 0]]
    accelerations = [[0.1, 0.0, -0.2], [0, 0, 0]]
    handle = client.send(trajectory_to_msg(JOINTS, times, positions, velocities, accelerations))
    assert handle.accepted
    result = result_of(handle)
    assert result.status == GoalStatus.STATUS_SUCCEEDED
    client.wait_states(3)
    recorded = [m.msg for m in rec.stop()["/joint_states"]]
    feedback = client.feedback_of(handle, 5)
    assert len(feedback) >= 5  # 20 Hz over ~1 s
    fb = feedback[0].feedback
    assert list(fb.joint_names) == JOINTS
    start = time_to_ns(fb.header.stamp) - duration_to_ns(fb.desired.time_from_start)
    # The blend: from the state at take-up (at rest at q0, acceleration 0) to the first point.
    splines = expected_spline([0.0] + times, [q0] + positions, [[0, 0, 0]] + velocities,
                              [[0, 0, 0]] + accelerations)
    checked = assert_follows(recorded, start, [0.0] + times, splines, q0, positions[-1])
    assert checked >= 40
    for item in feedback:
        f = item.feedback
        t = (time_to_ns(f.header.stamp) - start) * 1e-9
        expected = [s(min(t, times[-1])) for s in splines] if t < times[-1] else positions[-1]
        np.testing.assert_allclose(f.desired.positions, expected, atol=1e-6)
        assert list(f.actual.positions) == list(f.desired.positions)  # kinematic
        assert list(f.error.positions) == [0.0, 0.0, 0.0]
        assert len(f.desired.velocities) == 3 and len(f.desired.accelerations) == 3
        assert duration_to_ns(f.actual.time_from_start) == time_to_ns(f.header.stamp) - start


def test_linear_interpolation_and_joint_order(client, mcap_recorder):
    rec = mcap_recorder(["/joint_states"])
    rec.wait_for_topic("/joint_states")
    rec.wait_for_message("/joint_states")  # matched the broadcaster, not only subscribed
    q0 = current_q(client)
    order = [2, 0, 1]  # send joint3, joint1, joint2
    times = [0.0, 0.6]
    positions = np.array([q0, q0 + [0.2, 0.2, -0.3]])
    start = client.now_ns() + S // 4
    msg = trajectory_to_msg([JOINTS[i] for i in order], times, positions[:, order], stamp_ns=start)
    handle = client.send(msg)
    assert handle.accepted
    assert result_of(handle).status == GoalStatus.STATUS_SUCCEEDED
    client.wait_states(3)
    recorded = [m.msg for m in rec.stop()["/joint_states"]]
    splines = expected_spline(times, positions)
    assert assert_follows(recorded, start, times, splines, q0, positions[-1]) >= 30


def stamped(q, *steps, dt=0.5):
    """A rest-to-rest trajectory from q through q+step1, q+step2... with zero end velocity."""
    times = [dt * i for i in range(len(steps) + 1)]
    pos = [q] + [q + np.asarray(s, float) for s in steps]
    return trajectory_to_msg(JOINTS, times, pos, [[0, 0, 0]] * len(pos))


def reject_cases(q):
    """case -> (trajectory, start of the reason the simulator logs)."""
    m = {}
    m["wrong number of joints"] = (trajectory_to_msg(["joint1", "joint2"], [1.0], [[0, 0]]),
                                   "Joints on incoming trajectory don't match the controller joints.")
    m["unknown joint"] = (trajectory_to_msg(["joint1", "joint2", "wrist"], [1.0], [q]),
                          "Incoming joint wrist doesn't match the controller's joints.")
    m["empty"] = (trajectory_to_msg(JOINTS, [], []), "Empty trajectory received.")
    m["not increasing"] = (trajectory_to_msg(JOINTS, [0.5, 0.5], [q, q]),
                           "Time between points 0 and 1 is not strictly increasing")
    bad_size = trajectory_to_msg(JOINTS, [0.5, 1.0], [q, q])
    bad_size.points[1].positions = [0.0, 0.0]
    m["size mismatch"] = (bad_size,
                          "Mismatch between joint_names size (3) and positions (2) at point #1.")
    m["nan"] = (trajectory_to_msg(JOINTS, [1.0], [[q[0], float("nan"), q[2]]]),
                "Non-finite position nan of joint joint2 at point #0.")
    m["outside limits"] = (trajectory_to_msg(JOINTS, [1.0, 2.0], [q, [q[0], q[1], 3.5]]),
                           "Position 3.5000 of joint joint3 at point #1 is outside the URDF limits")
    m["moving at the end"] = (trajectory_to_msg(JOINTS, [1.0], [q], [[0, 0.2, 0]]),
                              "Velocity of last trajectory point of joint joint2 is not zero: 0.2")
    m["too fast"] = (stamped(q, [0, 0, 1.0], dt=0.5),
                     "Trajectory needs 3.000 rad/s on joint joint3 (at t = 0.250 s), above the "
                     "URDF velocity limit 1.25 rad/s")
    m["just over the velocity limit"] = (stamped(q, [0, 1.26 * 1.2 / 1.5, 0], dt=1.2),
                                         "Trajectory needs 1.260 rad/s on joint joint2 (at t = "
                                         "0.600 s), above the URDF velocity limit 1.25 rad/s")
    m["negative time"] = (trajectory_to_msg(JOINTS, [-0.5, 1.0], [q, q]),
                          "time_from_start of point #0 is negative (-0.5 s)")
    m["jump"] = (trajectory_to_msg(JOINTS, [0.0, 1.0], [q + [0.5, 0, 0], q + [0.5, 0, 0]]),
                 "Trajectory starts 0.5000 rad away from the current position of joint joint1")
    m["ends in the past"] = (trajectory_to_msg(JOINTS, [1.0], [q], stamp_ns=5 * S),
                             "Received trajectory with non-zero start time (5.000000) that ends "
                             "in the past")
    return m


@pytest.mark.parametrize("case", list(reject_cases(np.zeros(3))))
def test_rejections_are_refused_with_logged_reason(case, client, sim):
    msg, reason = reject_cases(current_q(client))[case]
    mark = len(sim.lines)
    handle = client.send(msg)
    assert not handle.accepted
    sim.wait_for(r"Rejected goal: " + re.escape(reason), timeout=10, start=mark)


def test_peak_exactly_at_the_velocity_limit_is_accepted(client):
    """The boundary partner of "just over the velocity limit": a rest-to-rest cubic whose peak
    1.5 Δ/T is exactly the URDF limit 1.25 rad/s runs to the end."""
    q0 = current_q(client)
    step = -1.0 if q0[1] > 0 else 1.0  # 1 rad in 1.2 s, away from the nearer limit
    handle = client.send(stamped(q0, [0, step, 0], dt=1.2))
    assert handle.accepted
    assert result_of(handle).status == GoalStatus.STATUS_SUCCEEDED
    np.testing.assert_allclose(client.wait_states(2)[-1].position, q0 + [0, step, 0], atol=1e-12)


def test_preemption_aborts_the_running_goal(client, sim):
    q0 = current_q(client)
    first_feedback = threading.Event()
    # 10 s: still running when the second goal comes, also after a stall of seconds (a host
    # that steals much CPU time; with 1.5 s the first goal could end before it)
    first = client.send(stamped(q0, [0.5, 0, 0], dt=10.0),
                        feedback=lambda _: first_feedback.set())
    assert first.accepted
    assert first_feedback.wait(10)
    mark = len(sim.lines)
    # The second goal starts from wherever the arm is: first point later than 0, so JTC blends.
    q_target = q0 + [0.1, 0.2, 0.0]
    second = client.send(trajectory_to_msg(JOINTS, [0.6], [q_target], [[0, 0, 0]]))
    assert second.accepted
    r1 = result_of(first)
    assert r1.status == GoalStatus.STATUS_ABORTED
    assert (r1.result.error_code, r1.result.error_string) == (
        FollowJointTrajectory.Result.INVALID_GOAL, "Current goal preempted by new incoming action.")
    r2 = result_of(second)
    assert r2.status == GoalStatus.STATUS_SUCCEEDED
    sim.wait_for("Current goal preempted by new incoming action.", start=mark, timeout=5)
    np.testing.assert_allclose(client.wait_states(2)[-1].position, q_target, atol=1e-12)


def test_cancel_stops_and_holds(client):
    q0 = current_q(client)
    moving = threading.Event()

    trigger = []

    def on_feedback(item):
        if item.feedback.desired.positions[1] - q0[1] > 0.05 and not moving.is_set():
            trigger.append(item.feedback)
            moving.set()

    # 10 s for 0.6 rad: the cancel lands part-way even when a busy machine delays it by seconds
    # (with 3 s, a host that lost 88 s of 517 to steal once delayed it past the goal's end)
    handle = client.send(stamped(q0, [0, 0.6, 0], dt=10.0), feedback=on_feedback)
    assert handle.accepted and moving.wait(30)
    cancel = wait(handle.cancel_goal_async())
    assert len(cancel.goals_canceling) == 1
    result = result_of(handle)
    assert result.status == GoalStatus.STATUS_CANCELED
    assert (result.result.error_code, result.result.error_string) == (0, "")
    held = client.wait_states(20)
    stopped = np.array(held[0].position)
    assert 0.05 < stopped[1] - q0[1] < 0.6, (q0, stopped, trigger)  # stopped part-way
    for js in held:
        assert list(js.position) == list(stopped)
        assert list(js.velocity) == [0.0, 0.0, 0.0]


def test_bad_tolerances_fall_back_to_defaults_and_goal_runs(client, sim):
    q0 = current_q(client)
    mark = len(sim.lines)
    handle = client.send(stamped(q0, [-0.1, -0.1, 0.1], dt=0.4),
                         path_tolerance=[JointTolerance(name="elbow", position=0.1)])
    assert handle.accepted
    assert result_of(handle).status == GoalStatus.STATUS_SUCCEEDED
    sim.wait_for(r"Ignoring the goal's tolerances, using the defaults: tolerance given for "
                 r"unknown joint 'elbow'", start=mark, timeout=5)


def test_topic_interface_moves_the_arm(client):
    q0 = current_q(client)
    target = q0 + [0.1, -0.1, 0.05]
    msg = trajectory_to_msg(JOINTS, [0.3], [target], [[0, 0, 0]])
    deadline = time.monotonic() + 10
    while client.topic.get_subscription_count() == 0 and time.monotonic() < deadline:
        client.wait_states(1)
    client.topic.publish(msg)
    for _ in range(200):
        js = client.wait_states(1)[0]
        if list(js.position) == list(target):
            break
    np.testing.assert_allclose(js.position, target, atol=1e-12)


@pytest.mark.parametrize("argv, message", [
    (["--ros-args", "-p", "initial_positions:=[0.0, 4.0, 0.0]"],
     "robot_3r_sim: error: initial_positions [0.0, 4.0, 0.0]: joint2 out of limits"),
    (["--ros-args", "-p", "initial_positions:=[0.0, 1.0]"],
     "robot_3r_sim: error: initial_positions must be 3 finite numbers"),
    (["--ros-args", "-p", "publish_rate:=0.5"], "robot_3r_sim: error: Invalid parameter value"),
])
def test_bad_configuration_is_one_line_and_exit_2(argv, message):
    proc = run(["robot_3r_sim"] + argv, timeout=60)
    assert proc.returncode == 2
    lines = [line for line in proc.stderr.splitlines() if line.strip()]
    assert lines[-1].startswith(message), proc.stderr
    assert "Traceback" not in proc.stderr


def test_runs_on_the_ros_clock_with_use_sim_time(client):
    """With use_sim_time the update timer follows /clock: every stamp is a simulated time.
    (A second simulator, renamed so that it does not disturb the module's one.)"""
    from rosgraph_msgs.msg import Clock

    argv = ["robot_3r_sim", "--ros-args", "-p", "use_sim_time:=true", "-p",
            "action_name:=/sim_time_test/follow_joint_trajectory", "-r", "__node:=sim_time_sim",
            "-r", "/joint_states:=/sim_time_joint_states"]
    with NodeProcess(argv) as proc:
        proc.wait_for("robot_3r_sim ready", timeout=30)
        node = Node("sim_time_clock")
        clock_pub = node.create_publisher(Clock, "/clock", 10)
        states = []
        sub = node.create_subscription(JointState, "/sim_time_joint_states", states.append, 100)
        deadline = time.monotonic() + 20
        # both ends matched first: the /clock reader and the broadcaster child's publisher (under
        # load a child matched late published its first states before this subscriber saw them)
        while clock_pub.get_subscription_count() == 0 or sub.get_publisher_count() == 0:
            assert time.monotonic() < deadline, "the simulator never matched /clock and /joint_states"
            rclpy.spin_once(node, timeout_sec=0.05)
        t0 = 1000 * S
        sent = []
        for k in range(400):  # 4 simulated seconds in 10 ms steps
            stamp = t0 + k * S // 100
            clock_pub.publish(Clock(clock=ns_to_time(stamp)))
            sent.append(stamp)
            rclpy.spin_once(node, timeout_sec=0.005)
            if len(states) > 20:
                break
        node.destroy_node()
    simulated = [time_to_ns(js.header.stamp) for js in states]
    assert simulated, "no /joint_states while /clock advanced"
    assert all(t0 <= s <= sent[-1] for s in simulated)
    assert simulated == sorted(simulated)
