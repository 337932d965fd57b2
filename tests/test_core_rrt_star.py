"""RRT* / Informed RRT*: radius rule, rewiring, progress, path validity, determinism, termination."""
import math

import numpy as np
import pytest

from core_scenes import box_world_3d, cluttered_world, disc_world, walled_world
from robot_3r_planners.core import (InformedRRTStar, PlanningProblem, RRTStar, RRTStarSettings, Status,
                                    any_of, euclidean_space, iteration_limit, make_primitives, path_cost,
                                    rrt_star_gamma, rrt_star_k, rrt_star_radius, time_limit, unit_ball_volume)
from robot_3r_planners.core.sampling import GoalBiasedSampler
from robot_3r_planners.core.tree import NO_PARENT


def test_lab_radius_rule_equals_its_formula():
    for n in (2, 10, 300, 10 ** 5):
        expected = 20.0 * (math.log(n) / n) ** (1 / 3)
        assert rrt_star_radius(n, 3, connect_circle_dist=20.0) == pytest.approx(expected)
        assert rrt_star_radius(n, 3, connect_circle_dist=20.0, max_radius=0.3) == pytest.approx(min(expected, 0.3))
    assert rrt_star_radius(1, 3, connect_circle_dist=20.0, max_radius=0.3) == 0.3
    # with the lab's constant the expand-distance cap always wins below ~10^6 vertices (lab5_facts §4.5)
    assert rrt_star_radius(300, 3, connect_circle_dist=20.0, max_radius=0.3) == 0.3


def test_gamma_radius_rule_equals_its_formula_and_the_worked_numbers():
    mu = (2 * math.pi) ** 3
    gamma = rrt_star_gamma(3, mu, rewire_factor=1.0)
    assert gamma == pytest.approx((2 * (1 + 1 / 3) * mu / unit_ball_volume(3)) ** (1 / 3))
    assert gamma == pytest.approx(5.41, abs=0.01)  # aesthetics.md §5, joints in [−π, π]^3
    assert rrt_star_radius(100, 3, measure=mu) == pytest.approx(2.13, abs=0.01)
    assert rrt_star_radius(1000, 3, measure=mu) == pytest.approx(1.13, abs=0.01)
    assert rrt_star_radius(10 ** 4, 3, measure=mu, max_radius=0.5) == 0.5
    assert rrt_star_k(100, 3) == 294
    with pytest.raises(ValueError):
        rrt_star_radius(10, 3)


def _tree_is_consistent(planner):
    tree, space = planner.tree, planner.primitives.space
    alive = tree.nn.alive
    for v in np.flatnonzero(alive)[1:]:
        p = tree.parent[v]
        assert p != NO_PARENT and alive[p] and v in tree.children[p]
        assert tree.cost[v] == pytest.approx(tree.cost[p] + space.distance(tree.state(p), tree.state(v)), abs=1e-9)
    for v in np.flatnonzero(alive):
        for c in tree.children[v]:
            assert tree.parent[c] == v


@pytest.fixture(scope="module")
def cluttered_run():
    problem, primitives, exact = cluttered_world()
    planner = RRTStar(problem, primitives, rng=3, expand_dist=1.0, radius_rule="gamma")
    result = planner.solve(iteration_limit(1500))
    return problem, primitives, planner, result, exact


def test_rrt_star_rewires_and_keeps_costs_consistent_on_a_cluttered_scene(cluttered_run):
    problem, primitives, planner, result, _ = cluttered_run
    assert result.status is Status.EXACT_SOLUTION
    assert result.rewires > 0
    _tree_is_consistent(planner)
    assert result.graph_states == len(planner.tree) and result.iterations == 1500


def test_best_cost_never_increases(cluttered_run):
    result = cluttered_run[3]
    costs = [c for _, _, c in result.progress]
    iterations = [i for _, i, _ in result.progress]
    assert len(costs) >= 3  # it did improve after the first solution
    assert all(b <= a for a, b in zip(costs, costs[1:]))
    assert iterations == sorted(iterations)
    assert costs[0] == result.cost_first_solution and costs[-1] == result.cost


def test_returned_path_is_free_at_ten_times_finer_resolution(cluttered_run):
    problem, primitives, _, result, exact = cluttered_run
    fine = make_primitives(primitives.space, valid_batch=exact, resolution=primitives.resolution / 10)
    path = result.path
    assert path[0] == pytest.approx(problem.start) and path[-1] == pytest.approx(problem.goal)
    assert fine.path_valid(path)
    assert result.cost == pytest.approx(path_cost(path, primitives.distance))
    assert np.all(np.linalg.norm(np.diff(path, axis=0), axis=1) <= 1.0 + 1e-9)  # ≤ η per edge


