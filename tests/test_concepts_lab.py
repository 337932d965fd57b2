"""The lab manual's §2 and §4.1 concept scripts, run exactly as the manual prints them (headless).

Each command runs the script's file with the manual's arguments, the working directory set to a fresh
temporary folder and the Agg backend, so the figures the scripts save land there. The script's code
runs in the test process (``inprocess.py``: same argv, output and exit status, without a new
interpreter's 0.9 s of imports); ``test_help_explains_with_an_example`` starts each one in a real interpreter.
"""

import importlib
import math
import os
import re
import shlex
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import inprocess

CONCEPTS = Path(__file__).resolve().parent.parent / "concepts"
PNG_MAGIC = b"\x89PNG\r\n\x1a\n"


def run_script(command, cwd, timeout=120):
    """Run a manual command line ("python3 coll_det.py ...") headless in cwd: the script's code in
    this process (``inprocess.run_script``, the same argv, exit status and output); ``timeout`` is
    kept for the callers and not enforced in-process."""
    argv = shlex.split(command)
    assert argv[0] == "python3"
    return inprocess.run_script(CONCEPTS / argv[1], argv[2:], cwd)


def assert_png(path):
    assert path.is_file(), f"{path.name} was not written"
    data = path.read_bytes()
    assert data.startswith(PNG_MAGIC) and len(data) > 5000


def lines(result):
    return result.stdout.splitlines()


@pytest.fixture(scope="module")
def lab2r():
    sys.path.insert(0, str(CONCEPTS))
    try:
        yield importlib.import_module("lab2r")
    finally:
        sys.path.remove(str(CONCEPTS))


# ---------------------------------------------------------------- §2.1.2 collision detection

def test_coll_det_rectangle_as_in_the_manual(tmp_path):
    result = run_script('python3 coll_det.py --link_lengths 1.0 1.0 --config np.pi/6 np.pi/4 '
                        '--obstacle_type "rect" --rect_params 0.05 1.25 0.75 0.9 --verbose true', tmp_path)
    assert result.returncode == 0, result.stderr
    assert lines(result)[0] == "No collision with rectangular obstacle at q=[0.5236 0.7854]"
    assert f"Saved figure: {tmp_path / 'wksp_rect_nocoll.png'}" in result.stdout
    assert_png(tmp_path / "wksp_rect_nocoll.png")


def test_coll_det_circle_distances_as_in_the_manual(tmp_path):
    free = run_script('python3 coll_det.py --link_lengths 1.0 1.0 --config np.pi/6 np.pi/4 '
                      '--obstacle_type "circle" --circ_params 0.425 1.625 0.5303 --verbose true', tmp_path)
    assert free.returncode == 0, free.stderr
    assert lines(free)[:2] == ["No collision with circular obstacle at q=[0.5236 0.7854]",
                               "Min. dist to obstacle: 0.7172 m"]
    hit = run_script('python3 coll_det.py --link_lengths 1.0 1.0 --config np.pi/6 2*np.pi/5 '
                     '--obstacle_type "circle" --circ_params 0.425 1.625 0.5303 --verbose true', tmp_path)
    assert hit.returncode == 0, hit.stderr
    assert lines(hit)[:2] == ["Collision with circular obstacle at q=[0.5236 1.2566]!",
                              "Min. dist to obstacle: 0.2755 m"]
    assert_png(tmp_path / "wksp_circle_nocoll.png")
    assert_png(tmp_path / "wksp_circle_coll.png")


def test_coll_det_question_2(tmp_path):
    # (ii) with the manual's quoting, against the default circle (r = 0.375) and the example one.
    default = run_script('python3 coll_det.py --config 5*np.pi/12 " -np.pi/4" --obstacle_type circle '
                         '--show_fig false', tmp_path)
    assert lines(default)[:2] == ["No collision with circular obstacle at q=[1.3090 -0.7854]",
                                  "Min. dist to obstacle: 0.4877 m"]
    example = run_script('python3 coll_det.py --config 5*np.pi/12 -np.pi/4 --obstacle_type circle '
                         '--circ_params 0.425 1.625 0.5303 --show_fig false', tmp_path)
    assert lines(example)[:2] == ["Collision with circular obstacle at q=[1.3090 -0.7854]!",
                                  "Min. dist to obstacle: 0.4877 m"]
    assert list(tmp_path.iterdir()) == []  # --show_fig false and no --save_fig: nothing written


