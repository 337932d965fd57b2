"""CS460 scripts run as the report runs them (from a working directory, headless): every command of
the report, outputs, progress lines, usage errors, impossible problems, the other scripts.

The commands run the script's code in this process (``inprocess.py``: the same argv, output and exit
status, without a new interpreter's imports); the ``--help`` tests start each script for real."""
import csv
import math
import pathlib
import shlex
import sys

import numpy as np
import pytest

import inprocess
from rosutil import run

CONCEPTS = pathlib.Path(__file__).resolve().parent.parent / "concepts"
if str(CONCEPTS) not in sys.path:
    sys.path.insert(0, str(CONCEPTS))

import cs460  # noqa: E402


def script(name, *args, cwd):
    """``python <concepts>/name args`` in cwd, the script's code run in this process (inprocess.py)."""
    return inprocess.run_script(CONCEPTS / name, args, cwd)


def assert_one_line_usage_error(result, fragment):
    assert result.returncode == 2, result.stdout + result.stderr
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1 and fragment in lines[0], result.stderr
    assert "Traceback" not in result.stderr


@pytest.mark.parametrize("command", cs460.REPORT_PLANNER_COMMANDS)
def test_report_command_finds_a_valid_path(tmp_path, command):
    argv = shlex.split(command)
    result = script(argv[0], *argv[1:], "--no_animation", "--save_path", "path.txt", cwd=tmp_path)
    assert result.returncode == 0, result.stdout + result.stderr
    assert "path found" in result.stdout and result.stderr == ""
    assert "Iteration: " in result.stdout and "Nodes: " in result.stdout
    pngs = list(tmp_path.glob("*_search.png"))
    assert len(pngs) == 1 and pngs[0].stat().st_size > 5000
    assert not list(tmp_path.glob("*.gif"))

    problem = cs460.parse_problem(command)
    robot = cs460.make_robot(problem.robot)
    checker = cs460.CollisionChecker(robot, cs460.scene_from_file(cs460.resolve_map(problem.map)))
    path = np.loadtxt(tmp_path / "path.txt", ndmin=2)
    start, goal = robot.canonical(problem.start), robot.canonical(problem.goal)
    assert path[0] == pytest.approx(start)
    if problem.robot == "car":
        # the saved path is the simulated trajectory (states <= 0.05 m apart): every state exactly free,
        # the end within the goal radius and heading tolerance
        assert np.all(checker.valid(path))
        assert np.max(np.hypot(*np.diff(path[:, :2], axis=0).T)) <= 0.05 + 1e-9
        position_error, heading_error = robot.position_heading_error(path[-1], goal)
        assert position_error[0] <= problem.goal_rad and heading_error[0] <= 0.5
    else:
        assert robot.distance(path[-1], goal) <= problem.goal_rad + 1e-9
        # re-checked exactly at a resolution ten times finer than the planner's
        assert cs460.path_is_valid(checker, path, robot.default_resolution / 10)


@pytest.mark.parametrize("command", [
    "rrt.py --robot arm --start 0 0 --goal -1.8 -1.8 --goal_rad 0.1 --map Env4.txt",
    "prm.py -robot freeBody -start 0 0 0 -goal 16 10 0 -map Env3.txt",
    "rrt.py -robot car -start 0 0 0 0 -goal 10 10 0 0 -goal_rad 0.5 -map Env1.txt",
])
def test_animation_is_a_small_gif(tmp_path, command):
    argv = shlex.split(command)
    result = script(argv[0], *argv[1:], "--frames", "4", cwd=tmp_path)
    assert result.returncode == 0, result.stderr
    gifs = list(tmp_path.glob("*_path.gif"))
    assert len(gifs) == 1 and f"path animation saved to {gifs[0]}" in result.stdout
    data = gifs[0].read_bytes()
    assert data[:6] in (b"GIF87a", b"GIF89a") and len(data) < 300_000


def test_rrt_prints_progress(tmp_path):
    result = script("rrt.py", "-robot", "arm", "-start", "1.5", "0", "-goal", "-7", "1", "-goal_rad", "0.1",
                    "-map", "Env3.txt", "--no_animation", "--progress_every", "5", cwd=tmp_path)
    assert result.returncode == 0, result.stderr
    progress = [line for line in result.stdout.splitlines() if line.startswith("Iteration ")]
    assert progress and progress[0].startswith("Iteration 5, nodes: ")
    assert all("distance to goal: " in line for line in progress)


