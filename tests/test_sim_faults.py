"""Fault injection against the simulator over real DDS: a huge goal, a burst of goals.

What a hostile or careless client does must not stall ``/joint_states`` (issue 13): they come
from the simulator's child process (node ``joint_state_broadcaster``), which no goal reaches, so
not even rclpy's deserialisation of a huge goal (one C call holding the simulator's GIL for
~150 ms) delays them; the simulator prepares a trajectory on the goal's executor thread, never on
the update path, and preemption never waits on an executor thread.

The watcher is a real, separate subscriber: the MCAP recorder records ``/joint_states`` while the
test sends goals, and the assertions are made on the recorded stamps. The stamps are the
broadcaster's update times, so a stalled update timer shows as a stamp gap however late the
samples arrive, except while a trajectory runs: then the samples of missed ticks are published
after the stall with their own stamps, and the broadcaster's debug log gives the stall itself
(``max_update_gap_ms``, the figure asserted). The recorder's receive times (MCAP ``log_time``)
are reported as well and bounded loosely: the recorder is a process of its own that a loaded
machine starves too.

Bounds. The target is a largest stamp gap of 30 ms (three update periods at 100 Hz). Other
processes on a loaded 2-core machine (a parallel test run) starve any process of the CPU now and
then for tens of milliseconds, which says nothing about the simulator. So each test first
records a control window of the same simulator left alone for :data:`CONTROL_S` seconds; under
fault at most 1 % of the intervals may exceed ``max(30 ms, 3 × the control's largest gap)``
(on a quiet machine the 30 ms target itself), and no gap may reach :data:`STALL_MS` (the same
for both tests) plus three times the longest stall of the machine itself in the same window. A
:class:`StallProbe` measures that: a process of its own that only sleeps 5 ms at a time and notes
how much later than asked it woke. Why: in suite runs on a host that took 14-92 s of CPU time away
from this VM ("steal"), the child's timer stalled 280-420 ms while the goal came in, and in one
of them an idle recorder stalled 340 ms in the control window; the probe saw 18 ms (burst) and
46 ms (huge goal) on a quiet host. The largest receive gap must stay ≤ 1 s. The figures (both windows, the
number of gaps over 30 ms and over the bound, the load average, how late the child had the huge
plan) go to ``artifacts/sim_faults.json`` and the test output.

Measured on this 2-core machine (largest stamp gap under a 100 000-point goal, 1-minute load
average): with /joint_states still published by the simulator's own timer 27 and 46 ms at load
1.2-1.3, 42 ms at 4.7, 128 ms at 8.6 (before issue 13 the take-up alone stalled 4.7-7.3 s); from
the child process 11-13 ms at load 1.6-2.3 and 16-25 ms at 7-10 (timer gaps its catch-up hid:
up to 43 ms at load 8.8), 104 ms at load 13.6, where the idle control window already had 40 ms.
The child had the huge plan 37 ms before its take-up at load 8.8, 4 ms before at 13.6. The
burst: 14-19 ms, up to 62 ms at load 10 (the machine's own noise: the control gaps grow alike).
"""
from __future__ import annotations

import json
import os
import re
import subprocess
import sys
import threading
import time

import numpy as np
import pytest

rclpy = pytest.importorskip("rclpy")
FollowJointTrajectory = pytest.importorskip("control_msgs.action").FollowJointTrajectory

from action_msgs.msg import GoalStatus  # noqa: E402
from rclpy.executors import MultiThreadedExecutor  # noqa: E402
from rclpy.node import Node  # noqa: E402
from rclpy.qos import qos_profile_services_default  # noqa: E402

from robot_3r_sim._cli import spin_until, stop_executor  # noqa: E402
from robot_3r_sim.action_client import SafeActionClient  # noqa: E402
from robot_3r_sim.conversions import time_to_ns, trajectory_to_msg  # noqa: E402
from rosutil import NodeProcess  # noqa: E402

pytestmark = [pytest.mark.ros]

ACTION = "/threedofbot_joint_trajectory_controller/follow_joint_trajectory"
JOINTS = ["joint1", "joint2", "joint3"]
MAX_STAMP_GAP_MS = 30.0
NOISE_FACTOR = 3.0
CONTROL_S = 3.0
MAX_RECEIVE_GAP_MS = 1000.0
STALL_MS = 250.0  # 5 x the worst gap seen under load 16; before issue 13: 1 s gaps in a burst,
                  # 4.7-7.3 s at a huge goal's take-up, then 50-250 ms from its deserialisation
