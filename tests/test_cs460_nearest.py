"""CS460 nearest_neighbors.py: linear search against a brute-force sort, wrap-around, the CLI."""
import itertools
import math
import pathlib
import sys

import numpy as np
import pytest

from rosutil import run

CONCEPTS = pathlib.Path(__file__).resolve().parent.parent / "concepts"
if str(CONCEPTS) not in sys.path:
    sys.path.insert(0, str(CONCEPTS))

import nearest_neighbors  # noqa: E402
from robot_3r_planners import planar  # noqa: E402

SCRIPT = str(CONCEPTS / "nearest_neighbors.py")


def brute_force_distance(robot_name, a, b):
    """The metric written out from scratch: the smallest difference over all 2 pi shifts of the angles."""
    if robot_name == "arm":
        return min(math.hypot(a[0] - b[0] + 2 * math.pi * i, a[1] - b[1] + 2 * math.pi * j)
                   for i, j in itertools.product((-1, 0, 1), repeat=2))
    turn = min(abs(a[2] - b[2] + 2 * math.pi * i) for i in (-1, 0, 1))
    return math.sqrt((a[0] - b[0]) ** 2 + (a[1] - b[1]) ** 2 + (0.5 * turn) ** 2)


@pytest.mark.parametrize("robot_name", ["freeBody", "arm"])
def test_linear_search_equals_brute_force_sort(robot_name):
    rng = np.random.default_rng(11)
    robot = planar.make_robot(robot_name)
    for _ in range(20):
        configs = robot.sample(rng, 200)
        target = robot.sample(rng)
        indices, distances = nearest_neighbors.nearest_neighbors(robot, target, configs, 7)
        expected = sorted(range(len(configs)), key=lambda i: brute_force_distance(robot_name, target, configs[i]))[:7]
        assert list(indices) == expected
        assert distances == pytest.approx([brute_force_distance(robot_name, target, configs[i]) for i in expected])


def test_angles_near_plus_and_minus_pi_are_close():
    arm = planar.Arm()
    configs = np.array([[0.0, 0.5], [-3.1, 0.5], [2.0, 0.5]])
    indices, distances = nearest_neighbors.nearest_neighbors(arm, [3.1, 0.5], configs, 1)
    assert indices.tolist() == [1] and distances[0] == pytest.approx(2 * math.pi - 6.2)
    body = planar.FreeBody()
    configs = np.array([[5.0, 5.0, 0.0], [5.0, 5.0, -3.1]])
    indices, _ = nearest_neighbors.nearest_neighbors(body, [5.0, 5.0, 3.1], configs, 1)
    assert indices.tolist() == [1]


def test_cli_default_reproduces_the_report_figure_6(tmp_path):
    result = run([sys.executable, SCRIPT], cwd=str(tmp_path))
    assert result.returncode == 0, result.stderr
    assert "Nearest configurations: [(0.75, 0.62), (1.01, 1.62), (0.57, 1.94)]" in result.stdout
    assert (tmp_path / "nearest_arm.png").stat().st_size > 1000


def test_cli_free_body_report_query_and_wrap_query(tmp_path):
    result = run([sys.executable, SCRIPT, "-robot", "freeBody", "-target", "0.5", "0.5", "0.79", "-k", "3"], cwd=str(tmp_path))
    assert result.returncode == 0, result.stderr
    assert "Nearest configurations: [(1.23, 0.89, 2.76), (0.98, 1.88, 2.01), (1.87, 2.34, 0.78)]" in result.stdout
    result = run([sys.executable, SCRIPT, "--robot", "arm", "--target", "3.13", "0.5", "--k", "2", "--out", "w.png"], cwd=str(tmp_path))
    assert "Nearest configurations: [(3.1, 0.5), (-3.1, 0.5)]" in result.stdout
    assert (tmp_path / "w.png").is_file()


@pytest.mark.parametrize("content, args, fragment", [
    ("1 2\n3 x\n", ["--robot", "arm", "--target", "0", "0"], "line 2: not a number"),
    ("1 2 3\n", ["--robot", "arm", "--target", "0", "0"], "line 1: expected 2 finite values"),
    (None, ["--robot", "arm", "--target", "0"], "--target takes 2 values"),
    (None, ["--robot", "freeBody", "--target", "1", "2", "3", "--k", "0"], "expected a positive integer"),
])
def test_cli_bad_input_is_one_line_and_exit_2(tmp_path, content, args, fragment):
    extra = []
    if content is not None:
        (tmp_path / "c.txt").write_text(content)
        extra = ["--configs", "c.txt"]
    result = run([sys.executable, SCRIPT, *args, *extra], cwd=str(tmp_path))
    assert result.returncode == 2
    assert fragment in result.stderr and len(result.stderr.strip().splitlines()) == 1
    assert "Traceback" not in result.stderr