def test_coll_det_out_of_bounds_exits_non_zero(tmp_path):
    result = run_script('python3 coll_det.py --link_lengths 1.0 1.0 --config np.pi/6 np.pi/2 '
                        '--obstacle_type "circle" --circ_params 0.425 1.625 0.5303 --verbose true', tmp_path)
    assert result.returncode == 1
    assert result.stdout.strip() == "Joint angles out of bounds: [-1.57, 1.57]!"


def test_coll_det_remediate_ranges_are_free(tmp_path, lab2r):
    result = run_script("python3 coll_det.py --config np.pi/6 np.pi/4 --obstacle_type circle --remediate "
                        "--show_fig false", tmp_path)
    match = re.search(r"\[(-?[\d.]+), (-?[\d.]+)\] for theta1 and \[(-?[\d.]+), (-?[\d.]+)\] for theta2",
                      result.stdout)
    assert match, result.stdout
    low1, high1, low2, high2 = map(float, match.groups())
    assert low1 <= math.pi / 6 <= high1 and low2 <= math.pi / 4 <= high2
    circle = lab2r.Circle(*lab2r.CIRC_OBS)
    q1 = np.column_stack([np.linspace(low1, high1, 50), np.full(50, math.pi / 4)])
    q2 = np.column_stack([np.full(50, math.pi / 6), np.linspace(low2, high2, 50)])
    assert not lab2r.in_collision(circle, np.vstack([q1, q2])).any()


# ---------------------------------------------------------------- §2.1.3 C-obstacles

def test_config_space_saves_the_cspace_figure(tmp_path):
    result = run_script('python3 config_space.py --link_lengths 1.0 1.0 --thetas np.pi/6 np.pi/4 '
                        '--joint_limits " -np.pi/2" np.pi/2 --rect_params 0.05 1.25 0.75 0.9', tmp_path)
    assert result.returncode == 0, result.stderr
    assert "q = [0.5236, 0.7854] is in Q_free" in result.stdout
    count = int(re.search(r": (\d+) of 100x100 configurations collide", result.stdout).group(1))
    assert 1000 < count < 3000
    assert_png(tmp_path / "cspace_obs_rect.png")
    assert result.stdout.count("Saved figure") == 1


def test_config_space_question_3(tmp_path):
    bigger = run_script('python3 config_space.py --thetas "-np.pi/3" np.pi/4 --rect_params 0.05 1.25 1.125 1.35 '
                        '--show_fig false --M 60', tmp_path)
    assert bigger.returncode == 0, bigger.stderr
    assert "q = [-1.0472, 0.7854] is in Q_free" in bigger.stdout
    short = run_script("python3 config_space.py --link_lengths 0.5 0.45 --rect_params 0.05 1.25 0.75 0.9 "
                       "--obstacle_type circle --save_fig false --show_fig false", tmp_path)
    assert "Q_obs is empty" in short.stdout
    assert_png(tmp_path / "cspace_obs_rect.png")
    assert not (tmp_path / "cspace_obs_circle.png").exists()


# ---------------------------------------------------------------- §2.2 A*

def test_astar_route_of_the_manual_query(tmp_path):
    result = run_script("python3 astar_search.py --start_idxs 33 33 --goal_idxs 89 10", tmp_path)
    assert result.returncode == 0, result.stderr
    out = lines(result)
    assert out[0] == "The route found covers 98 grid cells."
    cells = [line for line in out if line.startswith("  Cell: ")]
    assert len(cells) == 98
    assert cells[0] == "  Cell: (i, j) = (33, 33) -> (theta1, theta2) = (-0.52, -0.52) rad"
    assert cells[-1] == "  Cell: (i, j) = (89, 10) -> (theta1, theta2) = (1.25, -1.25) rad"
    assert "Minimum cost from start to goal: 97" in out
    for stem in ("astar_path_rect", "cspace_with_route_rect", "grid_with_route_rect"):
        assert_png(tmp_path / f"{stem}.png")