PROBE_PERIOD_S = 0.005  # the stall probe's sleep (see StallProbe)
PLAN_LATE_MS = 2000.0  # a stall: the huge plan reaches the child ~85 ms before its take-up
RARE = 0.01            # at most 1 % of the intervals above the noise bound
BURST = 100
FIGURES: dict = {}


def _deep(depth: int):
    """The services' default QoS with a deeper history: a burst client needs it too (its reply
    reader would otherwise keep only the last 10 answers)."""
    profile = qos_profile_services_default
    return type(profile)(history=profile.history, depth=depth, reliability=profile.reliability,
                         durability=profile.durability)


class Client:
    """Test-side node with an action client whose services hold a burst, spun in a thread."""

    def __init__(self):
        self.node = Node("sim_faults_client")
        deep = _deep(4 * BURST)
        self.action = SafeActionClient(self.node, FollowJointTrajectory, ACTION,
                                       goal_service_qos_profile=deep,
                                       result_service_qos_profile=deep,
                                       cancel_service_qos_profile=deep)
        self.executor = MultiThreadedExecutor(num_threads=3)
        self.executor.add_node(self.node)
        self._stop = threading.Event()
        self.thread = threading.Thread(target=spin_until, args=(self.executor, self._stop),
                                       daemon=True)
        self.thread.start()

    def shutdown(self):
        self._stop.set()
        self.thread.join(timeout=2.0)
        stop_executor(self.executor, [self.node])
        self.node.destroy_node()


def wait(future, timeout=60.0):
    done = threading.Event()
    future.add_done_callback(lambda _: done.set())
    assert done.wait(timeout), "future timed out"
    return future.result()


@pytest.fixture(scope="module")
def sim():
    # A deep /joint_states history, so that the recorder misses no sample even when it lags.
    # Debug level for the node (and so its broadcaster): the child logs how late each plan came.
    proc = NodeProcess(["robot_3r_sim", "--ros-args", "-p", "joint_states_depth:=2000",
                        "--log-level", "robot_3r_sim:=debug"])
    proc.wait_for("robot_3r_sim ready", timeout=30)
    yield proc
    proc.stop()


@pytest.fixture(scope="module")
def client(sim):
    rclpy.init()
    c = Client()
    assert c.action.wait_for_server(timeout_sec=30), "action server not discovered"
    yield c
    c.shutdown()
    rclpy.try_shutdown()
    path = pytest.importorskip("pathlib").Path(__file__).resolve().parent.parent / "artifacts"
    path.mkdir(exist_ok=True)
    (path / "sim_faults.json").write_text(json.dumps(FIGURES, indent=2) + "\n")


def gaps(recorded, start_ns: int, end_ns: int) -> tuple[float, float, int, np.ndarray]:
    """(largest stamp gap ms, largest receive gap ms, samples, every stamp gap in ms, largest
    first) of the states stamped in the window."""
    rows = [(time_to_ns(r.msg.header.stamp), r.log_time) for r in recorded]
    rows = [row for row in rows if start_ns <= row[0] <= end_ns]
    assert len(rows) > 10, "no /joint_states recorded in the window"
    stamps = np.array(sorted(row[0] for row in rows), dtype=np.int64)
    received = np.array(sorted(row[1] for row in rows), dtype=np.int64)
    assert np.all(np.diff(stamps) > 0), "repeated /joint_states stamps"
    steps = np.sort(np.diff(stamps))[::-1] * 1e-6
    return float(steps[0]), float(np.diff(received).max()) * 1e-6, len(rows), steps


def stamp_bound(control_gap_ms: float) -> float:
    """The largest stamp gap allowed under fault: 30 ms, or 3 × what the machine's own noise gave
    the idle simulator in the control window (see the module docstring)."""
    return max(MAX_STAMP_GAP_MS, NOISE_FACTOR * control_gap_ms)


def load_figure() -> float:
    """The 1-minute load average (2 cores here: above 2 the machine is overloaded)."""
    return round(os.getloadavg()[0], 2)


