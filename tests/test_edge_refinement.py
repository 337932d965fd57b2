"""Refined edge checks of the 3R planners: paths pass a re-check 10x (and 100x) finer than theirs.

The planners check edges at 0.1 rad with the 0.1 m margin; ArmCollisionChecker.motions_valid
refines the steps next to configurations within tau of the margin, so an accepted edge stays at
least 0.1 m from the obstacles in between too.
"""
import numpy as np
import pytest

from robot_3r_planners.arm_edges import RefinedMotionValidator
from robot_3r_planners.arm_problem import arm_primitives, make_arm_setup
from robot_3r_description.collision import EDGE_DIP_PER_RAD, ArmCollisionChecker, edge_configurations
from robot_3r_planners.core import InformedRRTStar, RRTStar, euclidean_space, iteration_limit, make_primitives
from robot_3r_planners.core.problem import DiscreteMotionValidator

DENSE_GOALS = {"G1": [-1.5, 1.5, 0.0], "G2": [2.0, -0.75, -1.0], "G3": [-3.0, -1.25, -0.5]}
# the settings the dense problems carried before issue 12 (docs/benchmarks.md, "How the dense goals were chosen")
DENSE_SETTINGS = dict(expand_dist=1.5, radius_rule="gamma", use_goal_biased_sampling=True,
                      goal_sample_rate=0.1, goal_noise_sigma=0.05, sample_free=True, sample_batch=64)


@pytest.fixture(scope="module")
def checker():
    return ArmCollisionChecker("dense", clearance=0.1)


def plain_edges_valid(checker, starts, ends, resolution):
    """Edges checked only on their edge_configurations at `resolution` (no refinement); all
    edges' configurations in one batch, each edge valid if all of its own are."""
    states = [edge_configurations(a, b, resolution) for a, b in zip(starts, ends)]
    first = np.cumsum([0] + [len(s) for s in states[:-1]])
    return np.logical_and.reduceat(checker.valid(np.concatenate(states)), first)


def near_obstacle_edges(checker, rng, count):
    """Short random edges (0.05-0.3 rad, max-norm) starting 0.1-0.2 m from an obstacle."""
    q = rng.uniform(checker.robot.lower, checker.robot.upper, (40 * count, 3))
    q = q[checker.valid(q, clearance=0.1) & ~checker.valid(q, clearance=0.2)][:count]
    assert len(q) == count
    direction = rng.normal(size=q.shape)
    direction /= np.max(np.abs(direction), axis=1, keepdims=True)
    ends = np.clip(q + rng.uniform(0.05, 0.3, (count, 1)) * direction, checker.robot.lower, checker.robot.upper)
    return q, ends


def test_clearance_override_and_two_margins_agree_with_separate_checkers(checker):
    rng = np.random.default_rng(5)
    qs = rng.uniform(checker.robot.lower, checker.robot.upper, (3000, 3))
    for low, high in ((0.1, 0.11), (0.0, 0.05), (0.1, 0.1), (0.05, 0.15)):
        expected_low = ArmCollisionChecker("dense", clearance=low).valid(qs)
        expected_high = ArmCollisionChecker("dense", clearance=high).valid(qs)
        np.testing.assert_array_equal(checker.valid(qs, clearance=low), expected_low)
        got_low, got_high = checker.valid_two(qs, low, high)
        np.testing.assert_array_equal(got_low, expected_low)
        np.testing.assert_array_equal(got_high, expected_high)
        assert 0 < np.count_nonzero(expected_high) < np.count_nonzero(expected_low) or low == high
    with pytest.raises(ValueError, match="clearance_hi"):
        checker.valid_two(qs[:2], 0.2, 0.1)
    with pytest.raises(ValueError, match="clearance"):
        checker.valid(qs[:2], clearance=-1.0)