@pytest.mark.parametrize("planner_class", [RRTStar, InformedRRTStar])
def test_same_seed_same_path_other_seed_other_path(planner_class):
    def run(seed):
        problem, primitives, _ = disc_world()
        planner = planner_class(problem, primitives, rng=np.random.default_rng(seed), expand_dist=0.5)
        return planner.solve(iteration_limit(400))

    a, b, c = run(42), run(42), run(43)
    assert a.solved and np.array_equal(a.path, b.path) and a.cost == b.cost and a.rewires == b.rewires
    assert not (len(a.path) == len(c.path) and np.allclose(a.path, c.path))


def test_impossible_problem_respects_iteration_and_time_limits():
    problem, primitives, _ = walled_world()
    result = RRTStar(problem, primitives, rng=0).solve(iteration_limit(300))
    assert result.status is Status.TIMEOUT and result.path is None and result.iterations == 300
    start = result.time
    result = InformedRRTStar(problem, primitives, rng=0).solve(any_of(time_limit(0.2), iteration_limit(10 ** 9)))
    assert result.status is Status.TIMEOUT and result.time >= 0.2 and result.iterations > 0 and start >= 0


def test_informed_collapsed_ellipse_does_not_hang():
    # Obstacle-free: the first solution already costs c_min (the case that hangs caelan's rrt_star).
    space = euclidean_space([-1, -1], [1, 1])
    primitives = make_primitives(space)
    problem = PlanningProblem(start=[-0.5, 0], goal=[0.5, 0], lower=space.lower, upper=space.upper)
    result = InformedRRTStar(problem, primitives, rng=0).solve(iteration_limit(50))
    assert result.solved and result.cost == pytest.approx(1.0) and "lower bound" in result.message
    planner = InformedRRTStar(problem, primitives, rng=0, stop_at_lower_bound=False, connect_start_to_goal=False)
    result = planner.solve(iteration_limit(50))
    assert result.iterations == 50 and result.solved and result.cost <= 1.0 + 0.2


def test_start_or_goal_in_collision_is_reported():
    problem, primitives, _ = disc_world()
    bad_start = PlanningProblem(start=[0, 0], goal=problem.goal, lower=problem.lower, upper=problem.upper)
    bad_goal = PlanningProblem(start=problem.start, goal=[0.2, 0.1], lower=problem.lower, upper=problem.upper)
    assert RRTStar(bad_start, primitives).solve(iteration_limit(10)).status is Status.INVALID_START
    result = RRTStar(bad_goal, primitives).solve(iteration_limit(10))
    assert result.status is Status.INVALID_GOAL and result.iterations == 0 and "goal" in result.message


def test_stop_at_first_solution_versus_search_until_max_iter():
    problem, primitives, _ = box_world_3d()
    first = RRTStar(problem, primitives, rng=1, expand_dist=1.0, search_until_max_iter=False)
    r1 = first.solve(iteration_limit(3000))
    assert r1.solved and r1.iterations == r1.iterations_first_solution < 3000
    full = RRTStar(problem, primitives, rng=1, expand_dist=1.0, search_until_max_iter=True)
    r2 = full.solve(iteration_limit(1500))
    assert r2.iterations == 1500 and r2.cost <= r2.cost_first_solution


def test_direct_connection_finds_the_free_straight_line_at_once():
    space = euclidean_space([-math.pi] * 3, [math.pi] * 3)
    primitives = make_primitives(space)
    problem = PlanningProblem(start=[0, 0, 0], goal=[1.5093, 0.6072, 1.4052], lower=space.lower, upper=space.upper)
    result = RRTStar(problem, primitives, rng=0).solve(iteration_limit(300))
    assert result.solved and result.iterations == 0 and result.cost == pytest.approx(2.1497, abs=1e-4)
    assert len(result.path) == 2