class StallProbe:
    """The machine's own longest stall (ms) while it runs: a bare Python process (``-S``: no
    site, no imports but its own) that sleeps :data:`PROBE_PERIOD_S` at a time until its stdin
    closes and then prints how much later than asked it woke up at worst. Nothing of the
    simulator's reaches it, so what it saw is the host's doing."""

    PROGRAM = ("import select, sys, time\n"
               f"period = {PROBE_PERIOD_S}\n"
               "worst, last = 0.0, time.monotonic()\n"
               "while not select.select([sys.stdin], [], [], period)[0]:\n"
               "    now = time.monotonic()\n"
               "    worst, last = max(worst, now - last - period), now\n"
               "print(round(worst * 1e3, 2))\n")

    def __init__(self):
        self.proc = subprocess.Popen([sys.executable, "-S", "-c", self.PROGRAM], stdin=subprocess.PIPE,
                                     stdout=subprocess.PIPE, text=True)

    def stop(self) -> float:
        """End the probe; its worst oversleep in ms."""
        out, _ = self.proc.communicate(timeout=30)
        return float(out)

    def close(self) -> None:
        if self.proc.poll() is None:
            self.proc.kill()
            self.proc.wait()


@pytest.fixture
def stall_probe():
    """Start a :class:`StallProbe` (``stall_probe()``); whatever is left running is killed after
    the test."""
    probes: list[StallProbe] = []

    def start() -> StallProbe:
        probes.append(StallProbe())
        return probes[-1]

    yield start
    for probe in probes:
        probe.close()


def stall_bound(f: dict) -> float:
    """No update gap may reach this: :data:`STALL_MS` plus :data:`NOISE_FACTOR` times the
    machine's own longest stall in the same window (module docstring).

    Times three, like the stamp bound: the probe only sleeps, and a sleeper is the first task a
    crowded scheduler wakes; the child has just worked (it read the 22 MB plan) and waits its
    turn behind the runnable ones. A suite run on a host that stole 98 s saw the probe stall
    89 ms and the child's timer 416 ms (load 10.8 on 2 cores, the goal taken in 8.5 s).
    """
    return STALL_MS + NOISE_FACTOR * f["machine_stall_ms"]


def huge_trajectory(points: int, q0):
    """``points`` points 10 ms apart with positions and velocities (cubic Hermite segments):
    a slow sine around the current position (≤ 0.04 rad/s), at rest at the end."""
    t = 0.01 * np.arange(1, points + 1)
    w = 2 * np.pi / 50.0
    positions = np.asarray(q0, float) + 0.3 * np.sin(w * t)[:, None] * [1.0, -0.5, 0.25]
    velocities = 0.3 * w * np.cos(w * t)[:, None] * [1.0, -0.5, 0.25]
    velocities[-1] = 0.0
    return trajectory_to_msg(JOINTS, t, positions, velocities)


def control_window(client) -> tuple[int, int]:
    """(start, end) stamps of CONTROL_S seconds in which the test leaves the simulator alone
    (a measurement interval, not a synchronisation)."""
    start = client.node.get_clock().now().nanoseconds
    time.sleep(CONTROL_S)
    return start, client.node.get_clock().now().nanoseconds


def update_gaps(lines) -> list[float]:
    """The broadcaster's update gaps (ms) that its catch-up samples hide in the stamps (it logs
    each at debug level, see the ``sim`` fixture)."""
    pattern = re.compile(r"update ([\d.]+) ms after the previous one: \d+ missed samples")
    return [float(m.group(1)) for m in map(pattern.search, lines) if m]


def figures(name: str, recorded, control, window, lines=(), **extra) -> dict:
    """Gaps of the control and the fault window (``lines``: the simulator's output meanwhile);
    stored in FIGURES[name] and printed. ``max_update_gap_ms`` is the broadcaster's largest
    timer gap: the largest stamp gap, or a stall its catch-up samples filled in."""
    control_gap, control_receive, _, _ = gaps(recorded, *control)
    stamp_gap, receive_gap, samples, steps = gaps(recorded, *window)
    bound = stamp_bound(control_gap)
    hidden = update_gaps(lines)
    FIGURES[name] = dict(extra, max_stamp_gap_ms=round(stamp_gap, 2),
                         max_update_gap_ms=round(max([stamp_gap] + hidden), 2),
                         stalls_filled_in=len(hidden),
                         gaps_over_30ms=int(np.sum(steps > MAX_STAMP_GAP_MS)),
                         gaps_over_bound=int(np.sum(steps > bound)),
                         max_receive_gap_ms=round(receive_gap, 2), samples=samples,
                         control_max_stamp_gap_ms=round(control_gap, 2),
                         control_max_receive_gap_ms=round(control_receive, 2),
                         stamp_bound_ms=round(bound, 2), load1=load_figure())
    print(f"\n{name}:", FIGURES[name])
    return FIGURES[name]


