"""Goal regions in the planning core: several goal states (IK branches) or a tolerance ball.

The planners stop at the first member they reach (RRT, PRM's first roadmap path), optimise over
all members (RRT*, Informed RRT*, PRM's A* to the cheapest), and say which member they reached.
Informed RRT*'s ellipsoid uses the nearest member (c_min, R_align), its informed set is the union of
one ellipsoid per member, each sample judged by its nearest member (OMPL's GoalStates).
"""
import math

import numpy as np
import pytest

from core_scenes import box_checker, disc_world
from robot_3r_description.ik import tool_ik
from robot_3r_description.model import load_robot
from robot_3r_planners.arm_problem import make_arm_setup
from robot_3r_planners.core import (PRM, RRT, GoalRegion, InformedRRTStar, InformedSampler, PlanningProblem,
                                    PRMStar, RRTStar, Status, euclidean_space, iteration_limit, make_primitives,
                                    path_cost)
from robot_3r_planners.core.informed import in_informed_set, phs_measure

PLANNERS = [RRT, RRTStar, InformedRRTStar, PRM]


def budget(planner_class, n=600):
    return iteration_limit(10 if planner_class in (PRM, PRMStar) else n)


def wall_world():
    """[-3, 3]²: start (0, 0); member "near" (1, 0) behind a wall, member "far" (-2, 0) in the open.

    The wall x ∈ [0.4, 0.6], |y| ≤ 2.5 makes "near" (c_min = 1) cost about 5.3 to reach and
    "far" exactly 2 (a free straight line): the cheapest member is not the nearest one.
    """
    space = euclidean_space([-3, -3], [3, 3])
    resolution = 0.02
    wall = ([[0.4, -2.5]], [[0.6, 2.5]])
    primitives = make_primitives(space, valid_batch=box_checker(*wall, resolution / 2), resolution=resolution)
    region = GoalRegion([[1.0, 0.0], [-2.0, 0.0]], ("near", "far"))
    problem = PlanningProblem.with_goal_region([0.0, 0.0], region, space.lower, space.upper)
    return problem, primitives


def prune_keeps_what_the_region_heuristic_keeps(planner, cost_to_go, naive_cost_to_go):
    """Prune now; every vertex with cost + h ≤ c_best survives, every survivor passes, and the
    region's h really matters: some survivor would fail with the naive h (one goal, no ball)."""
    tree, best = planner.tree, planner.best_cost
    alive = tree.nn.alive.copy()
    f = tree.cost + cost_to_go(tree.states)
    naive = tree.cost + naive_cost_to_go(tree.states)
    promising = alive & (f <= best * (1 + 1e-9))
    planner.prune()
    survivors = tree.nn.alive
    assert np.all(survivors[promising]) and np.all(f[survivors] <= best * (1 + 1e-9))
    assert np.any(survivors & (naive > best * (1 + 1e-9)))


# -- the data ------------------------------------------------------------------------------------
def test_goal_region_names_distances_and_the_single_goal_default():
    region = GoalRegion([[0.0, 0.0], [2.0, 0.0]], tolerance=0.5)
    space = euclidean_space([-3, -3], [3, 3])
    assert region.names == ("goal_0", "goal_1") and len(region) == 2 and region.dimension == 2
    assert region.distance_goal(space, [1.4, 0.0]) == pytest.approx(0.1)  # nearest member, minus τ
    assert region.cost_to_go(space, np.array([[1.4, 0.0], [2.2, 0.0]])) == pytest.approx([0.1, 0.0])
    assert region.reached(space, [2.3, 0.0]) == 1 and region.reached(space, [1.0, 0.0]) == -1
    # a single-goal problem is the one-member region {goal}, named "goal"
    single = PlanningProblem(start=[0, 0], goal=[1, 1], lower=[-3, -3], upper=[3, 3], goal_tolerance=0.2)
    assert single.goal_region.names == ("goal",) and single.goal_region.tolerance == 0.2
    assert np.array_equal(single.goal_region.states, [[1.0, 1.0]])
    # with_goal_region: goal is the member nearest to the start, the tolerance is the region's
    problem = PlanningProblem.with_goal_region([1.9, 0.1], region, [-3, -3], [3, 3])
    assert np.array_equal(problem.goal, [2.0, 0.0]) and problem.goal_tolerance == 0.5
    ball = GoalRegion.ball([1.0, 2.0], 0.3)
    assert ball.names == ("goal",) and ball.tolerance == 0.3