def test_informed_rrt_star_prunes_and_beats_rrt_star_at_equal_iterations():
    informed_costs, plain_costs = [], []
    for seed in range(5):
        problem, primitives, _ = disc_world()
        informed = InformedRRTStar(problem, primitives, rng=seed, expand_dist=0.5, radius_rule="gamma")
        r = informed.solve(iteration_limit(1200))
        informed_costs.append(r.cost)
        tree = informed.tree
        assert tree.removed > 0  # pruned during the run, at each improvement
        informed.prune()  # vertices added since the last improvement may be useless: prune now
        live = np.flatnonzero(tree.nn.alive)
        f = tree.cost[live] + np.linalg.norm(tree.states[live] - problem.goal, axis=1)
        assert np.all(f <= r.cost * (1 + 1e-6))  # pruning left only useful vertices
        assert informed.best_path() == pytest.approx(r.path)  # and never the best path
        _tree_is_consistent(informed)
        plain = RRTStar(problem, primitives, rng=seed, expand_dist=0.5, radius_rule="gamma")
        plain_costs.append(plain.solve(iteration_limit(1200)).cost)
    assert np.median(informed_costs) < np.median(plain_costs)
    optimum = 2 * math.sqrt(2.5 ** 2 - 1) + (math.pi - 2 * math.acos(1 / 2.5))  # around the unit disc
    assert np.median(informed_costs) < optimum * 1.03


def test_goal_biased_sampling_follows_equation_2():
    space = euclidean_space([-3.14] * 3, [3.14] * 3)
    goal = np.array([3.10, 0.0, 0.0])
    sampler = GoalBiasedSampler(space, goal, rate=0.3, sigma=0.05)
    rng = np.random.default_rng(0)
    x = np.array([sampler.sample(rng) for _ in range(20000)])
    near = np.linalg.norm(x - goal, axis=1) < 0.3
    assert np.mean(near) == pytest.approx(0.3, abs=0.015)
    assert np.all(x <= 3.14) and np.any(x[:, 0] == 3.14)  # noisy goal samples are clipped to the limits
    assert sampler.goal_samples / 20000 == pytest.approx(0.3, abs=0.015)


def test_k_nearest_rule_and_settings_validation():
    problem, primitives, exact = box_world_3d()
    result = RRTStar(problem, primitives, rng=2, expand_dist=1.0, radius_rule="k_nearest").solve(iteration_limit(800))
    assert result.solved and free_when_rechecked(primitives, exact, result.path)
    with pytest.raises(ValueError, match="expand_dist"):
        RRTStarSettings(expand_dist=0.0)
    with pytest.raises(ValueError, match="goal_sample_rate"):
        RRTStarSettings(goal_sample_rate=1.5)


def free_when_rechecked(primitives, exact, path):
    fine = make_primitives(primitives.space, valid_batch=exact, resolution=primitives.resolution / 10)
    return fine.path_valid(path)


def test_focus_restricts_a_fresh_tree_to_the_earlier_best_cost():
    # the lab's attempt scheme: a new tree per attempt, sampling focused by the best cost so far
    problem, primitives, _ = disc_world()
    planner = InformedRRTStar(problem, primitives, rng=0, expand_dist=0.5)
    planner.focus(6.0)
    samples = np.array([q for q in (planner.sample() for _ in range(500)) if q is not None])
    f = np.linalg.norm(samples - problem.start, axis=1) + np.linalg.norm(samples - problem.goal, axis=1)
    assert len(samples) == 500 and np.all(f <= 6.0 + 1e-9)
    assert planner.informed.c_min == pytest.approx(5.0) and planner.informed.b == pytest.approx(math.sqrt(11) / 2)
    result = planner.solve(iteration_limit(800))
    assert result.solved and result.cost < 6.0 and math.isinf(result.cost_first_solution) is False
    with pytest.raises(ValueError, match="informed"):
        RRTStar(problem, primitives).focus(6.0)


def test_sample_free_draws_only_valid_samples_deterministically():
    problem, primitives, exact = cluttered_world()

    def run(seed):
        planner = InformedRRTStar(problem, primitives, rng=seed, expand_dist=1.0, radius_rule="gamma",
                                  sample_free=True, sample_batch=16)
        return planner, planner.solve(iteration_limit(600))

    planner, a = run(5)
    _, b = run(5)
    assert a.solved and np.array_equal(a.path, b.path) and a.cost == b.cost
    assert free_when_rechecked(primitives, exact, a.path)
    _tree_is_consistent(planner)
    # the buffer holds only valid samples, and only ones inside the current informed set
    buffered = planner._free_samples
    assert primitives.valid(buffered).all()
    f = np.linalg.norm(buffered - problem.start, axis=1) + np.linalg.norm(buffered - problem.goal, axis=1)
    assert np.all(f <= a.cost + 1e-9)
    samples = np.array([q for q in (planner.sample() for _ in range(100)) if q is not None])
    assert len(samples) > 0 and primitives.valid(samples).all()


