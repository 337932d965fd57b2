"""RRT-Connect in the planning core (Kuffner & LaValle 2000): start-to-goal paths, valid at a 10x
finer resolution, reproducible per seed, stopped by its termination condition, goal regions."""
import math

import numpy as np
import pytest

from core_scenes import box_checker, cluttered_world, disc_world, walled_world
from robot_3r_planners.arm_problem import make_arm_setup
from robot_3r_planners.core import (GoalRegion, PlanningProblem, RRTConnect, RRTConnectSettings, Status,
                                    euclidean_space, iteration_limit, make_primitives, path_cost, time_limit,
                                    torus_space)
from robot_3r_planners.core.rrt_connect import ExtendStatus
from robot_3r_planners.core.tree import NO_PARENT

DENSE_GOALS = {"G1": [-1.5, 1.5, 0.0], "G2": [2.0, -0.75, -1.0], "G3": [-3.0, -1.25, -0.5]}


def fine_primitives(primitives, check, factor=10):
    """The same space with the exact obstacles, edges checked `factor` times finer."""
    return make_primitives(primitives.space, valid_batch=check, resolution=primitives.resolution / factor,
                           step_norm=primitives.step_norm)


def assert_tree_edges_valid(tree, primitives, max_edge):
    for child, parent in enumerate(tree.parent):
        if parent == NO_PARENT:
            continue
        a, b = tree.state(parent), tree.state(child)
        assert primitives.distance(a, b) <= max_edge + 1e-9
        assert primitives.is_motion_valid(a, b)


@pytest.mark.parametrize("world", [disc_world, cluttered_world])
def test_paths_run_start_to_goal_and_pass_the_ten_times_finer_recheck(world):
    problem, primitives, check = world()
    fine = fine_primitives(primitives, check)
    for seed in range(5):
        planner = RRTConnect(problem, primitives, rng=seed)
        result = planner.solve(iteration_limit(5000))
        assert result.status is Status.EXACT_SOLUTION and result.solved, seed
        np.testing.assert_array_equal(result.path[0], problem.start)
        np.testing.assert_array_equal(result.path[-1], problem.goal)
        assert fine.path_valid(result.path), seed
        assert result.cost == pytest.approx(path_cost(result.path, primitives.distance))
        assert result.cost_first_solution == result.cost and result.time_first_solution <= result.time
        assert result.goal_name == "goal" and result.goal_index == 0
        # both trees hold only valid edges of at most η; the counters add up
        for tree in (planner.start_tree, planner.goal_tree):
            assert_tree_edges_valid(tree, primitives, planner.expand_dist)
        assert result.graph_states == len(planner.start_tree) + len(planner.goal_tree)
        assert result.graph_motions == result.graph_states - 2
        assert result.motion_checks > 0 and result.state_checks >= result.motion_checks
        assert 1 <= result.iterations == result.iterations_first_solution


def test_range_defaults_to_a_fifth_of_the_maximum_extent_and_can_be_set():
    problem, primitives, _ = disc_world()
    planner = RRTConnect(problem, primitives, rng=0)
    assert planner.expand_dist == pytest.approx(0.2 * math.hypot(6.0, 6.0))  # OMPL's range default
    assert RRTConnect(problem, primitives, rng=0, expand_dist=0.25).expand_dist == 0.25
    settings = RRTConnectSettings(expand_dist=0.5, connect_start_to_goal=False)
    assert RRTConnect(problem, primitives, settings).settings == settings
    with pytest.raises(ValueError, match="expand_dist"):
        RRTConnectSettings(expand_dist=0.0)
    with pytest.raises(ValueError, match="expand_dist"):
        RRTConnect(problem, primitives, expand_dist=math.nan)


