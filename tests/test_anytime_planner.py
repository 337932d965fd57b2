"""The anytime planner of the core (issue 12 item 4): RRT-Connect's first path, simplified, then refined by
(Informed) RRT* seeded with it. Invariants: valid paths at a 10x finer resolution, a cost that never rises,
the first path at RRT-Connect's iteration, informed sampling active from the first path on."""
import math

import numpy as np
import pytest

from core_scenes import cluttered_world, disc_world
from robot_3r_planners.arm_problem import make_arm_setup
from robot_3r_planners.core import (AnytimeInformedRRTStar, AnytimeRRTStar, GoalRegion, PlanningProblem,
                                    RRTConnect, Status, default_range, iteration_limit, make_primitives, path_cost)

DENSE_GOALS = {"G1": [-1.5, 1.5, 0.0], "G2": [2.0, -0.75, -1.0], "G3": [-3.0, -1.25, -0.5]}


def fine_primitives(primitives, check, factor=10):
    return make_primitives(primitives.space, valid_batch=check, resolution=primitives.resolution / factor,
                           step_norm=primitives.step_norm)


def assert_cost_never_rises(result):
    costs = [c for _, _, c in result.progress]
    assert costs, "a solved run records its first path"
    assert all(b <= a + 1e-12 for a, b in zip(costs, costs[1:])), costs
    assert result.cost == pytest.approx(costs[-1])


@pytest.mark.parametrize("cls", [AnytimeRRTStar, AnytimeInformedRRTStar])
@pytest.mark.parametrize("world", [disc_world, cluttered_world])
def test_valid_paths_whose_cost_never_rises(world, cls):
    problem, primitives, check = world()
    fine = fine_primitives(primitives, check)
    for seed in range(3):
        planner = cls(problem, primitives, rng=seed)
        result = planner.solve(iteration_limit(400))
        assert result.status is Status.EXACT_SOLUTION, seed
        np.testing.assert_array_equal(result.path[0], problem.start)
        np.testing.assert_array_equal(result.path[-1], problem.goal)
        assert fine.path_valid(result.path), seed
        assert result.cost == pytest.approx(path_cost(result.path, primitives.distance))
        assert_cost_never_rises(result)
        assert result.cost <= result.cost_first_solution
        # the raw first path is RRT-Connect's; the simplified one is no longer and seeds the tree
        assert planner.simplified_cost <= path_cost(planner.raw_path, primitives.distance) + 1e-12
        assert result.cost <= planner.simplified_cost + 1e-12


def test_continuing_the_search_never_raises_the_cost():
    problem, primitives, check = cluttered_world()
    planner = AnytimeInformedRRTStar(problem, primitives, rng=4)
    costs = []
    for _ in range(6):
        result = planner.solve(iteration_limit(60))
        if result.solved:
            costs.append(result.cost)
            assert fine_primitives(primitives, check).path_valid(result.path)
    assert len(costs) >= 5
    assert all(b <= a + 1e-12 for a, b in zip(costs, costs[1:])), costs


@pytest.mark.parametrize("world", [disc_world, cluttered_world])
def test_first_path_at_rrt_connects_iteration_with_its_path(world):
    """Phase 1 is RRT-Connect on the same rng: the same first path at the same iteration, no later."""
    problem, primitives, _ = world()
    for seed in range(5):
        alone = RRTConnect(problem, primitives, rng=seed).solve(iteration_limit(5000))
        planner = AnytimeRRTStar(problem, primitives, rng=seed)
        result = planner.solve(iteration_limit(alone.iterations + 20))
        assert result.iterations_first_solution == alone.iterations_first_solution, seed
        assert result.cost_first_solution == pytest.approx(alone.cost), seed
        np.testing.assert_array_equal(planner.raw_path, alone.path)


