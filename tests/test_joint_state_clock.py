"""The simulator's joint_state_broadcaster child process (robot_3r_sim.joint_state_clock, issue 13).

What it must do: publish exactly the plan the simulator sends it (the same deterministic function
of clock time), under the simulator's name, namespace, remappings and parameters; end with the
simulator however that one ends; and stop quietly, status 0, on SIGINT/SIGTERM at any moment of
its own start-up. Real processes, real DDS, real pipes.
"""
from __future__ import annotations

import os
import pickle
import random
import signal
import subprocess
import sys
import threading
import time

import numpy as np
import pytest

rclpy = pytest.importorskip("rclpy")

from rcl_interfaces.srv import GetParameters  # noqa: E402
from rclpy.node import Node  # noqa: E402
from sensor_msgs.msg import JointState  # noqa: E402

from robot_3r_description.model import load_robot  # noqa: E402
from robot_3r_sim import conversions as conv  # noqa: E402
from robot_3r_sim import execution as ex  # noqa: E402
from robot_3r_description.node_main import answer_of  # noqa: E402
from robot_3r_sim import joint_state_clock as jsc  # noqa: E402
from rosutil import KILLABLE_ENV, NodeProcess  # noqa: E402

pytestmark = pytest.mark.ros

JOINTS = ["joint1", "joint2", "joint3"]
SEED = 13  # the signal moments below
BAD_OUTPUT = ("Traceback", "Fatal Python error", "Exception ignored", "KeyboardInterrupt")


@pytest.fixture(scope="module")
def ros():
    rclpy.init()
    node = Node("joint_state_clock_test")
    yield node
    node.destroy_node()
    rclpy.try_shutdown()


def plan_of(points: int, now_ns: int) -> ex.SplineTrajectory:
    """A validated cubic trajectory of ``points`` points (10 ms apart) as executed from ``now_ns``."""
    robot = load_robot()
    t = 0.01 * np.arange(1, points + 1)
    positions = 0.2 * np.sin(t)[:, None] * [1.0, -0.5, 0.25]
    velocities = 0.2 * np.cos(t)[:, None] * [1.0, -0.5, 0.25]
    velocities[-1] = 0.0
    raw = conv.trajectory_from_msg(conv.trajectory_to_msg(JOINTS, t, positions, velocities))
    trajectory = ex.validate_trajectory(raw, JOINTS, ex.Limits.from_robot(robot), now_ns)
    return ex.SplineTrajectory(trajectory, now_ns, now_ns, ex.hold([0.0, 0.0, 0.0]))


def test_a_plan_crosses_the_pipe_unchanged_and_its_arrays_out_of_band():
    """write_frame/read_frame: the child samples bit for bit what the simulator samples, and a
    100 000-point plan's arrays travel as raw buffers (the pickle itself stays small)."""
    plan = plan_of(100_000, 5 * conv.NS)
    message = (7, plan, ex.hold([0.1, 0.2, 0.3]))
    read_end, write_end = os.pipe()
    received = []
    with os.fdopen(read_end, "rb", buffering=0) as stream:
        reader = threading.Thread(target=lambda: received.append(jsc.read_frame(stream)))
        reader.start()
        jsc.write_frame(write_end, message)
        reader.join(30)
        os.close(write_end)
        with pytest.raises(EOFError):
            jsc.read_frame(stream)
    seq, copy, held = received[0]
    assert seq == 7 and held.positions.tolist() == [0.1, 0.2, 0.3]
    for t_ns in np.linspace(4 * conv.NS, 5 * conv.NS + 1001 * conv.NS, 97).astype(np.int64):
        a, b = plan.sample_at(int(t_ns)), copy.sample_at(int(t_ns))
        assert a.positions.tolist() == b.positions.tolist()
        assert a.velocities.tolist() == b.velocities.tolist()
    buffers = []
    pickled = pickle.dumps(message, protocol=5, buffer_callback=buffers.append)
    assert len(pickled) < 10_000 and sum(b.raw().nbytes for b in buffers) > 10_000_000


def _spawn_child() -> subprocess.Popen:
    return subprocess.Popen([sys.executable, "-m", "robot_3r_sim.joint_state_clock"],
                            stdin=subprocess.PIPE, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            start_new_session=True)


def _finish(proc: subprocess.Popen, timeout: float = 20.0) -> tuple[int, str]:
    """(status, stderr) once the child has exited (it prints nothing when all is well)."""
    try:
        proc.wait(timeout=timeout)
    except subprocess.TimeoutExpired:
        os.killpg(proc.pid, signal.SIGKILL)
        proc.wait()
        pytest.fail(f"the child did not exit within {timeout} s")
    return proc.returncode, proc.stderr.read().decode(errors="replace")