def test_astar_exact_intersection_gives_93(tmp_path):
    result = run_script("python3 astar_search.py --start_idxs 33 33 --goal_idxs 89 10 --margin 0 "
                        "--verbose false --show_fig false", tmp_path)
    assert lines(result)[:2] == ["The route found covers 94 grid cells.", "Minimum cost from start to goal: 93"]


def test_astar_colliding_goal_and_unchecked_search(tmp_path):
    blocked = run_script("python3 astar_search.py --start_idxs 33 33 --goal_idxs 48 68", tmp_path)
    assert blocked.returncode == 1
    assert lines(blocked)[0] == "Goal cell (48, 68) is in collision! No path found!"
    unchecked = run_script("python3 astar_search.py --start_idxs 33 33 --goal_idxs 48 68 --check_collision False",
                           tmp_path)
    assert unchecked.returncode == 0
    out = lines(unchecked)
    assert out[0] == "The route found covers 51 grid cells."
    assert "Minimum cost from start to goal: 50" in out
    assert any(line.startswith("Warning: collision checking is off") for line in out)


def test_astar_question_4_reports_disconnected_free_space(tmp_path):
    result = run_script("python3 astar_search.py --start_idxs 10 89 --goal_idxs 99 10 "
                        "--rect_params 0.25 0.0 1.75 0.75 --show_fig false", tmp_path)
    assert result.returncode == 1
    out = lines(result)
    assert out[0] == "No path found!"
    assert "different connected regions" in out[1] and "joint limits" in out[1]


# ---------------------------------------------------------------- §2.3–2.4 trees

TREE = 'python3 cspace_tree.py --qstart " -np.pi/6" " -np.pi/6" --qgoal 2*np.pi/5 " -2*np.pi/5" --max_iter 150'


def _metadata(result):
    text = result.stdout
    assert re.search(r"^---\s+Tree Metadata\s+---$", text, re.M), text
    nodes = int(re.search(r"^Total nodes in tree: (\d+)$", text, re.M).group(1))
    depth = int(re.search(r"^Maximum tree depth: (\d+)$", text, re.M).group(1))
    return nodes, depth


def test_cspace_tree_builds_the_whole_tree(tmp_path):
    plain = run_script(TREE, tmp_path)  # exactly as printed in the manual
    assert plain.returncode == 0, plain.stderr
    result = run_script(TREE + " --show_costs", tmp_path)
    assert result.returncode == 0, result.stderr
    nodes, depth = _metadata(result)
    assert _metadata(plain) == (nodes, depth)
    assert 20 < nodes <= 151 and 1 <= depth < nodes
    total = float(re.search(r"^Total tree cost: ([\d.]+)$", result.stdout, re.M).group(1))
    average = float(re.search(r"^Average node cost: ([\d.]+)$", result.stdout, re.M).group(1))
    assert average * nodes == pytest.approx(total, abs=0.001 * nodes)
    assert "Path found" not in result.stdout
    assert_png(tmp_path / "cspace_tree.png")
    again = run_script(TREE + " --show_costs --show_fig false", tmp_path)
    assert again.stdout.splitlines()[:5] == result.stdout.splitlines()[:5]  # same seed, same tree