def test_informed_refinement_starts_inside_the_ellipse_of_the_simplified_path():
    problem, primitives, _ = disc_world()
    planner = AnytimeInformedRRTStar(problem, primitives, rng=2)
    result = planner.solve(iteration_limit(1))
    while not result.solved:
        result = planner.solve(iteration_limit(1))
    assert planner.phase == "restart"  # the first restart runs; the tree is seeded already
    informed = planner.informed
    assert informed is not None and informed.active
    assert informed.c_best == pytest.approx(planner.simplified_cost)
    # the seeded tree holds the simplified path, start … goal, its cost the tree's best cost
    assert planner.star.best_cost == pytest.approx(planner.simplified_cost)
    np.testing.assert_array_equal(planner.star.best_path()[0], problem.start)
    np.testing.assert_array_equal(planner.star.best_path()[-1], problem.goal)
    # informed samples from now on lie in the ellipse of that cost
    samples = informed.sample_many(np.random.default_rng(0), 200)
    assert len(samples) and informed.contains(samples).all()
    # the plain-RRT* variant has no informed sampler
    plain = AnytimeRRTStar(problem, primitives, rng=2)
    plain.solve(iteration_limit(200))
    assert plain.informed is None


def test_settings_default_to_the_space_and_can_be_set():
    problem, primitives, _ = disc_world()
    planner = AnytimeInformedRRTStar(problem, primitives, rng=0)
    assert planner.expand_dist == pytest.approx(default_range(primitives.space))
    assert planner.settings.informed is True
    assert planner.resolved_settings().expand_dist == pytest.approx(default_range(primitives.space))
    planner = AnytimeInformedRRTStar(problem, primitives, rng=0, expand_dist=0.5)
    planner.solve(iteration_limit(300))
    assert planner.connect.expand_dist == 0.5 and planner.star.expand_dist == 0.5
    with pytest.raises(ValueError):
        AnytimeRRTStar(problem, primitives, expand_dist=-1.0)


def test_invalid_start_and_goal_region_members():
    problem, primitives, check = disc_world()
    blocked = PlanningProblem(start=[0.0, 0.0], goal=problem.goal, lower=problem.lower, upper=problem.upper)
    assert AnytimeRRTStar(blocked, primitives, rng=0).solve(iteration_limit(10)).status is Status.INVALID_START
    # a region with one member inside an obstacle: that member is dropped, the other is reached
    region = GoalRegion(np.array([[0.0, 0.0], [2.5, 0.0]]), ("inside", "free"))
    problem = PlanningProblem.with_goal_region([-2.5, 0.0], region, problem.lower, problem.upper)
    result = AnytimeInformedRRTStar(problem, primitives, rng=1).solve(iteration_limit(300))
    assert result.solved and result.goal_name == "free" and result.goal_index == 1
    np.testing.assert_array_equal(result.path[-1], [2.5, 0.0])
    assert fine_primitives(primitives, check).path_valid(result.path)


@pytest.mark.parametrize("goal_name", sorted(DENSE_GOALS))
def test_dense_arm_goals_pass_the_ten_times_finer_recheck(goal_name):
    setup = make_arm_setup("dense", start=[0, 0, 0], goal=DENSE_GOALS[goal_name], clearance=0.1, resolution=0.1)
    fine = make_primitives(setup.primitives.space, valid_batch=setup.checker.valid, resolution=0.01,
                           step_norm="max")
    result = AnytimeInformedRRTStar(setup.problem, setup.primitives, rng=0).solve(iteration_limit(150))
    assert result.solved, goal_name
    np.testing.assert_array_equal(result.path[-1], DENSE_GOALS[goal_name])
    assert fine.path_valid(result.path), goal_name
    assert_cost_never_rises(result)
    assert result.cost < result.cost_first_solution  # the simplification alone shortens RRT-Connect's path


def test_benchmark_runs_the_anytime_planner():
    from robot_3r_planners.bench.runner import (OURS, PROBLEMS_DIR, Task, build_setup, expand_planner_names,
                                                load_problem, run_task)

    assert "ours.AnytimeInformedRRTstar" in OURS
    assert expand_planner_names(["ours.AnytimeInformedRRTstar"]) == ["ours.AnytimeInformedRRTstar"]
    setup = build_setup(load_problem(PROBLEMS_DIR / "dense_g2.yaml"))
    record = run_task(Task(problem="dense_g2", planner="ours.AnytimeInformedRRTstar", time_limit=0.5, seed=0,
                           max_iterations=100), setup)
    assert record["solved"] and record["correct_solution_strict"], record.get("message")
    assert record["best_cost"] <= record["cost_first_solution"]
    assert math.isclose(record["settings"]["expand_dist"], 0.2 * math.sqrt(3) * 2 * 3.14, rel_tol=1e-3)