def test_same_seed_same_path_other_seed_other_tree():
    problem, primitives, _ = cluttered_world()
    first = RRTConnect(problem, primitives, rng=3).solve(iteration_limit(5000))
    again = RRTConnect(problem, primitives, rng=3).solve(iteration_limit(5000))
    other = RRTConnect(problem, primitives, rng=4).solve(iteration_limit(5000))
    np.testing.assert_array_equal(first.path, again.path)
    assert first.iterations == again.iterations and first.graph_states == again.graph_states
    assert not (first.path.shape == other.path.shape and np.array_equal(first.path, other.path))


def test_impossible_problem_ends_at_the_termination_condition():
    problem, primitives, _ = walled_world()
    result = RRTConnect(problem, primitives, rng=0).solve(iteration_limit(300))
    assert result.status is Status.TIMEOUT and not result.solved and result.path is None
    assert result.iterations == 300 and "timeout" in result.message
    assert math.isinf(result.cost) and math.isnan(result.time_first_solution)
    timed = RRTConnect(problem, primitives, rng=0).solve(time_limit(0.3))
    assert timed.status is Status.TIMEOUT and timed.iterations > 0
    assert timed.time < 10.0  # generous: it stops soon after 0.3 s even on a loaded machine


def test_invalid_start_and_goal_are_reported():
    problem, primitives, _ = disc_world()
    inside = PlanningProblem(start=[0.0, 0.0], goal=problem.goal, lower=problem.lower, upper=problem.upper)
    assert RRTConnect(inside, primitives, rng=0).solve(iteration_limit(10)).status is Status.INVALID_START
    blocked = PlanningProblem(start=problem.start, goal=[0.0, 0.0], lower=problem.lower, upper=problem.upper)
    result = RRTConnect(blocked, primitives, rng=0).solve(iteration_limit(10))
    assert result.status is Status.INVALID_GOAL and "goal configuration is invalid" in result.message


def test_direct_edge_and_the_named_steps():
    space = euclidean_space([-3, -3], [3, 3])
    primitives = make_primitives(space, resolution=0.05)
    problem = PlanningProblem(start=[-1.0, 0.0], goal=[1.0, 0.0], lower=space.lower, upper=space.upper)
    result = RRTConnect(problem, primitives, rng=0).solve(iteration_limit(10))
    assert result.iterations == 0 and result.num_waypoints == 2 and result.cost == pytest.approx(2.0)
    # without the direct edge: EXTEND advances by η, CONNECT reaches in steps of η
    planner = RRTConnect(problem, primitives, rng=0, expand_dist=0.5, connect_start_to_goal=False)
    planner._root_goal_tree(np.array([0]))
    status, i = planner.extend(planner.start_tree, np.array([1.0, 0.0]))
    assert status is ExtendStatus.ADVANCED and np.allclose(planner.start_tree.state(i), [-0.5, 0.0])
    status, j = planner.connect(planner.goal_tree, planner.start_tree.state(i))
    assert status is ExtendStatus.REACHED and len(planner.goal_tree) == 4  # 1 → 0.5 → 0 → -0.5
    np.testing.assert_allclose(planner.goal_tree.state(j), [-0.5, 0.0])
    path, member = planner.path(planner.start_tree, i, planner.goal_tree, j)
    np.testing.assert_allclose(path, [[-1, 0], [-0.5, 0], [0, 0], [0.5, 0], [1, 0]])
    assert member == 0
    # a wall stops CONNECT part-way: Advanced, with the valid prefix added
    walled = make_primitives(space, valid_batch=box_checker([[0.1, -1.0]], [[0.2, 1.0]]), resolution=0.05)
    planner = RRTConnect(problem, walled, rng=0, expand_dist=0.5, connect_start_to_goal=False)
    planner._root_goal_tree(np.array([0]))
    status, k = planner.connect(planner.start_tree, np.array([1.0, 0.0]))
    assert status is ExtendStatus.ADVANCED and len(planner.start_tree) == 3
    np.testing.assert_allclose(planner.start_tree.state(k), [0.0, 0.0])
    status, k = planner.extend(planner.start_tree, np.array([1.0, 0.0]))
    assert status is ExtendStatus.TRAPPED and k == -1


