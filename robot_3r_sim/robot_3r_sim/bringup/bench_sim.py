"""Benchmark of the kinematic simulator over real DDS (run via ``scripts/bench_sim``).

Starts ``robot_3r_sim`` as its own process on a private ROS domain and measures, from a client
process (this one):

1. the /joint_states rate over ``--duration`` seconds, from the message stamps and from the
   arrival times, as a ratio to the configured ``publish_rate`` (target: within 2 %);
2. the action round trip for ``--goals`` short goals: goal sent → goal accepted, and last point
   time (trajectory start + last time_from_start, the start read from the feedback) → result
   received. The simulator's clock is the system clock, so both ends share one time base;
3. how long ``robot_3r_bringup`` takes to stop after SIGINT (``--stops`` runs; target < 2 s).

Prints a small table; nothing is asserted (tests never assert timings).
"""
from __future__ import annotations

import argparse
import os
import signal
import subprocess
import sys
import threading
import time

import numpy as np

from robot_3r_description.cli_types import OneLineArgumentParser
from robot_3r_description.processes import stop_process


def _parser() -> argparse.ArgumentParser:
    p = OneLineArgumentParser(
        prog="bench_sim",
        description="Measure robot_3r_sim: /joint_states rate and FollowJointTrajectory latency.",
        epilog="example:\n  scripts/bench_sim --duration 10 --goals 20",
        formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--duration", type=float, default=10.0, help="seconds of /joint_states to count "
                   "(default 10)")
    p.add_argument("--goals", type=int, default=10, help="number of goals to time (default 10)")
    p.add_argument("--rate", type=float, default=100.0, help="publish_rate given to the simulator "
                   "(default 100)")
    p.add_argument("--stops", type=int, default=3, help="times to start robot_3r_bringup and time "
                   "its Ctrl+C shutdown (default 3, 0 = skip)")
    p.add_argument("--domain-id", type=int, default=None,
                   help="ROS_DOMAIN_ID to use (default: 1 + pid %% 100, i.e. a private one)")
    return p


def _percentiles(values_ms) -> str:
    a = np.asarray(values_ms, float)
    return (f"median {np.median(a):7.2f} ms   p90 {np.percentile(a, 90):7.2f} ms   "
            f"max {a.max():7.2f} ms   (n={a.size})")