def test_child_publishes_exactly_the_plan_it_is_sent(ros):
    """A child configured as a test node's broadcaster: ready, then every /joint_states is the
    held state before the plan's take-up and the plan's sample at its stamp from then on (exact
    floats: the same function of time as in the simulator); Ctrl+C ends it quietly."""
    states = []
    got = threading.Condition()

    def on_state(msg):
        with got:
            states.append(msg)
            got.notify_all()

    sub = ros.create_subscription(JointState, "/joint_states", on_state, 1000)
    proc = _spawn_child()
    try:
        config = jsc.child_config(ros, publish_rate=100.0, joint_states_depth=50, joints=JOINTS,
                                  state=ex.hold([0.0, 0.0, 0.0]))
        assert config["node"] == "joint_state_clock_test_joint_state_broadcaster"
        jsc.write_frame(proc.stdin.fileno(), config)
        assert proc.stdout.readline() == b"ready\n"
        # Discovery first: a held state received proves the child's publisher is matched, so the
        # plan's messages that follow cannot fall before the match (under load it takes seconds).
        end = time.monotonic() + 30
        while not states and time.monotonic() < end:
            rclpy.spin_once(ros, timeout_sec=0.05)
        assert states, "no /joint_states from the child within 30 s"
        # As the simulator does: a change decided now, in effect a little ahead.
        takeup = ros.get_clock().now().nanoseconds + jsc.lead_ns(300)
        plan = plan_of(300, takeup)
        jsc.write_frame(proc.stdin.fileno(), (1, (takeup, plan, ex.hold([0.0, 0.0, 0.0]))))
        # As the simulator does when a goal ends: ask for the report of a publish 0.5 s into the
        # plan; the child answers with one line, at its first publish that meets the request.
        jsc.write_frame(proc.stdin.fileno(), jsc.ReportRequest(takeup + conv.NS // 2, 1))
        report = [None]
        reader = threading.Thread(target=lambda: report.__setitem__(0, proc.stdout.readline()))
        reader.start()
        reader.join(30)
        assert report[0], "the child never reported the plan published"
        stamp, seq = map(int, report[0].split())
        assert seq == 1 and stamp >= takeup + conv.NS // 2
        end = time.monotonic() + 30
        while time.monotonic() < end:
            rclpy.spin_once(ros, timeout_sec=0.05)
            if any(conv.time_to_ns(m.header.stamp) >= stamp for m in states):
                break
        proc.send_signal(signal.SIGINT)
        status, err = _finish(proc)
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
        ros.destroy_subscription(sub)
    on_plan = 0
    for msg in sorted(states, key=lambda m: conv.time_to_ns(m.header.stamp)):
        t = conv.time_to_ns(msg.header.stamp)
        expected = plan.sample_at(t)
        # Every stamp before the take-up holds, and every stamp from the plan's arrival on is
        # the plan's exact sample. A machine stalled for longer than the lead delivers the plan
        # after its take-up: the stamps published before it arrived still hold, as the module
        # says, but never one after the first sample of the plan.
        if t >= takeup and (on_plan or list(msg.position) != [0.0, 0.0, 0.0]):
            assert list(msg.position) == expected.positions.tolist()
            assert list(msg.velocity) == expected.velocities.tolist()
            on_plan += 1
        else:
            assert list(msg.position) == [0.0, 0.0, 0.0]
    assert on_plan >= 10
    assert list(states[0].name) == JOINTS
    assert status == 0 and not any(word in err for word in BAD_OUTPUT), err


def _guard_installed(pid: int) -> bool:
    """SIGTERM caught: the start-up guard is in place (Python alone does not catch SIGTERM)."""
    with open(f"/proc/{pid}/status") as f:
        mask = next(line for line in f if line.startswith("SigCgt:")).split()[1]
    return bool(int(mask, 16) & (1 << (signal.SIGTERM - 1)))


def test_child_stops_quietly_whenever_a_signal_comes():
    """SIGINT/SIGTERM at seeded moments of the child's start-up after its guard is in place
    (imports, waiting for its configuration), and the end of stdin: status 0, no output."""
    rng = random.Random(SEED)
    cases = [(signal.SIGINT, 0.0), (signal.SIGINT, 0.05)] + [
        (signal.SIGINT, round(rng.uniform(0.0, 1.5), 2)) for _ in range(3)] + [
        (signal.SIGTERM, round(rng.uniform(0.0, 1.5), 2)) for _ in range(2)] + [(None, 0.0)]
    procs = [(sig, delay, _spawn_child()) for sig, delay in cases]
    for sig, delay, proc in procs:
        deadline = time.monotonic() + 30
        while not _guard_installed(proc.pid):
            assert time.monotonic() < deadline and proc.poll() is None, "no start-up guard"
            time.sleep(0.001)
        guarded = time.monotonic()
        time.sleep(max(0.0, guarded + delay - time.monotonic()))
        if sig is None:
            proc.stdin.close()  # the simulator went away before sending the configuration
        else:
            proc.send_signal(sig)
    for sig, delay, proc in procs:
        status, err = _finish(proc)
        label = f"{signal.Signals(sig).name if sig else 'EOF'} at +{delay} s"
        assert status == 0 and err.strip() == "", (label, status, err)


def _children(pid: int) -> list[int]:
    found = []
    for task in os.listdir(f"/proc/{pid}/task"):
        with open(f"/proc/{pid}/task/{task}/children") as f:
            found += [int(c) for c in f.read().split()]
    return found


def _alive(pid: int) -> bool:
    try:
        with open(f"/proc/{pid}/stat") as f:
            return f.read().rsplit(")", 1)[1].split()[0] != "Z"
    except OSError:
        return False


def _get_parameters(node: Node, service: str, names: list[str]) -> list:
    client = node.create_client(GetParameters, service)
    try:
        assert client.wait_for_service(timeout_sec=30), service
        # asked again every 2 s: Fast DDS may drop the reply to a node's first requests
        future = answer_of(lambda: client.call_async(GetParameters.Request(names=names)),
                           lambda t: rclpy.spin_once(node, timeout_sec=t), 30.0)
        assert future is not None, f"no answer from {service} within 30 s"
        return future.result().values
    finally:
        node.destroy_client(client)


def test_broadcaster_takes_the_simulators_names_and_ends_with_it(ros):
    """A renamed, namespaced, remapped simulator at 50 Hz: its broadcaster is
    /jsc/jsc_sim_joint_state_broadcaster, the only publisher of the remapped topic, with the
    simulator's publish_rate and joint_states_depth, publishing at 50 Hz; kill -9 of the simulator
    ends it too (no orphan)."""
    argv = ["robot_3r_sim", "--ros-args", "-r", "__node:=jsc_sim", "-r", "__ns:=/jsc",
            "-p", "publish_rate:=50.0", "-p", "joint_states_depth:=30",
            "-p", "action_name:=/jsc_test/follow_joint_trajectory",
            "-r", "/joint_states:=/jsc_states"]
    states = []
    sub = ros.create_subscription(JointState, "/jsc_states", states.append, 100)
    with NodeProcess(argv, env=KILLABLE_ENV) as sim:
        sim.wait_for("robot_3r_sim ready", timeout=60)
        deadline = time.monotonic() + 30
        while len(states) < 40:
            assert time.monotonic() < deadline, "no /jsc_states"
            rclpy.spin_once(ros, timeout_sec=0.05)
        publishers = ros.get_publishers_info_by_topic("/jsc_states")
        assert [(p.node_namespace, p.node_name) for p in publishers] == [
            ("/jsc", "jsc_sim_joint_state_broadcaster")]
        values = _get_parameters(ros, "/jsc/jsc_sim_joint_state_broadcaster/get_parameters",
                                 ["publish_rate", "joint_states_depth"])
        assert (values[0].double_value, values[1].integer_value) == (50.0, 30)
        stamps = np.array([conv.time_to_ns(m.header.stamp) for m in states])
        assert np.all(np.diff(stamps) > 0)
        assert 15e6 < np.median(np.diff(stamps)) < 30e6  # 20 ms ticks (generous: a loaded box)
        child = _children(sim.proc.pid)
        assert len(child) == 1 and _alive(child[0])
        os.kill(sim.proc.pid, signal.SIGKILL)
        sim.proc.wait(10)
        deadline = time.monotonic() + 10
        while _alive(child[0]) and time.monotonic() < deadline:
            time.sleep(0.05)
        assert not _alive(child[0]), "the broadcaster outlived a killed simulator"
    ros.destroy_subscription(sub)


def test_simulator_stops_when_its_broadcaster_is_killed():
    """Without its broadcaster there are no /joint_states: the simulator says so in one line
    and stops by itself, status 0."""
    with NodeProcess(["robot_3r_sim", "--ros-args", "-r", "__node:=orphan_sim",
                      "-p", "action_name:=/orphan_test/follow_joint_trajectory",
                      "-r", "/joint_states:=/orphan_states"], env=KILLABLE_ENV) as sim:
        sim.wait_for("robot_3r_sim ready", timeout=60)
        (child,) = _children(sim.proc.pid)
        os.kill(child, signal.SIGKILL)
        sim.wait_for(r"the joint_state_broadcaster process ended \(status -9\), so /joint_states "
                     r"stopped; stopping robot_3r_sim", timeout=30)
        assert sim.wait_exit(30) == 0
    assert "Traceback" not in sim.output


@pytest.mark.parametrize("sig, delay", [(signal.SIGINT, 0.0), (signal.SIGINT, 0.3),
                                        (signal.SIGTERM, 0.15)])
def test_simulator_stops_at_once_while_its_broadcaster_starts(sig, delay):
    """A signal to the simulator while its child starts (between the spawn and "ready"): the
    constructor's wait for the child ends, both exit quietly with status 0, no process is left."""
    with NodeProcess(["robot_3r_sim", "--ros-args", "-r", "__node:=early_sim",
                      "-p", "action_name:=/early_test/follow_joint_trajectory",
                      "-r", "/joint_states:=/early_states"]) as sim:
        deadline = time.monotonic() + 60
        while not _children(sim.proc.pid):
            assert time.monotonic() < deadline and sim.proc.poll() is None, sim.output
            time.sleep(0.002)
        (child,) = _children(sim.proc.pid)
        time.sleep(delay)
        signalled = time.monotonic()
        sim.proc.send_signal(sig)
        assert sim.wait_exit(30) == 0, sim.output
        took = time.monotonic() - signalled
        deadline = time.monotonic() + 10
        while _alive(child) and time.monotonic() < deadline:
            time.sleep(0.05)
        assert not _alive(child), "the broadcaster outlived its simulator"
    assert took < 8.0, took  # test_startup_signals' bound (target: under 2 s)
    assert not any(word in sim.output for word in BAD_OUTPUT), sim.output


@pytest.mark.parametrize("start, env", [
    ("fork", {}),
    ("fork", {"OPENBLAS_NUM_THREADS": "2"}),  # OpenBLAS's own threads: it handles the fork
    ("exec", {jsc.START_ENV: "exec"}),
])
def test_simulator_forks_its_broadcaster_unless_told_to_exec(ros, start, env):
    """robot_3r_sim forks its broadcaster before rclpy.init (jsc.fork_ahead): one child, named
    joint_state_bro, the simulator's own command line. ROBOT_3R_BROADCASTER_START=exec starts it
    as ``python -m robot_3r_sim.joint_state_clock`` instead. Either child publishes the
    simulator's /joint_states (here remapped) at its rate, and ends with a Ctrl+C to the
    simulator."""
    topic = f"/start_{start}_{len(env)}_states"
    states = []
    sub = ros.create_subscription(JointState, topic, states.append, 100)
    with NodeProcess(["robot_3r_sim", "--ros-args", "-r", f"__node:=start_{start}_sim",
                      "-p", f"action_name:=/start_{start}_test/follow_joint_trajectory",
                      "-r", f"/joint_states:={topic}"], env=env) as sim:
        sim.wait_for("robot_3r_sim ready", timeout=60)
        (child,) = _children(sim.proc.pid)
        with open(f"/proc/{child}/comm") as f:
            comm = f.read().strip()
        with open(f"/proc/{child}/cmdline", "rb") as f:
            cmdline = f.read().split(b"\0")
        with open(f"/proc/{sim.proc.pid}/cmdline", "rb") as f:
            own = f.read().split(b"\0")
        if start == "fork":
            assert comm == "joint_state_bro" and cmdline == own, (comm, cmdline)
        else:
            assert cmdline[1:3] == [b"-m", b"robot_3r_sim.joint_state_clock"], cmdline
        deadline = time.monotonic() + 30
        while len(states) < 30:
            assert time.monotonic() < deadline, f"no {topic}"
            rclpy.spin_once(ros, timeout_sec=0.05)
        stamps = np.array([conv.time_to_ns(m.header.stamp) for m in states])
        assert np.all(np.diff(stamps) > 0)
        assert 5e6 < np.median(np.diff(stamps)) < 20e6  # 10 ms ticks (generous: a loaded box)
        sim.proc.send_signal(signal.SIGINT)
        assert sim.wait_exit(30) == 0, sim.output
        deadline = time.monotonic() + 10
        while _alive(child) and time.monotonic() < deadline:
            time.sleep(0.05)
        assert not _alive(child), "the broadcaster outlived its simulator"
    assert not any(word in sim.output for word in BAD_OUTPUT), sim.output
    ros.destroy_subscription(sub)
