"""The simulator's execution core (no ROS): JTC acceptance checks, spline interpolation,
feasibility for a kinematic arm, tolerances and result codes.

Interpolation is checked against an independent implementation: scipy's
``BPoly.from_derivatives`` (piecewise Bernstein polynomials matching the given derivatives at
the breakpoints), which builds the same linear / cubic Hermite / quintic pieces.
"""
import math

import numpy as np
import pytest

from robot_3r_description.model import load_robot
from robot_3r_sim import execution as ex

JOINTS = ("joint1", "joint2", "joint3")
S = 1_000_000_000


@pytest.fixture(scope="module")
def limits():
    return ex.Limits.from_robot(load_robot())


def point(positions, t, velocities=(), accelerations=(), effort=()):
    return ex.RawPoint(tuple(positions), tuple(velocities), tuple(accelerations), tuple(effort),
                       int(round(t * S)))


def raw(points, names=JOINTS, stamp_ns=0):
    return ex.RawTrajectory(tuple(names), tuple(points), stamp_ns)


def reject_reason(trajectory, limits, now_ns=10 * S, **kwargs):
    with pytest.raises(ex.GoalRejected) as info:
        ex.validate_trajectory(trajectory, JOINTS, limits, now_ns, **kwargs)
    return str(info.value)


# ------------------------------------------------------------------------------------------
# Acceptance checks, in JTC's order and words
# ------------------------------------------------------------------------------------------
REJECTIONS = [
    ("too few joints", raw([point((0, 0), 1)], names=("joint1", "joint2")),
     "Joints on incoming trajectory don't match the controller joints."),
    ("no joints at all", raw([point((), 1)], names=()),
     "Joints on incoming trajectory don't match the controller joints."),
    ("empty", raw([]), "Empty trajectory received."),
    ("unknown joint", raw([point((0, 0, 0), 1)], names=("joint1", "joint2", "elbow")),
     "Incoming joint elbow doesn't match the controller's joints."),
    ("duplicate joint", raw([point((0, 0, 0), 1)], names=("joint1", "joint2", "joint2")),
     "Incoming joint joint2 appears more than once in joint_names."),
    ("last velocity", raw([point((0, 0, 0), 1), point((0.1, 0, 0), 2, (0, 0.5, 0))]),
     "Velocity of last trajectory point of joint joint2 is not zero: 0.5"),
    ("ends in the past", raw([point((0, 0, 0), 1)], stamp_ns=5 * S),
     "Received trajectory with non-zero start time (5.000000) that ends in the past (6.000000)"),
    ("time not increasing", raw([point((0, 0, 0), 1), point((0.1, 0, 0), 1)]),
     "Time between points 0 and 1 is not strictly increasing, it is 1 and 1 respectively"),
    ("time decreasing", raw([point((0, 0, 0), 1), point((0.1, 0, 0), 2), point((0, 0, 0), 1.5)]),
     "Time between points 1 and 2 is not strictly increasing, it is 2 and 1.5 respectively"),
    ("positions size", raw([point((0, 0, 0), 1), point((0.1, 0), 2)]),
     "Mismatch between joint_names size (3) and positions (2) at point #1."),
    ("velocities size", raw([point((0, 0, 0), 1, (0, 0))]),
     "Mismatch between joint_names size (3) and velocities (2) at point #0."),
    ("accelerations size", raw([point((0, 0, 0), 1, (0, 0, 0), (0,))]),
     "Mismatch between joint_names size (3) and accelerations (1) at point #0."),
    ("effort", raw([point((0, 0, 0), 1, effort=(1, 1, 1))]),
     "Trajectories with effort fields are only supported for controllers using the 'effort' "
     "command interface."),
    ("nan position", raw([point((0, math.nan, 0), 1)]),
     "Non-finite position nan of joint joint2 at point #0."),
    ("inf velocity", raw([point((0, 0, 0), 1, (math.inf, 0, 0)), point((0, 0, 0), 2)]),
     "Non-finite velocity inf of joint joint1 at point #0."),
    ("out of limits", raw([point((0, 0, 0), 1), point((0, 0, 3.2), 2)]),
     "Position 3.2000 of joint joint3 at point #1 is outside the URDF limits [-3.14, 3.14]."),
    ("negative time", raw([point((0, 0, 0), -0.5), point((0.1, 0, 0), 1)]),
     "time_from_start of point #0 is negative (-0.5 s): times count from the trajectory start "
     "and must be >= 0."),
    ("first bad size wins", raw([point((0, 0, 0), 1, (0, 0, 0), (0, 0)), point((0, 0), 2)]),
     "Mismatch between joint_names size (3) and accelerations (2) at point #0."),
    ("first non-finite wins", raw([point((0, 0, 0), 1, (0, 0, math.nan)),
                                   point((math.inf, 0, 0), 2, (0, 0, 0))]),
     "Non-finite velocity nan of joint joint3 at point #0."),
    ("non-finite in incoming order", raw([point((0, math.nan, math.inf), 1)],
                                         names=("joint3", "joint1", "joint2")),
     "Non-finite position nan of joint joint1 at point #0."),
]


