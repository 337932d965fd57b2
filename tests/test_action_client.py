"""SafeActionClient: requests keep their answers when the executor spins in another thread.

The race of rclpy 7.1's ActionClient (ros2/rclpy#1123) needs the answer to be handled between
"request sent" and "future registered"; on a busy machine that happens by chance (it did in our
own test runs, as a goal future that never completed). Here the window is widened on purpose:
the client's rcl handle is wrapped so that each send_*_request call returns 0.3 s after the
request went out, by which time the server has answered and the executor thread has handled it.
Real rclpy, real DDS, a real ActionServer, FollowJointTrajectory from our control_msgs.
"""
from __future__ import annotations

import threading
import time

import pytest

rclpy = pytest.importorskip("rclpy")
FollowJointTrajectory = pytest.importorskip("control_msgs.action").FollowJointTrajectory

from rclpy.action import ActionClient, ActionServer, CancelResponse  # noqa: E402
from rclpy.executors import MultiThreadedExecutor  # noqa: E402

from robot_3r_sim._cli import spin_until, stop_executor  # noqa: E402
from robot_3r_sim.action_client import SafeActionClient  # noqa: E402

pytestmark = pytest.mark.ros

DELAY = 0.3  # s between a request going out and send_*_request returning


class SlowSendHandle:
    """The client's rcl action-client handle, with every send_*_request returning late."""

    def __init__(self, handle):
        self._handle = handle

    def __getattr__(self, name):
        attr = getattr(self._handle, name)
        if name.startswith("send_") and name.endswith("_request"):
            def late(*args, **kwargs):
                sequence = attr(*args, **kwargs)
                time.sleep(DELAY)
                return sequence
            return late
        return attr

    def __enter__(self):
        return self._handle.__enter__()

    def __exit__(self, *exc):
        return self._handle.__exit__(*exc)


@pytest.fixture
def pair():
    """(node, executor) with an FJT server that succeeds at once, spun in a background thread."""
    context = rclpy.Context()
    rclpy.init(context=context)
    node = rclpy.create_node("safe_action_client_test", context=context)

    def execute(goal_handle):
        goal_handle.succeed()
        result = FollowJointTrajectory.Result()
        result.error_string = "done"
        return result

    server = ActionServer(node, FollowJointTrajectory, "race/follow_joint_trajectory", execute,
                          cancel_callback=lambda _: CancelResponse.ACCEPT)
    executor = MultiThreadedExecutor(num_threads=3, context=context)
    executor.add_node(node)
    stop = threading.Event()
    thread = threading.Thread(target=spin_until, args=(executor, stop), daemon=True)
    thread.start()
    yield node
    stop.set()
    thread.join(timeout=2.0)
    stop_executor(executor, [node])
    server.destroy()
    node.destroy_node()
    rclpy.try_shutdown(context=context)


def make_client(cls, node):
    client = cls(node, FollowJointTrajectory, "race/follow_joint_trajectory")
    assert client.wait_for_server(timeout_sec=10), "action server not discovered"
    client._client_handle = SlowSendHandle(client._client_handle)
    return client


def completes(future, timeout: float) -> bool:
    done = threading.Event()
    future.add_done_callback(lambda _: done.set())
    return done.wait(timeout)


def test_goal_and_result_answers_are_not_lost(pair):
    client = make_client(SafeActionClient, pair)
    for _ in range(3):
        future = client.send_goal_async(FollowJointTrajectory.Goal())
        assert completes(future, 5.0), "goal response lost"
        handle = future.result()
        assert handle.accepted
        result = handle.get_result_async()
        assert completes(result, 5.0), "result response lost"
        assert result.result().result.error_string == "done"
    client.destroy()


def test_plain_rclpy_client_loses_the_answer_in_the_same_setting(pair):
    """What SafeActionClient exists for: with this rclpy the plain client's future never completes."""
    client = make_client(ActionClient, pair)
    future = client.send_goal_async(FollowJointTrajectory.Goal())
    lost = not completes(future, 2.0 + DELAY)
    client.destroy()
    if not lost:
        pytest.skip("this rclpy already has the upstream fix (ros2/rclpy#1308)")
    assert not future.done()
