"""Cubic and quintic point-to-point polynomials (robot_3r_description.polynomial)."""
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from robot_3r_description.polynomial import (
    PiecewiseTrajectory, PolynomialSegment, boundary_matrix, cubic_coefficients,
    evaluate_coefficients, quintic_coefficients)

# The lab's concepts/cubic_trajectory.py example (lab5_facts §7).
Q0 = np.array([0.0, 0.5, 1.0])
QF = np.array([1.0, 1.0, 0.5])

finite = st.floats(-3.0, 3.0, allow_nan=False)
joint_vectors = st.lists(finite, min_size=3, max_size=3).map(np.array)


def test_cubic_matrix_is_the_manuals_system():
    a = boundary_matrix(1.0, 3.0, 3)
    expected = np.array([[1, 1, 1, 1], [0, 1, 2, 3], [1, 3, 9, 27], [0, 1, 6, 27]], dtype=float)
    np.testing.assert_array_equal(a, expected)


def test_quintic_matrix_rows():
    a = boundary_matrix(0.0, 2.0, 5)
    np.testing.assert_array_equal(a[:3], [[1, 0, 0, 0, 0, 0], [0, 1, 0, 0, 0, 0], [0, 0, 2, 0, 0, 0]])
    np.testing.assert_array_equal(a[3], [1, 2, 4, 8, 16, 32])
    np.testing.assert_array_equal(a[4], [0, 1, 4, 12, 32, 80])
    np.testing.assert_array_equal(a[5], [0, 0, 2, 12, 48, 160])


def test_lab_example_peak_velocity_at_half_time():
    """Manual Question 8: joint 1 peaks at tf/2 = 4 s; 0.1875, 0.09375, −0.09375 rad/s."""
    segment = PolynomialSegment.cubic(Q0, QF, 0.0, 8.0)
    times = np.linspace(0.0, 8.0, 801)
    v = segment.velocity(times)
    assert times[np.argmax(np.abs(v[:, 0]))] == pytest.approx(4.0)
    np.testing.assert_allclose(segment.velocity(4.0)[0], [0.1875, 0.09375, -0.09375], atol=1e-15)


@settings(max_examples=60, deadline=None)
@given(joint_vectors, joint_vectors, st.floats(-50, 50), st.floats(0.1, 20))
def test_rest_to_rest_cubic_peak_is_1_5_dq_over_t(q0, qf, t0, duration):
    segment = PolynomialSegment.cubic(q0, qf, t0, t0 + duration)
    peak = segment.velocity(t0 + duration / 2)[0]
    np.testing.assert_allclose(peak, 1.5 * (qf - q0) / duration, rtol=1e-12, atol=1e-12)
    # No sample on a fine grid exceeds the mid-time speed.
    v = segment.velocity(np.linspace(t0, t0 + duration, 401))
    assert np.all(np.abs(v) <= np.abs(peak) + 1e-12)
    # Peak acceleration 6 Δq / T² at both ends.
    np.testing.assert_allclose(segment.acceleration(t0)[0], 6 * (qf - q0) / duration**2, rtol=1e-10,
                               atol=1e-12)


@settings(max_examples=80, deadline=None)
@given(joint_vectors, joint_vectors, joint_vectors, joint_vectors, st.floats(-40, 40), st.floats(0.2, 10))
def test_cubic_boundary_conditions(q0, qf, v0, vf, t0, duration):
    tf = t0 + duration
    segment = PolynomialSegment.cubic(q0, qf, t0, tf, v0, vf)
    q, v, _ = segment.evaluate([t0, tf])
    np.testing.assert_allclose(q, [q0, qf], rtol=0, atol=1e-12)
    np.testing.assert_allclose(v, [v0, vf], rtol=0, atol=1e-12)


@settings(max_examples=80, deadline=None)
@given(joint_vectors, joint_vectors, joint_vectors, joint_vectors, joint_vectors, joint_vectors,
       st.floats(-40, 40), st.floats(0.5, 10))
def test_quintic_boundary_conditions(q0, qf, v0, vf, a0, af, t0, duration):
    tf = t0 + duration
    segment = PolynomialSegment.quintic(q0, qf, t0, tf, v0, vf, a0, af)
    q, v, a = segment.evaluate([t0, tf])
    np.testing.assert_allclose(q, [q0, qf], rtol=0, atol=1e-12)
    np.testing.assert_allclose(v, [v0, vf], rtol=0, atol=1e-12)
    np.testing.assert_allclose(a, [a0, af], rtol=0, atol=1e-11)


