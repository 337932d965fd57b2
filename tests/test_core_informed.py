"""Informed sampling: R_align, L_scale, unit-ball samples, and uniformity inside the c_best ellipsoid."""
import math

import numpy as np
import pytest

from robot_3r_planners.core import (InformedSampler, ellipsoid_centre, ellipsoid_transform, euclidean_space,
                                    rotation_to_world_frame, sample_unit_ball, torus_space)
from robot_3r_planners.core.informed import in_informed_set, phs_measure

START = np.array([0.0, 0.0, 0.0])
GOAL = np.array([1.5093, 0.6072, 1.4052])  # arm_ready, the lab's goal


@pytest.mark.parametrize("d", [2, 3, 5])
def test_rotation_is_proper_and_maps_e1_to_the_start_goal_direction(d):
    rng = np.random.default_rng(d)
    start, goal = rng.normal(size=d), rng.normal(size=d)
    c = rotation_to_world_frame(start, goal)
    assert np.allclose(c @ c.T, np.eye(d))
    assert np.linalg.det(c) == pytest.approx(1.0)
    assert c[:, 0] == pytest.approx((goal - start) / np.linalg.norm(goal - start))
    assert np.allclose(rotation_to_world_frame(start, start), np.eye(d))


def test_transform_and_centre_follow_the_manual_formulas():
    c_min = float(np.linalg.norm(GOAL - START))
    c_best = 3.143  # the lab's first RRT* cost
    lscale = ellipsoid_transform(c_best, c_min, 3)
    b = math.sqrt(c_best ** 2 - c_min ** 2) / 2
    assert np.allclose(lscale, np.diag([c_best / 2, b, b]))
    assert c_min == pytest.approx(2.1497, abs=1e-4)
    # the lab's log line "c_min=2.154, b=1.1445…" (goal [1.51, 0.61, 1.41], first cost 3.143)
    assert ellipsoid_transform(3.143, 2.154, 3)[1, 1] == pytest.approx(1.1445, abs=1e-4)
    assert ellipsoid_centre(START, GOAL) == pytest.approx(GOAL / 2)
    assert np.allclose(ellipsoid_transform(c_min * (1 - 1e-15), c_min, 3)[1:, 1:], 0.0)


def test_unit_ball_samples_are_uniform():
    rng = np.random.default_rng(0)
    x = sample_unit_ball(rng, 3, 40000)
    r = np.linalg.norm(x, axis=1)
    assert r.max() <= 1.0
    # uniform in the ball: P(r ≤ s) = s^3, E[x] = 0, E[x xᵀ] = I / (d + 2)
    assert np.mean(r <= 0.5) == pytest.approx(0.125, abs=0.01)
    assert np.allclose(x.mean(axis=0), 0.0, atol=0.01)
    assert np.allclose(np.cov(x.T), np.eye(3) / 5, atol=0.005)


def test_ellipsoid_samples_lie_inside_and_have_the_analytic_moments():
    space = euclidean_space([-50] * 3, [50] * 3)  # bounds far away: no rejection
    sampler = InformedSampler(space, START, GOAL)
    c_best = 3.0
    sampler.update(c_best)
    rng = np.random.default_rng(5)
    x = sampler.sample_ellipsoid(rng, 40000)
    assert in_informed_set(x, START, GOAL, c_best).all()
    # the affine image of the uniform ball: mean = centre, covariance = C L Lᵀ Cᵀ / (d + 2)
    c = rotation_to_world_frame(START, GOAL)
    lscale = ellipsoid_transform(c_best, sampler.c_min, 3)
    expected_cov = c @ lscale @ lscale.T @ c.T / 5
    assert np.allclose(x.mean(axis=0), sampler.centre, atol=0.02)
    assert np.allclose(np.cov(x.T), expected_cov, atol=0.01)
    # and it fills the ellipsoid: half the "radius" holds 1/8 of the samples
    inner = in_informed_set(x, START, GOAL, c_best)  # all True; compare with the shrunken copy
    local = (x - sampler.centre) @ c @ np.linalg.inv(lscale)
    assert inner.all() and np.mean(np.linalg.norm(local, axis=1) <= 0.5) == pytest.approx(0.125, abs=0.01)


def test_sampler_respects_bounds_is_uniform_before_a_solution_and_gives_up_when_empty():
    space = euclidean_space([-math.pi] * 3, [math.pi] * 3)
    sampler = InformedSampler(space, START, GOAL)
    rng = np.random.default_rng(1)
    before = np.array([sampler.sample(rng) for _ in range(2000)])
    assert before.min() < -2.5 and before.max() > 2.5  # the whole box
    sampler.update(2.5)
    after = np.array([sampler.sample(rng) for _ in range(2000)])
    assert in_informed_set(after, START, GOAL, 2.5).all()
    assert np.all(after >= space.lower) and np.all(after <= space.upper)
    # an ellipse that lies outside the bounds: bounded attempts, then None (no endless loop)
    far = InformedSampler(euclidean_space([0, 0], [1, 1]), np.array([5.0, 5.0]), np.array([6.0, 5.0]),
                          max_attempts=20)
    far.update(1.01)
    assert far.sample(rng) is None and far.rejected == 20


def test_big_ellipse_samples_the_box_and_keeps_points_inside():
    space = euclidean_space([-1, -1], [1, 1])
    sampler = InformedSampler(space, np.array([-0.5, 0.0]), np.array([0.5, 0.0]))
    sampler.update(10.0)  # ellipse area ≫ box area
    assert phs_measure(10.0, 1.0, 2) > space.measure
    rng = np.random.default_rng(2)
    x = np.array([sampler.sample(rng) for _ in range(4000)])
    assert x.mean(axis=0) == pytest.approx([0, 0], abs=0.05)
    assert np.var(x[:, 0]) == pytest.approx(1 / 3, abs=0.03)  # uniform on [-1, 1]


def test_informed_sampling_refuses_wrapped_spaces():
    with pytest.raises(ValueError, match="Euclidean"):
        InformedSampler(torus_space(2), np.zeros(2), np.ones(2))


def test_batched_informed_samples_stay_inside_the_set_and_the_bounds():
    space = euclidean_space([-math.pi] * 3, [math.pi] * 3)
    sampler = InformedSampler(space, START, GOAL)
    rng = np.random.default_rng(3)
    assert sampler.sample_many(rng, 50).shape == (50, 3)  # uniform before a solution
    sampler.update(5.5)  # an ellipsoid that pokes out of the box: some samples are dropped
    x = sampler.sample_many(rng, 5000)
    assert 0 < len(x) < 5000 and sampler.rejected == 5000 - len(x)
    assert in_informed_set(x, START, GOAL, 5.5).all()
    assert np.all(x >= space.lower) and np.all(x <= space.upper)