@pytest.mark.parametrize("bad, match", [
    (dict(states=np.empty((0, 2))), "at least one state"),
    (dict(states=[[0.0, math.nan]]), "finite"),
    (dict(states=[[0.0, 0.0], [1.0, 1.0]], names=("a",)), "2 names"),
    (dict(states=[[0.0, 0.0], [1.0, 1.0]], names=("a", "a")), "distinct"),
    (dict(states=[[0.0, 0.0]], tolerance=-1.0), "tolerance"),
])
def test_malformed_goal_regions_are_refused(bad, match):
    with pytest.raises(ValueError, match=match):
        GoalRegion(**bad)


def test_a_problem_refuses_a_goal_outside_its_region_or_of_another_dimension():
    region = GoalRegion([[0.0, 0.0], [2.0, 0.0]])
    with pytest.raises(ValueError, match="one of the goal region"):
        PlanningProblem(start=[1, 1], goal=[1, 0], lower=[-3, -3], upper=[3, 3], goal_region=region)
    with pytest.raises(ValueError, match="start must have 2 values"):
        PlanningProblem.with_goal_region([0, 0, 0], region, [-3] * 3, [3] * 3)


# -- planning to several members -----------------------------------------------------------------
@pytest.mark.parametrize("planner_class", PLANNERS)
def test_every_planner_reaches_a_member_and_names_it(planner_class):
    problem, primitives = wall_world()
    kwargs = {} if planner_class is PRM else dict(connect_start_to_goal=False)
    result = planner_class(problem, primitives, rng=3, **kwargs).solve(budget(planner_class))
    assert result.solved and result.goal_name in ("near", "far")
    member = problem.goal_region.states[result.goal_index]
    assert result.goal_name == problem.goal_region.names[result.goal_index]
    assert np.array_equal(result.path[-1], member) and primitives.path_valid(result.path)
    assert result.cost == pytest.approx(path_cost(result.path, primitives.distance))
    assert f"reached {result.goal_name}" in result.summary()


@pytest.mark.parametrize("planner_class", [RRTStar, InformedRRTStar, PRMStar])
def test_the_optimising_planners_choose_the_cheapest_member_not_the_nearest(planner_class):
    problem, primitives = wall_world()
    kwargs = (dict(stop_at_first_solution=False) if planner_class is PRMStar
              else dict(connect_start_to_goal=False, expand_dist=0.5, radius_rule="gamma"))
    stop = iteration_limit(4) if planner_class is PRMStar else iteration_limit(700)
    result = planner_class(problem, primitives, rng=5, **kwargs).solve(stop)
    assert result.solved and result.goal_name == "far"
    assert 2.0 <= result.cost < 2.2  # the free line to "far" costs 2; "near" costs over 5


def test_a_free_straight_line_to_any_member_is_taken_at_once():
    problem, primitives = wall_world()
    result = InformedRRTStar(problem, primitives, rng=0).solve(iteration_limit(50))
    # the straight line to "near" (c_min = 1) is blocked, the one to "far" is free: solution at
    # iteration 0 with cost 2, and the search goes on (2 > c_min, a cheaper member might exist)
    assert result.solved and result.goal_name == "far" and result.iterations_first_solution == 0
    assert result.cost_first_solution == pytest.approx(2.0) and result.iterations == 50


@pytest.mark.parametrize("planner_class", [RRT, RRTStar, InformedRRTStar])
def test_a_vertex_connects_to_the_next_member_when_the_nearest_is_blocked(planner_class):
    # start (0, 0); member "behind" (0.5, 0) sits behind a small box, member "open" (0, 0.6) not;
    # both are within goal_connect_dist of the start, so step 7 (RRT: step 5) on the start vertex
    # alone, with no iteration, must find the second one
    space = euclidean_space([-1, -1], [1, 1])
    primitives = make_primitives(space, valid_batch=box_checker([[0.2, -0.2]], [[0.3, 0.2]], 0.01), resolution=0.02)
    region = GoalRegion([[0.5, 0.0], [0.0, 0.6]], ("behind", "open"))
    problem = PlanningProblem.with_goal_region([0.0, 0.0], region, space.lower, space.upper)
    planner = planner_class(problem, primitives, rng=0, connect_start_to_goal=False, goal_connect_dist=1.0)
    result = planner.solve(iteration_limit(0))
    assert result.solved and result.iterations == 0
    assert result.goal_name == "open" and result.cost == pytest.approx(0.6)


def test_rrt_stops_at_the_first_member_it_reaches():
    problem, primitives = wall_world()
    planner = RRT(problem, primitives, rng=1, connect_start_to_goal=False, goal_sample_rate=0.2)
    result = planner.solve(iteration_limit(2000))
    assert result.solved and result.iterations < 2000
    assert planner.goal_vertex >= 0 and result.goal_name == problem.goal_region.names[result.goal_index]