def test_accepted_edges_are_free_at_ten_and_hundred_times_finer_resolution(checker):
    rng = np.random.default_rng(11)
    starts, ends = near_obstacle_edges(checker, rng, 3000)
    refined = checker.motions_valid(starts, ends, 0.1)
    coarse = plain_edges_valid(checker, starts, ends, 0.1)
    fine = plain_edges_valid(checker, starts, ends, 0.01)
    finest = plain_edges_valid(checker, starts, ends, 0.001)
    # the plain 0.1 rad check accepts edges that dip under the margin in between: the trouble
    assert np.count_nonzero(coarse & ~fine) > 0
    # refined: never more permissive than the plain check, and every accepted edge re-checks
    assert not np.any(refined & ~coarse)
    assert not np.any(refined & ~fine)
    assert not np.any(refined & ~finest)
    # and it costs few good edges: almost every edge free at 0.001 rad is accepted
    assert np.count_nonzero(refined) >= 0.97 * np.count_nonzero(finest)
    # one edge at a time gives the same answers
    for i in range(0, 3000, 97):
        assert checker.is_motion_valid(starts[i], ends[i], 0.1) == refined[i]


def test_the_dip_bound_covers_measured_dips(checker):
    """tau(r) = EDGE_DIP_PER_RAD r exceeds the clearance dip between two configurations r apart."""
    rng = np.random.default_rng(2)
    starts, _ = near_obstacle_edges(checker, rng, 100)
    for step in (0.1, 0.01):
        direction = rng.normal(size=starts.shape)
        direction /= np.max(np.abs(direction), axis=1, keepdims=True)
        ends = starts + step * direction
        t = np.linspace(0.0, 1.0, 21)
        states = starts[:, None, :] + t[None, :, None] * (ends - starts)[:, None, :]
        d = checker.clearances(states.reshape(-1, 3)).reshape(len(starts), len(t))
        dip = np.minimum(d[:, 0], d[:, -1]) - d.min(axis=1)
        assert dip.max() < EDGE_DIP_PER_RAD * step


def test_edge_ends_count_and_bad_arguments(checker):
    free = np.array([0.0, 0.0, 0.0])
    colliding = np.array([1.5, 1.5, 0.0])  # lying across the dense scene
    assert checker.is_valid(free)
    assert not checker.is_valid(colliding)
    # both ends are checked: an edge into or out of a collision is rejected even if 0 steps long
    assert not checker.is_motion_valid(free, colliding, 0.1)
    assert not checker.is_motion_valid(colliding, colliding, 0.1)
    assert checker.is_motion_valid(free, free, 0.1)
    assert checker.motions_valid(np.zeros((0, 3)), np.zeros((0, 3)), 0.1).shape == (0,)
    np.testing.assert_array_equal(checker.motions_valid([free, colliding], free, 0.1), [True, False])
    with pytest.raises(ValueError, match="resolution"):
        checker.motions_valid(free, free, 0.0)
    with pytest.raises(ValueError, match="shape"):
        checker.motions_valid(np.zeros((2, 2)), np.zeros((2, 2)), 0.1)


def test_arm_primitives_use_the_refined_edges(checker):
    primitives = arm_primitives(checker, 0.1)
    assert isinstance(primitives.motion_validator, RefinedMotionValidator)
    assert primitives.motion_validator.checker is checker
    rng = np.random.default_rng(4)
    starts, ends = near_obstacle_edges(checker, rng, 200)
    np.testing.assert_array_equal(primitives.motions_valid(starts, ends), checker.motions_valid(starts, ends, 0.1))
    assert primitives.motion_checks == 200 and primitives.state_checks > 200 * 2
    for a, b in zip(starts[:20], ends[:20]):
        assert primitives.is_motion_valid(a, b) == checker.is_motion_valid(a, b, 0.1)
    # a narrowed planning box (the benchmark's "bounds") still bounds the edges
    boxed = arm_primitives(checker, 0.1, space=euclidean_space([-1.0, -1.0, -1.0], [1.0, 1.0, 1.0]))
    assert isinstance(boxed.motion_validator, RefinedMotionValidator)
    assert not boxed.is_motion_valid([0.0, 0.0, 0.0], [1.2, 0.0, 0.0])
    assert boxed.is_motion_valid([0.0, 0.0, 0.0], [0.5, 0.0, 0.0])
    assert not boxed.is_valid([1.2, 0.0, 0.0]) and primitives.is_valid([1.2, 0.0, 0.0])
    assert isinstance(arm_primitives(None).motion_validator, DiscreteMotionValidator)


