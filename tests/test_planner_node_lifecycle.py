"""The planner nodes' life cycle as real processes over real DDS: stopping, responding, exiting.

Planning runs in a worker thread (issue 11 item 6, issue 16 items 1, 3, 4, 11): Ctrl+C at any
moment of a plan ends the process with 0 and no traceback; parameter services answer during a
plan, and a new request cancels it; ``exit_after_plan`` exits once the subscribers have the path;
a default goal that collides is named as such; a lab run is bound by iterations, not by the
clock, so a slowed-down checker gives the same path; the published path carries its planning
time as stamp.
"""
from __future__ import annotations

import os
import random
import re
import signal
import time
from concurrent.futures import ThreadPoolExecutor

import pytest
from nav_msgs.msg import Path
from trajectory_msgs.msg import JointTrajectory
from visualization_msgs.msg import MarkerArray

from rosutil import NodeProcess, run
from ros_fixtures import planner
from test_planner_nodes import GOAL_ARG

from robot_3r_planners.nodes.planner_node import TEST_CHECK_DELAY_ENV

pytestmark = pytest.mark.ros

#: A plan that cannot finish within the test: the node is surely planning when the signal comes.
ENDLESS = ("rrts_max_iter:=5000000", "rrts_search_until_max_iter:=true")
#: Lines that only a finished or cut-off plan prints.
PLAN_OUTCOME = r"Path cost: |Could not find a path|Publishing final path"


def stamp_ns(stamp) -> int:
    return stamp.sec * 1_000_000_000 + stamp.nanosec


# ------------------------------------------------------------------------------ Ctrl+C

def _interrupt(case) -> tuple:
    """Start one planner, SIGINT its process group (what a terminal's Ctrl+C does) ``delay`` s
    after the line ``after``; (output, exit code, seconds from signal to exit, was it planning)."""
    executable, params, after, delay = case
    node = planner(executable, *params)
    try:
        node.wait_for(after, timeout=180)
        time.sleep(delay)
        planning = "Planning attempt" in node.output and not re.search(PLAN_OUTCOME, node.output)
        os.killpg(node.proc.pid, signal.SIGINT)
        sent = time.monotonic()
        code = node.wait_exit(timeout=30)
        return node.output, code, time.monotonic() - sent, planning
    finally:
        node.stop()


@pytest.mark.slow
def test_ctrl_c_at_random_moments_of_planning_exits_0_without_traceback(world):
    """12 Ctrl+C at seeded random moments, for both planner nodes: during a long search (six,
    one in each quarter second of its first 1.5 s), while the node is built or waits for its
    inputs (two), and inside, between or after the informed node's short attempts (four).

    Stratified, not 20 uniform moments as before: a search is the same loop at every moment, so
    a second signal into the same quarter second adds a process start (about 1 CPU-s with its
    search) and no new code path."""
    world()
    rng = random.Random(16)
    names = ("sampling_based_planner", "informed_rrts_planner")
    searching = [rng.uniform(0.25 * i, 0.25 * (i + 1)) for i in range(6)]
    rng.shuffle(searching)
    cases = [(names[k % 2], (GOAL_ARG,) + ENDLESS, r"Planning attempt 1/", t)
             for k, t in enumerate(searching)]
    # the node is still being built, or waits for its inputs
    cases += [(name, (GOAL_ARG,) + ENDLESS, r"Initializing", rng.uniform(0.0, 1.5))
              for name in names]
    # short rounds (goal bias: each finds its path, so no node exits by itself before the signal)
    cases += [(name, (GOAL_ARG, "rrts_max_iter:=150", "use_goal_biased_sampling:=True"),
               r"Planning attempt 1/", rng.uniform(0.0, 1.5)) for name in names * 2]
    with ThreadPoolExecutor(max_workers=4) as pool:  # four at a time: the box has two cores
        results = list(pool.map(_interrupt, cases))
    for output, code, took, _ in results:
        assert code == 0, output
        assert "Traceback" not in output and "RCLError" not in output, output
        assert took < 10.0, f"took {took:.1f} s to stop:\n{output}"
    took = sorted(r[2] for r in results)
    print(f"\nCtrl+C to exit: median {took[len(took) // 2]:.2f} s, max {took[-1]:.2f} s over "
          f"{len(took)} runs, {sum(r[3] for r in results)} of them during a search")
    assert sum(r[3] for r in results) >= 6  # at least the six long searches were hit running