def test_invalid_members_are_skipped_and_all_invalid_is_an_invalid_goal():
    problem, primitives, _ = disc_world()
    inside_disc = [0.0, 0.0]  # the unit disc at the origin
    region = GoalRegion([inside_disc, [2.5, 0.0], [2.5, 1.5]], ("blocked", "east", "north_east"))
    with_blocked = PlanningProblem.with_goal_region(problem.start, region, problem.lower, problem.upper)
    assert np.array_equal(with_blocked.goal, inside_disc)  # nearest to the start, but in collision
    for planner_class in PLANNERS:
        result = planner_class(with_blocked, primitives, rng=2).solve(budget(planner_class))
        assert result.solved and result.goal_name in ("east", "north_east"), planner_class
        assert np.array_equal(result.path[-1], region.states[result.goal_index])
    all_blocked = PlanningProblem.with_goal_region(
        problem.start, GoalRegion([[0.0, 0.0], [0.2, 0.1]], ("a", "b")), problem.lower, problem.upper)
    for planner_class in PLANNERS:
        result = planner_class(all_blocked, primitives, rng=2).solve(budget(planner_class))
        assert result.status is Status.INVALID_GOAL
        assert result.message == "every goal region member is invalid (in collision or out of bounds): a, b"


# -- the informed set of a goal region -----------------------------------------------------------
def test_the_informed_ellipse_uses_the_nearest_member():
    problem, primitives = wall_world()
    planner = InformedRRTStar(problem, primitives, rng=4, connect_start_to_goal=False, expand_dist=0.5,
                              radius_rule="gamma", sample_free=True, sample_batch=64)
    result = planner.solve(iteration_limit(800))
    assert result.solved and result.goal_name == "far"
    informed = planner.informed
    near, far = problem.goal_region.states
    # c_min, the foci and R_align belong to the member nearest to the start ("near", 1 away) ...
    assert informed.c_min == pytest.approx(1.0) and np.array_equal(informed.goal, near)
    assert planner.c_min == pytest.approx(1.0)
    assert informed.r_align[:, 0] == pytest.approx([1.0, 0.0])
    # ... each state is judged by its nearest member: f(x) = ‖x − start‖ + min_k ‖g_k − x‖
    rng = np.random.default_rng(9)
    samples = informed.sample_many(rng, 4000)
    f_near = np.linalg.norm(samples - problem.start, axis=1) + np.linalg.norm(samples - near, axis=1)
    f_far = np.linalg.norm(samples - problem.start, axis=1) + np.linalg.norm(samples - far, axis=1)
    assert np.all(np.minimum(f_near, f_far) <= planner.best_cost * (1 + 1e-9))
    # so the set is the union of one ellipse per member: it holds samples that only the ellipse
    # about "far" contains, and samples that only the one about "near" contains (as far as the
    # heuristic knows, a path round the wall to "near" could still be cheaper)
    assert np.any(f_near > planner.best_cost) and np.any(f_far > planner.best_cost)
    # the buffered free samples and the pruning obey the same nearest-member test
    assert informed.contains(planner.free_samples).all()
    prune_keeps_what_the_region_heuristic_keeps(
        planner, lambda q: np.minimum(np.linalg.norm(q - near, axis=1), np.linalg.norm(q - far, axis=1)),
        lambda q: np.linalg.norm(q - far, axis=1))  # the reached member alone would prune more


def test_the_union_of_member_ellipses_is_sampled_uniformly():
    # two overlapping ellipses in a box large enough that no sample is dropped at the bounds
    space = euclidean_space([-20, -20], [20, 20])
    start, goals = np.array([0.0, 0.0]), np.array([[2.0, 0.0], [0.0, 1.5]])
    sampler = InformedSampler(space, start, goals)
    assert sampler.c_min == pytest.approx(1.5) and np.array_equal(sampler.goal, goals[1])
    sampler.update(2.6)
    rng = np.random.default_rng(0)
    x = sampler.sample_many(rng, 60000)
    assert in_informed_set(x, start, goals, 2.6).all()
    # reference: uniform samples of a box around both ellipses, kept when inside the union
    box = rng.uniform([-1.5, -1.5], [3.0, 2.5], (400000, 2))
    reference = box[in_informed_set(box, start, goals, 2.6)]

    def in_both(q):
        return in_informed_set(q, start, goals[:1], 2.6) & in_informed_set(q, start, goals[1:], 2.6)

    assert np.mean(in_both(x)) == pytest.approx(np.mean(in_both(reference)), abs=0.01)
    assert x.mean(axis=0) == pytest.approx(reference.mean(axis=0), abs=0.02)
    # and the measure is bounded by the two ellipses' sum (not the union's smaller area)
    total = phs_measure(2.6, 2.0, 2) + phs_measure(2.6, 1.5, 2)
    assert sampler.measure() == pytest.approx(total)
    # a member farther than c_best contributes nothing
    sampler.update(1.9)
    assert sampler.measure() == pytest.approx(phs_measure(1.9, 1.5, 2))
    assert in_informed_set(sampler.sample_many(rng, 2000), start, goals[1:], 1.9).all()


