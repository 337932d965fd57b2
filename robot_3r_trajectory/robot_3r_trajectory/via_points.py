"""Via-point trajectories: cubic segments through an ordered list of configurations (manual §4.2).

Given via points M = {q_0, ..., q_K} (K segments) this module builds a time-parameterised
trajectory through all of them, in one of two ways:

* rest to rest (``smooth=None``, the lab's Exercise 2): every segment i is the point-to-point cubic
  f_cubic(q_i, q_{i+1}, 0, T_i, N) of the manual's equation (8), starting and ending at rest.
  The arm stops at each via point.
* smooth (``smooth="spline"``): a clamped cubic spline. The arm is at rest at the first and last via point only;
  the velocities v_1..v_{K-1} at the interior via points are chosen so that velocity and
  acceleration are continuous there (see :func:`spline_via_velocities`). A cheaper
  ``heuristic`` choice (continuous velocity only) is also offered.

Segment durations come either from one fixed ``duration`` per segment (the lab's
``trajectory_duration``) or from the joint velocity and acceleration limits: the shortest
rest-to-rest durations in closed form (:func:`durations_from_limits`), or an iterative fit for
the smooth options (:func:`smooth_durations_from_limits`).

Why rest-to-rest is the safe default after a planner: a rest-to-rest cubic moves along the
straight joint-space edge q_i + s(t)(q_{i+1} − q_i), exactly the edge the planner collision-checked.
A smooth spline leaves those edges between via points, so its clearance must be checked again.

Sampling follows the lab: ``points_per_segment`` points per segment including both ends, with
the first point of every segment after the first left out because it repeats the previous
segment's last point. The lab's 19 via points, 10 points per segment, give
10 + 17·9 = 163 points over 18·2 = 36 s.

No rclpy here: plain numpy in, plain numpy out.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from robot_3r_description.polynomial import PiecewiseTrajectory, PolynomialSegment, TrajectorySamples

__all__ = [
    "LAB_VIA_POINTS",
    "lab_via_points",
    "as_via_points",
    "rest_to_rest_peaks",
    "durations_from_limits",
    "spline_via_velocities",
    "heuristic_via_velocities",
    "build_segments",
    "sample_segments",
    "peak_rates",
    "smooth_durations_from_limits",
    "ViaPointTrajectory",
    "via_point_trajectory",
]

# The 19 via points of the lab's via_point_trajectory.py (radians, start → goal), an RRT* path
# of Section 3 (lab5_facts.md §5). A tuple so that nobody can change it in place.
LAB_VIA_POINTS = (
    (-0.0, 0.0, 0.0), (-0.05, 0.17, 0.09), (-0.2, 0.29, 0.12), (0.08, 0.3, 0.17),
    (0.17, 0.43, 0.3), (0.22, 0.58, 0.42), (0.4, 0.67, 0.46), (0.37, 0.82, 0.59),
    (0.59, 0.7, 0.45), (0.75, 0.71, 0.57), (0.87, 0.83, 0.69), (1.04, 0.91, 0.75),
    (1.13, 1.01, 0.9), (1.12, 1.01, 1.29), (1.17, 0.85, 1.4), (1.24, 1.32, 1.51),
    (1.18, 1.44, 1.66), (1.04, 1.48, 1.8), (1.01, 1.51, 1.41),
)

SMOOTH_METHODS = ("spline", "heuristic")


def lab_via_points() -> np.ndarray:
    """The lab's 19 via points as a fresh (19, 3) array."""
    return np.array(LAB_VIA_POINTS, dtype=float)


def as_via_points(via_points, num_joints: int | None = None) -> np.ndarray:
    """Validate via points: a finite (K+1, n) array with at least two rows."""
    points = np.asarray(via_points, dtype=float)
    if points.ndim != 2:
        raise ValueError(f"via points must be a 2-D array (one row per via point), got shape {points.shape}")
    if points.shape[0] < 2:
        raise ValueError(f"a via-point trajectory needs at least 2 via points, got {points.shape[0]}")
    if num_joints is not None and points.shape[1] != num_joints:
        raise ValueError(f"via points have {points.shape[1]} joint values each, expected {num_joints}")
    if not np.all(np.isfinite(points)):
        raise ValueError("via points must be finite (found NaN or infinity)")
    return points


def _as_durations(durations, num_segments: int) -> np.ndarray:
    values = np.atleast_1d(np.asarray(durations, dtype=float))
    if values.size == 1:
        values = np.full(num_segments, float(values[0]))
    if values.size != num_segments:
        raise ValueError(f"got {values.size} segment durations for {num_segments} segments")
    if not np.all(np.isfinite(values)) or np.any(values <= 0):
        raise ValueError(f"segment durations must be finite and positive, got {values.tolist()}")
    return values


