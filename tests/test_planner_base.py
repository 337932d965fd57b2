"""The planner base (core/planner.py): one solve template, clear(), the attempt policy, and the
defaults every planner derives from the space (issue 11 item 3, issue 12 item 1)."""
import math

import numpy as np
import pytest

from core_scenes import disc_world, walled_world
from robot_3r_planners.core import (PRM, RRT, InformedRRTStar, Planner, PlanningAttempts, PlanningProblem, PRMStar,
                                    RRTConnect, RRTStar, Status, default_range, iteration_limit, make_primitives,
                                    rrt_star_gamma, torus_space)

PLANNERS = [RRT, RRTStar, InformedRRTStar, PRM, PRMStar, RRTConnect]


def _limit(planner_class, n=3000):
    return iteration_limit(20 if planner_class in (PRM, PRMStar) else n)


@pytest.mark.parametrize("planner_class", PLANNERS)
def test_every_planner_runs_the_one_solve_template(planner_class):
    problem, primitives, _ = disc_world()
    planner = planner_class(problem, primitives, rng=3)
    assert isinstance(planner, Planner)
    result = planner.solve(_limit(planner_class))
    assert result.solved and result.status is Status.EXACT_SOLUTION and result.message
    np.testing.assert_allclose(result.path[0], problem.start)
    np.testing.assert_allclose(result.path[-1], problem.goal)
    assert result.cost == pytest.approx(sum(np.linalg.norm(np.diff(result.path, axis=0), axis=1)), rel=1e-9)
    assert result.iterations >= result.iterations_first_solution >= 0
    assert result.cost <= result.cost_first_solution + 1e-12
    assert result.state_checks > 0 and result.motion_checks > 0 and result.graph_states >= 2
    assert result.progress and result.progress[-1][1] == result.iterations
    assert result.progress[-1][2] == pytest.approx(planner.best_cost)
    assert planner.total_iterations == result.iterations


@pytest.mark.parametrize("planner_class", PLANNERS)
def test_invalid_start_and_goal_are_refused_by_the_template(planner_class):
    problem, primitives, _ = disc_world()
    inside = PlanningProblem(start=[0.0, 0.0], goal=problem.goal, lower=problem.lower, upper=problem.upper)
    result = planner_class(inside, primitives, rng=0).solve(iteration_limit(10))
    assert result.status is Status.INVALID_START and result.iterations == 0 and result.path is None
    assert result.message == "start configuration is invalid (in collision or out of bounds)"
    blocked = PlanningProblem(start=problem.start, goal=[0.0, 0.0], lower=problem.lower, upper=problem.upper)
    result = planner_class(blocked, primitives, rng=0).solve(iteration_limit(10))
    assert result.status is Status.INVALID_GOAL and not result.solved
    assert "goal configuration is invalid" in result.message


@pytest.mark.parametrize("planner_class", PLANNERS)
def test_timeout_has_no_path_and_says_why(planner_class):
    problem, primitives, _ = walled_world()
    result = planner_class(problem, primitives, rng=0).solve(iteration_limit(0))
    assert result.status is Status.TIMEOUT and result.path is None and math.isinf(result.cost)
    assert result.message == "no solution before the termination condition (timeout)"


@pytest.mark.parametrize("planner_class", PLANNERS)
def test_clear_forgets_the_search_and_the_next_solve_starts_again(planner_class):
    problem, primitives, _ = disc_world()
    planner = planner_class(problem, primitives, rng=5)
    fresh_size = planner.graph_size()
    assert planner.solve(_limit(planner_class)).solved and math.isfinite(planner.best_cost)
    assert planner.graph_size() != fresh_size
    planner.clear()
    assert planner.graph_size() == fresh_size
    assert math.isinf(planner.best_cost) and planner.total_iterations == 0 and planner.rewires == 0
    again = planner.solve(_limit(planner_class))
    assert again.solved and again.iterations > 0  # searched again, not the old solution returned


def test_same_seed_same_path_through_the_base():
    problem, primitives, _ = disc_world()
    for planner_class in (RRT, RRTStar, RRTConnect):
        a = planner_class(problem, primitives, rng=9).solve(iteration_limit(400))
        b = planner_class(problem, primitives, rng=np.random.default_rng(9)).solve(iteration_limit(400))
        assert a.solved and np.array_equal(a.path, b.path) and a.iterations == b.iterations