def test_cspace_tree_generates_a_path(tmp_path, lab2r):
    full = run_script(TREE + " --show_fig false", tmp_path)
    plain = run_script(TREE + " --generate_path", tmp_path)
    result = run_script(TREE + " --generate_path --show_costs", tmp_path)
    assert result.returncode == 0, result.stderr
    nodes, depth = _metadata(result)
    assert _metadata(plain) == (nodes, depth) and "Path found: Yes" in plain.stdout
    assert nodes < _metadata(full)[0]  # Question 5(a): stopping at the first path explores less
    assert "Path found: Yes" in result.stdout
    count = int(re.search(r"^Path length: (\d+) waypoints$", result.stdout, re.M).group(1))
    cost = float(re.search(r"^Path cost: ([\d.]+)$", result.stdout, re.M).group(1))
    assert "-" * 23 in lines(result)
    waypoints = np.array([[float(a), float(b)] for a, b in
                          re.findall(r"^Waypoint \d+: \[(-?[\d.]+), (-?[\d.]+)\]$", result.stdout, re.M)])
    assert len(waypoints) == count
    assert waypoints[0] == pytest.approx([-0.524, -0.524]) and waypoints[-1] == pytest.approx([1.257, -1.257])
    assert np.sum(np.linalg.norm(np.diff(waypoints, axis=0), axis=1)) == pytest.approx(cost, abs=0.01)
    assert np.all(np.linalg.norm(np.diff(waypoints, axis=0), axis=1) <= 0.3 + 0.002)  # steer range
    obstacle = lab2r.Rect(*lab2r.RECT_OBS)
    dense = np.vstack([np.linspace(a, b, 20) for a, b in zip(waypoints[:-1], waypoints[1:])])
    assert not lab2r.in_collision(obstacle, dense, margin=0.04).any()
    assert_png(tmp_path / "cspace_tree_path.png")


def test_cspace_tree_more_iterations_find_a_path(tmp_path):
    outcomes = []
    for iterations in (10, 30, 150):
        result = run_script('python3 cspace_tree.py --qstart " -5*np.pi/12" " -np.pi/6" --qgoal 2*np.pi/5 '
                            f'" -2*np.pi/5" --generate_path --max_iter {iterations} --show_fig false', tmp_path)
        assert result.returncode == 0, result.stderr
        outcomes.append("Path found: Yes" in result.stdout)
    assert outcomes == [False, True, True]


def test_cspace_tree_colliding_start_as_printed(tmp_path):
    # The manual prints this command with a PDF line break: "\ --max_iter" arrives as " --max_iter".
    result = run_script('python3 cspace_tree.py --qstart np.pi/4 np.pi/4 --qgoal " -np.pi/6" " -np.pi/6" '
                        '\\ --max_iter 150', tmp_path)
    assert result.returncode == 1, result.stderr
    assert result.stdout.strip() == "Start configuration is in collision!"


# ---------------------------------------------------------------- §2.1.1, §2.3 snippets and §4.1

def test_random_sampling_prints_five_configurations_inside_the_limits(tmp_path):
    result = run_script("python3 random_sampling.py", tmp_path)
    assert result.returncode == 0, result.stderr
    samples = re.findall(r"^Sampled config: \[(-?[\d.]+) (-?[\d.]+)\]$", result.stdout, re.M)
    assert len(samples) == 5
    assert all(-math.pi / 2 < float(v) < math.pi / 2 for pair in samples for v in pair)
    assert run_script("python3 random_sampling.py --seed 42", tmp_path).stdout == result.stdout
    assert run_script("python3 random_sampling.py --seed 43", tmp_path).stdout != result.stdout


def test_sampling_guard_rejects_the_boundary(lab2r):
    random_sampling = importlib.import_module("random_sampling")
    low = 1.0
    high = np.nextafter(np.nextafter(low, 2.0), 2.0)  # two ulps: only one float lies strictly between
    messages = []
    rng = np.random.default_rng(0)
    samples = [random_sampling.sample_config(rng, 1, (low, high), report=messages.append)[0] for _ in range(200)]
    assert set(samples) == {np.nextafter(low, 2.0)}
    assert messages and all("out of bounds" in message for message in messages)
    with pytest.raises(random_sampling.SamplingError):
        random_sampling.sample_config(rng, 1, (low, np.nextafter(low, 2.0)), max_attempts=50, report=lambda m: None)


