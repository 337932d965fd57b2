"""RRT and PRM / PRM*: wrapped spaces, roadmap search, path validity, termination."""
import math

import numpy as np
import pytest

from core_scenes import cluttered_world, disc_world, walled_world
from robot_3r_planners.core import (PRM, RRT, PlanningProblem, PRMStar, RRTStar, Status, iteration_limit,
                                    make_primitives, path_cost, prm_star_k, se2_space, torus_space)
from robot_3r_planners.core.graph_search import astar_graph, dijkstra_graph


def _band_torus():
    """2-link arm torus; joint 1 may not pass through |q1| < 0.5, so going from 3 to −3 must wrap."""
    space = torus_space(2)

    def valid_batch(states, margin=0.0):
        return np.abs(states[:, 0]) > 0.5 + margin

    primitives = make_primitives(space, valid_batch=lambda q: valid_batch(q, 0.025), resolution=0.05)
    problem = PlanningProblem(start=[3.0, 1.0], goal=[-3.0, -1.0], lower=space.lower, upper=space.upper)
    return problem, primitives, valid_batch


def _rechecked(primitives, exact, path):
    return make_primitives(primitives.space, valid_batch=exact, resolution=primitives.resolution / 10).path_valid(path)


@pytest.mark.parametrize("planner_class", [RRT, RRTStar, PRM])
def test_planners_take_the_short_way_round_the_torus(planner_class):
    problem, primitives, exact = _band_torus()
    result = planner_class(problem, primitives, rng=0).solve(iteration_limit(3000))
    assert result.solved
    shortest = math.hypot(2 * math.pi - 6.0, 2.0)  # the straight wrapped line is free
    assert result.cost == pytest.approx(shortest, rel=1e-6)  # found by the direct start → goal check
    assert _rechecked(primitives, exact, result.path)
    # no state of the path crosses the forbidden band the long way
    assert np.all(np.abs(result.path[:, 0]) > 0.5)


def test_rrt_grows_across_the_wrap_when_the_direct_line_is_blocked():
    space = torus_space(2)

    def exact(states, margin=0.0):  # the band, and a wall at q2 ∈ [0.9, 1.3] with a gap at q1 ∈ [2.2, 2.5]
        band = np.abs(states[:, 0]) > 0.5 + margin
        gap = (states[:, 0] > 2.2 + margin) & (states[:, 0] < 2.5 - margin)
        wall = (np.abs(states[:, 1] - 1.1) > 0.2 + margin) | gap
        return band & wall

    primitives = make_primitives(space, valid_batch=lambda q: exact(q, 0.025), resolution=0.05)
    problem = PlanningProblem(start=[2.0, 0.0], goal=[-2.0, 2.0], lower=space.lower, upper=space.upper)
    assert not primitives.is_motion_valid(problem.start, problem.goal)
    result = RRT(problem, primitives, rng=5, expand_dist=0.3).solve(iteration_limit(5000))
    assert result.solved and _rechecked(primitives, exact, result.path)
    steps = [space.distance(a, b) for a, b in zip(result.path[:-1], result.path[1:])]
    assert max(steps) <= 0.3 + 1e-9  # every edge is a short (wrapped) step, never a jump across
    assert result.cost == pytest.approx(path_cost(result.path, space.distance))


def test_rrt_on_se2_with_a_weighted_heading():
    space = se2_space([0, 0], [10, 10], heading_weight=0.5)

    def exact(states, margin=0.0):
        return np.hypot(states[:, 0] - 5.0, states[:, 1] - 5.0) > 2.0 + margin

    primitives = make_primitives(space, valid_batch=lambda q: exact(q, 0.05), resolution=0.1)
    problem = PlanningProblem(start=[1.0, 5.0, 3.0], goal=[9.0, 5.0, -3.0], lower=space.lower, upper=space.upper)
    result = RRT(problem, primitives, rng=1, expand_dist=1.0).solve(iteration_limit(5000))
    assert result.solved and _rechecked(primitives, exact, result.path)
    assert np.all(np.abs(result.path[:, 2]) <= math.pi)


def test_rrt_same_seed_same_path_and_respects_limits():
    problem, primitives, _ = cluttered_world()
    a = RRT(problem, primitives, rng=9, expand_dist=0.5).solve(iteration_limit(5000))
    b = RRT(problem, primitives, rng=9, expand_dist=0.5).solve(iteration_limit(5000))
    assert a.solved and np.array_equal(a.path, b.path)
    problem, primitives, _ = walled_world()
    r = RRT(problem, primitives, rng=0).solve(iteration_limit(400))
    assert r.status is Status.TIMEOUT and r.iterations == 400 and r.path is None


def _brute_force_shortest(adjacency, source, target):
    n = len(adjacency)
    dist = np.full((n, n), np.inf)
    np.fill_diagonal(dist, 0.0)
    for v, edges in enumerate(adjacency):
        for w, c in edges:
            dist[v, w] = min(dist[v, w], c)
    for k in range(n):  # Floyd–Warshall
        dist = np.minimum(dist, dist[:, [k]] + dist[[k], :])
    return dist[source, target]


def test_graph_astar_and_dijkstra_are_optimal_on_random_graphs():
    rng = np.random.default_rng(4)
    for _ in range(20):
        n = 30
        points = rng.uniform(0, 10, (n, 2))
        adjacency = [[] for _ in range(n)]
        for v in range(n):
            for w in rng.choice(n, 3, replace=False):
                if w != v:
                    c = float(np.linalg.norm(points[v] - points[w]))
                    adjacency[v].append((int(w), c))
                    adjacency[int(w)].append((v, c))
        expected = _brute_force_shortest(adjacency, 0, 1)
        path, cost, _ = astar_graph(adjacency, 0, 1, lambda v, p=points: float(np.linalg.norm(p[v] - p[1])))
        d_path, d_cost, _ = dijkstra_graph(adjacency, 0, 1)
        assert cost == pytest.approx(expected) and d_cost == pytest.approx(expected)
        if path is not None:
            walked = sum(float(np.linalg.norm(points[a] - points[b])) for a, b in zip(path[:-1], path[1:]))
            assert walked == pytest.approx(cost) and path[0] == 0 and path[-1] == 1


@pytest.mark.parametrize("planner_class", [PRM, PRMStar])
def test_prm_paths_are_valid_and_optimal_on_their_roadmap(planner_class):
    problem, primitives, exact = disc_world()
    planner = planner_class(problem, primitives, rng=3, batch_size=150)
    result = planner.solve(iteration_limit(20))
    assert result.solved and _rechecked(primitives, exact, result.path)
    assert result.path[0] == pytest.approx(problem.start) and result.path[-1] == pytest.approx(problem.goal)
    assert result.cost == pytest.approx(_brute_force_shortest(planner.adjacency, 0, 1))
    assert result.graph_states == len(planner.states) and result.graph_motions == planner.num_edges > 0


def test_prm_star_k_formula_and_impossible_problem():
    assert prm_star_k(100, 3) == math.ceil(math.e * (4 / 3) * math.log(100)) == 17
    assert [prm_star_k(n, 3) for n in (1000, 10000)] == [26, 34]  # aesthetics.md §5
    problem, primitives, _ = walled_world()
    result = PRMStar(problem, primitives, rng=0, batch_size=50).solve(iteration_limit(5))
    assert result.status is Status.TIMEOUT and result.iterations == 5 and result.path is None
    bad = PlanningProblem(start=[0.0, 0.0], goal=problem.goal, lower=problem.lower, upper=problem.upper)
    assert PRM(bad, primitives).solve(iteration_limit(5)).status is Status.INVALID_START