# ------------------------------------------------------------------------------ responsive

def test_parameter_services_answer_during_a_plan_and_a_new_request_cancels_it(world):
    world()
    with planner("sampling_based_planner", GOAL_ARG, *ENDLESS) as node:
        node.wait_for(r"Planning attempt 1/1", timeout=120)
        got = run(["robot_3r_param", "get", "/sampling_based_planner", "rrts_max_iter"],
                  timeout=60)
        assert got.returncode == 0, got.stderr
        assert got.stdout.strip() == "Integer value is: 5000000"
        assert not re.search(PLAN_OUTCOME, node.output)  # answered while the search runs
        mark = len(node.lines)
        changed = run(["robot_3r_param", "set", "/sampling_based_planner", "rrts_max_iter", "300"],
                      timeout=60)
        assert changed.returncode == 0, changed.stderr
        node.wait_for(r"Parameters changed \(rrts_max_iter=300\): cancelling the running plan "
                      r"and planning again\.", timeout=30, start=mark)
        node.wait_for(r"Planning attempt 1/1", timeout=30, start=mark)
        metrics = node.wait_for(r"Planning metrics: (\d+) iterations", timeout=120, start=mark)
        assert int(metrics.group(1)) <= 300
        out = node.output
        assert out.count("Planning metrics") == 1  # the cancelled search reported nothing
        assert "Could not find a path" not in out
        assert node.proc.poll() is None


# ------------------------------------------------------------------------------ after success

def test_exit_after_plan_exits_0_once_the_subscriber_has_the_stamped_path(world, listener):
    topics = {"/smpb_planner/jsp_path": JointTrajectory, "/smpb_planner/ee_path": Path,
              "/planned_jsp_path_markers": MarkerArray}
    early = listener(topics)  # subscribed before the path exists
    # as a script would: consumer first, then the planner, which plans once its inputs come
    node = planner("sampling_based_planner", GOAL_ARG, "use_goal_biased_sampling:=True",
                   "exit_after_plan:=True")
    node.wait_for(r"Initializing", timeout=120)
    world()
    assert node.wait_exit(timeout=120) == 0, node.output
    out = node.output
    assert "Path cost" in out and "Traceback" not in out
    assert re.search(r"exit_after_plan: all [1-9]\d* subscriber\(s\) of /smpb_planner/jsp_path "
                     r"have the path; exiting\.", out), out
    path = early.wait("/smpb_planner/jsp_path", timeout=5)  # it arrived before the exit
    assert len(path.points) == int(re.search(r"Num waypoints: (\d+)", out).group(1))
    planned = stamp_ns(path.header.stamp)
    assert planned > 0  # the planning time, not zero
    assert stamp_ns(early.wait("/smpb_planner/ee_path").header.stamp) == planned
    markers = early.wait("/planned_jsp_path_markers").markers
    assert {stamp_ns(m.header.stamp) for m in markers} == {planned}
    # what is true after the exit: the latched path lived in the planner's process, so a
    # subscriber that starts now gets nothing (README: start consumers first)
    late = listener({"/smpb_planner/jsp_path": JointTrajectory})
    with pytest.raises(AssertionError, match="no message"):
        late.wait("/smpb_planner/jsp_path", timeout=3)


def test_by_default_the_node_keeps_the_latched_path_for_a_late_subscriber(world, listener):
    world()
    with planner("sampling_based_planner", GOAL_ARG, "use_goal_biased_sampling:=True") as node:
        node.wait_for(r"Path cost: ", timeout=120)
        late = listener({"/smpb_planner/jsp_path": JointTrajectory,
                         "/planned_jsp_path_markers": MarkerArray})
        path = late.wait("/smpb_planner/jsp_path", timeout=30)
        assert stamp_ns(path.header.stamp) > 0
        markers = late.wait("/planned_jsp_path_markers", timeout=30).markers
        assert {stamp_ns(m.header.stamp) for m in markers} == {stamp_ns(path.header.stamp)}
        assert node.proc.poll() is None and "exit_after_plan" not in node.output


# ------------------------------------------------------------------------------ failures

