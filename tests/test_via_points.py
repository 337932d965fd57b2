"""Via-point trajectories (robot_3r_trajectory.via_points)."""
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from robot_3r_trajectory.via_points import (
    LAB_VIA_POINTS, build_segments, durations_from_limits, heuristic_via_velocities, lab_via_points,
    peak_rates, rest_to_rest_peaks, spline_via_velocities, via_point_trajectory)

paths = st.integers(2, 8).flatmap(
    lambda k: st.lists(st.lists(st.floats(-3.0, 3.0), min_size=3, max_size=3), min_size=k, max_size=k)
).map(np.array)


def robot_limits():
    from robot_3r_description.model import load_robot
    robot = load_robot()
    return robot.velocity_limit, robot.acceleration_limit


def test_lab_via_points_are_the_19_of_the_lab():
    points = lab_via_points()
    assert points.shape == (19, 3)
    np.testing.assert_array_equal(points[0], [0.0, 0.0, 0.0])
    np.testing.assert_array_equal(points[12], [1.13, 1.01, 0.9])
    np.testing.assert_array_equal(points[-1], [1.01, 1.51, 1.41])
    points[0, 0] = 5.0  # a fresh copy: the constant stays intact
    assert LAB_VIA_POINTS[0][0] == 0.0


def test_lab_defaults_give_163_points_over_36_s():
    result = via_point_trajectory(lab_via_points(), duration=2.0, points_per_segment=10)
    assert result.num_points == 10 + 17 * 9 == 163
    assert result.duration == pytest.approx(36.0)
    assert result.samples.times[-1] == pytest.approx(36.0)
    # Shared endpoints are not duplicated: times strictly increase (the controller requires it).
    assert np.all(np.diff(result.samples.times) > 0)
    np.testing.assert_array_equal(result.via_indices, np.arange(19) * 9)
    # Every via point is a sample, reached at rest, at 2 s steps.
    np.testing.assert_allclose(result.samples.positions[result.via_indices], lab_via_points(), atol=1e-12)
    np.testing.assert_allclose(result.samples.velocities[result.via_indices], 0.0, atol=1e-12)
    np.testing.assert_allclose(result.samples.times[result.via_indices], np.arange(19) * 2.0, atol=1e-12)


def test_samples_lie_on_the_segment_cubics():
    points = lab_via_points()
    result = via_point_trajectory(points, duration=2.0, points_per_segment=10)
    for i in range(len(points) - 1):
        tau = np.linspace(0.0, 2.0, 10)
        s = tau / 2.0
        # Rest-to-rest cubic in closed form: q_i + Δq (3 s^2 − 2 s^3).
        expected = points[i] + np.outer(3 * s**2 - 2 * s**3, points[i + 1] - points[i])
        start = result.via_indices[i]
        np.testing.assert_allclose(result.samples.positions[start:start + 10], expected, atol=1e-12)


@settings(max_examples=40, deadline=None)
@given(paths, st.sampled_from([None, "spline", "heuristic"]))
def test_continuity_at_via_points(points, smooth):
    result = via_point_trajectory(points, duration=1.5, points_per_segment=5, smooth=smooth)
    segments = result.trajectory.segments
    for before, after in zip(segments, segments[1:]):
        q_end, v_end, a_end = before.evaluate(before.tf)
        q_start, v_start, a_start = after.evaluate(after.t0)
        np.testing.assert_allclose(q_end, q_start, atol=1e-12)
        np.testing.assert_allclose(v_end, v_start, atol=1e-12)
        if smooth == "spline":
            np.testing.assert_allclose(a_end, a_start, atol=1e-9)
    np.testing.assert_allclose(segments[0].velocity(segments[0].t0), 0.0, atol=1e-12)
    np.testing.assert_allclose(segments[-1].velocity(segments[-1].tf), 0.0, atol=1e-12)
    np.testing.assert_allclose(result.samples.positions[result.via_indices], points, atol=1e-12)


def test_spline_moves_through_via_points_without_stopping():
    points = np.array([[0.0, 0, 0], [1.0, 0.5, -0.5], [2.0, 1.0, -1.0], [3.0, 1.5, -1.5]])
    velocities = spline_via_velocities(points, [1.0, 1.0, 1.0])
    # Equally spaced collinear via points: the system is symmetric, so both interior velocities agree.
    assert np.all(velocities[1:-1, 0] > 0)
    np.testing.assert_allclose(velocities[1], velocities[2], atol=1e-12)
    # The spline system with v_0 = v_K = 0 for three equal steps gives v = 1.2 Δ/h (hand solution).
    np.testing.assert_allclose(velocities[1], 1.2 * (points[1] - points[0]), atol=1e-12)


def test_heuristic_velocity_is_zero_where_a_joint_turns_round():
    points = np.array([[0.0], [1.0], [0.0], [-1.0]])
    velocities = heuristic_via_velocities(points, [1.0, 1.0, 1.0])
    np.testing.assert_allclose(velocities[:, 0], [0.0, 0.0, -1.0, 0.0])


@pytest.mark.parametrize("durations", [[1.0, 1.0], [1.0, 0.25], [0.3, 2.0]])
def test_heuristic_pauses_where_the_slope_changes_sign(durations):
    """Points [0, 1, 0.5]: the slopes +1/T_0 and −0.5/T_1 have opposite signs, so the joint
    pauses at the middle via point whatever the durations (their average would not be 0)."""
    points = np.array([[0.0], [1.0], [0.5]])
    velocities = heuristic_via_velocities(points, durations)
    assert velocities[1, 0] == 0.0
    np.testing.assert_array_equal(velocities[[0, 2], 0], [0.0, 0.0])
    # The sampled trajectory stands still there too.
    result = via_point_trajectory(points, duration=durations, points_per_segment=5, smooth="heuristic")
    middle = result.via_indices[1]
    assert result.samples.positions[middle, 0] == pytest.approx(1.0, abs=1e-12)
    assert result.samples.velocities[middle, 0] == pytest.approx(0.0, abs=1e-12)


