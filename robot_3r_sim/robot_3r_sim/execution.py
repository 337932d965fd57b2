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
   start, speeds above the URDF velocity limit, an interpolated path that leaves the joint limits.
4. :func:`resolve_tolerances` and :func:`monitor` implement JTC's path/goal tolerances,
   ``goal_time_tolerance`` and the result codes and strings.

Source for every rule: ros2_controllers@jazzy ``joint_trajectory_controller.cpp``,
``trajectory.cpp``, ``tolerances.hpp`` as paraphrased in shared/reference/control_msgs_facts.md §2.

Times inside a :class:`SplineTrajectory` are seconds relative to the trajectory start
(``header.stamp``, or the take-up time when the stamp is zero); absolute times are integer
nanoseconds of the simulator clock so that a sample at a ``JointState`` stamp is exact.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Sequence

import numpy as np

from robot_3r_trajectory import polynomial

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
    """URDF joint limits of the controlled joints, in controller order."""

    lower: np.ndarray
    upper: np.ndarray
    velocity: np.ndarray

    @classmethod
    def from_robot(cls, robot) -> "Limits":
        """Limits of a ``robot_3r_description.model.RobotModel``."""
        return cls(np.asarray(robot.lower, float), np.asarray(robot.upper, float),
                   np.asarray(robot.velocity_limit, float))


# --------------------------------------------------------------------------------------------
# 1. Acceptance checks
# --------------------------------------------------------------------------------------------
def validate_trajectory(raw: RawTrajectory, controller_joints: Sequence[str], limits: Limits,
                        now_ns: int, *, allow_nonzero_velocity_at_trajectory_end: bool = False
                        ) -> Trajectory:
    """Run JTC's acceptance checks (control_msgs_facts.md §2.2, steps 2–10) and ours.

    Returns the trajectory re-sorted into ``controller_joints`` order, or raises
    :class:`GoalRejected` with JTC's log string. Checks of our own, after JTC's: duplicate
    joint names, non-finite numbers, positions outside the URDF limits.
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
    for i in range(1, len(points)):
        a, b = points[i - 1].time_from_start_ns, points[i].time_from_start_ns
        if not b > a:
            raise GoalRejected(
                f"Time between points {i - 1} and {i} is not strictly increasing, it is "
                f"{a * 1e-9:g} and {b * 1e-9:g} respectively")
    # 9. Sizes of each point.
    for i, point in enumerate(points):
        if len(point.positions) != n:
            raise GoalRejected(f"Mismatch between joint_names size ({n}) and positions "
                               f"({len(point.positions)}) at point #{i}.")
        for field_name in ("velocities", "accelerations"):
            size = len(getattr(point, field_name))
            if size not in (0, n):
                raise GoalRejected(f"Mismatch between joint_names size ({n}) and {field_name} "
                                   f"({size}) at point #{i}.")
    # 10. There is no effort command interface.
    if any(point.effort for point in points):
        raise GoalRejected("Trajectories with effort fields are only supported for controllers "
                           "using the 'effort' command interface.")
    # (ours) NaN/inf would propagate into the arm state.
    for i, point in enumerate(points):
        for field_name, noun in (("positions", "position"), ("velocities", "velocity"),
                                 ("accelerations", "acceleration")):
            for name, value in zip(names, getattr(point, field_name)):
                if not math.isfinite(value):
                    raise GoalRejected(f"Non-finite {noun} {value} of joint {name} "
                                       f"at point #{i}.")
    # Re-sort the columns into controller order.
    order = [names.index(j) for j in joints]
    k = len(points)
    positions = np.array([[p.positions[c] for c in order] for p in points], float)
    velocities = np.zeros((k, n))
    accelerations = np.zeros((k, n))
    has_vel = np.array([len(p.velocities) == n for p in points])
    has_acc = np.array([len(p.accelerations) == n for p in points])
    for i, p in enumerate(points):
        if has_vel[i]:
            velocities[i] = [p.velocities[c] for c in order]
        if has_acc[i]:
            accelerations[i] = [p.accelerations[c] for c in order]
    # (ours) every point inside the URDF limits.
    for i in range(k):
        for j, name in enumerate(joints):
            q = positions[i, j]
            if q < limits.lower[j] or q > limits.upper[j]:
                raise GoalRejected(
                    f"Position {q:.4f} of joint {name} at point #{i} is outside the URDF limits "
                    f"[{limits.lower[j]:g}, {limits.upper[j]:g}].")
    times = np.array([p.time_from_start_ns for p in points], float) * 1e-9
    return Trajectory(joints, times, positions, velocities, accelerations, has_vel, has_acc,
                      int(raw.stamp_ns))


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
    lab manual's boundary-value systems, solved by robot_3r_trajectory.polynomial.
    """
    if degree == 1:
        p0, p1 = np.asarray(p0, float), np.asarray(p1, float)
        return polynomial.PolynomialSegment(t0, t1, np.stack([p0, (p1 - p0) / (t1 - t0)]))
    if degree == 3:
        return polynomial.PolynomialSegment.cubic(p0, p1, t0, t1, v0, v1)
    return polynomial.PolynomialSegment.quintic(p0, p1, t0, t1, v0, v1, a0, a1)


def _interior_roots(coefficients: np.ndarray, duration: float) -> list[float]:
    """Real roots in (0, duration) of one ascending-coefficient polynomial."""
    c = np.trim_zeros(np.asarray(coefficients, float), "b")
    if len(c) < 2:
        return []
    return [float(r.real) for r in np.polynomial.polynomial.polyroots(c)
            if abs(r.imag) < 1e-9 and 0.0 < r.real < duration]