# -- a tolerance ball ----------------------------------------------------------------------------
@pytest.mark.parametrize("planner_class", PLANNERS)
def test_a_tolerance_ball_goal_is_reached_inside_the_ball(planner_class):
    problem, primitives, _ = disc_world()
    ball = GoalRegion.ball([2.5, 0.0], 0.5)
    problem = PlanningProblem.with_goal_region(problem.start, ball, problem.lower, problem.upper)
    kwargs = {} if planner_class is PRM else dict(connect_start_to_goal=False)
    planner = planner_class(problem, primitives, rng=6, **kwargs)
    result = planner.solve(budget(planner_class))
    assert result.solved and result.goal_name == "goal" and result.goal_index == 0
    assert np.linalg.norm(result.path[-1] - [2.5, 0.0]) <= 0.5 + 1e-9
    assert result.cost >= 5.0 - 0.5  # no path into the ball is shorter than d(start, centre) − τ
    if planner_class is InformedRRTStar:
        informed = planner.informed
        assert informed.transverse_diameter == pytest.approx(planner.best_cost + 0.5)
        rng = np.random.default_rng(1)
        f = lambda q: (np.linalg.norm(q - problem.start, axis=1)  # noqa: E731
                       + np.linalg.norm(q - [2.5, 0.0], axis=1))
        assert np.all(f(informed.sample_many(rng, 2000)) <= planner.best_cost + 0.5 + 1e-9)
        # pruning keeps every vertex that might still enter the ball more cheaply
        prune_keeps_what_the_region_heuristic_keeps(
            planner, lambda q: np.maximum(np.linalg.norm(q - [2.5, 0.0], axis=1) - 0.5, 0.0),
            lambda q: np.linalg.norm(q - [2.5, 0.0], axis=1))


# -- the arm: all IK branches of one tool position -----------------------------------------------
@pytest.fixture(scope="module")
def arm():
    robot = load_robot()
    target = robot.tool_positions(robot.named_states["arm_ready"])[0]
    return robot, target, tool_ik(target, robot)


@pytest.mark.parametrize("planner_class", PLANNERS)
def test_the_arm_plans_to_the_ik_branches_of_a_tool_position(arm, planner_class):
    robot, target, ik = arm
    setup = make_arm_setup("sparse", start=[0, 0, 0], goal="arm_ready")
    free = setup.checker.valid(ik.configurations)
    assert len(ik.solutions) == 4 and free.all()
    region = GoalRegion(ik.configurations, ik.branches)
    problem = PlanningProblem.with_goal_region([0, 0, 0], region, robot.lower, robot.upper)
    result = planner_class(problem, setup.primitives, rng=1).solve(budget(planner_class, 300))
    assert result.solved and result.goal_name in ik.branches
    end = result.path[-1]
    assert np.array_equal(end, ik.solution(result.goal_name).q)
    assert np.linalg.norm(robot.tool_positions(end)[0] - target) <= 1e-9
    if planner_class is InformedRRTStar:
        # the straight line to the nearest branch is free: the optimum, at once, and cheaper than
        # the single goal arm_ready (2.1497 rad) the lab plans to
        nearest = np.linalg.norm(ik.configurations, axis=1).min()
        assert result.goal_name == "shoulder_right/elbow_up" and result.iterations == 0
        assert result.cost == pytest.approx(nearest) and result.cost < 2.14


def test_the_arm_skips_the_branch_in_collision(arm):
    robot, _, _ = arm
    target = robot.tool_positions([2.0, -0.75, -1.0])[0]
    ik = tool_ik(target, robot)
    setup = make_arm_setup("dense", start=[0, 0, 0], goal=[2.0, -0.75, -1.0])
    free = setup.checker.valid(ik.configurations)
    assert free.tolist() == [True, True, True, False]  # shoulder_right/elbow_down hits a post
    region = GoalRegion(ik.configurations, ik.branches)
    problem = PlanningProblem.with_goal_region([0, 0, 0], region, robot.lower, robot.upper)
    result = RRT(problem, setup.primitives, rng=2).solve(iteration_limit(2000))
    assert result.solved and result.goal_name != "shoulder_right/elbow_down"
    assert setup.checker.valid(result.path).all()
