"""scripts/demo: the README's first command."""
import re

import numpy as np
import pytest
from PIL import Image

from robot_3r_description.collision import ArmCollisionChecker
from robot_3r_description.model import load_robot
from robot_3r_description.scene import Scene
from robot_3r_sim.tools import render
from rosutil import run


def demo(repo_root, *args, timeout=60):
    return run(["bash", str(repo_root / "scripts" / "demo"), *args], timeout=timeout, cwd=str(repo_root))


@pytest.mark.parametrize("args, message", [
    (["--goal", "a", "b", "c"], "--goal: invalid angle expression 'a'"),
    (["--goal", "__import__('os')", "0", "0"], "--goal: invalid angle expression"),
    (["--goal", "1", "2"], "--goal: expected 3 arguments"),
    (["--goal", "4", "0", "0"], "goal [4.0, 0.0, 0.0] is outside the joint limits"),
    (["--goal", "1.5093", "0.6072", "1.4052", "--dense"],
     "goal [1.5093, 0.6072, 1.4052] is not valid in the dense scene: link3 is 0.022 m inside obstacle 4"),
    (["--seed", "-1"], "--seed must be >= 0"),
])
def test_bad_input_is_one_line_and_exit_2(repo_root, tmp_path, args, message):
    result = demo(repo_root, *args, "--out", str(tmp_path))
    assert result.returncode == 2, result.stdout + result.stderr
    error_lines = [line for line in result.stderr.splitlines() if "error:" in line]
    assert len(error_lines) == 1 and message in error_lines[0], result.stderr
    assert "Traceback" not in result.stderr
    assert not (tmp_path / "demo.mcap").exists()


def test_negative_angle_expressions_need_no_quoting(repo_root, tmp_path):
    # -pi/2 would be an unknown option to argparse; the demo shields it. Out of the dense ring's
    # free space, so it stops at the goal check without starting any node.
    result = demo(repo_root, "--goal", "-pi/2", "-pi", "0", "--dense", "--out", str(tmp_path))
    assert result.returncode == 2
    assert "goal [-1.5708, -3.1416, 0.0]" in result.stderr


@pytest.mark.slow
def test_demo_plans_executes_records_and_draws(repo_root, tmp_path):
    result = demo(repo_root, "--out", str(tmp_path), "--seed", "42", "--max-frames", "20", timeout=300)
    assert result.returncode == 0, result.stdout + result.stderr
    out = result.stdout
    assert "planner:          informed_rrts_planner (Informed RRT*, seed 42)" in out
    cost = float(re.search(r"path cost: +([0-9.]+) rad", out).group(1))
    waypoints = int(re.search(r"waypoints: +(\d+)", out).group(1))
    assert re.search(r"planning time: +[0-9.]+ s \(10 attempts\)", out)
    assert "execution:        Goal successfully reached!" in out
    assert re.search(r"final joint error: 0\.00e\+00 rad|final joint error: [0-9.]+e-(0[7-9]|[1-9][0-9]) rad", out)
    assert re.search(r"wall time: +[0-9.]+ s", out)
    for name in ("demo.mcap", "demo.png", "demo.gif"):
        assert (tmp_path / name).stat().st_size > 1000
    assert (tmp_path / "demo.mp4").exists() == render.ffmpeg_available()
    recording = render.load_recording(tmp_path / "demo.mcap")
    assert recording.planned_path.shape == (waypoints, 3)
    segment_lengths = np.linalg.norm(np.diff(recording.planned_path, axis=0), axis=1)
    assert segment_lengths.sum() == pytest.approx(cost, abs=1e-3)
    np.testing.assert_allclose(recording.end, [1.5093, 0.6072, 1.4052], atol=1e-6)  # arm_ready
    assert len(recording.obstacles) == 2
    # Executed through every waypoint and clear of the posts (the sparse scene's plan-to-execution
    # run; test_end_to_end runs the dense one): rest-to-rest segments stop at each waypoint, and
    # every recorded state keeps the planners' 0.1 m clearance.
    q = recording.joint_positions
    assert q.shape[0] > 100
    np.testing.assert_allclose(q[-1], recording.planned_path[-1], atol=1e-6, rtol=0)
    robot = load_robot()
    executed, targets = robot.tool_positions(q), robot.tool_positions(recording.planned_path)
    misses = np.linalg.norm(executed[None, :, :] - targets[:, None, :], axis=2).min(axis=1)
    assert misses.max() <= 0.002, f"waypoint {int(misses.argmax())} missed by {misses.max():.4f} m"
    checker = ArmCollisionChecker(Scene("recorded", recording.obstacles), robot, clearance=0.1)
    valid = checker.valid(q)
    assert valid.all(), checker.why_invalid(q[int(np.argmin(valid))])
    assert Image.open(tmp_path / "demo.gif").n_frames == 20
    # the timings come with the machine they were measured on
    assert re.search(r"machine: +\d+ CPUs, 1-min load average [0-9.]+ before the run, [0-9.]+ after", out)
    # the picture: a real title, the goal star on top of the arm, the planned line over the executed band
    png = Image.open(tmp_path / "demo.png")
    assert png.info["Title"] == ("robot_3r demo: Informed RRT* to [1.51, 0.61, 1.41] (sparse scene)\n"
                                 f"path cost {cost:.3f} rad, {waypoints} waypoints, seed 42")
    pixels = np.asarray(png.convert("RGB")).astype(int)

    def share(rgb, tolerance):
        return float(np.mean(np.all(np.abs(pixels - np.array(rgb)) <= tolerance, axis=2)))
    assert share((255, 193, 7), 20) > 1e-4         # render.GOAL_COLOR
    assert share((0x4A, 0x14, 0x8C), 15) > 2e-4    # render.PLANNED_COLOR


@pytest.mark.slow
def test_dense_goal_nobody_tuned_for_runs_with_the_auto_preset(repo_root, tmp_path):
    """--dense --goal: a goal the lab's parameters were not made for (G2 of the benchmark, straight
    line blocked) is planned with planning_preset:=auto and reached (issue 12, item 6)."""
    result = demo(repo_root, "--dense", "--goal", "2.0", "-0.75", "-1.0", "--seed", "3",
                  "--out", str(tmp_path), "--no-animation", timeout=300)
    assert result.returncode == 0, result.stdout + result.stderr
    out = result.stdout
    assert "planner:          informed_rrts_planner (Informed RRT*, planning_preset auto, seed 3)" in out
    assert "execution:        Goal successfully reached!" in out
    recording = render.load_recording(tmp_path / "demo.mcap")
    np.testing.assert_allclose(recording.end, [2.0, -0.75, -1.0], atol=1e-6)
    assert len(recording.obstacles) == 10
