"""Trajectory execution core of the kinematic simulator (no rclpy).

This module is the joint_trajectory_controller (JTC, ros2_controllers Jazzy) reduced to what a
kinematic arm needs, written as plain functions over numpy arrays so that it can be tested
without ROS:

1. :func:`validate_trajectory` runs JTC's goal-acceptance checks, in JTC's order and with JTC's
   log strings, then three checks of our own (finite numbers, URDF position limits).
2. :class:`SplineTrajectory` is the trajectory as it will be executed: an optional blend segment
   from the arm's current state to the first point, then one polynomial per segment whose degree
   depends on the fields both end points carry (positions → linear, + velocities → cubic
   Hermite, + accelerations → quintic).
3. :func:`check_feasibility` rejects what a kinematic arm cannot do: an instantaneous jump at the
   start, speeds above the URDF velocity limit, accelerations above the ``max_acceleration`` of
   ``joint_limits.yaml`` (for joints whose ``has_acceleration_limits`` is true), an interpolated
   path that leaves the joint limits.
4. :func:`resolve_tolerances` and :func:`monitor` implement JTC's path/goal tolerances,
   ``goal_time_tolerance`` and the result codes and strings.

Source for every rule: ros2_controllers@jazzy ``joint_trajectory_controller.cpp``,
``trajectory.cpp``, ``tolerances.hpp`` as paraphrased in shared/reference/control_msgs_facts.md §2.

Times inside a :class:`SplineTrajectory` are seconds relative to the trajectory start
(``header.stamp``, or the take-up time when the stamp is zero); absolute times are integer
nanoseconds of the simulator clock so that a sample at a ``JointState`` stamp is exact.
"""
from __future__ import annotations

import functools
import math
from dataclasses import dataclass
from typing import Sequence

import numpy as np

from robot_3r_description import polynomial

# control_msgs/action/FollowJointTrajectory Result.error_code values.
SUCCESSFUL = 0
INVALID_GOAL = -1
INVALID_JOINTS = -2
OLD_HEADER_TIMESTAMP = -3
PATH_TOLERANCE_VIOLATED = -4
GOAL_TOLERANCE_VIOLATED = -5

SUCCESS_STRING = "Goal successfully reached!"
PREEMPTED_STRING = "Current goal preempted by new incoming action."
PATH_TOLERANCE_STRING = "Aborted due to path tolerance violation"

FLT_EPSILON = float(np.finfo(np.float32).eps)  # JTC compares against C's FLT_EPSILON
NS = 1_000_000_000


class GoalRejected(ValueError):
    """A trajectory that the controller refuses; ``str(exc)`` is the one-line log reason."""


# --------------------------------------------------------------------------------------------
# Plain data
# --------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class RawPoint:
    """One trajectory_msgs/JointTrajectoryPoint as received (arrays may have any length)."""

    positions: tuple[float, ...]
    velocities: tuple[float, ...] = ()
    accelerations: tuple[float, ...] = ()
    effort: tuple[float, ...] = ()
    time_from_start_ns: int = 0


@dataclass(frozen=True)
class RawTrajectory:
    """A trajectory_msgs/JointTrajectory as received: names, points, header stamp (ns, 0 = now)."""

    joint_names: tuple[str, ...]
    points: tuple[RawPoint, ...]
    stamp_ns: int = 0


@dataclass(frozen=True)
class Trajectory:
    """A validated trajectory, re-sorted into the controller's joint order.

    ``velocities``/``accelerations`` are (K, n) arrays; rows of points that did not carry the
    field are zero and flagged False in ``has_velocities``/``has_accelerations``.
    """

    joint_names: tuple[str, ...]
    times: np.ndarray            # (K,) seconds from the trajectory start
    positions: np.ndarray        # (K, n)
    velocities: np.ndarray       # (K, n)
    accelerations: np.ndarray    # (K, n)
    has_velocities: np.ndarray   # (K,) bool
    has_accelerations: np.ndarray  # (K,) bool
    stamp_ns: int = 0

    @property
    def duration(self) -> float:
        return float(self.times[-1])

    @functools.cached_property
    def point_segments(self) -> tuple[np.ndarray, np.ndarray]:
        """:func:`point_segments` of this trajectory, computed on first use and kept."""
        return point_segments(self)


@dataclass(frozen=True)
class Sample:
    """Desired (or actual) joint state at one instant."""

    positions: np.ndarray
    velocities: np.ndarray
    accelerations: np.ndarray

    def __sub__(self, other: "Sample") -> "Sample":
        return Sample(self.positions - other.positions, self.velocities - other.velocities,
                      self.accelerations - other.accelerations)


