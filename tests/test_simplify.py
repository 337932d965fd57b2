"""Path simplification in the planning core (OMPL PathSimplifier): simplified paths keep the
planner's validity (they pass the 10x finer re-check), are never longer, and are reproducible."""
import math

import numpy as np
import pytest

from core_scenes import box_checker, cluttered_world
from robot_3r_planners.arm_problem import make_arm_setup
from robot_3r_planners.core import (RRT, PathSimplifier, RRTConnect, SimplifyReport, Status,
                                    euclidean_space, iteration_limit, make_primitives, path_cost, simplify_path,
                                    simplify_result, time_limit)
from robot_3r_planners.core.result import PlanResult

DENSE_GOALS = {"G1": [-1.5, 1.5, 0.0], "G2": [2.0, -0.75, -1.0], "G3": [-3.0, -1.25, -0.5]}
RESOLUTION = 0.02
BOX = ([[-0.5, -0.5]], [[0.5, 0.5]])
# around the unit box from (-2, 0) to (2, 0), with a removable detour over (0, 2.5)
DETOUR = np.array([[-2.0, 0.0], [-1.0, 1.0], [0.0, 2.5], [1.0, 1.0], [2.0, 0.0]])


def box_scene():
    """[-3, 3]² with the box [-0.5, 0.5]² (grown by half the resolution for the planner's check)."""
    space = euclidean_space([-3, -3], [3, 3])
    primitives = make_primitives(space, valid_batch=box_checker(*BOX, RESOLUTION / 2), resolution=RESOLUTION)
    fine = make_primitives(space, valid_batch=box_checker(*BOX), resolution=RESOLUTION / 10)
    return primitives, fine


def cost(path):
    return path_cost(path, lambda a, b: float(np.linalg.norm(np.subtract(a, b))))


def test_a_removable_detour_gets_shorter_by_the_expected_amount():
    primitives, fine = box_scene()
    assert primitives.path_valid(DETOUR)
    simplifier = PathSimplifier(primitives, rng=0)
    # collapse: the closest non-adjacent pair (-1, 1)–(1, 1) is joined; the others cross the box
    collapsed = simplifier.collapse_close_vertices(DETOUR)
    np.testing.assert_array_equal(collapsed, DETOUR[[0, 1, 3, 4]])
    assert cost(DETOUR) - cost(collapsed) == pytest.approx(2 * math.sqrt(1 + 1.5 ** 2) - 2.0)
    np.testing.assert_array_equal(DETOUR[2], [0.0, 2.5])  # the input is left alone
    # the full simplification goes further, down to about the shortest way round the grown box
    simplified, report = simplify_path(DETOUR, primitives, rng=0)
    grown = 0.5 + RESOLUTION / 2
    shortest = 2 * math.hypot(2.0 - grown, grown) + 2 * grown
    assert shortest - 1e-9 <= report.cost_after <= cost(collapsed) - 0.3
    assert report.cost_after <= 1.05 * shortest
    assert report.cost_before == pytest.approx(cost(DETOUR)) and report.cost_after == pytest.approx(cost(simplified))
    assert report.waypoints_before == 5 and report.waypoints_after == len(simplified)
    assert report.motion_checks > 0 and 0 < report.cost_ratio < 1
    assert "simplified: cost" in report.summary()
    assert fine.path_valid(simplified) and primitives.path_valid(simplified)
    np.testing.assert_array_equal(simplified[[0, -1]], DETOUR[[0, -1]])


def test_reduce_vertices_straightens_a_zigzag_in_free_space():
    space = euclidean_space([-3, -3], [3, 3])
    primitives = make_primitives(space, resolution=RESOLUTION)
    zigzag = np.array([[x, 0.5 * (-1) ** i] for i, x in enumerate(np.linspace(-2, 2, 9))])
    zigzag[[0, -1], 1] = 0.0
    for seed in range(3):
        straight = PathSimplifier(primitives, rng=seed).reduce_vertices(zigzag, max_steps=500, max_empty_steps=200)
        np.testing.assert_array_equal(straight, zigzag[[0, -1]])
        assert cost(zigzag) - cost(straight) == pytest.approx(cost(zigzag) - 4.0)


def test_shortcut_splits_edges_and_rechecks_the_parts():
    """A shortcut between points inside two edges keeps both points as vertices, all edges valid."""
    primitives, fine = box_scene()
    corner = np.array([[-2.0, 1.0], [1.0, 1.0], [1.0, -2.0]])
    result = PathSimplifier(primitives, rng=1).shortcut_path(corner, max_steps=50, max_empty_steps=50)
    assert len(result) > 3 and cost(result) < cost(corner)
    np.testing.assert_array_equal(result[[0, -1]], corner[[0, -1]])
    assert fine.path_valid(result)


