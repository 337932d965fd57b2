"""CS460 planners (PRM, RRT, RRT*, car RRT) on the core: valid paths, wrap-around, determinism,
quality, and termination on impossible problems."""
import math
import pathlib
import sys

import numpy as np
import pytest

CONCEPTS = pathlib.Path(__file__).resolve().parent.parent / "concepts"
if str(CONCEPTS) not in sys.path:
    sys.path.insert(0, str(CONCEPTS))

import cs460  # noqa: E402
import prm  # noqa: E402
import rrt  # noqa: E402
import rrt_star  # noqa: E402
from robot_3r_planners.core import Status  # noqa: E402

#: The free body's goal (10, 10) walled in on all four sides.
BOX = [cs460.Obstacle(10, 12, 0, 6, 1), cs460.Obstacle(10, 8, 0, 6, 1),
       cs460.Obstacle(7.5, 10, 0, 1, 5), cs460.Obstacle(12.5, 10, 0, 1, 5)]
#: Two posts beside the arm's base: link 1 can pass neither theta1 = pi/2 nor -pi/2, so theta1 near 0
#: and theta1 near pi lie in different components of the free C-space.
POSTS = [cs460.Obstacle(10, 11, 0, 0.4, 0.4), cs460.Obstacle(10, 9, 0, 0.4, 0.4)]


def setup_for(robot, obstacles, start, goal, goal_rad=0.1):
    checker = cs460.CollisionChecker(robot, obstacles)
    problem = cs460.PlanningProblem(start=robot.canonical(start), goal=robot.canonical(goal), lower=robot.lower(),
                                    upper=robot.upper(), goal_tolerance=goal_rad)
    return cs460.Setup(robot, obstacles, checker, cs460.make_primitives(checker, robot.default_resolution), problem, "test",
                       robot.default_resolution)


def planner_for(name, setup, seed):
    if name == "prm":
        return prm.make_planner(setup, seed), cs460.termination_for(10, 60)
    if name == "rrt":
        return rrt.make_planner(setup, seed), cs460.termination_for(5000, 60)
    return rrt_star.make_planner(setup, seed), cs460.termination_for(300, 60)


def assert_valid_path(setup, result):
    assert result.solved, result.message
    path = result.path
    assert np.allclose(path[0], setup.problem.start)
    assert setup.robot.distance(path[-1], setup.problem.goal) <= setup.problem.goal_tolerance + 1e-9
    # re-checked exactly at a resolution ten times finer than the planner's
    assert cs460.path_is_valid(setup.checker, path, setup.resolution / 10)
    assert result.cost == pytest.approx(cs460.path_length(setup.robot, path))


@pytest.mark.parametrize("planner_name", ["prm", "rrt", "rrt_star"])
@pytest.mark.parametrize("problem_index", range(5))
def test_comparison_problems_give_valid_paths(planner_name, problem_index):
    problem = cs460.parse_problem(cs460.COMPARISON_PROBLEMS[problem_index])
    for seed in (0, 1):
        setup = cs460.build_problem(problem)
        planner, termination = planner_for(planner_name, setup, seed)
        assert_valid_path(setup, planner.solve(termination))


@pytest.mark.parametrize("planner_name", ["prm", "rrt", "rrt_star"])
def test_arm_motions_wrap_the_short_way(planner_name):
    setup = setup_for(cs460.Arm(), [], [3.0, 0.2], [-3.0, 0.2])
    planner, termination = planner_for(planner_name, setup, 0)
    result = planner.solve(termination)
    assert_valid_path(setup, result)
    assert result.cost == pytest.approx(2 * math.pi - 6.0, abs=1e-9)  # not 6.0 through theta1 = 0


def test_free_body_heading_wraps_the_short_way():
    setup = setup_for(cs460.FreeBody(), [], [5, 5, 3.0], [6, 5, -3.0])
    result = rrt.make_planner(setup, 0).solve(cs460.termination_for(100, 10))
    assert result.cost == pytest.approx(math.hypot(1.0, 0.5 * (2 * math.pi - 6.0)))


@pytest.mark.parametrize("planner_name", ["prm", "rrt", "rrt_star"])
def test_same_seed_same_path(planner_name):
    problem = cs460.parse_problem(cs460.COMPARISON_PROBLEMS[3])
    paths = []
    for seed in (5, 5, 6):
        setup = cs460.build_problem(problem)
        planner, termination = planner_for(planner_name, setup, seed)
        paths.append(planner.solve(termination).path)
    assert np.array_equal(paths[0], paths[1])
    assert not np.array_equal(paths[0], paths[2])