def rest_to_rest_peaks(delta_q, duration) -> tuple[np.ndarray, np.ndarray]:
    """Peak |velocity| and |acceleration| of a rest-to-rest cubic moving ``delta_q`` in ``duration``.

    With q(τ) = q_0 + Δq (3 (τ/T)^2 − 2 (τ/T)^3), the velocity 6 Δq (τ/T)(1 − τ/T)/T peaks at
    τ = T/2 with 1.5 |Δq| / T, and the acceleration 6 Δq (1 − 2 τ/T)/T^2 peaks at both ends with
    6 |Δq| / T^2.
    """
    delta_q = np.abs(np.asarray(delta_q, dtype=float))
    duration = np.asarray(duration, dtype=float)
    return 1.5 * delta_q / duration, 6.0 * delta_q / duration**2


def durations_from_limits(via_points, velocity_limit, acceleration_limit,
                          min_duration: float = 0.1) -> np.ndarray:
    """Shortest rest-to-rest cubic duration of every segment that respects the joint limits.

    From :func:`rest_to_rest_peaks`, segment i with joint steps Δq_ij needs
    T_i ≥ 1.5 |Δq_ij| / v_max,j (velocity) and T_i ≥ sqrt(6 |Δq_ij| / a_max,j) (acceleration)
    for every joint j; T_i is the largest of these bounds and ``min_duration`` (which keeps a
    segment between two equal via points from getting zero length).
    """
    points = as_via_points(via_points)
    n = points.shape[1]
    v_max = np.broadcast_to(np.asarray(velocity_limit, dtype=float), (n,))
    a_max = np.broadcast_to(np.asarray(acceleration_limit, dtype=float), (n,))
    if np.any(~np.isfinite(v_max)) or np.any(v_max <= 0) or np.any(~np.isfinite(a_max)) or np.any(a_max <= 0):
        raise ValueError("velocity and acceleration limits must be finite and positive")
    if not min_duration > 0:
        raise ValueError(f"min_duration must be positive, got {min_duration}")
    delta = np.abs(np.diff(points, axis=0))                 # (K, n)
    by_velocity = 1.5 * delta / v_max                        # T ≥ 1.5 Δq / v_max
    by_acceleration = np.sqrt(6.0 * delta / a_max)           # T ≥ sqrt(6 Δq / a_max)
    needed = np.maximum(by_velocity, by_acceleration).max(axis=1)
    return np.maximum(needed, min_duration)


def spline_via_velocities(via_points, durations) -> np.ndarray:
    """Via-point velocities of the clamped cubic spline (rest at both ends), shape (K+1, n).

    Each segment i is the cubic through (q_i, v_i) and (q_{i+1}, v_{i+1}) over h_i = T_i. Its
    accelerations at the two ends are
    α_i(0) = 6 Δ_i / h_i^2 − (4 v_i + 2 v_{i+1}) / h_i and α_i(h_i) = −6 Δ_i / h_i^2 + (2 v_i + 4 v_{i+1}) / h_i
    with Δ_i = q_{i+1} − q_i. Equal accelerations at each interior via point, α_{i−1}(h_{i−1}) = α_i(0),
    give for i = 1..K−1 the tridiagonal system

        v_{i−1} / h_{i−1} + 2 (1/h_{i−1} + 1/h_i) v_i + v_{i+1} / h_i = 3 (Δ_{i−1} / h_{i−1}^2 + Δ_i / h_i^2)

    with v_0 = v_K = 0, solved for all joints at once with ``numpy.linalg.solve``.
    """
    points = as_via_points(via_points)
    h = _as_durations(durations, points.shape[0] - 1)
    velocities = np.zeros_like(points)
    interior = points.shape[0] - 2
    if interior == 0:
        return velocities
    delta = np.diff(points, axis=0)
    a = np.zeros((interior, interior))
    b = np.zeros((interior, points.shape[1]))
    for row, i in enumerate(range(1, interior + 1)):
        a[row, row] = 2.0 * (1.0 / h[i - 1] + 1.0 / h[i])
        if row > 0:
            a[row, row - 1] = 1.0 / h[i - 1]
        if row < interior - 1:
            a[row, row + 1] = 1.0 / h[i]
        b[row] = 3.0 * (delta[i - 1] / h[i - 1] ** 2 + delta[i] / h[i] ** 2)
    velocities[1:-1] = np.linalg.solve(a, b)
    return velocities


