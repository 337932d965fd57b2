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


class _World:
    """The simulator and the obstacle publisher of one test module, kept running between its
    tests while they ask for the same ones.

    Why: a simulator (with its broadcaster child) costs about 1.5 CPU-s to start and the obstacle
    publisher 0.5, and the planner tests only read them (/joint_states and the latched markers;
    no planner test moves the arm), so a fresh pair per test bought nothing but start-ups. A
    test that asks for another one (a dense scene, another initial state, no simulator) stops
    the running one first: one domain never has two of either.
    """

    def __init__(self):
        self.sim: NodeProcess | None = None
        self.sim_key: tuple | None = None
        self.obstacles: NodeProcess | None = None
        self.dense: bool | None = None

    @staticmethod
    def _alive(proc: NodeProcess | None) -> bool:
        return proc is not None and proc.proc.poll() is None

    def start_sim(self, initial) -> NodeProcess:
        key = None if initial is None else tuple(map(float, initial))
        if self._alive(self.sim) and self.sim_key == key:
            return self.sim
        self.stop_sim()
        argv = ["robot_3r_sim"]
        if key is not None:
            argv += ["--ros-args", "-p", f"initial_positions:={list(key)}"]
        self.sim, self.sim_key = NodeProcess(argv), key
        self.sim.wait_for(r"robot_3r_sim ready", timeout=60)
        return self.sim

    def start_obstacles(self, dense: bool) -> NodeProcess:
        if self._alive(self.obstacles) and self.dense == dense:
            return self.obstacles
        self.stop_obstacles()
        self.obstacles = NodeProcess(["simple_obstacle_publisher", "--ros-args", "-p",
                                      f"is_dense:={'true' if dense else 'false'}"])
        self.dense = dense
        self.obstacles.wait_for(r"Published \d+ obstacle markers", timeout=60)
        return self.obstacles

    def stop_sim(self) -> None:
        if self.sim is not None:
            self.sim.stop()
        self.sim = self.sim_key = None

    def stop_obstacles(self) -> None:
        if self.obstacles is not None:
            self.obstacles.stop()
        self.obstacles = self.dense = None

    def close(self) -> None:
        self.stop_obstacles()
        self.stop_sim()


@pytest.fixture(scope="module")
def _module_world():
    running = _World()  # starts nothing until a test asks
    yield running
    running.close()


@pytest.fixture(autouse=True)
def _no_world_unless_asked(request, _module_world):
    """A test that does not ask for ``world`` runs without the module's world (it may start a
    simulator or an obstacle publisher of its own)."""
    if "world" not in request.fixturenames:
        _module_world.close()


@pytest.fixture
def world(_module_world):
    """``world(dense=False, sim=True, initial=None, moves_arm=False)``: the simulator (joint state
    0, 0, 0, or ``initial``) and the sparse (or dense) obstacle set, both running; ``sim=False``:
    no simulator. Returns (simulator or False, obstacle publisher). Kept for the module's next
    test that asks for the same (see _World), except a simulator whose arm the test moves
    (``moves_arm=True``): the next test gets a new one, with the arm where it starts."""
    moved = []

    def start(dense: bool = False, sim: bool = True, initial=None, moves_arm: bool = False):
        if sim:
            sim = _module_world.start_sim(initial)
            if moves_arm:
                moved.append(sim)
        else:
            _module_world.stop_sim()
        return sim, _module_world.start_obstacles(dense)

    yield start
    if moved:
        _module_world.stop_sim()


def planner(executable: str, *params: str) -> NodeProcess:
    """A planner node process: ``executable --ros-args -p P1 -p P2 ...``."""
    argv = [executable, "--ros-args"]
    for item in params:
        argv += ["-p", item]
    return NodeProcess(argv)