@pytest.mark.slow
def test_huge_goal_is_accepted_fast_and_joint_states_keep_their_rate(client, sim, mcap_recorder,
                                                                       stall_probe):
    """A 100 000-point goal (positions and velocities, 1000 s): accepted (in seconds, not a
    minute), executed (feedback follows the trajectory), canceled; /joint_states keep their rate
    from before the goal is sent to the end of the cancel."""
    rec = mcap_recorder(["/joint_states"])
    rec.wait_for_message("/joint_states")
    control = control_window(client)
    msg = huge_trajectory(100_000, [0.0, 0.0, 0.0])
    mark = len(sim.lines)
    probe = stall_probe()
    window_start = client.node.get_clock().now().nanoseconds
    sent = time.monotonic()
    feedback = []
    first_feedback = threading.Event()

    def on_feedback(item):
        feedback.append(item.feedback)
        first_feedback.set()

    handle = wait(client.action.send_goal_async(FollowJointTrajectory.Goal(trajectory=msg),
                                                feedback_callback=on_feedback), timeout=240)
    accept_s = time.monotonic() - sent
    assert handle.accepted, sim.output[-2000:]
    # Executing: feedback arrives and follows the trajectory's first seconds.
    assert first_feedback.wait(60), "no feedback from the running 100 000-point goal"
    deadline = time.monotonic() + 60
    while time.monotonic() < deadline and feedback[-1].desired.time_from_start.sec < 2:
        time.sleep(0.05)
    desired = feedback[-1].desired
    t = desired.time_from_start.sec + desired.time_from_start.nanosec * 1e-9
    assert t >= 2.0
    np.testing.assert_allclose(desired.positions[0], 0.3 * np.sin(2 * np.pi / 50.0 * t), atol=1e-3)
    cancel = wait(handle.cancel_goal_async())
    assert len(cancel.goals_canceling) == 1
    assert wait(handle.get_result_async()).status == GoalStatus.STATUS_CANCELED
    window_end = client.node.get_clock().now().nanoseconds
    machine_stall = probe.stop()
    time.sleep(0.3)  # let the last samples of the window reach the recorder
    recorded = rec.stop()["/joint_states"]
    late = sim.wait_for(r"plan \d+ applied (-?[\d.]+) ms after its take-up \(100000 points\)",
                        timeout=30, start=mark)
    f = figures("huge_goal", recorded, control, (window_start, window_end), sim.lines[mark:],
                points=100_000, machine_stall_ms=machine_stall,
                accept_s=round(accept_s, 3), plan_late_ms=float(late.group(1)))
    assert "Accepted new action goal" in "\n".join(sim.lines[mark:])
    # No stall (before issue 13: 4.7-7.3 s at take-up, 0.3-0.5 s full garbage collections, then
    # 50-250 ms while rclpy deserialised the request in the publishing process), and the gaps
    # over the noise bound stay rare: the same bounds as for the burst of small goals.
    assert f["max_update_gap_ms"] <= stall_bound(f), f
    assert f["gaps_over_bound"] <= RARE * f["samples"], f
    assert f["max_receive_gap_ms"] <= MAX_RECEIVE_GAP_MS, f
    assert f["plan_late_ms"] <= PLAN_LATE_MS, f  # (< 0: before its take-up, samples exact)
    assert accept_s < 40.0  # seconds here; 45-55 s (minutes under load) before issue 13