def heuristic_via_velocities(via_points, durations) -> np.ndarray:
    """Via-point velocities by the classic heuristic (e.g. Craig, *Introduction to Robotics*, §7.3).

    With the average slopes s_i = Δ_i / T_i of the segments on either side of an interior via
    point: v = (s_{i−1} + s_i) / 2 when both slopes have the same sign, else 0 (the joint turns
    round there, so it pauses). A zero slope on either side counts as a change of sign: the
    joint that stands still on one side arrives or leaves at rest instead of overshooting.
    Rest at the first and last via point. Velocity is continuous, acceleration is not.
    """
    points = as_via_points(via_points)
    h = _as_durations(durations, points.shape[0] - 1)
    slopes = np.diff(points, axis=0) / h[:, None]
    velocities = np.zeros_like(points)
    same_sign = np.sign(slopes[:-1]) == np.sign(slopes[1:])
    velocities[1:-1] = np.where(same_sign, 0.5 * (slopes[:-1] + slopes[1:]), 0.0)
    return velocities


def build_segments(via_points, durations, via_velocities=None, t0: float = 0.0) -> PiecewiseTrajectory:
    """Cubic segments through the via points; ``via_velocities`` None means rest at every via point."""
    points = as_via_points(via_points)
    h = _as_durations(durations, points.shape[0] - 1)
    velocities = np.zeros_like(points) if via_velocities is None else np.asarray(via_velocities, dtype=float)
    if velocities.shape != points.shape:
        raise ValueError(f"via velocities have shape {velocities.shape}, expected {points.shape}")
    times = float(t0) + np.concatenate([[0.0], np.cumsum(h)])
    segments = tuple(
        PolynomialSegment.cubic(points[i], points[i + 1], times[i], times[i + 1], velocities[i], velocities[i + 1])
        for i in range(points.shape[0] - 1))
    return PiecewiseTrajectory(segments)


def sample_segments(trajectory: PiecewiseTrajectory, points_per_segment: int) -> tuple[TrajectorySamples, np.ndarray]:
    """Sample every segment at ``points_per_segment`` evenly spaced times (both ends included),
    leaving out each later segment's first point (it repeats the previous segment's last point).

    Returns the samples and the index of each via point (segment boundary) among them.
    """
    points_per_segment = int(points_per_segment)
    if points_per_segment < 2:
        raise ValueError(f"points_per_segment must be at least 2 (the two ends), got {points_per_segment}")
    chunks = []
    via_indices = [0]
    for i, segment in enumerate(trajectory.segments):
        samples = segment.sample(points_per_segment)
        keep = slice(0 if i == 0 else 1, None)
        chunks.append((samples.times[keep], samples.positions[keep], samples.velocities[keep],
                       samples.accelerations[keep]))
        via_indices.append(via_indices[-1] + points_per_segment - 1)
    times, q, v, a = (np.concatenate(parts) for parts in zip(*chunks))
    return TrajectorySamples(times, q, v, a), np.array(via_indices)


def peak_rates(trajectory: PiecewiseTrajectory, resolution: int = 200) -> tuple[np.ndarray, np.ndarray]:
    """Largest |velocity| and |acceleration| of every joint, from ``resolution`` samples per segment.

    Also evaluates both ends of every segment, where a cubic's acceleration peaks.
    """
    times = np.concatenate([np.linspace(s.t0, s.tf, resolution) for s in trajectory.segments])
    velocity_peak = np.zeros(trajectory.num_joints)
    acceleration_peak = np.zeros(trajectory.num_joints)
    for segment in trajectory.segments:
        t = times[(times >= segment.t0) & (times <= segment.tf)]
        velocity_peak = np.maximum(velocity_peak, np.abs(segment.velocity(t)).max(axis=0))
        acceleration_peak = np.maximum(acceleration_peak, np.abs(segment.acceleration(t)).max(axis=0))
    return velocity_peak, acceleration_peak


def _segment_limit_ratios(trajectory: PiecewiseTrajectory, v_max, a_max, resolution: int = 100) -> np.ndarray:
    """Per segment: max(|v| / v_max, sqrt(|a| / a_max)) over joints and samples (1 = at a limit).

    Scaling a segment's time by s divides its velocities by s and accelerations by s², so this is
    the factor by which the segment alone would have to be stretched to just meet its limits.
    """
    ratios = []
    for segment in trajectory.segments:
        t = np.linspace(segment.t0, segment.tf, resolution)
        v = np.max(np.abs(segment.velocity(t)) / v_max)
        a = np.max(np.abs(segment.acceleration(t)) / a_max)
        ratios.append(max(float(v), float(np.sqrt(a))))
    return np.array(ratios)