@dataclass(frozen=True)
class Limits:
    """Joint limits of the controlled joints, in controller order: positions and velocities from the
    URDF, accelerations from ``joint_limits.yaml`` (inf, or None for all joints: not bounded)."""

    lower: np.ndarray
    upper: np.ndarray
    velocity: np.ndarray
    acceleration: np.ndarray | None = None

    @classmethod
    def from_robot(cls, robot) -> "Limits":
        """Limits of a ``robot_3r_description.model.RobotModel`` (its acceleration_limit is inf for
        a joint whose ``has_acceleration_limits`` is false)."""
        return cls(np.asarray(robot.lower, float), np.asarray(robot.upper, float),
                   np.asarray(robot.velocity_limit, float), np.asarray(robot.acceleration_limit, float))


# --------------------------------------------------------------------------------------------
# 1. Acceptance checks
# --------------------------------------------------------------------------------------------
def validate_trajectory(raw: RawTrajectory, controller_joints: Sequence[str], limits: Limits,
                        now_ns: int, *, allow_nonzero_velocity_at_trajectory_end: bool = False
                        ) -> Trajectory:
    """Run JTC's acceptance checks (control_msgs_facts.md §2.2, steps 2–10) and ours.

    Returns the trajectory re-sorted into ``controller_joints`` order, or raises
    :class:`GoalRejected` with JTC's log string. Checks of our own, after JTC's: duplicate
    joint names, a negative time_from_start, non-finite numbers, positions outside the URDF
    limits.

    The per-point checks run on numpy arrays (a 100 000-point goal takes a fraction of a second)
    and report the first offending point, as JTC's loops do. Arrays are built from the points in
    chunks, so that this thread never holds the GIL for long: the simulator's update timer runs
    in another thread of the same process.
    """
    joints = tuple(controller_joints)
    n = len(joints)
    names = tuple(raw.joint_names)
    points = raw.points
    # 2. (allow_partial_joints_goal is false) the set size must match.
    if len(names) != n:
        raise GoalRejected("Joints on incoming trajectory don't match the controller joints.")
    # 3.
    if not names:
        raise GoalRejected("Empty joint names on incoming trajectory.")
    # 4.
    if not points:
        raise GoalRejected("Empty trajectory received.")
    # 5.
    for name in names:
        if name not in joints:
            raise GoalRejected(f"Incoming joint {name} doesn't match the controller's joints.")
    # (ours) JTC does not notice a repeated name; it would leave one joint without a command.
    for name in names:
        if names.count(name) > 1:
            raise GoalRejected(f"Incoming joint {name} appears more than once in joint_names.")
    # 6.
    if not allow_nonzero_velocity_at_trajectory_end:
        last = points[-1]
        for name, vel in zip(names, last.velocities):
            if abs(vel) > FLT_EPSILON:
                raise GoalRejected(
                    f"Velocity of last trajectory point of joint {name} is not zero: {vel:.6g}")
    # 7. A non-zero stamp whose end lies in the past.
    if raw.stamp_ns != 0:
        end_ns = raw.stamp_ns + points[-1].time_from_start_ns
        if end_ns < now_ns:
            raise GoalRejected(
                f"Received trajectory with non-zero start time ({raw.stamp_ns * 1e-9:.6f}) that "
                f"ends in the past ({end_ns * 1e-9:.6f})")
    # 8. time_from_start strictly increasing from point 1 on.
    k = len(points)
    times_ns = _column(points, lambda p: p.time_from_start_ns, np.int64)
    not_increasing = np.flatnonzero(np.diff(times_ns) <= 0)
    if not_increasing.size:
        i = int(not_increasing[0]) + 1
        a, b = points[i - 1].time_from_start_ns, points[i].time_from_start_ns
        raise GoalRejected(
            f"Time between points {i - 1} and {i} is not strictly increasing, it is "
            f"{a * 1e-9:g} and {b * 1e-9:g} respectively")
    # 9. Sizes of each point (the first point with a wrong size, fields in this order).
    sizes = {name: _column(points, lambda p, f=name: len(getattr(p, f)), np.int64)
             for name in ("positions", "velocities", "accelerations")}
    wrong = {"positions": sizes["positions"] != n,
             "velocities": (sizes["velocities"] != 0) & (sizes["velocities"] != n),
             "accelerations": (sizes["accelerations"] != 0) & (sizes["accelerations"] != n)}
    first = _first_point(wrong)
    if first is not None:
        i, field_name = first
        raise GoalRejected(f"Mismatch between joint_names size ({n}) and {field_name} "
                           f"({int(sizes[field_name][i])}) at point #{i}.")
    # 10. There is no effort command interface.
    if _column(points, lambda p: len(p.effort), np.int64).any():
        raise GoalRejected("Trajectories with effort fields are only supported for controllers "
                           "using the 'effort' command interface.")
    # (ours) JTC would sample such a point before the trajectory starts; the message says why.
    negative = np.flatnonzero(times_ns < 0)
    if negative.size:
        i = int(negative[0])
        raise GoalRejected(
            f"time_from_start of point #{i} is negative ({times_ns[i] * 1e-9:g} s): times count "
            "from the trajectory start and must be >= 0.")
    # Arrays in the incoming column order; rows of points without the field stay zero.
    has_vel = sizes["velocities"] == n
    has_acc = sizes["accelerations"] == n
    raw_arrays = {"positions": _rows(points, "positions", np.ones(k, bool), n),
                  "velocities": _rows(points, "velocities", has_vel, n),
                  "accelerations": _rows(points, "accelerations", has_acc, n)}
    # (ours) NaN/inf would propagate into the arm state.
    nonfinite = {name: ~np.isfinite(a) for name, a in raw_arrays.items()}
    first = _first_point({name: bad.any(axis=1) for name, bad in nonfinite.items()})
    if first is not None:
        i, field_name = first
        j = int(np.argmax(nonfinite[field_name][i]))
        noun = {"positions": "position", "velocities": "velocity",
                "accelerations": "acceleration"}[field_name]
        raise GoalRejected(f"Non-finite {noun} {raw_arrays[field_name][i, j]} of joint "
                           f"{names[j]} at point #{i}.")
    # Re-sort the columns into controller order.
    order = [names.index(j) for j in joints]
    positions, velocities, accelerations = (raw_arrays[name][:, order] for name in
                                            ("positions", "velocities", "accelerations"))
    # (ours) every point inside the URDF limits (the first point, then the first joint).
    outside = (positions < limits.lower) | (positions > limits.upper)
    if outside.any():
        i, j = (int(x) for x in np.argwhere(outside)[0])
        q = positions[i, j]
        raise GoalRejected(
            f"Position {q:.4f} of joint {joints[j]} at point #{i} is outside the URDF limits "
            f"[{limits.lower[j]:g}, {limits.upper[j]:g}].")
    times = times_ns.astype(float) * 1e-9
    return Trajectory(joints, times, positions, velocities, accelerations, has_vel, has_acc,
                      int(raw.stamp_ns))