@pytest.mark.parametrize("case, trajectory, reason", REJECTIONS, ids=[r[0] for r in REJECTIONS])
def test_rejections_give_jtc_reason(case, trajectory, reason, limits):
    assert reject_reason(trajectory, limits) == reason


def test_nonzero_end_velocity_allowed_by_flag(limits):
    tr = ex.validate_trajectory(raw([point((0, 0, 0), 1), point((0.1, 0, 0), 2, (0, 0.5, 0))]),
                                JOINTS, limits, 0, allow_nonzero_velocity_at_trajectory_end=True)
    assert tr.velocities[-1, 1] == 0.5


def test_past_stamp_that_ends_in_the_future_is_accepted(limits):
    tr = ex.validate_trajectory(raw([point((0, 0, 0), 1), point((0.1, 0, 0), 8)], stamp_ns=5 * S),
                                JOINTS, limits, 10 * S)
    assert tr.stamp_ns == 5 * S


def test_point_zero_may_be_at_time_zero_and_joints_are_resorted(limits):
    tr = ex.validate_trajectory(
        raw([point((1, 2, 3), 0, (0.1, 0.2, 0.3)), point((0.4, 0.5, 0.6), 1.25, (0, 0, 0))],
            names=("joint3", "joint1", "joint2")), JOINTS, limits, 0)
    np.testing.assert_array_equal(tr.positions, [[2, 3, 1], [0.5, 0.6, 0.4]])
    np.testing.assert_array_equal(tr.velocities[0], [0.2, 0.3, 0.1])
    np.testing.assert_array_equal(tr.times, [0.0, 1.25])
    assert tr.has_velocities.tolist() == [True, True]
    assert tr.has_accelerations.tolist() == [False, False]


# ------------------------------------------------------------------------------------------
# Interpolation against scipy
# ------------------------------------------------------------------------------------------
def reference(times, positions, velocities=None, accelerations=None):
    """scipy piecewise polynomial matching the given derivatives at each point, per joint."""
    from scipy.interpolate import BPoly  # here: only this file's worker pays the import

    columns = [positions] + [d for d in (velocities, accelerations) if d is not None]
    stacked = np.stack(columns, axis=-1)  # (K, n, derivatives)
    return [BPoly.from_derivatives(times, stacked[:, j, :]) for j in range(stacked.shape[1])]


def plan_for(points, state=(0, 0, 0), stamp_ns=0, takeup_ns=0, limits=None):
    tr = ex.validate_trajectory(raw(points, stamp_ns=stamp_ns), JOINTS, limits, takeup_ns)
    start = stamp_ns or takeup_ns
    return ex.SplineTrajectory(tr, start, takeup_ns, ex.hold(state))