@pytest.mark.parametrize("executable", ["sampling_based_planner", "informed_rrts_planner"])
def test_default_goal_in_collision_in_the_dense_scene_says_so_and_how_to_change_it(world,
                                                                                   executable):
    world(dense=True)
    node = planner(executable)  # no goal_config: the default arm_ready
    assert node.wait_exit(timeout=120) == 1, node.output
    out = node.output
    assert "Goal configuration [1.509 0.607 1.405] is in collision!" in out
    assert re.search(r"The default goal \(def_group_state arm_ready, \[1\.5093 0\.6072 1\.4052\]\) "
                     r"is in collision in this scene \(10 obstacles on /obstacle_markers\); give "
                     r"another goal with --ros-args -p goal_config:=", out), out
    assert "Planning attempt" not in out  # no attempt was made ...
    assert "repeated planning failures" not in out  # ... so none failed repeatedly
    if executable == "informed_rrts_planner":
        assert "Planning failed: no attempt can succeed (the start or goal configuration is in " \
               "collision). Stopping further planning." in out
    assert "Traceback" not in out


def test_informed_node_counts_its_failed_attempts(world):
    world()
    node = planner("informed_rrts_planner", GOAL_ARG, "rrts_expand_dist:=0.01",
                   "max_planning_attempts:=2", "rrts_max_iter:=100")
    assert node.wait_exit(timeout=120) == 1, node.output
    out = node.output
    assert "Could not find a path (attempt 1/2)" in out and "Could not find a path (attempt 2/2)" in out
    assert "Planning failed after 2 attempts. Stopping further planning." in out
    assert "Scheduling node shutdown due to repeated planning failures." in out
    assert "default goal" not in out  # goal_config was given


# ------------------------------------------------------------------------------ same seed, same path

def lab_result(output: str) -> tuple:
    waypoints = re.findall(r"Waypoint: (\[[^\]]*\])", output)
    cost = re.search(r"Path cost: (\d+\.\d{3})", output)
    metrics = re.search(r"Planning metrics: (\d+) iterations, (\d+) tree nodes, (\d+) rewires, "
                        r"(\d+) configurations collision-checked, (\d+\.\d+) s", output)
    return waypoints, cost and cost.group(1), metrics


@pytest.mark.slow
def test_lab_run_is_bound_by_iterations_so_a_slow_checker_gives_the_same_path(world):
    """The manual's -p rrts_expand_dist:=0.05 (goal bias on, seed 42) with and without the TEST
    HOOK that makes every collision check 0.07 s slower: the same path. The hook is a real
    slowdown: with a wall-clock limit set, the slowed run is cut short."""
    world()
    lab = (GOAL_ARG, "check_collision:=True", "use_goal_biased_sampling:=True",
           "rrts_expand_dist:=0.05")
    slow_env = {TEST_CHECK_DELAY_ENV: "0.07"}
    runs = {"quick": lab_planner({}, *lab),
            "slow": lab_planner(slow_env, *lab),
            "slow_limited": lab_planner(slow_env, *lab, "planning_time:=1.0")}
    try:
        for node in runs.values():
            node.wait_for(r"Planning metrics: ", timeout=240)
        quick, slow = lab_result(runs["quick"].output), lab_result(runs["slow"].output)
        assert f"TEST HOOK {TEST_CHECK_DELAY_ENV}=0.07" in runs["slow"].output
        assert quick[1] is not None, runs["quick"].output  # the lab command finds a path
        assert len(quick[0]) == 52
        assert slow[0] == quick[0] and slow[1] == quick[1]  # same waypoints, same cost
        assert slow[2].groups()[:4] == quick[2].groups()[:4]  # iterations, nodes, rewires, checks
        # every checker call slept 0.07 s, so the slowed search took longer than the 5 s the old
        # default planning_time allowed (a lower bound the sleeps guarantee, not a timing guess)
        assert float(slow[2].group(5)) > 5.0
        limited = runs["slow_limited"].output
        cut = re.search(r"planning_time 1 s ran out after (\d+) iterations", limited)
        assert cut and int(cut.group(1)) < int(quick[2].group(1)), limited
    finally:
        for node in runs.values():
            node.stop()


def lab_planner(env: dict, *params: str) -> NodeProcess:
    argv = ["sampling_based_planner", "--ros-args"]
    for item in params:
        argv += ["-p", item]
    return NodeProcess(argv, env=env, fresh=True)  # runs that must agree: a string-hash seed each