def _time_bringup_stop() -> float:
    """Start robot_3r_bringup, wait until it runs, send SIGINT; ms until the process is gone."""
    exe = os.path.join(os.path.dirname(sys.executable), "robot_3r_bringup")
    argv = [exe] if os.path.exists(exe) else [sys.executable, "-P", "-m", "robot_3r_sim.bringup.stack"]
    proc = subprocess.Popen(argv, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    for line in proc.stdout:
        if line.startswith("robot_3r_bringup: running"):
            break
    t0 = time.monotonic()
    proc.send_signal(2)
    proc.wait(timeout=30)
    elapsed = (time.monotonic() - t0) * 1e3
    proc.stdout.close()
    return elapsed


def main(args=None) -> int:
    opts = _parser().parse_args(args)
    if opts.duration <= 0 or opts.goals < 1 or opts.rate <= 0:
        _parser().error("--duration and --rate must be > 0 and --goals >= 1")
    domain = opts.domain_id if opts.domain_id is not None else 1 + os.getpid() % 100
    os.environ["ROS_DOMAIN_ID"] = str(domain)
    os.environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")

    import rclpy
    from control_msgs.action import FollowJointTrajectory
    from ..action_client import SafeActionClient as ActionClient
    from rclpy.node import Node
    from sensor_msgs.msg import JointState

    from .._cli import single_threaded_executor, spin_until, stop_executor
    from ..conversions import duration_to_ns, time_to_ns, trajectory_to_msg

    exe = os.path.join(os.path.dirname(sys.executable), "robot_3r_sim")
    argv = [exe] if os.path.exists(exe) else [sys.executable, "-P", "-m", "robot_3r_sim.sim_node"]
    sim = None
    lines: list[str] = []
    ready = threading.Event()

    def read():
        for line in sim.stdout:
            lines.append(line.rstrip())
            if "robot_3r_sim ready" in line:
                ready.set()

    # No rclpy signal handlers: Ctrl+C/SIGTERM is then a plain KeyboardInterrupt (from the start-up
    # guard), not a context shut down under Node() or the spin thread (an RCLError traceback).
    from rclpy.signals import SignalHandlerOptions
    rclpy.init(signal_handler_options=SignalHandlerOptions.NO)
    node = Node("bench_sim_client")
    stamps, arrivals = [], []
    lock = threading.Lock()

    def on_state(msg):
        with lock:
            stamps.append(time_to_ns(msg.header.stamp))
            arrivals.append(time.time_ns())
            latest[0] = msg

    latest = [None]
    node.create_subscription(JointState, "/joint_states", on_state, 100)
    client = ActionClient(node, FollowJointTrajectory,
                          "/threedofbot_joint_trajectory_controller/follow_joint_trajectory")
    # The nodes' executor (rclpy's events executor). rclpy 7's MultiThreadedExecutor spins its
    # wait loop while a pool thread takes each message: with 100 /joint_states a second it kept
    # a core busy and fell behind, so the client dropped a quarter of the samples (a "0.77" rate)
    # and added ~100 ms to every action reply; that measured this client, not the simulator.
    executor = single_threaded_executor()
    executor.add_node(node)
    stop = threading.Event()
    spin = threading.Thread(target=spin_until, args=(executor, stop), daemon=True)
    spin.start()
    try:
        # Started inside the try, so that the finally below stops it whenever Ctrl+C comes.
        sim = subprocess.Popen(argv + ["--ros-args", "-p", f"publish_rate:={opts.rate}"],
                               stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
        threading.Thread(target=read, daemon=True).start()
        if not ready.wait(30):
            print("bench_sim: robot_3r_sim did not start:\n" + "\n".join(lines), file=sys.stderr)
            return 1
        if not client.wait_for_server(timeout_sec=30):
            print("bench_sim: action server not found", file=sys.stderr)
            return 1
        while latest[0] is None:
            time.sleep(0.05)
        # 1. rate
        with lock:
            stamps.clear()
            arrivals.clear()
        time.sleep(opts.duration)  # the benchmark's measuring window
        with lock:
            s = np.array(stamps, np.int64)
            r = np.array(arrivals, np.int64)
        by_stamp = (len(s) - 1) / ((s[-1] - s[0]) * 1e-9)
        by_arrival = (len(r) - 1) / ((r[-1] - r[0]) * 1e-9)
        gaps = np.diff(s) * 1e-6
        print(f"robot_3r_sim benchmark (ROS_DOMAIN_ID={domain}, publish_rate {opts.rate:g} Hz)")
        print(f"/joint_states over {opts.duration:g} s: {len(s)} messages")
        print(f"  rate from stamps   {by_stamp:8.3f} Hz   ratio {by_stamp / opts.rate:.4f}")
        print(f"  rate from arrivals {by_arrival:8.3f} Hz   ratio {by_arrival / opts.rate:.4f}")
        print(f"  stamp gaps: median {np.median(gaps):.2f} ms, max {gaps.max():.2f} ms")
        # 2. action latency
        accept_ms, result_ms = [], []
        names = ["joint1", "joint2", "joint3"]
        for k in range(opts.goals):
            q = np.array(latest[0].position)
            step = np.array([0.1, -0.1, 0.05]) * (1 if k % 2 == 0 else -1)
            msg = trajectory_to_msg(names, [0.3], [q + step], [[0.0, 0.0, 0.0]])
            feedback = []
            goal = FollowJointTrajectory.Goal(trajectory=msg)
            done = threading.Event()
            sent = time.time_ns()
            future = client.send_goal_async(goal, feedback_callback=feedback.append)
            future.add_done_callback(lambda _, done=done: done.set())
            done.wait(10)
            accepted = time.time_ns()
            handle = future.result()
            if not handle.accepted:
                print(f"bench_sim: goal {k} rejected: " + "\n".join(lines[-3:]), file=sys.stderr)
                return 1
            accept_ms.append((accepted - sent) * 1e-6)
            got = threading.Event()
            rfuture = handle.get_result_async()
            rfuture.add_done_callback(lambda _, got=got: got.set())
            got.wait(10)
            arrived = time.time_ns()
            if not feedback:
                continue  # too short for a feedback message: no start time to measure against
            fb = feedback[0].feedback
            start = time_to_ns(fb.header.stamp) - duration_to_ns(fb.desired.time_from_start)
            last_point = start + duration_to_ns(msg.points[-1].time_from_start)
            result_ms.append((arrived - last_point) * 1e-6)
        print(f"FollowJointTrajectory, {opts.goals} goals of 0.3 s:")
        print(f"  goal sent -> accepted:       {_percentiles(accept_ms)}")
        if result_ms:
            print(f"  last point time -> result:   {_percentiles(result_ms)}")
        if opts.stops > 0:
            stops = [_time_bringup_stop() for _ in range(opts.stops)]
            print(f"robot_3r_bringup, SIGINT -> exited (target < 2000 ms): {_percentiles(stops)}")
        return 0
    finally:
        # The simulator first: it is a process of its own, and nothing below may keep it running.
        # Then the spin thread out of its spin before the executor shuts down and the node goes
        # (shutting down under a running spin aborted the process: "terminate called without an
        # active exception", seen once on SIGTERM).
        if sim is not None:
            stop_process(sim, ((signal.SIGINT, 5.0), (signal.SIGKILL, 5.0)))
        stop.set()
        spin.join(timeout=2.0)
        stop_executor(executor, [node])
        node.destroy_node()
        rclpy.try_shutdown()


if __name__ == "__main__":
    sys.exit(main())