def test_tree_cost_is_the_distance_between_the_samples(tmp_path):
    plain = run_script("python3 tree_cost.py", tmp_path)
    assert plain.returncode == 0 and "not a distance" in plain.stdout
    result = run_script("python3 tree_cost.py --num_pairs 4 --seed 3", tmp_path)
    assert result.returncode == 0, result.stderr
    pairs = re.findall(r"q_1 = \[(.*?)\], q_2 = \[(.*?)\]\n  Cost \|\|q_1 - q_2\|\|: ([\d.]+)\n"
                       r"  np.linalg.norm\(\[q_1, q_2\]\): ([\d.]+)", result.stdout)
    assert len(pairs) == 4
    for q_1, q_2, cost, stacked in pairs:
        a, b = np.array(q_1.split(), float), np.array(q_2.split(), float)
        assert float(cost) == pytest.approx(np.linalg.norm(a - b), abs=2e-4)
        assert float(stacked) == pytest.approx(math.sqrt(a @ a + b @ b), abs=2e-4)
    assert "the cost is 0.0000" in result.stdout


def test_cubic_trajectory_peaks_at_half_time(tmp_path):
    result = run_script("python3 cubic_trajectory.py --numpoints 50 --tf 6.0", tmp_path)
    assert result.returncode == 0, result.stderr
    assert "Joint 1: peak velocity 0.25 rad/s at t = 3 s" in result.stdout
    assert_png(tmp_path / "cubic_trajectory.png")
    question_8 = run_script("python3 cubic_trajectory.py --tf 8 --show_fig false", tmp_path)
    assert lines(question_8)[1:] == ["Joint 1: peak velocity 0.1875 rad/s at t = 4 s",
                                     "Joint 2: peak velocity 0.09375 rad/s at t = 4 s",
                                     "Joint 3: peak velocity -0.09375 rad/s at t = 4 s"]


# ---------------------------------------------------------------- help and bad input

SCRIPTS = ["random_sampling.py", "coll_det.py", "config_space.py", "astar_search.py", "cspace_tree.py",
           "tree_cost.py", "cubic_trajectory.py"]


@pytest.mark.parametrize("script", SCRIPTS)
def test_help_explains_with_an_example(tmp_path, script):
    # a real interpreter (every other command runs in-process): the script's imports and parser
    env = {k: v for k, v in os.environ.items() if k not in ("DISPLAY", "WAYLAND_DISPLAY")}
    result = subprocess.run([sys.executable, str(CONCEPTS / script), "--help"], cwd=tmp_path, env=env,
                            capture_output=True, text=True, timeout=120, stdin=subprocess.DEVNULL)
    assert result.returncode == 0
    assert "example" in result.stdout and f"python3 {script}" in result.stdout


@pytest.mark.parametrize("script", SCRIPTS)
def test_outside_the_venv_is_one_line_not_a_traceback(tmp_path, script):
    # python -S hides site-packages: numpy and the robot_3r packages are then missing, as with a bare
    # system python3 when the venv is not active
    result = subprocess.run([sys.executable, "-S", str(CONCEPTS / script), "--help"], cwd=tmp_path,
                            capture_output=True, text=True, timeout=60, stdin=subprocess.DEVNULL)
    assert result.returncode == 1 and result.stdout == ""
    error = result.stderr.strip()
    assert "\n" not in error and "Traceback" not in error
    assert error.startswith(f"{script}: error: numpy") and "virtual environment" in error


def test_astar_help_explains_the_difference_from_the_manual(tmp_path):
    text = " ".join(run_script("python3 astar_search.py --help", tmp_path).stdout.split())
    assert "cost 99" in text and "Liang-Barsky" in text and "cost 97" in text and "cost 93" in text