def test_goal_region_grows_one_goal_tree_root_per_valid_member():
    space = euclidean_space([-3, -3], [3, 3])
    walls = box_checker([[0.4, -2.5], [-0.6, -2.5]], [[0.6, 2.5], [-0.4, 2.5]], 0.01)
    primitives = make_primitives(space, valid_batch=walls, resolution=0.02)
    # "right" and "left" each behind a wall, "inside" in a wall (invalid: no root)
    region = GoalRegion([[1.0, 0.0], [-1.0, 0.0], [0.5, 0.0]], ("right", "left", "inside"))
    problem = PlanningProblem.with_goal_region([0.0, 0.0], region, space.lower, space.upper)
    reached = set()
    for seed in range(8):
        planner = RRTConnect(problem, primitives, rng=seed)
        result = planner.solve(iteration_limit(5000))
        assert result.solved, seed
        assert sorted(planner.root_member.values()) == [0, 1]
        assert result.goal_name in ("right", "left")
        np.testing.assert_array_equal(result.path[-1], region.states[result.goal_index])
        np.testing.assert_array_equal(result.path[0], problem.start)
        assert primitives.path_valid(result.path)
        assert result.graph_motions == result.graph_states - 3  # one start root, two goal roots
        reached.add(result.goal_name)
    assert reached == {"right", "left"}  # the forest lets either member's branch connect first


def test_torus_paths_take_the_short_way_round():
    space = torus_space(2)
    primitives = make_primitives(space, valid_batch=box_checker([[-0.2, -4.0]], [[0.2, 4.0]]), resolution=0.02)
    problem = PlanningProblem(start=[-2.8, 0.0], goal=[2.8, 0.0], lower=space.lower, upper=space.upper)
    result = RRTConnect(problem, primitives, rng=1).solve(iteration_limit(2000))
    assert result.solved and result.cost == pytest.approx(2 * math.pi - 5.6, abs=1e-9)  # across ±π


@pytest.mark.parametrize("goal_name", sorted(DENSE_GOALS))
def test_dense_arm_paths_pass_the_ten_times_finer_recheck(goal_name):
    setup = make_arm_setup("dense", start=[0, 0, 0], goal=DENSE_GOALS[goal_name], clearance=0.1, resolution=0.1)
    fine = make_primitives(setup.primitives.space, valid_batch=setup.checker.valid, resolution=0.01, step_norm="max")
    for seed in (0, 1, 2):
        result = RRTConnect(setup.problem, setup.primitives, rng=seed).solve(iteration_limit(3000))
        assert result.solved, (goal_name, seed)
        np.testing.assert_array_equal(result.path[0], [0.0, 0.0, 0.0])
        np.testing.assert_array_equal(result.path[-1], DENSE_GOALS[goal_name])
        assert fine.path_valid(result.path), (goal_name, seed)


def test_benchmark_runs_ours_rrt_connect():
    from robot_3r_planners.bench.runner import (FIRST_SOLUTION_PLANNERS, OURS, Task, build_setup,
                                                expand_planner_names, load_problem, run_task, PROBLEMS_DIR)

    assert "ours.RRTConnect" in OURS and "ours.RRTConnect" in FIRST_SOLUTION_PLANNERS
    assert expand_planner_names(["ours.RRTConnect"]) == ["ours.RRTConnect"]
    setup = build_setup(load_problem(PROBLEMS_DIR / "dense_g2.yaml"))
    record = run_task(Task(problem="dense_g2", planner="ours.RRTConnect", time_limit=10.0, seed=0), setup)
    assert record["solved"] and record["correct_solution_strict"], record.get("message")
    assert record["planner"] == "ours.RRTConnect"


def test_bisection_order_visits_every_state_once_end_first():
    from robot_3r_planners.core.problem import bisection_order

    assert bisection_order(1).tolist() == [0]
    assert bisection_order(4).tolist() == [3, 1, 0, 2]  # the end, t = 1/2, then 1/4 and 3/4
    for n in range(1, 40):
        order = bisection_order(n)
        assert sorted(order.tolist()) == list(range(n)) and order[0] == n - 1