def test_same_seed_same_result_and_reshortened_paths_are_seeded_into_the_tree():
    problem, primitives, check = cluttered_world()
    runs = [AnytimeInformedRRTStar(problem, primitives, rng=5).solve(iteration_limit(300)) for _ in range(2)]
    np.testing.assert_array_equal(runs[0].path, runs[1].path)
    assert runs[0].cost == runs[1].cost and [c for *_, c in runs[0].progress] == [c for *_, c in runs[1].progress]
    planner = AnytimeInformedRRTStar(problem, primitives, rng=5)
    result = planner.solve(iteration_limit(300))
    assert planner.shorten_checks > 0 and planner.refine_checks > 0  # the refinement's paths were shortened
    # the best path is a path of the refinement's tree, valid finely, its cost the reported one
    np.testing.assert_array_equal(planner.star.best_path(), result.path)
    assert fine_primitives(primitives, check).path_valid(result.path)
    assert_cost_never_rises(result)
    # without reshortening the same seed gives the plain refinement, never a cheaper first path
    plain_planner = AnytimeInformedRRTStar(problem, primitives, rng=5, reshorten=False)
    plain = plain_planner.solve(iteration_limit(300))
    assert plain.cost_first_solution == result.cost_first_solution and plain.solved
    assert plain_planner.shorten_checks == 0


def test_restarts_take_turns_with_the_refinement_and_seed_shorter_paths():
    """Restarts: fresh RRT-Connect searches that sample the informed set, in turn with the
    refinement (a restart iteration whenever the restarts have made no more motion checks than
    the refinement); a shorter path found is seeded into the tree, never a longer one."""
    problem, primitives, check = cluttered_world()
    fine = fine_primitives(primitives, check)
    seeded = 0
    for seed in range(3):
        planner = AnytimeInformedRRTStar(problem, primitives, rng=seed)
        assert planner.settings.restarts is None  # no cap: half of the planning work
        result = planner.solve(iteration_limit(1))
        while not result.solved:
            result = planner.solve(iteration_limit(1))
        turns = {"restart": 0, "refine": 0}
        for _ in range(300):
            restarts_so_far = planner.restart_checks
            refinement_so_far = planner.refine_checks - planner.restart_checks
            phase = planner.phase
            turns[phase] += 1
            if phase == "restart":
                assert restarts_so_far <= refinement_so_far
            else:
                assert planner.restart is None or restarts_so_far > refinement_so_far
            result = planner.solve(iteration_limit(1))
            if phase == "refine":  # the refinement's iterations leave the restarts' count alone
                assert planner.restart_checks == restarts_so_far
        assert turns["restart"] > 0 and turns["refine"] > 0, turns
        assert planner.restarts_done >= 2  # restarts end (a path or their limit) and new ones start
        assert fine.path_valid(result.path)
        assert_cost_never_rises(result)
        seeded += planner.restart_paths_seeded
    assert seeded > 0  # on this world some restart found a shorter way
    # a cap: two restarts, then the refinement alone
    planner = AnytimeInformedRRTStar(problem, primitives, rng=0, restarts=2)
    planner.solve(iteration_limit(1500))
    assert planner.restarts_done == 2 and planner.restart is None and planner.phase == "refine"
    checks = planner.restart_checks
    planner.solve(iteration_limit(50))
    assert planner.restart_checks == checks and planner.phase == "refine"
    # restarts=0: straight from the seeded tree to the refinement
    planner = AnytimeInformedRRTStar(problem, primitives, rng=0, restarts=0)
    planner.solve(iteration_limit(200))
    assert planner.restarts_done == 0 and planner.phase == "refine" and planner.restart_checks == 0
    with pytest.raises(ValueError):
        AnytimeInformedRRTStar(problem, primitives, restarts=-1)