@pytest.mark.parametrize("command", [
    "coll_det.py --config abc 1",
    "coll_det.py --config 1",
    "coll_det.py --config \"__import__('os').system('touch pwned')\" 1",
    "coll_det.py --config np.sin(1) 0",
    "coll_det.py --link_lengths 1 0",
    "coll_det.py --rect_params 0 0 1",
    "coll_det.py --circ_params 0 0 -1",
    "coll_det.py --obstacle_type square",
    "coll_det.py --verbose maybe",
    "coll_det.py --joint_limits 1 -1",
    "coll_det.py --M -4",
    "config_space.py --thetas \"__import__('os')\" 0",
    "config_space.py --M -5",
    "config_space.py --M 0",
    "config_space.py --M 100000000",
    "astar_search.py --M 5000",
    "cspace_tree.py --M 100000",
    "random_sampling.py --num_samples 10000000000",
    "random_sampling.py --seed -1",
    "cspace_tree.py --seed -1",
    "tree_cost.py --seed -1",
    "config_space.py --rect_params 0 0 -1 1",
    "astar_search.py --start_idxs 1",
    "astar_search.py --start_idxs 100 0",
    "astar_search.py --goal_idxs -1 5",
    "astar_search.py --M -1",
    "astar_search.py --check_collision nope",
    "astar_search.py --connectivity 6",
    "cspace_tree.py --qstart \"__import__('os')\" 0",
    "cspace_tree.py --qgoal 1",
    "cspace_tree.py --max_iter -3",
    "cspace_tree.py --M -2",
    "cspace_tree.py --goal_sample_rate 2",
    "cspace_tree.py --expand_dist 0",
    "cspace_tree.py --obstacle_type circle --obstacle_params 1 2",
    "random_sampling.py --num_samples 0",
    "random_sampling.py --joint_limits pi -pi",
    "random_sampling.py --joint_limits 1 1",
    "tree_cost.py --n 0",
    "cubic_trajectory.py --numpoints 1",
    "cubic_trajectory.py --tf 0",
    "cubic_trajectory.py --q0 1 2",
    "cubic_trajectory.py --tf nan",
])
def test_malformed_flags_give_one_line_and_exit_2(tmp_path, command):
    result = run_script(f"python3 {command}", tmp_path)
    assert result.returncode == 2, (result.stdout, result.stderr)
    assert result.stdout == ""
    error = result.stderr.strip()
    assert "\n" not in error and ": error: " in error and "Traceback" not in error
    assert not (tmp_path / "pwned").exists()
    assert list(tmp_path.iterdir()) == []


# ---------------------------------------------------------------- geometry of lab2r

def test_segment_rectangle_distance_matches_dense_sampling(lab2r):
    rng = np.random.default_rng(1)
    rect = lab2r.Rect(0.2, -0.3, 0.7, 0.4)
    a = rng.uniform(-1.5, 1.5, (400, 2))
    b = rng.uniform(-1.5, 1.5, (400, 2))
    exact = rect.segment_distance(a, b)
    t = np.linspace(0, 1, 4001)[None, :, None]
    points = a[:, None, :] + t * (b - a)[:, None, :]
    low, high = np.array([0.2, -0.3]), np.array([0.9, 0.1])
    gap = np.maximum(np.maximum(low - points, points - high), 0)
    sampled = np.linalg.norm(gap, axis=2).min(axis=1)
    assert np.all(exact <= sampled + 1e-12)  # the exact distance is a lower bound of the samples
    assert np.allclose(exact, sampled, atol=2e-3)  # and they converge to it
    assert np.array_equal(exact == 0, rect.segments_intersect(a, b))
    # Axis-parallel and degenerate segments.
    a = np.array([[0.0, 0.0], [0.5, -1.0], [0.5, 0.5], [1.0, -0.1]])
    b = np.array([[1.0, 0.0], [0.5, 1.0], [0.5, 0.5], [2.0, -0.1]])
    assert rect.segment_distance(a, b) == pytest.approx([0.0, 0.0, 0.4, 0.1])


def test_circle_distance_and_manual_geometry(lab2r):
    circle = lab2r.Circle(0.425, 1.625, 0.5303)
    centre = lab2r.link_distances(circle, [[math.pi / 6, math.pi / 4], [math.pi / 6, 2 * math.pi / 5]], centre=True)
    assert centre.min(axis=1) == pytest.approx([0.7172, 0.2755], abs=5e-5)
    points = lab2r.forward_kinematics([math.pi / 2, 0.0])[0]
    assert points == pytest.approx(np.array([[0, 0], [0, 1], [0, 2]]), abs=1e-12)
    theta, occupied = lab2r.cspace_grid(lab2r.Rect(*lab2r.RECT_OBS_ASTAR))
    assert theta[33] == pytest.approx(-math.pi / 6) and occupied[48, 68] and not occupied[33, 33]
