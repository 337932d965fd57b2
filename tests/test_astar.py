"""Grid A* (robot_3r_planners.core.astar): optimal like BFS/Dijkstra, consistent heuristic, input untouched."""

import math

import numpy as np
import pytest
from hypothesis import given, settings, strategies as st

from robot_3r_planners.core.astar import (
    astar,
    bfs,
    free_components,
    grid_heuristic,
    neighbour_offsets,
)
from robot_3r_planners.core.result import Status


def _random_grid(rng, shape, density):
    grid = rng.random(shape) < density
    free = np.argwhere(~grid)
    if len(free) < 2:
        grid.flat[:2] = False
        free = np.argwhere(~grid)
    start, goal = (tuple(int(v) for v in free[k]) for k in rng.choice(len(free), 2, replace=False))
    return grid, start, goal


def _dijkstra_cost(grid, start, goal, diagonal=False, wrap=False):
    """Reference optimum from scipy's Dijkstra on the explicit grid graph (independent of our code)."""
    shape = grid.shape
    index = np.arange(grid.size).reshape(shape)
    rows, cols, weights = [], [], []
    for offset, cost in neighbour_offsets(grid.ndim, diagonal):
        for cell in np.argwhere(~grid):
            target = cell + np.array(offset)
            if wrap:
                target %= shape
            elif np.any(target < 0) or np.any(target >= shape):
                continue
            if grid[tuple(target)]:
                continue
            rows.append(index[tuple(cell)])
            cols.append(index[tuple(target)])
            weights.append(cost)
    from scipy.sparse import coo_matrix  # here: only the worker that runs this file pays the import
    from scipy.sparse.csgraph import shortest_path

    graph = coo_matrix((weights, (rows, cols)), shape=(grid.size, grid.size)).tocsr()
    distances = shortest_path(graph, method="D", directed=True, indices=[index[start]])
    return float(distances[0, index[goal]])


def _assert_valid_route(grid, result, start, goal, diagonal=False, wrap=False):
    path = result.path
    assert path[0] == start and path[-1] == goal
    assert all(not grid[cell] for cell in path)
    total = 0.0
    for a, b in zip(path[:-1], path[1:]):
        steps = []
        for x, y, size in zip(a, b, grid.shape):
            delta = (y - x) % size if wrap else y - x
            if wrap and size > 1 and delta == size - 1:
                delta = -1
            steps.append(delta)
        assert all(step in (-1, 0, 1) for step in steps) and any(steps)
        moved = sum(1 for step in steps if step)
        assert diagonal or moved == 1
        total += math.sqrt(moved)
    assert total == pytest.approx(result.cost)


@settings(max_examples=60, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), rows=st.integers(1, 25), cols=st.integers(2, 25),
       density=st.floats(0.0, 0.5), wrap=st.booleans())
def test_astar_cost_equals_bfs_on_random_grids(seed, rows, cols, density, wrap):
    grid, start, goal = _random_grid(np.random.default_rng(seed), (rows, cols), density)
    before = grid.copy()
    found = astar(grid, start, goal, wrap=wrap)
    reference = bfs(grid, start, goal, wrap=wrap)
    assert found.cost == reference.cost
    assert np.array_equal(grid, before)
    if found.found:
        _assert_valid_route(grid, found, start, goal, wrap=wrap)
        _assert_valid_route(grid, reference, start, goal, wrap=wrap)
        assert found.status is Status.EXACT_SOLUTION
    else:
        assert found.status is Status.INFEASIBLE and reference.path is None


@settings(max_examples=25, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), density=st.floats(0.0, 0.45), diagonal=st.booleans(), wrap=st.booleans(),
       three_d=st.booleans())
def test_astar_matches_scipy_dijkstra(seed, density, diagonal, wrap, three_d):
    shape = (6, 7, 5) if three_d else (14, 12)
    grid, start, goal = _random_grid(np.random.default_rng(seed), shape, density)
    found = astar(grid, start, goal, diagonal=diagonal, wrap=wrap)
    expected = _dijkstra_cost(grid, start, goal, diagonal=diagonal, wrap=wrap)
    assert found.cost == pytest.approx(expected) if math.isfinite(expected) else found.cost == math.inf
    if found.found:
        _assert_valid_route(grid, found, start, goal, diagonal=diagonal, wrap=wrap)