#: points converted per numpy call in :func:`validate_trajectory` (a few ms of GIL each)
CHUNK = 4096


def _column(points, value, dtype) -> np.ndarray:
    """One number per point, as an array, built chunk by chunk."""
    parts = [np.array([value(p) for p in points[s:s + CHUNK]], dtype=dtype)
             for s in range(0, len(points), CHUNK)]
    return np.concatenate(parts) if parts else np.zeros(0, dtype)


def _rows(points, field_name: str, present: np.ndarray, n: int) -> np.ndarray:
    """(K, n) array of one field; rows where ``present`` is False (field absent) stay zero."""
    out = np.zeros((len(points), n))
    for s in range(0, len(points), CHUNK):
        index = np.flatnonzero(present[s:s + CHUNK]) + s
        if index.size:
            out[index] = np.array([getattr(points[i], field_name) for i in index], float)
    return out


def _first_point(flags: dict) -> tuple[int, str] | None:
    """(point, field) of the first True among per-point flags; fields in dict order at a tie."""
    best = None
    for name, flag in flags.items():
        hits = np.flatnonzero(flag)
        if hits.size and (best is None or hits[0] < best[0]):
            best = (int(hits[0]), name)
    return best


# --------------------------------------------------------------------------------------------
# 2. Interpolation
# --------------------------------------------------------------------------------------------
def segment_degree(has_vel0: bool, has_acc0: bool, has_vel1: bool, has_acc1: bool) -> int:
    """Spline degree JTC picks from the fields present in BOTH end points (facts §2.6).

    positions only → 1 (linear); + velocities → 3 (cubic Hermite); + accelerations → 5
    (quintic). JTC's quirk for accelerations without velocities (it outputs zero positions) is
    not reproduced: such a segment is linear.
    """
    if has_vel0 and has_vel1:
        return 5 if (has_acc0 and has_acc1) else 3
    return 1


def make_segment(t0: float, t1: float, p0, v0, a0, p1, v1, a1, degree: int
                 ) -> polynomial.PolynomialSegment:
    """One segment on [t0, t1] in local time τ = t − t0.

    Linear: q(τ) = p0 + (p1 − p0) τ / T. Cubic (p, v at both ends) and quintic (p, v, a) are the
    lab manual's boundary-value systems, solved by robot_3r_description.polynomial.
    """
    if degree == 1:
        p0, p1 = np.asarray(p0, float), np.asarray(p1, float)
        return polynomial.PolynomialSegment(t0, t1, np.stack([p0, (p1 - p0) / (t1 - t0)]))
    if degree == 3:
        return polynomial.PolynomialSegment.cubic(p0, p1, t0, t1, v0, v1)
    return polynomial.PolynomialSegment.quintic(p0, p1, t0, t1, v0, v1, a0, a1)


#: coefficient rows of every segment (degree 5 at most), zero-padded above a segment's degree
ROWS = 6