def test_never_longer_and_valid_finely_on_random_tree_paths():
    problem, primitives, check = cluttered_world(resolution=RESOLUTION)
    fine = make_primitives(primitives.space, valid_batch=check, resolution=RESOLUTION / 10)
    for seed in range(4):
        planned = RRT(problem, primitives, rng=seed, expand_dist=0.5).solve(iteration_limit(20000))
        assert planned.solved
        simplified, report = simplify_result(planned, primitives, rng=seed)
        assert report.cost_after <= report.cost_before
        assert simplified.cost == pytest.approx(path_cost(simplified.path, primitives.distance))
        assert simplified.cost < planned.cost  # an RRT path always has slack
        assert fine.path_valid(simplified.path) and primitives.path_valid(simplified.path)
        np.testing.assert_array_equal(simplified.path[[0, -1]], planned.path[[0, -1]])
        # each operation alone never lengthens either
        simplifier = PathSimplifier(primitives, rng=seed)
        for operation in (simplifier.reduce_vertices, simplifier.collapse_close_vertices, simplifier.shortcut_path):
            assert cost(operation(planned.path)) <= planned.cost + 1e-9
        # the planner's own figures stay
        assert simplified.cost_first_solution == planned.cost_first_solution
        assert simplified.iterations == planned.iterations and simplified.path is not planned.path


def test_same_seed_same_result_other_seed_may_differ():
    problem, primitives, _ = cluttered_world(resolution=RESOLUTION)
    planned = RRT(problem, primitives, rng=2, expand_dist=0.5).solve(iteration_limit(20000))
    one, report_one = simplify_path(planned.path, primitives, rng=7)
    two, report_two = simplify_path(planned.path, primitives, rng=7)
    np.testing.assert_array_equal(one, two)
    assert report_one.cost_after == report_two.cost_after and report_one.motion_checks == report_two.motion_checks
    others = {round(simplify_path(planned.path, primitives, rng=s)[1].cost_after, 9) for s in range(8, 12)}
    assert len(others | {round(report_one.cost_after, 9)}) > 1  # the seed does drive the choices


def test_unsolved_results_termination_and_bad_arguments():
    primitives, _ = box_scene()
    unsolved = PlanResult(status=Status.TIMEOUT, planner="RRT")
    assert simplify_result(unsolved, primitives, rng=0) == (unsolved, None)
    # a condition that is already true stops before the first step: the path comes back unchanged
    same, report = simplify_path(DETOUR, primitives, rng=0, termination=lambda: True)
    np.testing.assert_array_equal(same, DETOUR)
    assert isinstance(report, SimplifyReport) and report.motion_checks == 0 and report.cost_ratio == 1.0
    bounded, _ = simplify_path(DETOUR, primitives, rng=0, termination=time_limit(5.0))
    assert cost(bounded) < cost(DETOUR)
    two = DETOUR[[0, -1]]
    np.testing.assert_array_equal(simplify_path(two, primitives, rng=0)[0], two)  # nothing to remove
    with pytest.raises(ValueError, match="range_ratio"):
        PathSimplifier(primitives).reduce_vertices(DETOUR, range_ratio=0.0)
    with pytest.raises(ValueError, match="range_ratio"):
        PathSimplifier(primitives).shortcut_path(DETOUR, range_ratio=1.5)


@pytest.mark.parametrize("goal_name", sorted(DENSE_GOALS))
def test_simplified_dense_arm_paths_pass_the_ten_times_finer_recheck(goal_name):
    """On the arm the simplifier uses the planner's primitives: the refined edge check."""
    setup = make_arm_setup("dense", start=[0, 0, 0], goal=DENSE_GOALS[goal_name], clearance=0.1, resolution=0.1)
    fine = make_primitives(setup.primitives.space, valid_batch=setup.checker.valid, resolution=0.01, step_norm="max")
    planned = RRTConnect(setup.problem, setup.primitives, rng=1).solve(iteration_limit(3000))
    assert planned.solved
    simplified, report = simplify_result(planned, setup.primitives, rng=1)
    assert report.cost_after <= report.cost_before
    assert fine.path_valid(simplified.path), goal_name
    np.testing.assert_array_equal(simplified.path[0], [0.0, 0.0, 0.0])
    np.testing.assert_array_equal(simplified.path[-1], DENSE_GOALS[goal_name])
    again, _ = simplify_result(planned, setup.primitives, rng=1)
    np.testing.assert_array_equal(again.path, simplified.path)