def _derivative(c: np.ndarray) -> np.ndarray:
    """Ascending coefficients of the derivative of one polynomial."""
    return c[1:] * np.arange(1, len(c)) if len(c) > 1 else np.zeros(1)


def _extremes(segment: polynomial.PolynomialSegment, joint: int, order: int
              ) -> tuple[np.ndarray, np.ndarray]:
    """(τ, value) of the order-th derivative of one joint at the segment ends and at its interior
    stationary points, where the extremes of a polynomial on an interval lie."""
    c = segment.coefficients[:, joint]
    for _ in range(order):
        c = _derivative(c)
    taus = np.array([0.0, segment.duration] + _interior_roots(_derivative(c), segment.duration))
    return taus, np.polynomial.polynomial.polyval(taus, c)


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

    Sampling before the first segment holds its start; after the last point it holds the last
    point with zero velocity and acceleration (a kinematic arm stops there).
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
        segments = []
        if self.has_blend:
            v0 = np.asarray(state.velocities, float) if tr.has_velocities[0] else np.zeros(n)
            degree = segment_degree(True, True, bool(tr.has_velocities[0]),
                                    bool(tr.has_accelerations[0]))
            segments.append(make_segment(self.takeup_time, float(tr.times[0]),
                                         np.asarray(state.positions, float), v0, np.zeros(n),
                                         tr.positions[0], tr.velocities[0], tr.accelerations[0],
                                         degree))
        for i in range(len(tr.times) - 1):
            degree = segment_degree(bool(tr.has_velocities[i]), bool(tr.has_accelerations[i]),
                                    bool(tr.has_velocities[i + 1]),
                                    bool(tr.has_accelerations[i + 1]))
            segments.append(make_segment(float(tr.times[i]), float(tr.times[i + 1]),
                                         tr.positions[i], tr.velocities[i], tr.accelerations[i],
                                         tr.positions[i + 1], tr.velocities[i + 1],
                                         tr.accelerations[i + 1], degree))
        self.segments = tuple(segments)
        # A single point taken directly has no segment: the arm just holds it.
        self._piecewise = polynomial.PiecewiseTrajectory(self.segments) if segments else None

    def relative_time(self, now_ns: int) -> float:
        """Seconds from the trajectory start to ``now_ns`` (negative before the start)."""
        return (int(now_ns) - self.start_ns) * 1e-9

    def sample(self, t: float) -> Sample:
        """Desired state ``t`` seconds after the trajectory start."""
        if self._piecewise is None or t >= self.end_time:
            return hold(self.trajectory.positions[-1])
        q, v, a = self._piecewise.evaluate(t)
        return Sample(q[0], v[0], a[0])

    def sample_at(self, now_ns: int) -> Sample:
        """Desired state at the absolute clock time ``now_ns``."""
        return self.sample(self.relative_time(now_ns))

    def _executed(self):
        """(segment, first τ executed) for the segments the arm actually runs through."""
        for seg in self.segments:
            if seg.tf > self.takeup_time:
                yield seg, max(0.0, self.takeup_time - seg.t0)

    def peak_speed(self) -> tuple[int, float, float]:
        """(joint index, max |velocity|, time) over the executed trajectory.

        The maximum of |q'(τ)| on a segment lies at an end or where q''(τ) = 0, so it is exact.
        """
        best = (0, 0.0, max(self.takeup_time, 0.0))
        for seg, tau0 in self._executed():
            for j in range(seg.num_joints):
                taus, speeds = _extremes(seg, j, 1)
                keep = taus >= tau0
                if not keep.any():
                    continue
                k = int(np.argmax(np.abs(speeds[keep])))
                speed = float(abs(speeds[keep][k]))
                if speed > best[1]:
                    best = (j, speed, seg.t0 + float(taus[keep][k]))
        return best

    def position_extremes(self) -> tuple[np.ndarray, np.ndarray]:
        """(min, max) position per joint over the executed trajectory (ends and roots of q')."""
        last = self.trajectory.positions[-1]
        lo, hi = last.copy(), last.copy()
        for seg, tau0 in self._executed():
            for j in range(seg.num_joints):
                taus, values = _extremes(seg, j, 0)
                start = float(seg.position(seg.t0 + tau0)[0, j])
                values = np.append(values[taus >= tau0], start)
                lo[j] = min(lo[j], values.min())
                hi[j] = max(hi[j], values.max())
        return lo, hi


# --------------------------------------------------------------------------------------------
# 3. What a kinematic arm can execute
# --------------------------------------------------------------------------------------------
def check_feasibility(plan: SplineTrajectory, limits: Limits, state: Sample, *,
                      enforce_velocity_limits: bool = True, jump_tolerance: float = 1e-3,
                      limit_tolerance: float = 1e-9) -> None:
    """Reject (``GoalRejected``) what the kinematic simulator cannot execute faithfully.

    - An instantaneous jump: the first point is at or before the take-up time but further than
      ``jump_tolerance`` rad from the current position (it would need infinite speed).
    - A speed above the URDF velocity limit anywhere on the executed spline (peak of |v|).
    - An interpolated position outside the URDF limits (a cubic/quintic can overshoot).
    The first two only when ``enforce_velocity_limits`` is true.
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