def test_typographic_dashes_from_the_report_work(tmp_path):
    # the report's PDF prints "--robot" as "—robot" (figure 29) and "–robot" (figure 39)
    result = script("rrt.py", "\u2014robot", "freeBody", "\u2014start", "5", "2.5", "0", "\u2013goal", "15", "10", "0",
                    "\u2013goal_rad", "0.1", "\u2013map", "Env3.txt", "--no_animation", cwd=tmp_path)
    assert result.returncode == 0, result.stderr
    assert "path found" in result.stdout


def test_angle_expressions_and_negative_values(tmp_path):
    result = script("rrt.py", "-robot", "arm", "-start", "-pi/2", "1", "-goal", "-1.8", "-1.8", "-map", "Env4.txt",
                    "--no_animation", "--save_path", "p.txt", cwd=tmp_path)
    assert result.returncode == 0, result.stderr
    assert np.loadtxt(tmp_path / "p.txt", ndmin=2)[0] == pytest.approx([-math.pi / 2, 1.0])


@pytest.mark.parametrize("name, args, fragment", [
    ("rrt.py", "-robot freeBody -start 0 0 -goal 1 1 0 -map Env1.txt", "--start takes 3 values for freeBody"),
    ("prm.py", "-robot arm -start 0 0 0 -goal 1 1 -map Env1.txt", "--start takes 2 values for arm"),
    ("rrt.py", "-robot car -start 0 0 0 -goal 1 1 0 0 -map Env1.txt", "--start takes 4 values for car"),
    ("rrt.py", "-robot freeBody -start 25 0 0 -goal 1 1 0 -map Env1.txt", "outside the 20 m x 20 m world"),
    ("rrt_star.py", "-robot freeBody -start 1 1 0 -goal 5 -1 0 -map Env1.txt", "goal configuration (5, -1, 0) is invalid"),
    ("prm.py", "-robot freeBody -start 6.8 5.3 0 -goal 1 1 0 -map Env1.txt", "collides with obstacle #1"),
    ("rrt.py", "-robot freeBody -start 1 1 0 -goal 2 2 0 -map nope.txt", "unknown map file 'nope.txt'"),
    ("rrt.py", "-robot car -start 1 1 0 0.9 -goal 5 5 0 0 -map Env1.txt", "exceeds the maximum steering angle"),
    ("rrt_star.py", "-robot car -start 1 1 0 0 -goal 5 5 0 0 -map Env1.txt", "invalid choice: 'car'"),
    ("rrt.py", "-robot arm -start 1 1 -goal 2 2 -map Env1.txt -max_iter 0", "expected a positive integer"),
    ("prm.py", "-robot arm -start 1 1 -goal 2 2 -map Env1.txt -k -3", "expected a positive integer"),
    ("rrt.py", "-robot arm -start __import__('os') 1 -goal 2 2 -map Env1.txt", "invalid angle expression"),
    ("rrt_star.py", "-robot arm -start 1 1 -goal nan 2 -map Env1.txt", "invalid angle expression"),
    ("rrt.py", "-robot arm -start 1 1 -goal 2 2", "the following arguments are required: -map/--map"),
    ("rrt.py", "-robot arm -start 1 1 -goal 2 2 -map Env1.txt -resolution 1", "--resolution 1 is too coarse for arm"),
    ("environments.py", "--num_obstacles 100000", "--num_obstacles must be at most 500"),
    ("rrt.py", "-robot arm -start 1.5 0 -goal 1.7 1 -map Env3.txt -seed -1", "expected an integer >= 0"),
    ("rrt.py", "-robot arm -start 1.5 0 -goal 1.7 1 -map Env3.txt -progress_every -5", "expected an integer >= 0"),
    ("compare_planners.py", "--seed -2", "expected an integer >= 0"),
    ("collision_checking.py", "--seed -2", "expected an integer >= 0"),
])
def test_usage_errors_are_one_line_and_exit_2(tmp_path, name, args, fragment):
    assert_one_line_usage_error(script(name, *shlex.split(args), cwd=tmp_path), fragment)


@pytest.mark.parametrize("name", ["prm.py", "rrt.py", "rrt_star.py", "compare_planners.py", "environments.py",
                                  "nearest_neighbors.py", "collision_checking.py"])
def test_outside_the_venv_is_one_line_not_a_traceback(tmp_path, name):
    # python -S hides site-packages, as a bare system python3 without the venv would
    result = run([sys.executable, "-S", str(CONCEPTS / name), "--help"], cwd=str(tmp_path), timeout=60)
    assert result.returncode == 1 and result.stdout == ""
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith(f"{name}: error: numpy") and "virtual environment" in lines[0]