Q = np.array([[0.0, 0.0, 0.0], [0.3, -0.2, 0.5], [0.6, 0.1, 0.2], [0.4, 0.4, -0.1]])
V = np.array([[0.0, 0.0, 0.0], [0.3, 0.1, -0.2], [-0.1, 0.2, 0.0], [0.0, 0.0, 0.0]])
A = np.array([[0.0, 0.0, 0.0], [0.1, -0.3, 0.2], [0.0, 0.4, -0.1], [0.0, 0.0, 0.0]])
T = np.array([0.0, 0.8, 1.7, 2.5])


@pytest.mark.parametrize("fields", ["p", "pv", "pva"])
def test_spline_matches_scipy(fields, limits):
    vel = V if "v" in fields else None
    acc = A if "a" in fields else None
    points = [point(Q[i], T[i], () if vel is None else vel[i], () if acc is None else acc[i])
              for i in range(len(T))]
    plan = plan_for(points, limits=limits, takeup_ns=3 * S)
    expected = reference(T, Q, vel, acc)
    degree = {"p": 1, "pv": 3, "pva": 5}[fields]
    assert {seg.order for seg in plan.segments} == {degree}
    for t in np.linspace(0, T[-1] - 1e-9, 97):
        sample = plan.sample(float(t))
        for j in range(3):
            assert sample.positions[j] == pytest.approx(expected[j](t), abs=1e-12)
            assert sample.velocities[j] == pytest.approx(expected[j](t, 1), abs=1e-10)
            if fields != "p":
                assert sample.accelerations[j] == pytest.approx(expected[j](t, 2), abs=1e-9)


def test_mixed_fields_pick_the_degree_per_segment(limits):
    points = [point(Q[0], T[0], V[0], A[0]), point(Q[1], T[1], V[1], A[1]), point(Q[2], T[2], V[2]),
              point(Q[3], T[3])]
    plan = plan_for(points, limits=limits)
    assert [seg.order for seg in plan.segments] == [5, 3, 1]


def test_blend_from_current_state_when_first_point_is_later(limits):
    state = ex.Sample(np.array([0.1, 0.2, 0.3]), np.array([0.05, 0.0, -0.05]), np.zeros(3))
    tr = ex.validate_trajectory(raw([point(Q[1], 1.0, V[1]), point(Q[2], 2.0, (0, 0, 0))]), JOINTS,
                                limits, 0)
    plan = ex.SplineTrajectory(tr, 4 * S, 4 * S, state)
    assert plan.has_blend and plan.segments[0].order == 3
    expected = reference([0.0, 1.0], np.stack([state.positions, Q[1]]),
                         np.stack([state.velocities, V[1]]))
    for t in (0.0, 0.25, 0.5, 0.99):
        np.testing.assert_allclose(plan.sample(t).positions, [e(t) for e in expected], atol=1e-12)
    np.testing.assert_allclose(plan.sample_at(4 * S + S).positions, Q[1], atol=1e-12)


def test_linear_blend_when_points_carry_positions_only(limits):
    plan = plan_for([point((0.4, 0, 0), 2.0)], state=(0.0, 0.1, 0.0), takeup_ns=S, limits=limits)
    assert plan.segments[0].order == 1
    np.testing.assert_allclose(plan.sample(1.0).positions, [0.2, 0.05, 0.0], atol=1e-15)
    np.testing.assert_allclose(plan.sample(1.0).velocities, [0.2, -0.05, 0.0], atol=1e-15)