# -- the attempt policy ------------------------------------------------------------------------------

def test_attempts_plan_again_after_a_failure_and_stop_at_the_first_path():
    problem, primitives, _ = disc_world()
    attempts = PlanningAttempts(max_attempts=5, stop_if_plan_found=True,
                                lower_bound=primitives.distance(problem.start, problem.goal))
    made = []

    def make_planner(attempt):  # attempt 1 gets no iteration (the line is blocked); attempt 2 has 3000
        made.append(attempt)
        return RRT(problem, primitives, rng=attempt)

    limits = iter([iteration_limit(0), iteration_limit(3000), iteration_limit(3000)])
    best = attempts.run(make_planner, lambda: next(limits))
    assert made == [1, 2] and attempts.attempt == 2 and attempts.done
    assert not attempts.results[0].solved and attempts.results[1].solved
    assert best is attempts.best is attempts.first is attempts.results[1]


def test_attempts_keep_the_cheapest_path_and_stop_at_the_limit():
    problem, primitives, _ = disc_world()
    attempts = PlanningAttempts(max_attempts=3, stop_if_plan_found=False,
                                lower_bound=primitives.distance(problem.start, problem.goal))
    best = attempts.run(lambda k: RRT(problem, primitives, rng=10 + k), lambda: iteration_limit(3000))
    assert attempts.attempt == 3 and len(attempts.results) == 3 and all(r.solved for r in attempts.results)
    assert best.cost == min(r.cost for r in attempts.results)
    assert attempts.first is attempts.results[0] and not attempts.optimal


def test_attempts_stop_once_the_straight_line_lower_bound_is_reached():
    problem, primitives, _ = disc_world()
    free = PlanningProblem(start=[-2.5, 2.5], goal=[2.5, 2.5], lower=problem.lower, upper=problem.upper)
    attempts = PlanningAttempts(max_attempts=5, stop_if_plan_found=False,
                                lower_bound=primitives.distance(free.start, free.goal))
    attempts.run(lambda k: RRTStar(free, primitives, rng=k), lambda: iteration_limit(100))
    assert attempts.attempt == 1 and attempts.optimal and attempts.done
    assert attempts.best.num_waypoints == 2


def test_attempts_record_says_whether_the_path_improved():
    problem, primitives, _ = disc_world()
    attempts = PlanningAttempts(max_attempts=4, stop_if_plan_found=False)
    failed = RRT(problem, primitives, rng=0).solve(iteration_limit(0))
    assert attempts.begin() == 1 and attempts.record(failed) is False and attempts.best is None
    assert not attempts.done
    result = RRT(problem, primitives, rng=1).solve(iteration_limit(3000))
    attempts.begin()
    assert attempts.record(result) is True and attempts.record(result) is False  # not cheaper
    with pytest.raises(ValueError, match="max_attempts"):
        PlanningAttempts(max_attempts=0)


# -- defaults derived from the problem (issue 12 item 1) ---------------------------------------------

ARM_EXTENT = math.sqrt(3) * 6.28  # the URDF limits ±3.14 rad on 3 joints
ARM_RANGE = 0.2 * ARM_EXTENT  # 2.1755 rad


@pytest.fixture(scope="module")
def arm():
    from robot_3r_planners.arm_problem import arm_primitives, arm_problem
    return arm_problem([0.0, 0.0, 0.0], "arm_ready"), arm_primitives(None)