def point_segments(tr: Trajectory) -> tuple[np.ndarray, np.ndarray]:
    """(degrees (K−1,), coefficients (K−1, 6, n) in local time) of the segments between points.

    All segments of one degree are solved together (:func:`polynomial.batch_coefficients`), in
    chunks of :data:`CHUNK` segments so that no single numpy call holds the GIL for long.
    This is the expensive part of the interpolation set-up; it does not depend on when or from
    which state the trajectory is taken up, so it is done once, while the goal is prepared.
    """
    k, n = tr.positions.shape
    hv, ha = tr.has_velocities, tr.has_accelerations
    degrees = np.where(hv[:-1] & hv[1:], np.where(ha[:-1] & ha[1:], 5, 3), 1)
    coefficients = np.zeros((k - 1, ROWS, n))
    durations = np.diff(tr.times)
    p, v, a = tr.positions, tr.velocities, tr.accelerations
    for degree in (1, 3, 5):
        index = np.flatnonzero(degrees == degree)
        for s in range(0, index.size, CHUNK):
            i = index[s:s + CHUNK]
            starts = [p[i], v[i], a[i]][:(degree + 1) // 2]
            ends = [p[i + 1], v[i + 1], a[i + 1]][:(degree + 1) // 2]
            coefficients[i, :degree + 1] = polynomial.batch_coefficients(
                degree, durations[i], starts, ends)
    return degrees, coefficients


def _horner(c: np.ndarray, s: np.ndarray) -> np.ndarray:
    """Σ_k c[..., k] s^k for coefficient rows on the last axis, broadcast against ``s``."""
    out = np.zeros(np.broadcast_shapes(c.shape[:-1], s.shape))
    for k in range(c.shape[-1] - 1, -1, -1):
        out = out * s + c[..., k]
    return out


def _one_signed(c: np.ndarray) -> np.ndarray:
    """Rows of ascending power coefficients ``c`` (M, d+1) whose polynomial is certainly nonzero
    on [0, 1]: all Bernstein coefficients b_j = Σ_{k≤j} C(j,k)/C(d,k) a_k of one strict sign."""
    d = c.shape[1] - 1
    to_bernstein = np.array([[math.comb(j, k) / math.comb(d, k) if k <= j else 0.0
                              for k in range(d + 1)] for j in range(d + 1)])
    b = c @ to_bernstein.T
    return np.all(b > 0.0, axis=1) | np.all(b < 0.0, axis=1)


def _stationary_points(c: np.ndarray) -> np.ndarray:
    """Candidates for the extremes on [0, 1] of polynomials in s with ascending rows ``c`` (M, d+1).

    The real parts of all roots of the derivative, clipped to [0, 1], one column per root
    (nan where a polynomial has fewer). Every candidate lies in the interval, so taking the
    complex roots' real parts too costs nothing and never misses a real root (when the
    discriminant is negative the quadratic's "roots" are just points inside). Linear and
    quadratic derivatives (linear and cubic segments) have closed forms; the quintic's come from
    the eigenvalues of the companion matrix (batched numpy), per effective degree.
    """
    m, d1 = c.shape
    dc = c[:, 1:] * np.arange(1, d1)                  # derivative, degree d − 1
    out = np.full((m, max(d1 - 2, 0)), np.nan)
    if out.shape[1] == 0:
        return out
    size = np.abs(dc).max(axis=1)
    nonzero = np.abs(dc) > 1e-12 * size[:, None]
    top = np.where(nonzero.any(axis=1), d1 - 2 - np.argmax(nonzero[:, ::-1], axis=1), 0)
    # A polynomial lies in the convex hull of its Bernstein coefficients on [0, 1]: where they
    # all have one sign the derivative has no root there, and only the ends count. That spares
    # the root finding for almost every short segment of a dense trajectory.
    top = np.where(_one_signed(dc), 0, top)
    linear = np.flatnonzero(top == 1)
    if linear.size:  # c0 + c1 s = 0
        out[linear, 0] = np.clip(-dc[linear, 0] / dc[linear, 1], 0.0, 1.0)
    quadratic = np.flatnonzero(top == 2)
    if quadratic.size:  # c0 + c1 s + c2 s² = 0: the stable form q = −(c1 + sign(c1)·√D)/2
        c0, c1, c2 = dc[quadratic, 0], dc[quadratic, 1], dc[quadratic, 2]
        root_d = np.sqrt(np.maximum(c1 * c1 - 4.0 * c2 * c0, 0.0))  # complex pair: real part
        q = -0.5 * (c1 + np.where(c1 >= 0.0, root_d, -root_d))
        safe_q = np.where(q == 0.0, 1.0, q)
        out[quadratic, 0] = np.clip(q / c2, 0.0, 1.0)
        out[quadratic, 1] = np.clip(np.where(q == 0.0, 0.0, c0 / safe_q), 0.0, 1.0)
    for degree in range(3, d1 - 1):  # the quintic's quartic and cubic: companion eigenvalues
        rows = np.flatnonzero(top == degree)
        if rows.size == 0:
            continue
        monic = dc[rows, :degree] / dc[rows, degree, None]
        companion = np.zeros((rows.size, degree, degree))
        companion[:, np.arange(1, degree), np.arange(degree - 1)] = 1.0
        companion[:, :, -1] = -monic
        roots = np.linalg.eigvals(companion)
        out[rows, :degree] = np.clip(roots.real, 0.0, 1.0)
    return out


def _derivative_extremes(coefficients: np.ndarray, durations: np.ndarray, s0: np.ndarray,
                         order: int) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Exact min and max of the ``order``-th time derivative of every (segment, joint) polynomial
    on its executed part [s0·T, T]: (min, s of the min, max, s of the max), each (S, n).

    A polynomial's extremes on an interval lie at its ends or where its derivative is zero. The
    work is done in s = τ/T with the coefficients b_k = c_k T^k, so that 10 ms segments and 10 s
    segments are treated alike; d^r q/dτ^r = T^−r d^r q/ds^r.
    """
    num, rows, n = coefficients.shape
    b = coefficients * (durations[:, None] ** np.arange(rows))[:, :, None]   # (S, rows, n)
    for _ in range(order):
        b = b[:, 1:] * np.arange(1, b.shape[1])[None, :, None]
    flat = np.moveaxis(b, 1, 2).reshape(num * n, b.shape[1])                 # (S·n, d+1)
    stationary = _stationary_points(flat)
    start = np.repeat(s0, n)[:, None]
    candidates = np.concatenate([start, np.ones_like(start), stationary], axis=1)
    candidates = np.where(candidates < start, np.nan, candidates)            # before take-up
    values = _horner(flat[:, None, :], np.nan_to_num(candidates, nan=1.0))
    values = values / (np.repeat(durations, n)[:, None] ** order)
    low = np.where(np.isnan(candidates), np.inf, values)
    high = np.where(np.isnan(candidates), -np.inf, values)
    i_low, i_high = np.argmin(low, axis=1), np.argmax(high, axis=1)
    rows_m = np.arange(num * n)
    shape = (num, n)
    return (low[rows_m, i_low].reshape(shape), candidates[rows_m, i_low].reshape(shape),
            high[rows_m, i_high].reshape(shape), candidates[rows_m, i_high].reshape(shape))


class SplineTrajectory:
    """A validated trajectory as executed from a given take-up time and arm state.

    Parameters
    ----------
    trajectory:
        The validated trajectory (controller order).
    start_ns:
        Absolute trajectory start (``header.stamp``, or the take-up time when the stamp is 0).
    takeup_ns:
        When the controller takes the trajectory up (its first sample). If that is before the
        first point's time, a blend segment from ``state`` at that moment to the first point is
        inserted, of the degree the first point's fields allow (the state's missing acceleration
        counts as zero, as JTC fills it: the lab's state interfaces are position and velocity).
        Otherwise the first point is taken directly (a jump, which :func:`check_feasibility`
        refuses).
    state:
        The arm's state at ``takeup_ns``.

    The segments between the points come from ``trajectory.point_segments`` (computed once per
    trajectory, by the first SplineTrajectory: the simulator's acceptance check), so a
    construction at take-up is O(1): only the blend segment is solved. Sampling is
    a binary search for the segment and one polynomial evaluation, O(log K). Before the first
    segment the trajectory holds its start; after the last point it holds the last point with
    zero velocity and acceleration (a kinematic arm stops there).
    """

    def __init__(self, trajectory: Trajectory, start_ns: int, takeup_ns: int, state: Sample):
        tr = self.trajectory = trajectory
        n = len(tr.joint_names)
        self.start_ns = int(start_ns)
        self.takeup_ns = int(takeup_ns)
        self.takeup_time = (self.takeup_ns - self.start_ns) * 1e-9
        self.end_time = float(tr.times[-1])
        self.end_ns = self.start_ns + int(tr.times[-1] * NS + 0.5)
        self.has_blend = bool(self.takeup_time < tr.times[0])
        self._degrees, self._coefficients = tr.point_segments
        self._blend = None  # (degree, coefficients (6, n)) on [takeup_time, times[0]]
        if self.has_blend:
            v0 = np.asarray(state.velocities, float) if tr.has_velocities[0] else np.zeros(n)
            degree = segment_degree(True, True, bool(tr.has_velocities[0]),
                                    bool(tr.has_accelerations[0]))
            blend = make_segment(self.takeup_time, float(tr.times[0]),
                                 np.asarray(state.positions, float), v0, np.zeros(n),
                                 tr.positions[0], tr.velocities[0], tr.accelerations[0], degree)
            padded = np.zeros((ROWS, n))
            padded[:degree + 1] = blend.coefficients
            self._blend = (degree, padded)

    @property
    def segments(self) -> tuple[polynomial.PolynomialSegment, ...]:
        """The executed pieces as PolynomialSegments (blend first), for inspection and teaching.

        Built on demand, O(K): the simulator itself samples the coefficient arrays.
        """
        out = []
        if self._blend is not None:
            degree, c = self._blend
            out.append(polynomial.PolynomialSegment(self.takeup_time, float(self.trajectory.times[0]),
                                                    c[:degree + 1].copy()))
        times = self.trajectory.times
        for i, degree in enumerate(self._degrees):
            out.append(polynomial.PolynomialSegment(float(times[i]), float(times[i + 1]),
                                                    self._coefficients[i, :degree + 1].copy()))
        return tuple(out)

    def relative_time(self, now_ns: int) -> float:
        """Seconds from the trajectory start to ``now_ns`` (negative before the start)."""
        return (int(now_ns) - self.start_ns) * 1e-9

    def _piece(self, t: float) -> tuple[np.ndarray, float] | None:
        """(coefficients (6, n), τ) of the piece that holds ``t``, τ clamped to its start;
        None when there is no piece (a single point taken directly)."""
        times = self.trajectory.times
        if self._blend is not None and t < times[0]:
            return self._blend[1], max(t - self.takeup_time, 0.0)
        if len(times) < 2:
            return None
        i = int(np.searchsorted(times[1:-1], t, side="right"))
        return self._coefficients[i], max(t - float(times[i]), 0.0)

    def sample(self, t: float) -> Sample:
        """Desired state ``t`` seconds after the trajectory start."""
        piece = None if t >= self.end_time else self._piece(t)
        if piece is None:
            return hold(self.trajectory.positions[-1])
        c, tau = piece
        first = self.takeup_time if self._blend is not None else float(self.trajectory.times[0])
        if t < first:  # before the first piece: hold its start, at rest
            return hold(c[0])
        return Sample(*(polynomial.evaluate_coefficients(c, tau, d)[0] for d in range(3)))

    def sample_at(self, now_ns: int) -> Sample:
        """Desired state at the absolute clock time ``now_ns``."""
        return self.sample(self.relative_time(now_ns))

    def _executed(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """(t0 (S,), durations (S,), coefficients (S, 6, n), first executed s (S,)) of the pieces
        the arm actually runs through: the blend, and every point segment ending after take-up."""
        times = self.trajectory.times
        keep = np.flatnonzero(times[1:] > self.takeup_time)
        t0, coefficients = times[:-1][keep], self._coefficients[keep]
        if self._blend is not None:
            t0 = np.concatenate([[self.takeup_time], t0])
            coefficients = np.concatenate([self._blend[1][None], coefficients])
        durations = np.concatenate([[times[0] - self.takeup_time], np.diff(times)[keep]]) \
            if self._blend is not None else np.diff(times)[keep]
        s0 = np.clip((self.takeup_time - t0) / durations, 0.0, 1.0) if t0.size else t0
        return t0, durations, coefficients, s0

    def _extremes(self, order: int):
        """Yield :func:`_derivative_extremes` of the executed pieces, chunk by chunk, with t0, T."""
        t0, durations, coefficients, s0 = self._executed()
        for s in range(0, t0.size, CHUNK):
            part = slice(s, s + CHUNK)
            yield t0[part], durations[part], _derivative_extremes(
                coefficients[part], durations[part], s0[part], order)

    def peak_speed(self) -> tuple[int, float, float]:
        """(joint index, max |velocity|, time) over the executed trajectory.

        The maximum of |q'(τ)| on a segment lies at an end or where q''(τ) = 0, so it is exact.
        """
        best = (0, 0.0, max(self.takeup_time, 0.0))
        for t0, durations, (low, s_low, high, s_high) in self._extremes(1):
            for value, s in ((-low, s_low), (high, s_high)):
                i, j = np.unravel_index(int(np.argmax(value)), value.shape)
                if value[i, j] > best[1]:
                    best = (int(j), float(value[i, j]), float(t0[i] + s[i, j] * durations[i]))
        return best

    def peak_accelerations(self) -> tuple[np.ndarray, np.ndarray]:
        """(max |acceleration| (n,), time of it (n,)) per joint over the executed trajectory.

        Exact like :meth:`peak_speed`: the extremes of q̈(τ) lie at the ends or where q‴(τ) = 0.
        Only the polynomial pieces count: a velocity jump at a point that carries no velocities
        (linear interpolation) is bounded by nothing but the velocity limit, as in JTC.
        """
        n = len(self.trajectory.joint_names)
        peak, when = np.zeros(n), np.full(n, max(self.takeup_time, 0.0))
        for t0, durations, (low, s_low, high, s_high) in self._extremes(2):
            for value, s in ((-low, s_low), (high, s_high)):
                rows = np.argmax(value, axis=0)
                columns = np.arange(n)
                better = value[rows, columns] > peak
                peak = np.where(better, value[rows, columns], peak)
                when = np.where(better, t0[rows] + s[rows, columns] * durations[rows], when)
        return peak, when

    def position_extremes(self) -> tuple[np.ndarray, np.ndarray]:
        """(min, max) position per joint over the executed trajectory (ends and roots of q')."""
        last = self.trajectory.positions[-1]
        lo, hi = last.copy(), last.copy()
        for _, _, (low, _, high, _) in self._extremes(0):
            lo = np.minimum(lo, low.min(axis=0))
            hi = np.maximum(hi, high.max(axis=0))
        return lo, hi


# --------------------------------------------------------------------------------------------
# 3. What a kinematic arm can execute
# --------------------------------------------------------------------------------------------
def check_feasibility(plan: SplineTrajectory, limits: Limits, state: Sample, *,
                      enforce_velocity_limits: bool = True, jump_tolerance: float = 1e-3,
                      limit_tolerance: float = 1e-9, enforce_acceleration_limits: bool = False) -> None:
    """Reject (``GoalRejected``) what the kinematic simulator cannot execute faithfully.

    - An instantaneous jump: the first point is at or before the take-up time but further than
      ``jump_tolerance`` rad from the current position (it would need infinite speed).
    - A speed above the URDF velocity limit anywhere on the executed spline (peak of |v|).
    - An acceleration above ``limits.acceleration`` (joint_limits.yaml) anywhere on it, for the
      joints with a finite limit (peak of |a|, exact, as for the speed).
    - An interpolated position outside the URDF limits (a cubic/quintic can overshoot).
    The first two only when ``enforce_velocity_limits`` is true, the acceleration bound only when
    ``enforce_acceleration_limits`` is true too (JTC has no acceleration check at all; a caller
    opts in, e.g. the simulator node from a parameter).
    """
    names = plan.trajectory.joint_names
    if enforce_velocity_limits and not plan.has_blend:
        entry = plan.sample(plan.takeup_time)
        jump = np.abs(entry.positions - np.asarray(state.positions, float))
        j = int(np.argmax(jump))
        if jump[j] > jump_tolerance:
            raise GoalRejected(
                f"Trajectory starts {jump[j]:.4f} rad away from the current position of joint "
                f"{names[j]} ({state.positions[j]:.4f}) with no time to get there: start it at the "
                "current state or give the first point a time_from_start > 0.")
    if enforce_velocity_limits:
        j, speed, t = plan.peak_speed()
        if speed > limits.velocity[j] * (1.0 + 1e-9) + 1e-12:
            raise GoalRejected(
                f"Trajectory needs {speed:.3f} rad/s on joint {names[j]} (at t = {t:.3f} s), above "
                f"the URDF velocity limit {limits.velocity[j]:g} rad/s; slow it down, or start the "
                "simulator with -p enforce_velocity_limits:=false.")
    bounded = (np.isfinite(limits.acceleration) if limits.acceleration is not None
               else np.zeros(len(names), bool))
    if enforce_velocity_limits and enforce_acceleration_limits and bounded.any():
        peak, when = plan.peak_accelerations()
        over = bounded & (peak > np.where(bounded, limits.acceleration, np.inf) * (1.0 + 1e-9) + 1e-12)
        if over.any():
            j = int(np.argmax(np.where(over, peak / np.where(bounded, limits.acceleration, 1.0), -np.inf)))
            raise GoalRejected(
                f"Trajectory needs {peak[j]:.3f} rad/s^2 on joint {names[j]} (at t = {when[j]:.3f} s), "
                f"above its acceleration limit {limits.acceleration[j]:g} rad/s^2 (joint_limits.yaml "
                "max_acceleration); slow it down (e.g. via_point_trajectory "
                "time_parameterization:=toppra or time_from_limits:=true).")
    lo, hi = plan.position_extremes()
    for j, name in enumerate(names):
        if lo[j] < limits.lower[j] - limit_tolerance or hi[j] > limits.upper[j] + limit_tolerance:
            value = lo[j] if lo[j] < limits.lower[j] - limit_tolerance else hi[j]
            raise GoalRejected(
                f"The interpolated trajectory takes joint {name} to {value:.4f}, outside the URDF "
                f"limits [{limits.lower[j]:g}, {limits.upper[j]:g}].")


# --------------------------------------------------------------------------------------------
# 4. Tolerances and result
# --------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class StateTolerance:
    """Per-joint tolerances on position, velocity, acceleration; 0 = not checked."""

    position: np.ndarray
    velocity: np.ndarray
    acceleration: np.ndarray

    @classmethod
    def uniform(cls, n: int, position=0.0, velocity=0.0, acceleration=0.0) -> "StateTolerance":
        return cls(np.broadcast_to(np.asarray(position, float), (n,)).copy(),
                   np.broadcast_to(np.asarray(velocity, float), (n,)).copy(),
                   np.broadcast_to(np.asarray(acceleration, float), (n,)).copy())


@dataclass(frozen=True)
class Tolerances:
    """Path ("state") and goal tolerances plus goal_time (s, 0 = wait indefinitely)."""

    path: StateTolerance
    goal: StateTolerance
    goal_time: float = 0.0


@dataclass(frozen=True)
class ToleranceEntry:
    """One control_msgs/JointTolerance from a goal."""

    name: str
    position: float = 0.0
    velocity: float = 0.0
    acceleration: float = 0.0


def default_tolerances(n: int, *, path_position=0.0, goal_position=0.0,
                       stopped_velocity_tolerance: float = 0.01, goal_time: float = 0.0
                       ) -> Tolerances:
    """JTC's defaults (facts §2.3): constraints.<joint>.trajectory / .goal,
    constraints.stopped_velocity_tolerance (goal velocity), constraints.goal_time."""
    return Tolerances(StateTolerance.uniform(n, path_position),
                      StateTolerance.uniform(n, goal_position, stopped_velocity_tolerance),
                      float(goal_time))


def _override(default: float, value: float) -> float:
    """JTC's rule: > 0 replaces, 0 keeps, -1 (within FLT_EPSILON) disables, other < 0 illegal."""
    if not math.isfinite(value):
        raise ValueError(f"non-finite tolerance {value}")
    if value > 0.0:
        return float(value)
    if value == 0.0:
        return default
    if abs(value + 1.0) <= FLT_EPSILON:
        return 0.0
    raise ValueError(f"illegal tolerance {value:g} (use > 0, 0 for the default or -1 for none)")


def resolve_tolerances(defaults: Tolerances, joint_names: Sequence[str],
                       path_tolerance: Sequence[ToleranceEntry],
                       goal_tolerance: Sequence[ToleranceEntry],
                       goal_time_tolerance: float) -> tuple[Tolerances, str | None]:
    """Apply a goal's tolerance overrides (facts §2.3).

    Returns (tolerances, problem). If any entry names an unknown joint or holds an illegal value,
    all overrides are dropped and ``problem`` says why (JTC only logs this; the goal is accepted).
    """
    names = list(joint_names)

    def apply(base: StateTolerance, entries: Sequence[ToleranceEntry]) -> StateTolerance:
        pos, vel, acc = base.position.copy(), base.velocity.copy(), base.acceleration.copy()
        for entry in entries:
            if entry.name not in names:
                raise ValueError(f"tolerance given for unknown joint {entry.name!r}")
            j = names.index(entry.name)
            pos[j] = _override(pos[j], entry.position)
            vel[j] = _override(vel[j], entry.velocity)
            acc[j] = _override(acc[j], entry.acceleration)
        return StateTolerance(pos, vel, acc)

    try:
        path = apply(defaults.path, path_tolerance)
        goal = apply(defaults.goal, goal_tolerance)
        goal_time = _override(defaults.goal_time, goal_time_tolerance)
    except ValueError as exc:
        return defaults, f"Ignoring the goal's tolerances, using the defaults: {exc}"
    return Tolerances(path, goal, goal_time), None


def violations(tolerance: StateTolerance, error: Sample, joint_names: Sequence[str]
               ) -> list[str]:
    """Human-readable list of the tolerances ``error`` exceeds (T > 0 and |e| > T)."""
    out = []
    for quantity, plural in (("position", "positions"), ("velocity", "velocities"),
                             ("acceleration", "accelerations")):
        tol = getattr(tolerance, quantity)
        err = getattr(error, plural)
        for j, name in enumerate(joint_names):
            if tol[j] > 0.0 and abs(err[j]) > tol[j]:
                out.append(f"{name} {quantity} error {err[j]:.6g} > {tol[j]:g}")
    return out


@dataclass(frozen=True)
class Outcome:
    """How a goal ended: status is 'succeeded', 'aborted' or 'canceled'."""

    status: str
    error_code: int = SUCCESSFUL
    error_string: str = ""
    detail: str = ""


SUCCEEDED = Outcome("succeeded", SUCCESSFUL, SUCCESS_STRING)
PREEMPTED = Outcome("aborted", INVALID_GOAL, PREEMPTED_STRING)
CANCELED = Outcome("canceled", SUCCESSFUL, "")


def monitor(t: float, end_time: float, error: Sample, tolerances: Tolerances,
            joint_names: Sequence[str]) -> Outcome | None:
    """One JTC monitoring step at trajectory time ``t`` (facts §2.3); None = keep going.

    Before the last point the path tolerance applies; from the last point's time on the goal
    tolerance, and once goal_time_tolerance (> 0) has passed without meeting it, the goal aborts.
    """
    if t < end_time:
        bad = violations(tolerances.path, error, joint_names)
        if bad:
            return Outcome("aborted", PATH_TOLERANCE_VIOLATED, PATH_TOLERANCE_STRING,
                           "; ".join(bad))
        return None
    bad = violations(tolerances.goal, error, joint_names)
    if not bad:
        return SUCCEEDED
    late = t - end_time
    if tolerances.goal_time > 0.0 and late > tolerances.goal_time:
        return Outcome("aborted", GOAL_TOLERANCE_VIOLATED,
                       f"Aborted due to goal_time_tolerance exceeding by {late:.6f} seconds",
                       "; ".join(bad))
    return None


def hold(positions) -> Sample:
    """A standing-still state at ``positions``."""
    p = np.asarray(positions, float).copy()
    return Sample(p, np.zeros_like(p), np.zeros_like(p))