def smooth_durations_from_limits(via_points, velocity_limit, acceleration_limit, method: str = "spline",
                                 iterations: int = 40, min_duration: float = 0.1) -> np.ndarray:
    """Short segment durations for a smooth (spline or heuristic) trajectory within the joint limits.

    The via velocities of a smooth trajectory couple neighbouring segments, so there is no closed
    form like :func:`durations_from_limits`. Starting from the rest-to-rest durations, each
    iteration stretches or shrinks every segment by the square root of its own limit ratio
    (:func:`_segment_limit_ratios`; the square root damps the coupling), then re-solves the via
    velocities. A final common scale factor makes the largest ratio exactly 1, so the result
    respects every limit whatever the iteration reached.
    """
    points = as_via_points(via_points)
    n = points.shape[1]
    v_max = np.broadcast_to(np.asarray(velocity_limit, dtype=float), (n,))
    a_max = np.broadcast_to(np.asarray(acceleration_limit, dtype=float), (n,))
    velocities_for = spline_via_velocities if method == "spline" else heuristic_via_velocities
    durations = durations_from_limits(points, v_max, a_max, min_duration)
    for _ in range(int(iterations)):
        trajectory = build_segments(points, durations, velocities_for(points, durations))
        ratios = _segment_limit_ratios(trajectory, v_max, a_max)
        durations = np.maximum(durations * np.sqrt(ratios), min_duration)
    trajectory = build_segments(points, durations, velocities_for(points, durations))
    scale = float(np.max(_segment_limit_ratios(trajectory, v_max, a_max)))
    return durations * scale if scale > 0 else durations


@dataclass(frozen=True)
class ViaPointTrajectory:
    """A via-point trajectory and the points sampled from it for a JointTrajectory message.

    ``via_points`` (K+1, n); ``via_times`` (K+1,) the time each via point is reached;
    ``via_velocities`` (K+1, n); ``trajectory`` the continuous piecewise cubic; ``samples`` the
    sampled points; ``via_indices`` (K+1,) where each via point sits in ``samples``.
    """

    via_points: np.ndarray
    via_times: np.ndarray
    via_velocities: np.ndarray
    trajectory: PiecewiseTrajectory
    samples: TrajectorySamples
    via_indices: np.ndarray
    smooth: str | None

    @property
    def duration(self) -> float:
        return float(self.via_times[-1] - self.via_times[0])

    @property
    def num_points(self) -> int:
        return len(self.samples)


def via_point_trajectory(via_points, duration=2.0, points_per_segment: int = 10, smooth=None,
                         velocity_limit=None, acceleration_limit=None) -> ViaPointTrajectory:
    """Build and sample a trajectory through ``via_points`` (the lab's generate_via_point_trajectory).

    duration: seconds per segment, a scalar (the lab's ``trajectory_duration``) or one per segment.
        Ignored when both limits are given.
    smooth: None / False for rest-to-rest segments (the lab), ``"spline"`` (or True) for the
        clamped cubic spline, ``"heuristic"`` for heuristic via velocities.
    velocity_limit, acceleration_limit: per-joint limits (e.g. ``load_robot().velocity_limit``).
        When given, segment durations come from them: for rest-to-rest segments the shortest
        ones, :func:`durations_from_limits`; for smooth ones :func:`smooth_durations_from_limits`.
    """
    points = as_via_points(via_points)
    if smooth is None or smooth is False:
        method = None
    elif smooth is True:
        method = "spline"
    else:
        method = smooth
    if method is not None and method not in SMOOTH_METHODS:
        raise ValueError(f"smooth must be one of {SMOOTH_METHODS} (or True/False), got {smooth!r}")
    limited = velocity_limit is not None and acceleration_limit is not None
    if limited and method is None:
        durations = durations_from_limits(points, velocity_limit, acceleration_limit)
    elif limited:
        durations = smooth_durations_from_limits(points, velocity_limit, acceleration_limit, method)
    else:
        durations = _as_durations(duration, points.shape[0] - 1)
    if method == "spline":
        velocities = spline_via_velocities(points, durations)
    elif method == "heuristic":
        velocities = heuristic_via_velocities(points, durations)
    else:
        velocities = np.zeros_like(points)
    trajectory = build_segments(points, durations, velocities)
    samples, via_indices = sample_segments(trajectory, points_per_segment)
    return ViaPointTrajectory(points, trajectory.breakpoints, velocities, trajectory, samples, via_indices, method)