@pytest.mark.parametrize("line, fragment", [
    ("1 2 3 4", "bad.txt line 3: expected 5 numbers"),
    ("1 2 three 4 5", "bad.txt line 3: not a number"),
    ("1 2 3 4 0", "bad.txt line 3: width and height must be positive"),
])
def test_malformed_map_is_a_usage_error_naming_the_line(tmp_path, line, fragment):
    (tmp_path / "bad.txt").write_text(f"# my map\n15 15 0 1 1\n{line}\n")
    for name in ("prm.py", "rrt.py", "rrt_star.py"):
        result = script(name, "-robot", "arm", "-start", "0", "0", "-goal", "1", "1", "-map", "bad.txt", cwd=tmp_path)
        assert_one_line_usage_error(result, fragment)


@pytest.mark.parametrize("name, limits", [
    ("rrt.py", ["--max_iter", "400"]),
    ("rrt_star.py", ["--max_iter", "300"]),
    ("prm.py", ["--samples", "1000"]),
    ("rrt.py", ["--max_iter", "1000000000", "--time_limit", "0.5"]),
])
def test_impossible_problem_reports_no_path_and_exits_1(tmp_path, name, limits):
    walls = ["10 12 0 6 1", "10 8 0 6 1", "7.5 10 0 1 5", "12.5 10 0 1 5"]  # the goal is boxed in
    (tmp_path / "box.txt").write_text("\n".join(walls) + "\n")
    result = script(name, "-robot", "freeBody", "-start", "2", "2", "0", "-goal", "10", "10", "0", "-map", "box.txt",
                    *limits, cwd=tmp_path)
    assert result.returncode == 1, result.stdout + result.stderr
    assert "No path found" in result.stdout and "Traceback" not in result.stderr
    assert list(tmp_path.glob("*_search.png")) and not list(tmp_path.glob("*.gif"))


def test_car_impossible_problem_reports_no_path(tmp_path):
    (tmp_path / "box.txt").write_text("10 12 0 6 1\n10 8 0 6 1\n7.5 10 0 1 5\n12.5 10 0 1 5\n")
    result = script("rrt.py", "-robot", "car", "-start", "2", "2", "0", "0", "-goal", "10", "10", "0", "0", "-goal_rad", "0.5",
                    "-map", "box.txt", "--max_iter", "300", cwd=tmp_path)
    assert result.returncode == 1 and "No path found: RRT stopped after 300 iterations" in result.stdout


def test_environments_cli(tmp_path):
    result = script("environments.py", "--num_obstacles", "6", "--seed", "2", "--out", "mine.txt", cwd=tmp_path)
    assert result.returncode == 0, result.stderr
    assert len(cs460.scene_from_file(tmp_path / "mine.txt")) == 6 and (tmp_path / "mine.png").stat().st_size > 1000
    result = script("environments.py", "-show_map", "Env3.txt", cwd=tmp_path)
    assert result.returncode == 0 and "Env3: 8 obstacles" in result.stdout and (tmp_path / "Env3.png").is_file()
    result = script("environments.py", "--make_maps", "--out_dir", "maps", cwd=tmp_path)
    assert result.returncode == 0
    for i in range(1, 6):
        assert (tmp_path / "maps" / f"Env{i}.txt").read_text() == (cs460.MAPS_DIR / f"Env{i}.txt").read_text()
    assert_one_line_usage_error(script("environments.py", "--show_map", "nothere.txt", cwd=tmp_path), "unknown map file")


def test_collision_checking_cli(tmp_path):
    result = script("collision_checking.py", "-robot", "freeBody", "-map", "Env5.txt", cwd=tmp_path)
    assert result.returncode == 0, result.stderr
    poses = [line for line in result.stdout.splitlines() if line.strip().startswith("pose ")]
    assert len(poses) == 10 and all(line.endswith("free") or "collides with obstacle #" in line for line in poses)
    assert (tmp_path / "collision_Env5_freeBody.png").stat().st_size > 5000
    alone = [line for line in result.stdout.splitlines() if line.strip().startswith("pose ")]
    result = script("collision_checking.py", cwd=tmp_path)  # both robots on every shipped map
    assert result.returncode == 0, result.stderr
    # the same seed gives Env5's freeBody the same poses when the other maps and the arm run too
    text = result.stdout.split("Env5, freeBody:")[1]
    assert [line for line in text.splitlines() if line.strip().startswith("pose ")][:10] == alone
    assert len(list(tmp_path.glob("collision_Env*_arm.png"))) == 5
    assert len(list(tmp_path.glob("collision_Env*_freeBody.png"))) == 5


