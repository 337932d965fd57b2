"""The planning core on the 3R arm: arm_problem binding, lab problem P1, a dense-scene goal."""
import numpy as np
import pytest

from robot_3r_planners.arm_problem import arm_primitives, make_arm_setup, resolve_configuration
from robot_3r_description.collision import ArmCollisionChecker
from robot_3r_planners.core import InformedRRTStar, RRTStar, Status, iteration_limit, make_primitives

ARM_READY = np.array([1.5093, 0.6072, 1.4052])


@pytest.fixture(scope="module")
def sparse():
    return make_arm_setup("sparse", start=[0, 0, 0], goal="arm_ready", clearance=0.1, resolution=0.1)


@pytest.fixture(scope="module")
def dense():
    return make_arm_setup("dense", start=[0, 0, 0], goal=[2.0, -0.75, -1.0], clearance=0.1, resolution=0.1)


def test_edge_states_match_the_checker_discretisation(sparse):
    rng = np.random.default_rng(0)
    checker = sparse.checker
    for _ in range(20):
        a, b = rng.uniform(-3, 3, 3), rng.uniform(-3, 3, 3)
        assert np.allclose(sparse.primitives.edge_states(a, b), checker.edge(a, b, 0.1)[1:])
        if checker.is_valid(a):  # an edge check assumes its start is valid (it is a tree vertex)
            assert sparse.primitives.is_motion_valid(a, b) == checker.is_motion_valid(a, b, 0.1)


def test_p1_straight_line_is_the_optimum_and_found_at_once(sparse):
    assert sparse.problem.goal == pytest.approx(ARM_READY)
    result = InformedRRTStar(sparse.problem, sparse.primitives, rng=42).solve(iteration_limit(300))
    assert result.status is Status.EXACT_SOLUTION
    assert result.cost == pytest.approx(2.1497, abs=1e-4) and result.iterations == 0
    assert len(result.path) == 2


@pytest.mark.parametrize("seed", [0, 1])
def test_p1_tree_path_is_free_at_ten_times_finer_resolution(sparse, seed):
    # without the direct check the tree has to find the way; the lab's goal-biased settings
    planner = RRTStar(sparse.problem, sparse.primitives, rng=seed, connect_start_to_goal=False,
                      use_goal_biased_sampling=True, goal_sample_rate=0.3, goal_noise_sigma=0.05,
                      expand_dist=0.3, radius_rule="lab")
    result = planner.solve(iteration_limit(400))
    assert result.solved and len(result.path) > 2 and result.rewires > 0
    assert result.path[0] == pytest.approx([0, 0, 0]) and result.path[-1] == pytest.approx(ARM_READY)
    # re-check with the obstacles themselves (clearance 0) at 0.01 rad: the 0.1 m margin covers
    # what a link can sweep between two configurations 0.1 rad apart
    exact = ArmCollisionChecker("sparse", clearance=0.0)
    fine = make_primitives(sparse.primitives.space, valid_batch=exact.valid, resolution=0.01, step_norm="max")
    assert fine.path_valid(result.path)
    # and with the planner's own 0.1 m margin at 0.01 rad, allowing a sliver of 2 mm
    near = ArmCollisionChecker("sparse", clearance=0.098)
    assert make_primitives(sparse.primitives.space, valid_batch=near.valid, resolution=0.01,
                           step_norm="max").path_valid(result.path)


def test_dense_goal_with_blocked_straight_line_is_solved(dense):
    assert not dense.primitives.is_motion_valid(dense.problem.start, dense.problem.goal)
    planner = InformedRRTStar(dense.problem, dense.primitives, rng=3, expand_dist=0.5, radius_rule="gamma",
                              use_goal_biased_sampling=True, goal_sample_rate=0.1, goal_noise_sigma=0.05)
    result = planner.solve(iteration_limit(600))
    assert result.solved
    exact = ArmCollisionChecker("dense", clearance=0.0)
    assert make_primitives(dense.primitives.space, valid_batch=exact.valid, resolution=0.01,
                           step_norm="max").path_valid(result.path)
    costs = [c for _, _, c in result.progress]
    assert all(b <= a for a, b in zip(costs, costs[1:]))


def test_colliding_goal_of_the_manual_is_reported():
    setup = make_arm_setup("sparse", goal=[1.38, 1.91, 0.51])
    result = RRTStar(setup.problem, setup.primitives, rng=0).solve(iteration_limit(10))
    assert result.status is Status.INVALID_GOAL


def test_without_collision_checks_only_limits_count():
    primitives = arm_primitives(None)
    assert primitives.is_valid([1.38, 1.91, 0.51])  # in collision, but not checked
    assert not primitives.is_valid([3.2, 0.0, 0.0])  # beyond the 3.14 limit


def test_configurations_by_name_or_numbers():
    setup = make_arm_setup("sparse", goal="arm_up", check_collision=False)
    assert setup.problem.goal == pytest.approx([0, 0, 0])
    with pytest.raises(ValueError, match="unknown named state 'arm_nowhere'"):
        resolve_configuration("arm_nowhere", setup.checker.robot if setup.checker else __import__(
            "robot_3r_description.model", fromlist=["load_robot"]).load_robot())
    with pytest.raises(ValueError, match="3 finite values"):
        make_arm_setup("sparse", goal=[1.0, 2.0], check_collision=False)
