"""Planning core: spaces, primitives, nearest neighbours, termination conditions."""
import math

import numpy as np
import pytest

from core_scenes import disc_world
from robot_3r_planners.core import (LinearNeighbors, PlanningProblem, SearchProgress, all_of, any_of,
                                    cost_threshold, euclidean_space, exact_solution, iteration_limit, kd_tree,
                                    make_primitives, se2_space, time_limit, torus_space, unit_ball_volume)
from robot_3r_planners.core.nearest import kd_coordinates


def test_torus_distance_and_interpolation_take_the_short_way():
    space = torus_space(2)
    a, b = np.array([3.0, -3.0]), np.array([-3.0, 3.0])
    # straight across would be 6 rad per joint; round the back it is 2π − 6 ≈ 0.283
    assert space.distance(a, b) == pytest.approx(math.hypot(2 * math.pi - 6, 2 * math.pi - 6))
    mid = space.interpolate(a, b, 0.5)
    assert np.allclose(np.abs(mid), math.pi)  # the halfway point is at ±π, not at 0
    states = space.edge_states(a, b, 0.05)
    steps = [space.distance(p, q) for p, q in zip(np.vstack([a, states])[:-1], np.vstack([a, states])[1:])]
    assert max(steps) <= 0.05 + 1e-12
    assert sum(steps) == pytest.approx(space.distance(a, b))
    assert np.all(states >= -math.pi) and np.all(states < math.pi)


def test_se2_wraps_only_the_heading_and_weights_it():
    space = se2_space([0, 0], [20, 20], heading_weight=0.5)
    a, b = np.array([1.0, 1.0, 3.0]), np.array([2.0, 1.0, -3.0])
    dtheta = 2 * math.pi - 6.0
    assert space.distance(a, b) == pytest.approx(math.hypot(1.0, 0.5 * dtheta))
    q = space.steer(a, b, 0.1)
    assert q[0] > a[0] and (q[2] > 3.0 or q[2] < -3.0)  # heading moved past +π, wrapping round
    assert space.enforce_bounds(np.array([25.0, -1.0, 4.0])) == pytest.approx([20.0, 0.0, 4.0 - 2 * math.pi])


def test_euclidean_steer_and_edge_states():
    space = euclidean_space([-1, -1], [1, 1])
    q = space.steer([0, 0], [1, 0], 0.3)
    assert q == pytest.approx([0.3, 0.0])
    assert space.steer([0, 0], [0.1, 0], 0.3) == pytest.approx([0.1, 0.0])
    states = space.edge_states(np.zeros(2), np.array([1.0, 0.0]), 0.3)
    assert len(states) == 4 and states[-1] == pytest.approx([1.0, 0.0])  # ⌈1/0.3⌉ equal steps
    assert space.measure == pytest.approx(4.0)
    assert unit_ball_volume(3) == pytest.approx(4.0 / 3.0 * math.pi)


def test_batched_motion_check_equals_one_by_one_and_counts():
    problem, primitives, _ = disc_world(resolution=0.05)
    rng = np.random.default_rng(3)
    a = rng.uniform(-3, 3, (40, 2))
    b = rng.uniform(-3, 3, (40, 2))
    one_by_one = np.array([primitives.is_motion_valid(p, q) for p, q in zip(a, b)])
    primitives.reset_counters()
    batched = primitives.motions_valid(a, b)
    assert np.array_equal(one_by_one, batched)
    assert one_by_one.any() and not one_by_one.all()
    assert primitives.motion_checks == 40 and primitives.state_checks > 40


def test_out_of_bounds_states_are_invalid():
    space = euclidean_space([-1, -1], [1, 1])
    primitives = make_primitives(space)
    assert primitives.is_valid([0.5, 0.5])
    assert not primitives.is_valid([1.5, 0.0])
    assert not primitives.is_valid([math.nan, 0.0])


def test_problem_rejects_bad_input():
    with pytest.raises(ValueError, match="goal must have 2 values"):
        PlanningProblem(start=[0, 0], goal=[0, 0, 0], lower=[-1, -1], upper=[1, 1])
    with pytest.raises(ValueError, match="finite"):
        PlanningProblem(start=[0, math.nan], goal=[0, 0], lower=[-1, -1], upper=[1, 1])
    with pytest.raises(ValueError, match="resolution"):
        make_primitives(euclidean_space([0], [1]), resolution=0.0)


@pytest.mark.parametrize("space", [euclidean_space([-3, -3, -3], [3, 3, 3]), torus_space(3),
                                   se2_space([0, 0], [10, 10], 0.3)])
def test_linear_and_kd_neighbours_match_brute_force(space):
    rng = np.random.default_rng(11)
    states = space.sample_many(rng, 300)
    nn = LinearNeighbors(space, capacity=4)  # tiny capacity: exercises the doubling
    for q in states:
        nn.add(q)
    nn.remove([5, 17])
    tree = kd_tree(space, states)
    for q in space.sample_many(rng, 20):
        brute = np.array([space.distance(s, q) for s in states])
        brute_live = brute.copy()
        brute_live[[5, 17]] = np.inf
        assert nn.nearest(q) == int(np.argmin(brute_live))
        idx, d = nn.k_nearest(q, 7)
        assert idx.tolist() == np.argsort(brute_live, kind="stable")[:7].tolist()
        within, _ = nn.within(q, 1.0)
        assert set(within.tolist()) == set(np.flatnonzero(brute_live <= 1.0).tolist())
        coords, _ = kd_coordinates(space, q)
        kd_d, kd_i = tree.query(coords[0], k=5)
        assert kd_d == pytest.approx(np.sort(brute)[:5])


def test_kd_tree_finds_neighbours_across_the_wrap():
    space = torus_space(2)
    states = np.array([[3.1, 0.0], [0.0, 0.0], [-3.1, 0.0]])
    tree = kd_tree(space, states)
    coords, _ = kd_coordinates(space, np.array([3.13, 0.0]))
    d, i = tree.query(coords[0], k=2)
    assert sorted(i.tolist()) == [0, 2]  # -3.1 is 0.0832 away through ±π
    assert d[1] == pytest.approx(2 * math.pi - 6.23)


def _started(condition, progress=None):
    progress = progress or SearchProgress()
    condition.start(progress)
    return condition, progress


def test_termination_conditions_and_combinators():
    stop, progress = _started(iteration_limit(3))
    assert not stop()
    progress.iterations = 3
    assert stop()

    stop, progress = _started(any_of(iteration_limit(5), cost_threshold(2.0)))
    progress.solved, progress.best_cost = True, 2.5
    assert not stop()
    progress.best_cost = 1.9
    assert stop()

    stop, progress = _started(all_of(exact_solution(), iteration_limit(2)))
    progress.solved = True
    assert not stop()
    progress.iterations = 2
    assert stop()

    stop, _ = _started(time_limit(0.0) | iteration_limit(10 ** 9))
    assert stop()
    stop, _ = _started(time_limit(60.0) & iteration_limit(0))
    assert not stop()
    with pytest.raises(ValueError):
        iteration_limit(-1)
    with pytest.raises(RuntimeError, match="start"):
        iteration_limit(1)()  # used without a planner