def test_input_grid_is_never_written():
    grid, start, goal = _random_grid(np.random.default_rng(5), (40, 40), 0.3)
    grid.setflags(write=False)  # any write into the caller's grid would raise
    for diagonal in (False, True):
        astar(grid, start, goal, diagonal=diagonal)
    as_list = grid.tolist()
    result = astar(as_list, start, goal)
    assert as_list == grid.tolist()
    assert result.closed is not None and result.closed is not grid


@pytest.mark.parametrize("diagonal", [False, True])
@pytest.mark.parametrize("wrap", [False, True])
def test_heuristic_is_consistent_and_admissible(diagonal, wrap):
    rng = np.random.default_rng(11)
    grid = rng.random((15, 15)) < 0.25
    goal = (7, 3)
    grid[goal] = False
    shape = grid.shape
    for _ in range(200):
        cell = tuple(int(v) for v in rng.integers(0, 15, 2))
        h = grid_heuristic(cell, goal, shape, diagonal, wrap)
        for offset, cost in neighbour_offsets(2, diagonal):
            other = tuple((c + o) % s if wrap else c + o for c, o, s in zip(cell, offset, shape))
            if all(0 <= v < s for v, s in zip(other, shape)):
                assert h <= cost + grid_heuristic(other, goal, shape, diagonal, wrap) + 1e-12
        if not grid[cell]:
            true_cost = _dijkstra_cost(grid, cell, goal, diagonal, wrap)
            assert h <= true_cost + 1e-12


def test_empty_grid_expands_only_the_route():
    # With a consistent heuristic and ties broken towards the goal, A* walks straight to it:
    # a greedy or uninformed search would expand far more cells.
    grid = np.zeros((50, 50), dtype=bool)
    result = astar(grid, (0, 0), (49, 49))
    assert result.cost == 98 and len(result.path) == 99
    assert result.expanded == 98
    assert bfs(grid, (0, 0), (49, 49)).expanded > 2000


def test_endpoints_in_collision_and_out_of_range():
    grid = np.zeros((5, 5), dtype=bool)
    grid[0, 0] = grid[4, 4] = True
    assert astar(grid, (0, 0), (2, 2)).status is Status.INVALID_START
    result = astar(grid, (2, 2), (4, 4))
    assert result.status is Status.INVALID_GOAL and result.message == "Goal cell (4, 4) is in collision!"
    with pytest.raises(ValueError, match="outside the grid"):
        astar(grid, (2, 2), (5, 0))
    with pytest.raises(ValueError, match="indices"):
        astar(grid, (2, 2), (1, 1, 1))
    same = astar(grid, (2, 2), (2, 2))
    assert same.cost == 0 and same.path == [(2, 2)]


def test_wall_makes_goal_unreachable_unless_the_grid_wraps():
    grid = np.zeros((10, 10), dtype=bool)
    grid[5, :] = True
    assert astar(grid, (2, 2), (8, 2)).status is Status.INFEASIBLE
    wrapped = astar(grid, (2, 2), (8, 2), wrap=True)
    assert wrapped.cost == 4  # 2 → 1 → 0 → 9 → 8 across the seam
    labels, count = free_components(grid)
    assert count == 2 and labels[2, 2] != labels[8, 2]
    labels, count = free_components(grid, wrap=True)
    assert count == 1


@settings(max_examples=30, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), density=st.floats(0.2, 0.6))
def test_components_agree_with_reachability(seed, density):
    grid, start, goal = _random_grid(np.random.default_rng(seed), (12, 12), density)
    labels, count = free_components(grid)
    assert set(np.unique(labels[~grid])) == set(range(1, count + 1))
    assert np.all(labels[grid] == 0)
    assert (labels[start] == labels[goal]) == bfs(grid, start, goal).found