def test_holds_before_start_and_after_end(limits):
    stamp = 7 * S
    plan = plan_for([point((0, 0, 0), 0), point((0.5, 0, 0), 1.0)], stamp_ns=stamp,
                    takeup_ns=6 * S, limits=limits)
    before = plan.sample_at(6 * S + S // 2)
    np.testing.assert_array_equal(before.positions, [0, 0, 0])
    after = plan.sample_at(stamp + 5 * S)
    np.testing.assert_array_equal(after.positions, [0.5, 0, 0])
    np.testing.assert_array_equal(after.velocities, [0, 0, 0])
    assert plan.end_ns == 8 * S


def test_single_point_at_time_zero_holds_it(limits):
    plan = plan_for([point((0.0, 0.0, 0.0), 0.0)], limits=limits)
    assert plan.segments == ()
    np.testing.assert_array_equal(plan.sample(0.5).positions, [0, 0, 0])


# ------------------------------------------------------------------------------------------
# Feasibility for a kinematic arm
# ------------------------------------------------------------------------------------------
def test_peak_speed_of_rest_to_rest_cubic_is_three_halves_mean_speed(limits):
    # q(t) = Δ(3s² − 2s³), s = t/T: peak speed 1.5 Δ/T at t = T/2.
    plan = plan_for([point((0, 0, 0), 0, (0, 0, 0)), point((0, 1.0, 0), 2.0, (0, 0, 0))],
                    limits=limits)
    joint, speed, t = plan.peak_speed()
    assert (joint, t) == (1, pytest.approx(1.0))
    assert speed == pytest.approx(0.75, abs=1e-12)
    ex.check_feasibility(plan, limits, ex.hold((0, 0, 0)))


def test_too_fast_is_rejected_with_joint_and_speed(limits):
    plan = plan_for([point((0, 0, 0), 0, (0, 0, 0)), point((0, 0, 2.0), 1.0, (0, 0, 0))],
                    limits=limits)
    with pytest.raises(ex.GoalRejected) as info:
        ex.check_feasibility(plan, limits, ex.hold((0, 0, 0)))
    assert str(info.value).startswith(
        "Trajectory needs 3.000 rad/s on joint joint3 (at t = 0.500 s), above the URDF velocity "
        "limit 1.25 rad/s")
    ex.check_feasibility(plan, limits, ex.hold((0, 0, 0)), enforce_velocity_limits=False)


@pytest.mark.parametrize("peak, accepted", [(1.25, True), (1.26, False)])
def test_velocity_limit_boundary(peak, accepted, limits):
    """A rest-to-rest cubic over T peaks at 1.5 Δ/T (at T/2): exactly at the URDF limit of
    1.25 rad/s it is accepted, at 1.26 rad/s rejected with the speed in the message."""
    duration = 1.2
    delta = peak * duration / 1.5
    plan = plan_for([point((0, 0, 0), 0, (0, 0, 0)), point((delta, 0, 0), duration, (0, 0, 0))],
                    limits=limits)
    assert plan.peak_speed()[1] == pytest.approx(peak, abs=1e-12)
    if accepted:
        ex.check_feasibility(plan, limits, ex.hold((0, 0, 0)))
        return
    with pytest.raises(ex.GoalRejected) as info:
        ex.check_feasibility(plan, limits, ex.hold((0, 0, 0)))
    assert str(info.value).startswith(
        "Trajectory needs 1.260 rad/s on joint joint1 (at t = 0.600 s), above the URDF velocity "
        "limit 1.25 rad/s")


def test_blend_speed_counts(limits):
    # 1 rad in 0.5 s on the linear blend: 2 rad/s.
    plan = plan_for([point((1.0, 0, 0), 0.5)], state=(0, 0, 0), limits=limits)
    with pytest.raises(ex.GoalRejected, match=r"needs 2\.000 rad/s on joint joint1"):
        ex.check_feasibility(plan, limits, ex.hold((0, 0, 0)))


def test_jump_at_start_is_rejected(limits):
    plan = plan_for([point((0, 0.5, 0), 0), point((0, 0.6, 0), 1)], state=(0, 0, 0), limits=limits)
    with pytest.raises(ex.GoalRejected, match=r"starts 0\.5000 rad away from the current position "
                                              r"of joint joint2"):
        ex.check_feasibility(plan, limits, ex.hold((0, 0, 0)))


def test_interpolated_overshoot_beyond_limits_is_rejected(limits):
    # Points inside the limits, but the cubic through a fast via point overshoots 3.14.
    points = [point((0, 0, 3.0), 0, (0, 0, 0)), point((0, 0, 3.1), 1.0, (0, 0, 1.2)),
              point((0, 0, 3.0), 2.0, (0, 0, 0))]
    plan = plan_for(points, state=(0, 0, 3.0), limits=limits)
    lo, hi = plan.position_extremes()
    dense = reference([0.0, 1.0, 2.0], np.array([[3.0], [3.1], [3.0]]),
                      np.array([[0.0], [1.2], [0.0]]))[0](np.linspace(0, 2, 200001))
    assert hi[2] == pytest.approx(dense.max(), abs=1e-9) and hi[2] > 3.14
    assert lo[2] == pytest.approx(dense.min(), abs=1e-9)
    with pytest.raises(ex.GoalRejected, match=f"interpolated trajectory takes joint joint3 to "
                                              f"{dense.max():.4f}, outside the URDF limits"):
        ex.check_feasibility(plan, limits, ex.hold((0, 0, 3.0)), enforce_velocity_limits=False)


def test_late_takeup_checks_only_what_is_executed(limits):
    # Started 0.9 s ago: the fast first second is mostly behind us; the jump check compares the
    # trajectory at take-up with the state.
    points = [point((0, 0, 0), 0), point((1.5, 0, 0), 1.0), point((1.6, 0, 0), 3.0)]
    tr = ex.validate_trajectory(raw(points, stamp_ns=9 * S), JOINTS, limits, 10 * S)
    plan = ex.SplineTrajectory(tr, 9 * S, 10 * S, ex.hold((1.5, 0, 0)))
    joint, speed, _ = plan.peak_speed()
    assert speed == pytest.approx(0.05)
    ex.check_feasibility(plan, limits, ex.hold((1.5, 0, 0)))


# ------------------------------------------------------------------------------------------
# Tolerances and results
# ------------------------------------------------------------------------------------------
def test_default_tolerances_are_jtc_defaults():
    tol = ex.default_tolerances(3)
    np.testing.assert_array_equal(tol.path.position, [0, 0, 0])
    np.testing.assert_array_equal(tol.goal.position, [0, 0, 0])
    np.testing.assert_array_equal(tol.goal.velocity, [0.01, 0.01, 0.01])
    assert tol.goal_time == 0.0


def test_goal_overrides_follow_jtc_rules():
    defaults = ex.default_tolerances(3, path_position=0.2, goal_position=0.05, goal_time=1.0)
    tol, problem = ex.resolve_tolerances(
        defaults, JOINTS,
        [ex.ToleranceEntry("joint2", position=0.3), ex.ToleranceEntry("joint3", position=-1.0)],
        [ex.ToleranceEntry("joint1", position=0.0, velocity=-1.0)], 0.5)
    assert problem is None
    np.testing.assert_array_equal(tol.path.position, [0.2, 0.3, 0.0])
    np.testing.assert_array_equal(tol.goal.position, [0.05, 0.05, 0.05])
    np.testing.assert_array_equal(tol.goal.velocity, [0.0, 0.01, 0.01])
    assert tol.goal_time == 0.5


@pytest.mark.parametrize("path, goal_time, word", [
    ([ex.ToleranceEntry("elbow", position=0.3)], 0.0, "unknown joint 'elbow'"),
    ([ex.ToleranceEntry("joint1", position=-0.5)], 0.0, "illegal tolerance -0.5"),
    ([], -2.0, "illegal tolerance -2"),
])
def test_bad_overrides_drop_all_of_them(path, goal_time, word):
    defaults = ex.default_tolerances(3, path_position=0.2)
    tol, problem = ex.resolve_tolerances(defaults, JOINTS, path + [ex.ToleranceEntry("joint2", 0.9)],
                                         [], goal_time)
    assert tol is defaults
    assert word in problem


def err(positions=(0, 0, 0), velocities=(0, 0, 0)):
    return ex.Sample(np.array(positions, float), np.array(velocities, float), np.zeros(3))


def test_monitor_path_goal_and_goal_time():
    tol = ex.Tolerances(ex.StateTolerance.uniform(3, 0.1), ex.StateTolerance.uniform(3, 0.01),
                        goal_time=0.1)
    assert ex.monitor(0.5, 1.0, err((0.05, 0, 0)), tol, JOINTS) is None
    outcome = ex.monitor(0.5, 1.0, err((0, -0.2, 0)), tol, JOINTS)
    assert (outcome.status, outcome.error_code, outcome.error_string) == (
        "aborted", -4, "Aborted due to path tolerance violation")
    assert "joint2 position error -0.2 > 0.1" in outcome.detail
    assert ex.monitor(1.0, 1.0, err((0.005, 0, 0)), tol, JOINTS) == ex.SUCCEEDED
    assert ex.monitor(1.05, 1.0, err((0.02, 0, 0)), tol, JOINTS) is None
    # JTC prints the time since the last point (not the excess over goal_time).
    late = ex.monitor(1.104, 1.0, err((0.02, 0, 0)), tol, JOINTS)
    assert (late.error_code, late.error_string) == (
        -5, "Aborted due to goal_time_tolerance exceeding by 0.104000 seconds")


def test_goal_time_zero_waits_forever():
    tol = ex.Tolerances(ex.StateTolerance.uniform(3), ex.StateTolerance.uniform(3, 0.01))
    assert ex.monitor(1e6, 1.0, err((0.5, 0, 0)), tol, JOINTS) is None


def test_result_codes_match_control_msgs():
    fjt = pytest.importorskip("control_msgs.action").FollowJointTrajectory
    r = fjt.Result
    assert (r.SUCCESSFUL, r.INVALID_GOAL, r.INVALID_JOINTS, r.OLD_HEADER_TIMESTAMP,
            r.PATH_TOLERANCE_VIOLATED, r.GOAL_TOLERANCE_VIOLATED) == (
        ex.SUCCESSFUL, ex.INVALID_GOAL, ex.INVALID_JOINTS, ex.OLD_HEADER_TIMESTAMP,
        ex.PATH_TOLERANCE_VIOLATED, ex.GOAL_TOLERANCE_VIOLATED)
    assert ex.PREEMPTED.error_code == r.INVALID_GOAL
    assert ex.SUCCEEDED.error_string == "Goal successfully reached!"


@pytest.mark.parametrize("seed", range(12))
def test_random_trajectories_pass_through_their_points_continuously(seed, limits):
    """Seeded random trajectories with random fields per point: the executed spline hits every
    point at its time, is continuous in position at every breakpoint (and in velocity where
    both sides carry velocities), and its exact peak speed bounds a dense sampling."""
    rng = np.random.default_rng(seed)
    k = int(rng.integers(2, 7))
    times = np.cumsum(rng.uniform(0.2, 1.0, k))
    q = rng.uniform(-1.0, 1.0, (k, 3))
    fields = rng.integers(0, 3, k)  # 0: p, 1: p+v, 2: p+v+a
    fields[-1] = 0 if rng.random() < 0.5 else 2
    pts = []
    for i in range(k):
        v = () if fields[i] == 0 else tuple(rng.uniform(-0.5, 0.5, 3) if i < k - 1 else (0, 0, 0))
        a = () if fields[i] < 2 else tuple(rng.uniform(-0.5, 0.5, 3))
        pts.append(point(q[i], times[i], v, a))
    state = ex.Sample(rng.uniform(-0.5, 0.5, 3), rng.uniform(-0.2, 0.2, 3), np.zeros(3))
    tr = ex.validate_trajectory(raw(pts), JOINTS, limits, 0)
    plan = ex.SplineTrajectory(tr, 0, 0, state)
    assert plan.has_blend
    times = tr.times  # time_from_start as the message carries it (whole nanoseconds)
    np.testing.assert_allclose(plan.sample(0.0).positions, state.positions, atol=1e-12)
    for i in range(k - 1):
        np.testing.assert_allclose(plan.sample(times[i]).positions, q[i], atol=1e-9)
        before, after = plan.sample(times[i] - 1e-9), plan.sample(times[i] + 1e-9)
        np.testing.assert_allclose(before.positions, after.positions, atol=1e-6)
        # The point's velocity is matched by every Hermite/quintic segment that touches it.
        ends_smooth = fields[i] > 0 and (i == 0 or fields[i - 1] > 0)
        starts_smooth = fields[i] > 0 and fields[i + 1] > 0
        if ends_smooth:
            np.testing.assert_allclose(before.velocities, tr.velocities[i], atol=1e-6)
        if starts_smooth:
            np.testing.assert_allclose(plan.sample(times[i]).velocities, tr.velocities[i],
                                       atol=1e-9)
    np.testing.assert_array_equal(plan.sample(times[-1]).positions, q[-1])
    dense = np.linspace(0.0, times[-1] - 1e-9, 1201)
    speeds = np.array([np.abs(plan.sample(float(t)).velocities) for t in dense])
    _, peak, _ = plan.peak_speed()
    assert speeds.max() <= peak + 1e-9
    assert speeds.max() >= peak - 2e-2  # the dense grid gets close to the exact maximum


def test_long_trajectory_across_chunks_matches_scipy(limits):
    """9 000 points (the vectorised set-up works in chunks of ex.CHUNK) with fields that change
    from point to point: samples match scipy per segment degree, the exact peak speed and
    position extremes match a dense sampling, and a late take-up reuses the prepared segments."""
    assert 9000 > 2 * ex.CHUNK
    rng = np.random.default_rng(7)
    k = 9000
    times = np.cumsum(rng.uniform(0.005, 0.02, k))
    q = np.cumsum(rng.uniform(-0.002, 0.002, (k, 3)), axis=0)
    v = rng.uniform(-0.1, 0.1, (k, 3))
    a = rng.uniform(-0.5, 0.5, (k, 3))
    fields = np.repeat(rng.integers(0, 3, k // 500), 500)  # runs of p, p+v, p+v+a points
    v[-1] = 0.0
    pts = [point(q[i], times[i], v[i] if fields[i] else (), a[i] if fields[i] == 2 else ())
           for i in range(k)]
    tr = ex.validate_trajectory(raw(pts), JOINTS, limits, 0)
    times = tr.times  # whole nanoseconds, as the message carries them
    plan = ex.SplineTrajectory(tr, 0, int(round(times[0] * S)), ex.hold(q[0]))  # at point 0
    degrees, _ = tr.point_segments
    expected_degrees = np.where((fields[:-1] > 0) & (fields[1:] > 0),
                                np.where((fields[:-1] == 2) & (fields[1:] == 2), 5, 3), 1)
    np.testing.assert_array_equal(degrees, expected_degrees)
    checks = rng.uniform(times[0], times[-1], 150)
    for t in checks:
        i = int(np.searchsorted(times, t, side="right")) - 1
        d = expected_degrees[i]
        cols = [q[i:i + 2]] + ([v[i:i + 2]] if d > 1 else []) + ([a[i:i + 2]] if d == 5 else [])
        ref = reference(times[i:i + 2], *cols)
        sample = plan.sample(float(t))
        np.testing.assert_allclose(sample.positions, [r(t) for r in ref], atol=1e-12)
        np.testing.assert_allclose(sample.velocities, [r(t, 1) for r in ref], atol=1e-9)
    samples = [plan.sample(float(t)) for t in np.linspace(times[0], times[-1] - 1e-9, 3001)]
    speeds = np.abs(np.array([s.velocities for s in samples]))
    _, peak, _ = plan.peak_speed()
    assert speeds.max() <= peak + 1e-9
    lo, hi = plan.position_extremes()
    positions = np.array([s.positions for s in samples])
    assert np.all(lo <= positions.min(axis=0) + 1e-12) and np.all(hi >= positions.max(axis=0) - 1e-12)
    late = ex.SplineTrajectory(tr, 0, int(round(times[4000] * S)), ex.hold(q[4000]))
    assert late.trajectory.point_segments is tr.point_segments
    assert len(late.segments) == len(plan.segments) == k - 1
