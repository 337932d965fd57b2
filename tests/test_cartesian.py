"""Cartesian paths (issue 14 item 4): a straight tool line followed on one IK branch, with MoveIt's
computeCartesianPath semantics (fraction achieved, stop at the first invalid or discontinuous step)."""
import math
import re

import numpy as np
import pytest

from robot_3r_description.ik import ToolIK
from robot_3r_description.model import load_robot
from robot_3r_description.scene import Box, Scene, load_scene
from robot_3r_description.collision import ArmCollisionChecker
from robot_3r_description.cartesian import arm_cartesian_path, cartesian_path, line_distances

ROBOT = load_robot()
Q_START = np.array([0.0, 0.6, 0.9])          # shoulder_left/elbow_up, tool at (0.525, 0.1, 1.706)
P_START = ROBOT.tool_positions(Q_START[None])[0]
TARGET = P_START + np.array([0.0, 0.2, -0.2])  # 0.283 m down and sideways, free in the sparse scene


def free_checker():
    return ArmCollisionChecker(load_scene("sparse"), robot=ROBOT, clearance=0.0)


def test_a_free_line_is_followed_to_the_end_on_the_start_branch():
    result = arm_cartesian_path(Q_START, TARGET, checker=free_checker(), step=0.01)
    assert result.complete and result.stop == "" and result.reason == ""
    assert result.fraction == 1.0
    assert result.branch == "shoulder_left/elbow_up"
    steps = math.ceil(np.linalg.norm(TARGET - P_START) / 0.01)
    assert result.path.shape == (steps + 1, 3) and result.requested.shape == (steps + 1, 3)
    np.testing.assert_array_equal(result.path[0], Q_START)
    # every sample's FK lies on the line, at its requested place, and consecutive samples are 1 cm apart
    tool = ROBOT.tool_positions(result.path)
    assert np.max(np.linalg.norm(tool - result.requested, axis=1)) < 1e-9
    assert np.max(line_distances(tool, P_START, TARGET)) < 1e-9
    assert np.max(np.linalg.norm(np.diff(tool, axis=0), axis=1)) <= 0.01 + 1e-12
    np.testing.assert_allclose(tool[-1], TARGET, atol=1e-9)
    # one branch, continuous: every sample is its branch's IK solution and steps are small
    solver = ToolIK(ROBOT)
    for q, p in zip(result.path[1:], result.requested[1:]):
        np.testing.assert_allclose(solver.solve(p).solution(result.branch).q, q, atol=1e-9)
    assert np.max(np.abs(np.diff(result.path, axis=0))) < 0.1


def test_the_branch_is_the_start_configurations_own():
    solver = ToolIK(ROBOT)
    start_ik = solver.solve(P_START)
    other = next(s for s in start_ik.solutions if s.branch == "shoulder_left/elbow_down")
    result = arm_cartesian_path(other.q, TARGET)
    assert result.branch == "shoulder_left/elbow_down" and result.complete
    # the elbow stays on its side of the line joint2 -> tool all the way
    assert np.all(result.path[:, 2] < 0)


def test_a_line_through_an_obstacle_stops_before_it_with_the_collision_reason():
    post = Box(7, np.array([0.525, 0.22, 1.58]), np.array([0.05, 0.05, 0.05]))
    checker = ArmCollisionChecker(Scene("post on the line", (post,)), robot=ROBOT, clearance=0.0)
    result = arm_cartesian_path(Q_START, TARGET, checker=checker, step=0.01)
    assert result.stop == "collision" and not result.complete
    assert 0.0 < result.fraction < 1.0
    assert "collision" in result.reason and "obstacle 7" in result.reason and "inside" in result.reason
    # what is kept is valid, and the next sample is not
    assert checker.valid(result.path).all()
    n_kept = result.path.shape[0]
    nxt = ToolIK(ROBOT).solve(result.requested[n_kept]).solution(result.branch).q
    states = result.path[-1] + np.linspace(0, 1, 50)[:, None] * (nxt - result.path[-1])
    assert not checker.valid(states).all()
    assert result.fraction == pytest.approx((n_kept - 1) / (result.requested.shape[0] - 1))
    assert "fraction" in result.summary() and "stopped: collision" in result.summary()


def test_a_clearance_margin_counts_as_collision_too():
    result = arm_cartesian_path(Q_START, TARGET, checker=ArmCollisionChecker(
        Scene("near", (Box(1, np.array([0.525, 0.42, 1.5]), np.array([0.05, 0.05, 0.05])),)),
        robot=ROBOT, clearance=0.1))
    assert result.stop == "collision" and "clearance" in result.reason


def test_an_unreachable_target_stops_at_the_edge_of_the_workspace():
    result = arm_cartesian_path(Q_START, [2.0, 0.0, 1.0])
    assert result.stop == "unreachable" and 0 < result.fraction < 0.2
    assert "out of reach by" in result.reason
    # the last kept sample is still reachable, within the 0.7 m reach of joint2's axis
    assert np.max(np.linalg.norm(ROBOT.tool_positions(result.path) - result.requested[:len(result.path)],
                                 axis=1)) < 1e-9