@pytest.mark.parametrize("goal_name", ["G1", "G3"])
def test_probing_edges_first_never_changes_an_answer(goal_name):
    """The probe checks states the validator checks too: same answers, with probe 0 or 4."""
    setup = make_arm_setup("dense", start=[0, 0, 0], goal=DENSE_GOALS[goal_name], clearance=0.1, resolution=0.1)
    primitives = setup.primitives
    rng = np.random.default_rng(7)
    starts = rng.uniform(-3.14, 3.14, (300, 3))
    starts = starts[primitives.valid(starts)][:120]
    ends = np.array([primitives.steer(a, b, 2.175) for a, b in zip(starts, rng.uniform(-3.14, 3.14, (120, 3)))])
    whole = primitives.motions_valid(starts, ends)
    assert 0 < whole.sum() < len(whole)  # both kinds of edges are tested
    before = primitives.state_checks
    np.testing.assert_array_equal(primitives.motions_valid(starts, ends, probe=4), whole)
    assert primitives.state_checks - before > 0
    passed = primitives.probe_motions(starts, ends, 4)
    assert passed[whole].all()  # a free edge always passes the probe
    assert (~passed).sum() > 0  # and the probe alone rejects some blocked ones


def test_the_probe_gives_the_same_search_with_fewer_checked_states():
    """Same seed, probe 0 or 4: the same iterations and path (only the checker's work differs)."""
    setup = make_arm_setup("dense", start=[0, 0, 0], goal=DENSE_GOALS["G3"], clearance=0.1, resolution=0.1)
    fewer = 0
    for seed in range(4):
        whole = RRTConnect(setup.problem, setup.primitives, rng=seed, probe=0).solve(iteration_limit(3000))
        probed = RRTConnect(setup.problem, setup.primitives, rng=seed).solve(iteration_limit(3000))
        assert whole.solved and probed.solved
        assert probed.iterations == whole.iterations
        np.testing.assert_array_equal(probed.path, whole.path)
        fewer += probed.state_checks < whole.state_checks
    assert fewer >= 3
    with pytest.raises(ValueError):
        RRTConnectSettings(probe=-1)


@pytest.mark.parametrize("world", [disc_world, cluttered_world])
def test_extend_batch_one_is_the_papers_iteration_and_three_still_meets(world):
    """extend_batch 1: the same trees as the paper's loop (RANDOM_CONFIG, EXTEND, CONNECT, SWAP)
    replayed by hand on the same seed; extend_batch 3 (the default) finds start-to-goal paths."""
    problem, primitives, check = world()
    for seed in range(3):
        planner = RRTConnect(problem, primitives, rng=seed, extend_batch=1)
        result = planner.solve(iteration_limit(3000))
        replay = RRTConnect(problem, primitives, rng=seed, extend_batch=1)
        replay.solve(iteration_limit(0))  # checks and roots the trees, no iteration
        found = None
        for _ in range(result.iterations):
            status, i_new = replay.extend(replay.tree_a, replay.random_config())
            if status is not ExtendStatus.TRAPPED:
                status, i_other = replay.connect(replay.tree_b, replay.tree_a.state(i_new))
                if status is ExtendStatus.REACHED:
                    found = replay.path(replay.tree_a, i_new, replay.tree_b, i_other)
            replay.swap()
        assert found is not None, seed
        np.testing.assert_array_equal(found[0], result.path)
        np.testing.assert_array_equal(replay.start_tree.states, planner.start_tree.states)
        batched = RRTConnect(problem, primitives, rng=seed).solve(iteration_limit(3000))
        assert batched.solved and planner.settings.extend_batch == 1
        np.testing.assert_array_equal(batched.path[0], problem.start)
        assert fine_primitives(primitives, check).path_valid(batched.path)
