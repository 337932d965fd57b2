"""The planner base (core/planner.py): one solve template, clear(), the attempt policy, and the
defaults every planner derives from the space (issue 11 item 3, issue 12 item 1)."""
import math

import numpy as np
import pytest

from core_scenes import disc_world, walled_world
from robot_3r_planners.core import (PRM, RRT, InformedRRTStar, Planner, PlanningAttempts, PlanningProblem, PRMStar,
                                    RRTConnect, RRTStar, Status, default_range, iteration_limit, make_primitives,
                                    rrt_star_gamma, rrt_star_radius)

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