def test_heuristic_averages_the_slopes_where_a_joint_keeps_going():
    """Same sign: the average of the adjacent slopes Δ_i/T_i, per joint and with unequal
    durations; in the same via point another joint that turns round pauses."""
    points = np.array([[0.0, 0.0], [1.0, 1.0], [3.0, 0.5]])
    velocities = heuristic_via_velocities(points, [1.0, 0.5])
    # joint 0: slopes 1 and 4 -> 2.5; joint 1: slopes 1 and -1 -> 0
    np.testing.assert_allclose(velocities[1], [2.5, 0.0], atol=1e-15)
    # A joint that stands still on one side arrives at rest (no overshoot past the via point).
    assert heuristic_via_velocities(np.array([[0.0], [1.0], [1.0]]), [1.0, 1.0])[1, 0] == 0.0


def test_rest_to_rest_peak_formulas():
    v, a = rest_to_rest_peaks([0.6, -1.2], 2.0)
    np.testing.assert_allclose(v, [0.45, 0.9])
    np.testing.assert_allclose(a, [0.9, 1.8])


def test_durations_from_urdf_limits_meet_a_limit_exactly():
    v_max, a_max = robot_limits()
    np.testing.assert_allclose(v_max, 1.25)
    np.testing.assert_allclose(a_max, 0.8)
    points = lab_via_points()
    durations = durations_from_limits(points, v_max, a_max)
    trajectory = build_segments(points, durations)
    for i, segment in enumerate(trajectory.segments):
        delta = np.abs(points[i + 1] - points[i])
        v_peak, a_peak = rest_to_rest_peaks(delta, segment.duration)
        assert np.all(v_peak <= v_max + 1e-12) and np.all(a_peak <= a_max + 1e-12)
        # Shortest: some joint touches a limit (or the segment has the minimum duration).
        touches = np.isclose(v_peak, v_max).any() or np.isclose(a_peak, a_max).any()
        assert touches or np.isclose(segment.duration, 0.1)
    # These small steps are acceleration bound: T = sqrt(6 |Δq| / 0.8) for the largest step.
    np.testing.assert_allclose(durations[0], np.sqrt(6 * 0.17 / 0.8))


def test_large_step_is_velocity_bound():
    durations = durations_from_limits([[0.0, 0, 0], [3.0, 0, 0]], 1.25, 0.8)
    # With the URDF limits the acceleration bound sqrt(6·3/0.8) = 4.74 s exceeds 1.5·3/1.25 = 3.6 s ...
    np.testing.assert_allclose(durations, [np.sqrt(6 * 3.0 / 0.8)])
    # ... and with a generous acceleration limit the velocity bound decides.
    durations = durations_from_limits([[0.0, 0, 0], [3.0, 0, 0]], 1.25, 10.0)
    np.testing.assert_allclose(durations, [1.5 * 3.0 / 1.25])


@pytest.mark.parametrize("smooth", [None, "spline", "heuristic"])
def test_limit_timing_respects_urdf_limits(smooth):
    v_max, a_max = robot_limits()
    result = via_point_trajectory(lab_via_points(), points_per_segment=10, smooth=smooth,
                                  velocity_limit=v_max, acceleration_limit=a_max)
    v_peak, a_peak = peak_rates(result.trajectory, resolution=400)
    assert np.all(v_peak <= v_max + 1e-9)
    assert np.all(a_peak <= a_max + 1e-9)
    # Shortest under the rule: a limit is met (within the sampling of the peak search).
    assert max(np.max(v_peak / v_max), np.max(a_peak / a_max)) > 0.99
    assert result.duration < 36.0


def test_identical_consecutive_via_points_get_the_minimum_duration():
    durations = durations_from_limits([[0.0, 0, 0], [0.0, 0, 0], [0.5, 0, 0]], 1.25, 0.8, min_duration=0.25)
    assert durations[0] == 0.25


@pytest.mark.parametrize("kwargs, message", [
    (dict(via_points=[[0, 0, 0]]), "at least 2 via points"),
    (dict(via_points=[0, 0, 0]), "2-D array"),
    (dict(via_points=[[0, 0, 0], [np.nan, 0, 0]]), "finite"),
    (dict(via_points=[[0, 0, 0], [1, 1, 1]], duration=0.0), "finite and positive"),
    (dict(via_points=[[0, 0, 0], [1, 1, 1]], duration=[1.0, 2.0]), "2 segment durations for 1"),
    (dict(via_points=[[0, 0, 0], [1, 1, 1]], points_per_segment=1), "at least 2"),
    (dict(via_points=[[0, 0, 0], [1, 1, 1]], smooth="bezier"), "smooth must be one of"),
])
def test_bad_input_is_a_clear_value_error(kwargs, message):
    with pytest.raises(ValueError, match=message):
        via_point_trajectory(**kwargs)


def test_smooth_limit_timing_is_much_shorter_than_rest_to_rest():
    v_max, a_max = robot_limits()
    rest = via_point_trajectory(lab_via_points(), velocity_limit=v_max, acceleration_limit=a_max)
    spline = via_point_trajectory(lab_via_points(), smooth=True, velocity_limit=v_max, acceleration_limit=a_max)
    assert spline.duration < 0.8 * rest.duration
    # It keeps moving through the interior via points.
    assert np.all(np.abs(spline.via_velocities[1:-1]).max(axis=1) > 0)