@pytest.mark.slow
def test_burst_of_goals_is_answered_and_joint_states_keep_their_rate(client, sim, mcap_recorder,
                                                                     stall_probe):
    """100 goals at once, every fifth one invalid (NaN): every goal gets an answer, the valid
    ones preempt one another (only one goal is ever active: each accepted goal is aborted as
    preempted or, the last one, succeeds), and the update timer keeps its rate. Each goal takes
    4 s, far longer than the burst takes to arrive, so normally exactly one succeeds."""
    rec = mcap_recorder(["/joint_states"])
    rec.wait_for_message("/joint_states")
    control = control_window(client)
    mark = len(sim.lines)
    goals = []
    for k in range(BURST):
        target = [0.2 + 0.001 * k, -0.1, 0.1]
        if k % 5 == 4:
            target[1] = float("nan")
        goals.append(FollowJointTrajectory.Goal(
            trajectory=trajectory_to_msg(JOINTS, [4.0], [target], [[0.0, 0.0, 0.0]])))
    probe = stall_probe()
    window_start = client.node.get_clock().now().nanoseconds
    futures = [client.action.send_goal_async(goal) for goal in goals]
    handles = [wait(f, timeout=120) for f in futures]
    accepted = [h for h in handles if h.accepted]
    rejected = len(handles) - len(accepted)
    results = [wait(h.get_result_async(), timeout=120) for h in accepted]
    window_end = client.node.get_clock().now().nanoseconds
    machine_stall = probe.stop()
    time.sleep(0.3)
    recorded = rec.stop()["/joint_states"]
    f = figures("burst", recorded, control, (window_start, window_end), sim.lines[mark:],
                goals=BURST, machine_stall_ms=machine_stall,
                answered=len(handles), accepted=len(accepted), rejected=rejected)
    assert len(handles) == BURST
    assert rejected == BURST // 5 and len(accepted) == BURST - BURST // 5
    statuses = [r.status for r in results]
    assert statuses.count(GoalStatus.STATUS_SUCCEEDED) >= 1, statuses
    for r in results:
        if r.status != GoalStatus.STATUS_SUCCEEDED:
            assert r.status == GoalStatus.STATUS_ABORTED
            assert (r.result.error_code, r.result.error_string) == (
                FollowJointTrajectory.Result.INVALID_GOAL,
                "Current goal preempted by new incoming action.")
    # Every rejection is logged with its reason.
    reasons = [line for line in sim.lines[mark:]
               if "Rejected goal: Non-finite position nan of joint joint2" in line]
    assert len(reasons) == rejected
    # Before issue 13: 1 s gaps, and 11 of 100 goals answered within 90 s.
    assert f["max_update_gap_ms"] <= stall_bound(f), f
    assert f["gaps_over_bound"] <= RARE * f["samples"], f
    assert f["max_receive_gap_ms"] <= MAX_RECEIVE_GAP_MS, f


def test_point_limit_rejects_with_a_reason(client):  # client: rclpy is initialised
    """``max_trajectory_points``: one point more than the limit is refused, and the log says so
    (a second simulator, renamed, with a small limit)."""
    argv = ["robot_3r_sim", "--ros-args", "-p", "max_trajectory_points:=50",
            "-p", "action_name:=/limit_test/follow_joint_trajectory",
            "-r", "__node:=limit_sim", "-r", "/joint_states:=/limit_joint_states"]
    with NodeProcess(argv) as proc:
        proc.wait_for("robot_3r_sim ready", timeout=30)
        node = Node("limit_client")
        action = SafeActionClient(node, FollowJointTrajectory, "/limit_test/follow_joint_trajectory")
        executor = MultiThreadedExecutor(num_threads=2)
        executor.add_node(node)
        stop = threading.Event()
        thread = threading.Thread(target=spin_until, args=(executor, stop), daemon=True)
        thread.start()
        try:
            assert action.wait_for_server(timeout_sec=30)
            t = 0.02 * np.arange(1, 52)
            positions = np.zeros((51, 3))
            too_many = trajectory_to_msg(JOINTS, t, positions)
            handle = wait(action.send_goal_async(FollowJointTrajectory.Goal(trajectory=too_many)))
            assert not handle.accepted
            proc.wait_for(r"Rejected goal: Trajectory has 51 points, more than "
                          r"max_trajectory_points \(50\)", timeout=10)
            just = trajectory_to_msg(JOINTS, t[:50], positions[:50])
            handle = wait(action.send_goal_async(FollowJointTrajectory.Goal(trajectory=just)))
            assert handle.accepted
            assert wait(handle.get_result_async()).status == GoalStatus.STATUS_SUCCEEDED
        finally:
            stop.set()
            thread.join(timeout=2.0)
            stop_executor(executor, [node])
            node.destroy_node()