def test_compare_planners_cli(tmp_path):
    result = script("compare_planners.py", "--trials", "2", "--envs", "2", "4", "--rrt_star_iter", "200", "--seed", "3",
                    cwd=tmp_path)
    assert result.returncode == 0, result.stdout + result.stderr
    out = result.stdout
    for planner in ("PRM", "RRT", "RRT*"):
        assert f"Env4 (-robot arm -start 0 0 -goal -1.7 -1.5 -goal_rad 0.1 -map Env4.txt) - {planner}" in out
    assert out.count("Averages:") == 6 and "time  Iterations   Nodes      Path  Success" in out
    assert "target: RRT* 200 iterations, arm, Env4: median" in out and "target: RRT first path, arm, Env4: median" in out
    with open(tmp_path / "compare_planners.csv", newline="") as stream:
        rows = list(csv.DictReader(stream))
    assert len(rows) == 2 * 2 * 3
    assert {row["seed"] for row in rows} == {"3", "4"}
    assert all(row["success"] == "1" and row["path_valid"] == "1" for row in rows)
    assert all(int(row["iterations"]) == 200 for row in rows if row["planner"] == "rrt_star")
    assert (tmp_path / "compare_planners.png").stat().st_size > 5000


def test_compare_planners_problems_are_the_bench_problems():
    # every trial is a benchmark run: the arm problems are the shipped bench problem files, and the
    # planners get the settings the scripts prm.py / rrt.py / rrt_star.py give them
    import argparse

    import compare_planners
    import rrt_star
    from robot_3r_planners.bench import runner

    args = argparse.Namespace(prm_k=7, prm_batch=300)
    for number in (2, 4):
        setup = compare_planners.bench_setup(number, cs460.parse_problem(cs460.COMPARISON_PROBLEMS[number - 1]), args)
        shipped = runner.load_problem(setup.spec.name)
        assert setup.spec.name == f"cs460_env{number}_arm"
        for key in ("kind", "robot", "map", "start", "goal", "goal_rad", "resolution"):
            assert getattr(setup.spec, key) == getattr(shipped, key), key
    env1 = compare_planners.bench_setup(1, cs460.parse_problem(cs460.COMPARISON_PROBLEMS[0]), args)
    assert env1.spec.robot == "freeBody" and env1.spec.kind == "cs460"
    assert env1.spec.settings["prm"]["k"] == 7 and env1.spec.settings["prm"]["batch_size"] == 300
    assert env1.spec.settings["prm"]["connection"] == "k_nearest" and env1.spec.settings["prm"]["stop_at_first_solution"]
    star = rrt_star.make_planner(cs460.build_problem(cs460.parse_problem(cs460.COMPARISON_PROBLEMS[0])), 0)
    assert env1.spec.settings["rrt_star"]["expand_dist"] == star.settings.expand_dist == 2.0
    row = compare_planners.run_trial("prm", env1, 5, argparse.Namespace(
        prm_samples=3000, prm_batch=300, time_limit=30.0, rrt_max_iter=1, rrt_star_iter=1))
    assert row["success"] == row["path_valid"] == 1 and row["iterations"] % 300 == 0 and row["env"] == "Env1"


def test_compare_planners_progress_bar(tmp_path):
    result = script("compare_planners.py", "--trials", "2", "--envs", "1", "--planners", "rrt", "--progress", "always",
                    "--no_plot", cwd=tmp_path)
    assert result.returncode == 0, result.stderr
    assert "[" + "#" * 30 + "] 2/2" in result.stderr and "RRT Env1 seed 1" in result.stderr
    assert not (tmp_path / "compare_planners.png").exists()


@pytest.mark.parametrize("name", ["environments.py", "nearest_neighbors.py", "collision_checking.py", "prm.py", "rrt.py",
                                  "rrt_star.py", "compare_planners.py"])
def test_help_explains_flags_with_an_example(tmp_path, name):
    # a real interpreter (every other command runs in-process): the script's imports and parser
    result = run([sys.executable, str(CONCEPTS / name), "--help"], cwd=str(tmp_path), timeout=120)
    assert result.returncode == 0 and "example" in result.stdout and "--" in result.stdout
