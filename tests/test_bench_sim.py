"""scripts/bench_sim runs end to end and prints its table (the figures themselves are the host's:
tests never assert timings).

Its /joint_states rate is ~1.0 of publish_rate only with a client that keeps up; with rclpy's
MultiThreadedExecutor it fell behind and reported 0.77-0.92. An idle broadcaster does not re-send
the ticks a stalled machine made it miss, so the ratio can dip on a busy host whatever the client;
hence only a loose floor here.
"""
import os
import re

import pytest

pytest.importorskip("rclpy")

from rosutil import run

pytestmark = pytest.mark.ros

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def test_bench_sim_prints_the_rate_and_times_every_goal():
    # This worker's own domain: bench_sim's default (1 + pid % 100) could be another worker's.
    result = run([os.path.join(ROOT, "scripts", "bench_sim"), "--duration", "3", "--goals", "3",
                  "--stops", "0", "--domain-id", os.environ["ROS_DOMAIN_ID"]], timeout=120)
    assert result.returncode == 0, result.stdout + result.stderr
    out = result.stdout
    count = int(re.search(r"^/joint_states over 3 s: (\d+) messages$", out, re.M).group(1))
    ratio = float(re.search(r"rate from stamps +[0-9.]+ Hz +ratio ([0-9.]+)", out).group(1))
    assert count >= 150, out
    assert 0.5 <= ratio <= 1.01, out
    assert re.search(r"goal sent -> accepted: .*\(n=3\)", out), out
    assert "robot_3r_bringup, SIGINT" not in out  # --stops 0 skips the stop timing