def test_defaults_are_computed_from_the_arm_space(arm):
    problem, primitives = arm
    space = primitives.space
    assert space.maximum_extent == pytest.approx(ARM_EXTENT, rel=1e-12)
    assert default_range(space) == pytest.approx(ARM_RANGE, rel=1e-12) == pytest.approx(2.17546, abs=1e-5)
    for planner_class in (RRT, RRTStar, InformedRRTStar, RRTConnect):
        planner = planner_class(problem, primitives, rng=0)
        assert planner.expand_dist == pytest.approx(ARM_RANGE, rel=1e-12), planner_class
        assert planner.resolved_settings().expand_dist == planner.expand_dist
        assert planner.settings.expand_dist is None  # derived, not written into the settings
    rrt = RRT(problem, primitives, rng=0)
    assert rrt.goal_connect_dist == rrt.expand_dist
    assert (rrt.sampler.rate, rrt.sampler.sigma) == (0.05, 0.0)  # OMPL's goal_bias, the goal itself
    star = RRTStar(problem, primitives, rng=0)
    assert star.settings.radius_rule == "gamma" and star.sample_free and star.settings.sample_batch == 32
    assert (star.goal_biased.rate, star.goal_biased.sigma) == (0.05, 0.05)  # ε as OMPL, σ the lab's eq. (2)
    # γ = 1.1 (2 (1 + 1/3) μ(X) / ζ_3)^(1/3), μ(X) = 6.28³, ζ_3 = 4π/3
    gamma = 1.1 * (2 * (4 / 3) * 6.28 ** 3 / (4 * math.pi / 3)) ** (1 / 3)
    assert rrt_star_gamma(3, space.measure) == pytest.approx(gamma, rel=1e-12) == pytest.approx(5.9426, abs=1e-4)
    assert star.near_radius() == pytest.approx(ARM_RANGE)  # n = 2: r is capped at η
    for _ in range(998):  # n = |V| + 1 = 1000
        star.tree.add(problem.start, 0, 0.0)
    expected = gamma * (math.log(1000) / 1000) ** (1 / 3)
    assert star.near_radius() == pytest.approx(expected, rel=1e-12) == pytest.approx(1.1318, abs=1e-4)


def test_defaults_follow_the_space_not_the_problem_numbers():
    problem, primitives, _ = disc_world()  # the square [-3, 3]²: extent 6√2
    assert RRTStar(problem, primitives, rng=0).expand_dist == pytest.approx(0.2 * 6 * math.sqrt(2))
    torus = make_primitives(torus_space(2))
    wrapped = PlanningProblem(start=[0.0, 0.0], goal=[1.0, 1.0], lower=torus.space.lower, upper=torus.space.upper)
    assert RRT(wrapped, torus, rng=0).expand_dist == pytest.approx(0.2 * math.pi * math.sqrt(2))  # half a turn


def test_explicit_settings_override_the_derived_defaults(arm):
    problem, primitives = arm
    lab = RRTStar(problem, primitives, rng=0, expand_dist=0.3, radius_rule="lab", connect_circle_dist=20.0,
                  use_goal_biased_sampling=False, goal_connect_dist=0.5)
    assert lab.expand_dist == 0.3 and lab.goal_connect_dist == 0.5 and lab.goal_biased is None
    assert not lab.sample_free  # the lab's rule: q_rand from the whole box, as the lab's planner
    assert lab.near_radius() == 0.3
    for _ in range(98):
        lab.tree.add(problem.start, 0, 0.0)
    assert lab.near_radius() == pytest.approx(min(20.0 * (math.log(100) / 100) ** (1 / 3), 0.3))
    assert RRTStar(problem, primitives, rng=0, radius_rule="lab", sample_free=True).sample_free
    assert not RRTStar(problem, primitives, rng=0, sample_free=False).sample_free
    assert RRT(problem, primitives, rng=0, expand_dist=0.7).expand_dist == 0.7
    assert RRTConnect(problem, primitives, rng=0, expand_dist=0.4).resolved_settings().expand_dist == 0.4


def test_the_planner_nodes_pass_the_lab_settings_explicitly(arm):
    from robot_3r_planners import params as pp
    from robot_3r_planners.nodes.planner_node import make_sampling_planner, rrt_star_settings

    problem, primitives = arm
    for variant in (pp.SAMPLING, pp.INFORMED):
        params = pp.default_params(variant)
        settings = rrt_star_settings(params)
        assert settings.expand_dist == params.rrts_expand_dist == 0.3
        assert settings.radius_rule == "lab" and settings.connect_circle_dist == params.rrts_connect_circle_dist
        assert settings.sample_free is False
        assert settings.use_goal_biased_sampling == params.use_goal_biased_sampling
        planner = make_sampling_planner(problem.start, problem.goal, problem.lower, problem.upper, primitives,
                                        params, np.random.default_rng(0), informed=variant == pp.INFORMED)
        assert planner.expand_dist == 0.3 and not planner.sample_free
    rrt = make_sampling_planner(problem.start, problem.goal, problem.lower, problem.upper, primitives,
                                pp.default_params(pp.SAMPLING, planning_algorithm="rrt"), np.random.default_rng(0))
    assert isinstance(rrt, RRT) and rrt.expand_dist == 0.3 and rrt.goal_connect_dist == 0.3