def test_rrt_star_improves_on_rrt_and_never_gets_worse():
    problem = cs460.parse_problem(cs460.COMPARISON_PROBLEMS[3])  # arm, Env4
    rrt_costs, star_costs = [], []
    for seed in range(5):
        setup = cs460.build_problem(problem)
        rrt_costs.append(rrt.make_planner(setup, seed).solve(cs460.termination_for(5000, 60)).cost)
        setup = cs460.build_problem(problem)
        result = rrt_star.make_planner(setup, seed).solve(cs460.termination_for(1000, 60))
        star_costs.append(result.cost)
        costs = [cost for _, _, cost in result.progress]
        assert all(b <= a + 1e-12 for a, b in zip(costs, costs[1:]))
        assert result.rewires > 0
        assert_valid_path(setup, result)
    assert np.median(star_costs) < np.median(rrt_costs)


IMPOSSIBLE = [
    (cs460.FreeBody, BOX, [2, 2, 0], [10, 10, 0]),
    (cs460.Arm, POSTS, [0.0, 0.0], [math.pi - 0.01, 0.0]),
]


@pytest.mark.parametrize("planner_name", ["prm", "rrt", "rrt_star"])
@pytest.mark.parametrize("robot_class, obstacles, start, goal", IMPOSSIBLE)
def test_impossible_problem_stops_at_the_iteration_limit(planner_name, robot_class, obstacles, start, goal):
    setup = setup_for(robot_class(), obstacles, start, goal)
    limit = 3 if planner_name == "prm" else 300
    planner, _ = planner_for(planner_name, setup, 0)
    result = planner.solve(cs460.termination_for(limit, 60))
    assert result.status is Status.TIMEOUT and result.path is None
    assert result.iterations == limit


@pytest.mark.parametrize("planner_name", ["prm", "rrt", "rrt_star"])
def test_impossible_problem_stops_at_the_time_limit(planner_name):
    setup = setup_for(cs460.FreeBody(), BOX, [2, 2, 0], [10, 10, 0])
    planner, _ = planner_for(planner_name, setup, 0)
    result = planner.solve(cs460.termination_for(10 ** 9, 0.3))
    assert result.status is Status.TIMEOUT and 0 < result.iterations < 10 ** 9


def car_planner(setup, seed=0, **options):
    return rrt.CarRRT(setup.problem, setup.primitives, setup.robot, setup.checker, rng=seed, resolution=setup.resolution,
                      **options)


def test_car_rrt_trajectory_is_feasible_and_ends_in_the_goal():
    car = cs460.Car(max_steering=0.6, speed=1.0)
    problem = cs460.parse_problem(cs460.REPORT_PLANNER_COMMANDS[-5])  # Env1 car
    setup = cs460.build_problem(problem, robot=car)
    planner = car_planner(setup)
    result = planner.solve(cs460.termination_for(5000, 60))
    assert result.solved
    vertices = planner.path_vertices()
    # re-simulated from the start with a time step ten times finer: the same end states, all exactly free
    fine = rrt.resimulate_path(planner, vertices, planner.dt / 10)
    assert np.all(setup.checker.valid(fine))
    assert fine[-1] == pytest.approx(planner.tree.state(vertices[-1]), abs=1e-9)
    position_error, heading_error = car.position_heading_error(fine[-1], setup.problem.goal)
    assert position_error[0] <= problem.goal_rad and heading_error[0] <= planner.heading_tolerance
    # the kinematic constraint: on an arc of curvature kappa <= tan(phi_max) / L a chord c turns the
    # heading by 2 asin(c kappa / 2) at most; |phi| <= max steering
    trajectory = planner.path_trajectory(vertices)
    chord = np.hypot(*np.diff(trajectory[:, :2], axis=0).T)
    turn = np.abs(cs460.wrap_angle(np.diff(trajectory[:, 2])))
    kappa = math.tan(car.max_steering) / car.wheelbase
    assert np.all(turn <= 2 * np.arcsin(np.minimum(1.0, chord * kappa / 2)) + 1e-9)
    assert turn.max() > 0.5 * 2 * np.arcsin(chord.max() * kappa / 2)  # it does steer
    assert np.all(np.abs(trajectory[:, 3]) <= car.max_steering + 1e-12)


def test_car_rrt_impossible_problem_terminates():
    setup = setup_for(cs460.Car(), BOX, [2, 2, 0, 0], [10, 10, 0, 0], goal_rad=0.5)
    result = car_planner(setup).solve(cs460.termination_for(300, 60))
    assert result.status is Status.TIMEOUT and result.iterations == 300


def test_car_same_seed_same_trajectory():
    problem = cs460.parse_problem(cs460.REPORT_PLANNER_COMMANDS[-3])  # Env3 car
    runs = []
    for _ in range(2):
        setup = cs460.build_problem(problem, robot=cs460.Car())
        planner = car_planner(setup, seed=3)
        planner.solve(cs460.termination_for(5000, 60))
        runs.append(planner.path_trajectory(planner.path_vertices()))
    assert np.array_equal(runs[0], runs[1])
