"""Fixtures of the planner-node tests (registered in conftest.py): a latched-topic listener in the
test process, and the running world (simulator and obstacle publisher) the planners plan in."""
from __future__ import annotations

import threading
import time

import pytest
import rclpy
from rclpy.executors import SingleThreadedExecutor
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

from rosutil import NodeProcess

LATCHED = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=1,
                     reliability=ReliabilityPolicy.RELIABLE,
                     durability=DurabilityPolicy.TRANSIENT_LOCAL)


class Listener:
    """A node in the test process that keeps the messages of some latched topics."""

    def __init__(self, topics: dict):
        self.context = rclpy.Context()
        rclpy.init(context=self.context)
        self.node = rclpy.create_node("planner_test_listener", context=self.context)
        self.messages: dict[str, list] = {name: [] for name in topics}
        self._cond = threading.Condition()
        for name, msg_type in topics.items():
            self.node.create_subscription(msg_type, name, self._store(name), LATCHED)
        self.executor = SingleThreadedExecutor(context=self.context)
        self.executor.add_node(self.node)
        self._thread = threading.Thread(target=self._spin, daemon=True)
        self._thread.start()

    def publish_periodically(self, topic: str, msg_type, msg, period: float = 0.05):
        """Publish ``msg`` every ``period`` s (a real publisher, e.g. a foreign joint state)."""
        publisher = self.node.create_publisher(msg_type, topic, 10)
        self.node.create_timer(period, lambda: publisher.publish(msg))

    def _spin(self):
        try:
            self.executor.spin()
        except Exception:  # shut down from close()
            pass

    def _store(self, name):
        def callback(msg):
            with self._cond:
                self.messages[name].append(msg)
                self._cond.notify_all()
        return callback

    def wait(self, name: str, count: int = 1, timeout: float = 30.0):
        deadline = time.monotonic() + timeout
        with self._cond:
            while len(self.messages[name]) < count:
                remaining = deadline - time.monotonic()
                assert remaining > 0, f"no message #{count} on {name} within {timeout} s"
                self._cond.wait(min(remaining, 0.2))
            return self.messages[name][count - 1]

    def close(self):
        self.executor.shutdown(timeout_sec=1.0)
        self.node.destroy_node()
        rclpy.try_shutdown(context=self.context)
        self._thread.join(timeout=5)


@pytest.fixture
def listener():
    made = []

    def make(topics):
        made.append(Listener(topics))
        return made[-1]

    yield make
    for item in made:
        item.close()


@pytest.fixture
def world():
    """The simulator (joint state 0, 0, 0) and the sparse obstacle set, both running."""
    procs = []

    def start(dense: bool = False, sim: bool = True, initial=None):
        if sim:
            argv = ["robot_3r_sim"]
            if initial is not None:
                argv += ["--ros-args", "-p", f"initial_positions:={list(map(float, initial))}"]
            sim = NodeProcess(argv)
            procs.append(sim)
            sim.wait_for(r"robot_3r_sim ready", timeout=60)
        obstacles = NodeProcess(["simple_obstacle_publisher", "--ros-args", "-p",
                                 f"is_dense:={'true' if dense else 'false'}"])
        procs.append(obstacles)
        obstacles.wait_for(r"Published \d+ obstacle markers", timeout=60)
        return sim, obstacles

    yield start
    for proc in reversed(procs):
        proc.stop()


def planner(executable: str, *params: str) -> NodeProcess:
    """A planner node process: ``executable --ros-args -p P1 -p P2 ...``."""
    argv = [executable, "--ros-args"]
    for item in params:
        argv += ["-p", item]
    return NodeProcess(argv)