@pytest.mark.parametrize("goal_name", sorted(DENSE_GOALS))
@pytest.mark.parametrize("planner_class", [RRTStar, InformedRRTStar])
def test_dense_paths_pass_the_ten_times_finer_recheck(goal_name, planner_class):
    setup = make_arm_setup("dense", start=[0, 0, 0], goal=DENSE_GOALS[goal_name], clearance=0.1, resolution=0.1)
    space = setup.primitives.space
    fine = make_primitives(space, valid_batch=setup.checker.valid, resolution=0.01, step_norm="max")
    finest = make_primitives(space, valid_batch=setup.checker.valid, resolution=0.001, step_norm="max")
    for seed in (0, 1, 2):
        planner = planner_class(setup.problem, setup.primitives, rng=seed, **DENSE_SETTINGS)
        result = planner.solve(iteration_limit(400))
        assert result.solved, (goal_name, seed)
        assert fine.path_valid(result.path), (goal_name, seed)
        assert finest.path_valid(result.path), (goal_name, seed)


def test_self_collision_between_checked_states_rejects_the_edge():
    """Two arm links approach each other between samples just as a link and an obstacle do: the
    refinement's "far" also holds the self-collision pairs to their margin + tau. These edges
    (found by a seeded search of 150 000 random 0.1 rad edges in the sparse scene) have both ends
    and every 0.1 rad sample free, but link3 touches link0 in between; they used to be accepted."""
    checker = ArmCollisionChecker("sparse")
    edges = [([2.143112889270031, 1.9496688508332798, 1.710746228012194],
              [2.043787273261222, 1.9126333479301751, 1.6571742108882015]),
             ([1.876007821664054, -2.073488090214882, -1.971828763616935],
              [1.9500931830826065, -1.9849267514860978, -1.8824352269478932])]
    t = np.linspace(0.0, 1.0, 101)[:, None]
    for a, b in edges:
        a, b = np.array(a), np.array(b)
        assert checker.valid(np.array([a, b])).all()
        fine = checker.valid(a + t * (b - a))
        assert not fine.all()
        assert not checker.is_motion_valid(a, b, 0.1)
        q = (a + t * (b - a))[~fine][0]  # the contact is the arm's own: link3 and link0
        assert any(kind == "self" and d < 0.0 + 1e-9 for _, _, kind, d in checker.signed_distances(q))


def test_self_extra_raises_only_the_self_collision_margins():
    """valid_two's second answer with self_extra s equals a checker whose self_clearance is s."""
    rng = np.random.default_rng(9)
    base = ArmCollisionChecker("dense", clearance=0.1)
    qs = rng.uniform(base.robot.lower, base.robot.upper, (4000, 3))
    for extra in (0.0, 0.01, 0.05):
        low, high = base.valid_two(qs, 0.1, 0.1, extra)
        np.testing.assert_array_equal(low, base.valid(qs))
        np.testing.assert_array_equal(
            high, ArmCollisionChecker("dense", clearance=0.1, self_clearance=extra).valid(qs))
    assert np.count_nonzero(base.valid_two(qs, 0.1, 0.1, 0.05)[1]) < np.count_nonzero(base.valid(qs))
    with pytest.raises(ValueError, match="self_extra"):
        base.valid_two(qs[:2], 0.1, 0.1, -1.0)