def test_buffered_free_samples_are_refiltered_whenever_the_best_cost_improves():
    # issue 13: a sample_free batch drawn under an old (larger) c_best must not survive an
    # improvement. A large batch keeps the buffer full across improvements, so an unfiltered
    # buffer would hand out samples outside the new informed set.
    problem, primitives, _ = cluttered_world()
    planner = InformedRRTStar(problem, primitives, rng=11, expand_dist=1.0, radius_rule="gamma",
                              sample_free=True, sample_batch=256)
    best, improvements, checked = math.inf, 0, 0
    for _ in range(1500):
        planner.solve(iteration_limit(1))
        if planner.best_cost < best:
            best = planner.best_cost
            improvements += 1
            buffered = planner.free_samples
            checked += len(buffered)
            f = (np.linalg.norm(buffered - problem.start, axis=1)
                 + np.linalg.norm(buffered - problem.goal, axis=1))
            assert np.all(f <= best * (1 + 1e-12) + 1e-12), f"{np.count_nonzero(f > best)} stale samples"
            assert primitives.valid(buffered).all()
    # the check had teeth: several improvements happened while samples were buffered
    assert improvements >= 3 and checked > 50


def test_batched_samplers_follow_their_single_sample_laws():
    space = euclidean_space([-3.14] * 3, [3.14] * 3)
    goal = np.array([1.0, 0.5, -0.5])
    rng = np.random.default_rng(8)
    x = GoalBiasedSampler(space, goal, rate=0.25, sigma=0.05).sample_many(rng, 20000)
    assert np.mean(np.linalg.norm(x - goal, axis=1) < 0.3) == pytest.approx(0.25, abs=0.015)
    assert np.all(x >= -3.14) and np.all(x <= 3.14)


@pytest.mark.parametrize("planner_class", [RRTStar, InformedRRTStar])
def test_exact_goal_drawn_again_adds_no_duplicate_vertex(planner_class):
    # σ = 0: every goal-biased sample is the goal itself; once it is a vertex, a new draw steers a
    # zero-length step, which must be skipped (counted as an iteration, no vertex, no edge)
    space = euclidean_space([-1.57] * 2, [1.57] * 2)
    primitives = make_primitives(space)
    problem = PlanningProblem(start=[0, 0], goal=[0.52, 0.78], lower=space.lower, upper=space.upper)
    planner = planner_class(problem, primitives, rng=42, use_goal_biased_sampling=True, goal_sample_rate=0.3,
                            goal_noise_sigma=0.0, connect_start_to_goal=False, prune=False,
                            expand_dist=0.3, radius_rule="lab")  # the lab's η and rule: many steps to the goal
    result = planner.solve(iteration_limit(150))
    states = planner.tree.states[planner.tree.nn.alive]
    assert result.solved and result.iterations == 150
    assert np.count_nonzero(np.all(states == problem.goal, axis=1)) <= 1
    assert len(np.unique(states, axis=0)) == len(states) == result.graph_states
    parents = np.array([planner.tree.parent[v] for v in range(1, planner.tree.slots)])
    lengths = np.linalg.norm(planner.tree.states[1:] - planner.tree.states[parents], axis=1)
    assert np.all(lengths > 0)  # no zero-length edge
    _tree_is_consistent(planner)


@pytest.mark.parametrize("planner_class", [RRTStar, InformedRRTStar])
def test_best_path_recomputed_every_iteration_never_gets_longer(planner_class):
    # result.progress only records improvements, so check the tree itself: after every single
    # iteration the best path read back from the tree must cost what the planner claims, and never
    # more than after the previous iteration (a rewire that forgot to update a subtree, or a prune
    # that cut the best path, breaks this)
    problem, primitives, exact = cluttered_world()
    planner = planner_class(problem, primitives, rng=11, expand_dist=1.0, radius_rule="gamma")
    previous, solved_at, rewires = math.inf, None, 0
    for i in range(700):
        result = planner.solve(iteration_limit(1))
        rewires += result.rewires
        if not result.solved:
            continue
        solved_at = i if solved_at is None else solved_at
        path = planner.best_path()
        cost = path_cost(path, primitives.distance)
        assert cost == pytest.approx(planner.best_cost, abs=1e-9) and cost == pytest.approx(result.cost)
        assert cost <= previous + 1e-9
        previous = cost
    assert solved_at is not None and solved_at < 600 and rewires > 0
    assert free_when_rechecked(primitives, exact, planner.best_path())
    _tree_is_consistent(planner)