def test_a_jump_larger_than_the_threshold_stops_the_walk():
    # From the fully stretched arm (a singularity) a 1 cm step down bends the elbow by 0.33 rad.
    result = arm_cartesian_path([0.0, 0.0, 0.0], [0.3, 0.1, 1.2], jump_threshold=0.2)
    assert result.stop == "discontinuity" and result.fraction == 0.0
    assert "joint3 would jump 0.33" in result.reason and "jump_threshold 0.2" in result.reason
    assert result.path.shape == (1, 3)
    # the default threshold (0.5 rad) lets the same line through; 0 disables the check
    assert arm_cartesian_path([0.0, 0.0, 0.0], [0.3, 0.1, 1.2]).complete
    assert arm_cartesian_path([0.0, 0.0, 0.0], [0.3, 0.1, 1.2], jump_threshold=0.0).complete


def test_a_branch_flip_inside_injected_ik_is_a_discontinuity():
    """An IK whose branch solution flips half a turn in the middle of the line (as a numerical solver
    hopping branches would): the walk stops at that sample, not after it."""
    solver = ToolIK(ROBOT)

    def flipping_ik(p):
        real = solver.solve(p)
        if p[1] < P_START[1] + 0.1:
            return real
        flipped = [type(s)(s.branch, s.q + np.array([0.0, 0.0, 1.0]), s.error) for s in real.solutions]
        return type(real)(real.target, tuple(flipped))

    result = cartesian_path(Q_START, TARGET, fk=ROBOT.tool_positions, ik=flipping_ik, step=0.01)
    assert result.stop == "discontinuity" and "joint3 would jump 1.0" in result.reason
    assert np.all(ROBOT.tool_positions(result.path)[:, 1] < P_START[1] + 0.1)
    assert 0.4 < result.fraction < 0.6


def test_a_joint_limit_on_the_way_stops_the_walk():
    # joint1 near its +3.14 limit, the line turns it further: the branch would need > 3.14 rad
    q = np.array([3.0, 0.6, 0.9])
    p = ROBOT.tool_positions(q[None])[0]
    rotated = np.array([math.cos(0.4) * p[0] - math.sin(0.4) * p[1], math.sin(0.4) * p[0] + math.cos(0.4) * p[1], p[2]])
    result = arm_cartesian_path(q, rotated, step=0.01)
    assert result.stop == "joint limit" and "joint1" in result.reason and "3.14" in result.reason
    assert np.all(result.path[:, 0] <= ROBOT.upper[0])


def test_the_start_must_be_valid_and_a_zero_line_is_complete():
    inside = ArmCollisionChecker(Scene("on the tool", (Box(1, P_START, np.array([0.1, 0.1, 0.1])),)),
                                 robot=ROBOT, clearance=0.0)
    result = arm_cartesian_path(Q_START, TARGET, checker=inside)
    assert result.stop == "invalid start" and result.fraction == 0.0 and "inside obstacle 1" in result.reason
    same = arm_cartesian_path(Q_START, P_START)
    assert same.complete and same.fraction == 1.0 and same.path.shape == (1, 3)


@pytest.mark.parametrize("target", [[float("nan"), 0, 1], [0, float("inf"), 1], [1, 2], "abc", None])
def test_bad_targets_are_one_line_errors(target):
    with pytest.raises(ValueError, match="three finite numbers") as info:
        arm_cartesian_path(Q_START, target)
    assert "\n" not in str(info.value)


@pytest.mark.parametrize("option, value", [("step", 0.0), ("step", -0.01), ("step", float("nan")),
                                           ("jump_threshold", -1.0), ("resolution", 0.0)])
def test_bad_options_are_one_line_errors(option, value):
    with pytest.raises(ValueError, match=option):
        arm_cartesian_path(Q_START, TARGET, **{option: value})


# -- scripts/demo --cartesian -------------------------------------------------------------------
def demo(repo_root, *args, timeout=60):
    from rosutil import run

    return run(["bash", str(repo_root / "scripts" / "demo"), *args], timeout=timeout, cwd=str(repo_root))


@pytest.mark.parametrize("args, message", [
    (["--cartesian", "nan", "0", "1"], "--cartesian must be three finite numbers (m), got [nan, 0.0, 1.0]"),
    (["--cartesian", "0.4", "0.3"], "--cartesian: expected 3 arguments"),
    (["--cartesian", "0.4", "0.3", "1.5", "--goal", "0", "0", "0"], "--cartesian and --goal exclude each other"),
    (["--timing", "fast"], "--timing: invalid choice: 'fast'"),
])
def test_demo_bad_cartesian_arguments_are_one_line_and_exit_2(repo_root, tmp_path, args, message):
    result = demo(repo_root, *args, "--out", str(tmp_path))
    assert result.returncode == 2
    errors = [line for line in result.stderr.splitlines() if "error:" in line]
    assert len(errors) == 1 and message in errors[0], result.stderr
    assert not (tmp_path / "demo.mcap").exists()


@pytest.mark.ros
@pytest.mark.slow
def test_demo_cartesian_prints_branch_fraction_and_timing(repo_root, tmp_path):
    result = demo(repo_root, "--cartesian", "0.4", "0.3", "1.5", "--no-animation", "--out", str(tmp_path), timeout=300)
    assert result.returncode == 0, result.stdout + result.stderr
    out = result.stdout
    assert "Cartesian target: [0.4, 0.3, 1.5] m (frame world), no planner" in out
    assert "Cartesian line:   fraction 1.000 of 72 steps of 0.01 m" in out
    assert "IK branch:        shoulder_left/elbow_up (the start configuration's)" in out
    assert "timing:           time_parameterization:=toppra" in out
    assert "execution:        Goal successfully reached!" in out
    error = float(re.search(r"final tool error: ([0-9.e+-]+) m", out).group(1))
    assert error < 1e-6
    assert "planner:" not in out