def test_absolute_time_coefficients_give_the_same_polynomial():
    """The manual's system in absolute t and the local-time segment describe one polynomial."""
    v0, vf = np.array([0.1, -0.2, 0.3]), np.array([0.0, 0.4, -0.1])
    absolute = cubic_coefficients(Q0, v0, QF, vf, tf=5.0, t0=2.0)
    segment = PolynomialSegment.cubic(Q0, QF, 2.0, 5.0, v0, vf)
    times = np.linspace(2.0, 5.0, 31)
    for k in range(3):
        np.testing.assert_allclose(evaluate_coefficients(absolute, times, k),
                                   [segment.position, segment.velocity, segment.acceleration][k](times),
                                   atol=1e-11)
    absolute5 = quintic_coefficients(Q0, v0, 0.2, QF, vf, -0.3, 3.0)
    segment5 = PolynomialSegment.quintic(Q0, QF, 1.0, 4.0, v0, vf, 0.2, -0.3)
    taus = np.linspace(0.0, 3.0, 31)
    np.testing.assert_allclose(evaluate_coefficients(absolute5, taus), segment5.position(1.0 + taus), atol=1e-10)
    shifted5 = quintic_coefficients(Q0, v0, 0.2, QF, vf, -0.3, tf=4.0, t0=1.0)
    np.testing.assert_allclose(evaluate_coefficients(shifted5, 1.0 + taus), segment5.position(1.0 + taus),
                               atol=1e-9)


def test_derivatives_match_finite_differences():
    segment = PolynomialSegment.quintic(Q0, QF, 0.0, 3.0, 0.2, -0.1, 0.5, 0.0)
    t, h = np.linspace(0.2, 2.8, 9), 1e-5
    np.testing.assert_allclose(segment.velocity(t), (segment.position(t + h) - segment.position(t - h)) / (2 * h),
                               atol=1e-8)
    np.testing.assert_allclose(segment.acceleration(t),
                               (segment.velocity(t + h) - segment.velocity(t - h)) / (2 * h), atol=1e-8)


def test_samples_lie_on_the_polynomial():
    segment = PolynomialSegment.cubic(Q0, QF, 0.0, 6.0)
    samples = segment.sample(50)
    assert len(samples) == 50
    assert samples.times[0] == 0.0 and samples.times[-1] == 6.0
    coefficients = segment.coefficients
    for t, q in zip(samples.times, samples.positions):
        by_hand = sum(coefficients[k] * t**k for k in range(4))
        np.testing.assert_allclose(q, by_hand, atol=1e-13)
    np.testing.assert_allclose(samples.velocities[[0, -1]], 0.0, atol=1e-15)


def test_scalar_velocity_broadcasts_and_single_joint_works():
    one = PolynomialSegment.cubic(0.0, 2.0, 0.0, 1.0, v0=1.0)
    assert one.coefficients.shape == (4, 1)
    np.testing.assert_allclose(one.velocity(0.0), [[1.0]])
    many = PolynomialSegment.cubic(Q0, QF, 0.0, 1.0, v0=0.5)
    np.testing.assert_allclose(many.velocity(0.0), [[0.5, 0.5, 0.5]], atol=1e-15)


@pytest.mark.parametrize("kwargs, message", [
    (dict(q0=[0, 0, 0], qf=[1, 1], t0=0, tf=1), "qf has 2 joint values, expected 3"),
    (dict(q0=[0, np.nan, 0], qf=[1, 1, 1], t0=0, tf=1), "q0 must be finite"),
    (dict(q0=[0, 0, 0], qf=[1, 1, 1], t0=1, tf=1), "final time must come after"),
    (dict(q0=[0, 0, 0], qf=[1, 1, 1], t0=0, tf=np.inf), "times must be finite"),
])
def test_bad_input_is_a_clear_value_error(kwargs, message):
    with pytest.raises(ValueError, match=message):
        PolynomialSegment.cubic(**kwargs)


def test_sample_needs_two_points():
    with pytest.raises(ValueError, match="at least 2"):
        PolynomialSegment.cubic(Q0, QF, 0, 1).sample(1)


def test_piecewise_evaluation_picks_segments_and_holds_ends():
    first = PolynomialSegment.cubic(Q0, QF, 0.0, 2.0)
    second = PolynomialSegment.cubic(QF, Q0, 2.0, 5.0)
    trajectory = PiecewiseTrajectory((first, second))
    np.testing.assert_array_equal(trajectory.breakpoints, [0.0, 2.0, 5.0])
    times = np.array([-1.0, 0.0, 1.0, 2.0, 3.5, 5.0, 9.0])
    q, v, a = trajectory.evaluate(times)
    np.testing.assert_allclose(q[[0, 1]], [Q0, Q0], atol=1e-15)
    np.testing.assert_allclose(q[2], first.position(1.0)[0])
    np.testing.assert_allclose(q[3], QF, atol=1e-12)
    np.testing.assert_allclose(q[4], second.position(3.5)[0])
    np.testing.assert_allclose(q[[5, 6]], [Q0, Q0], atol=1e-12)
    np.testing.assert_array_equal(v[[0, 6]], 0.0)
    np.testing.assert_array_equal(a[[0, 6]], 0.0)


def test_piecewise_rejects_gaps():
    with pytest.raises(ValueError, match="contiguous"):
        PiecewiseTrajectory((PolynomialSegment.cubic(Q0, QF, 0, 1), PolynomialSegment.cubic(QF, Q0, 1.5, 2)))
    with pytest.raises(ValueError, match="at least one segment"):
        PiecewiseTrajectory(())
