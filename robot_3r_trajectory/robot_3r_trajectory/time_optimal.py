"""Time-optimal timing of a joint path under velocity and acceleration limits (TOPP-RA).

The via-point cubics of :mod:`robot_3r_trajectory.via_points` choose the timing segment by
segment; time-optimal path parameterisation (TOPP) instead fixes the *geometric* path q(s) and
asks for the fastest s(t) with |q̇_j| ≤ v_max,j and |q̈_j| ≤ a_max,j for every joint. With
q̇ = q'(s) ṡ and q̈ = q'(s) s̈ + q''(s) ṡ², both constraints are linear in (u, x) = (s̈, ṡ²),
so the problem becomes a sequence of small linear programs along a grid in s. TOPP-RA
(Pham & Pham, "A New Approach to Time-Optimal Path Parameterization Based on Reachability
Analysis", IEEE T-RO 34(3), 2018) solves them with a backward pass (controllable sets) and a
greedy forward pass; we use the authors' ``toppra`` library from PyPI for that.

What this module adds around the library, and why:

1. **The path.** The waypoints (via points, a planned path or a Cartesian line's IK samples) are
   joined by toppra's ``SplineInterpolator``: a C² cubic spline in s with clamped ends (q' = 0 at
   the first and last waypoint), s = cumulative joint-space distance (chord length), which keeps
   q'(s) of order 1. Like the ``smooth`` spline, it leaves the straight planner edges between the
   waypoints, so the node checks the clearance of the timed trajectory itself.
2. **The sampling.** The result is sampled every ``sample_period`` s into positions, velocities
   (TOPP-RA's, exact) and accelerations. ``toppra``'s constant-acceleration parametrizer has a
   discontinuous s̈ at every grid point, and a quintic through samples that straddle such a jump
   (what the simulator, as joint_trajectory_controller, runs between points carrying
   accelerations) overshoots it; the acceleration sent with each sample is therefore the mean of
   TOPP-RA's acceleration over the sample's own period, (q̇(t + h/2) − q̇(t − h/2)) / h (over the
   half period inside the trajectory at both ends), which averages a jump instead; for a smooth
   stretch it differs from q̈(t) by O(h²).
3. **The guarantee.** The trajectory returned is the piecewise quintic through those samples,
   exactly what the simulator executes. Its peak |q̇| and |q̈| are measured on 201 sub-samples
   of every segment (0.05 ms apart);
   TOPP-RA enforces the limits only at its grid points, and the interpolation adds a little, so
   when a peak exceeds a limit the whole trajectory is slowed down by the factor
   k = max(max_j |q̇_j|/v_max,j, sqrt(max_j |q̈_j|/a_max,j)) (time t → k t divides velocities by k
   and accelerations by k²). ``stretch`` reports k; ``optimal_duration`` TOPP-RA's own duration.

No rclpy here; the ``toppra`` import is deferred so that a missing package is one line, not a
traceback (:class:`ToppraUnavailable`).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from robot_3r_description.polynomial import (PiecewiseTrajectory, PolynomialSegment, TrajectorySamples,
                                             batch_coefficients)

__all__ = ["SAMPLE_PERIOD", "CHECK_PERIOD", "ToppraUnavailable", "TimeOptimalTrajectory",
           "toppra_trajectory", "peak_ratios"]

#: Time between the points sent to the controller (s): 100 points per second of motion.
SAMPLE_PERIOD = 0.01
#: The issue's check period (s): the tests sample the result at 1 ms.
CHECK_PERIOD = 1e-3
#: Sub-samples per segment of the limit check (ends included), and segments per vectorised chunk.
SUBSAMPLES = 201
CHUNK = 500
#: The limits are met with this relative margin so that the simulator's exact peak (it finds the
#: roots of q⃛) cannot land above a limit that the 1 ms sub-samples just met.
LIMIT_MARGIN = 1e-3
#: Grid points of the TOPP-RA grid per radian of path (at least MIN_GRIDPOINTS in all).
GRIDPOINTS_PER_RAD = 100
MIN_GRIDPOINTS = 100
#: Consecutive waypoints closer than this (rad) are one waypoint (the spline needs s increasing).
DUPLICATE_TOLERANCE = 1e-9


class ToppraUnavailable(RuntimeError):
    """The ``toppra`` package is not installed (one-line message)."""


@dataclass(frozen=True)
class TimeOptimalTrajectory:
    """A TOPP-RA-timed trajectory and the points sampled from it for a JointTrajectory message.

    ``trajectory`` is the piecewise quintic through ``samples`` (what the simulator executes);
    ``via_points`` the waypoints used (duplicates removed); ``optimal_duration`` TOPP-RA's
    duration before the ``stretch`` (≥ 1) that keeps the executed interpolation within the limits;
    ``peak_velocity``/``peak_acceleration`` (n,) the largest |q̇|, |q̈| per joint at 1 ms sampling.
    """

    via_points: np.ndarray
    trajectory: PiecewiseTrajectory
    samples: TrajectorySamples
    optimal_duration: float
    stretch: float
    sample_period: float
    gridpoints: int
    peak_velocity: np.ndarray
    peak_acceleration: np.ndarray

    @property
    def duration(self) -> float:
        return float(self.samples.times[-1] - self.samples.times[0])

    @property
    def num_points(self) -> int:
        return len(self.samples)


def _limit_vector(name: str, value, n: int) -> np.ndarray:
    array = np.broadcast_to(np.asarray(value, dtype=float), (n,)).copy()
    if not np.all(np.isfinite(array)) or np.any(array <= 0):
        raise ValueError(f"TOPP-RA needs a finite positive {name} for every joint, got {array.tolist()}")
    return array


def _distinct_waypoints(waypoints) -> np.ndarray:
    points = np.asarray(waypoints, dtype=float)
    if points.ndim != 2 or points.shape[0] < 1 or not np.all(np.isfinite(points)):
        raise ValueError("waypoints must be a finite 2-D array, one row per waypoint")
    keep = np.concatenate([[True], np.linalg.norm(np.diff(points, axis=0), axis=1) > DUPLICATE_TOLERANCE])
    points = points[keep]
    if points.shape[0] < 2:
        raise ValueError("a time-optimal trajectory needs at least two distinct waypoints")
    return points


def _quintic_coefficients(samples: TrajectorySamples) -> np.ndarray:
    """(S, 6, n) coefficients of the quintics between consecutive samples (local time)."""
    t, q, v, a = samples.times, samples.positions, samples.velocities, samples.accelerations
    return batch_coefficients(5, np.diff(t), [q[:-1], v[:-1], a[:-1]], [q[1:], v[1:], a[1:]])


def peak_ratios(samples: TrajectorySamples, velocity_limit, acceleration_limit,
                per_segment: int = SUBSAMPLES) -> tuple[np.ndarray, np.ndarray]:
    """Peak |q̇| and |q̈| per joint of the piecewise quintic through ``samples``, divided by the limits.

    Every segment is evaluated at ``per_segment`` evenly spaced times, both ends included (0.05 ms
    apart for 10 ms segments, so a peak between two of them is missed by at most max|q⁗|·δ²/8).
    """
    coefficients = _quintic_coefficients(samples)
    durations = np.diff(samples.times)
    k = np.arange(coefficients.shape[1])
    v_peak = np.zeros(coefficients.shape[2])
    a_peak = np.zeros(coefficients.shape[2])
    for first in range(0, durations.size, CHUNK):
        c, h = coefficients[first:first + CHUNK], durations[first:first + CHUNK]
        tau = h[:, None] * np.linspace(0.0, 1.0, per_segment)[None, :]            # (S, m)
        # q̇ = Σ k c_k τ^(k−1), q̈ = Σ k (k−1) c_k τ^(k−2), for all segments and sub-samples at once
        powers = tau[:, :, None] ** np.maximum(k - 1, 0)[None, None, :]            # (S, m, 6)
        v_peak = np.maximum(v_peak, np.abs(np.einsum("smk,skn->smn", powers * k, c)).max(axis=(0, 1)))
        powers = tau[:, :, None] ** np.maximum(k - 2, 0)[None, None, :]
        a_peak = np.maximum(a_peak, np.abs(np.einsum("smk,skn->smn", powers * (k * (k - 1)), c)).max(axis=(0, 1)))
    return v_peak / velocity_limit, a_peak / acceleration_limit


def toppra_trajectory(waypoints, velocity_limit, acceleration_limit, *,
                      sample_period: float = SAMPLE_PERIOD) -> TimeOptimalTrajectory:
    """The time-optimal trajectory along the spline through ``waypoints`` (see the module docstring).

    Starts and ends at rest. Raises ValueError for unusable input (fewer than two distinct or
    non-finite waypoints, limits that are not finite and positive) and ToppraUnavailable when
    the ``toppra`` package is missing.
    """
    points = _distinct_waypoints(waypoints)
    n = points.shape[1]
    v_max = _limit_vector("velocity limit", velocity_limit, n)
    a_max = _limit_vector("acceleration limit (joint_limits.yaml max_acceleration)", acceleration_limit, n)
    if not (math.isfinite(sample_period) and 1e-4 <= sample_period <= 1.0):
        raise ValueError(f"sample_period must be between 1e-4 and 1 s, got {sample_period}")
    try:
        import toppra
        import toppra.algorithm
        import toppra.constraint
    except ImportError:
        raise ToppraUnavailable("time_parameterization 'toppra' needs the toppra package "
                                "(pip install toppra, or rerun scripts/bootstrap)") from None
    toppra.setup_logging("WARNING")  # its INFO lines would flood a node's log
    s_way = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(points, axis=0), axis=1))])
    path = toppra.SplineInterpolator(s_way, points, bc_type="clamped")
    grid = max(MIN_GRIDPOINTS, int(math.ceil(GRIDPOINTS_PER_RAD * s_way[-1])))
    constraints = [toppra.constraint.JointVelocityConstraint(np.column_stack([-v_max, v_max])),
                   toppra.constraint.JointAccelerationConstraint(np.column_stack([-a_max, a_max]))]
    instance = toppra.algorithm.TOPPRA(constraints, path, gridpoints=np.linspace(0.0, s_way[-1], grid + 1),
                                       parametrizer="ParametrizeConstAccel")
    timed = instance.compute_trajectory(0.0, 0.0)
    if timed is None or not math.isfinite(timed.duration) or timed.duration <= 0:
        raise ValueError("TOPP-RA found no feasible parameterisation of the path")
    optimal = float(timed.duration)
    count = max(2, int(math.ceil(optimal / sample_period)) + 1)
    times = np.linspace(0.0, optimal, count)
    q = np.asarray(timed(times), float)
    v = np.asarray(timed(times, 1), float)
    q[0], q[-1] = points[0], points[-1]  # exact ends (the spline passes through them)
    v[0] = v[-1] = 0.0
    h = times[1] - times[0]
    left, right = np.clip(times - h / 2, 0.0, optimal), np.clip(times + h / 2, 0.0, optimal)
    a = (np.asarray(timed(right, 1), float) - np.asarray(timed(left, 1), float)) / (right - left)[:, None]
    samples = TrajectorySamples(times, q, v, a)
    v_ratio, a_ratio = peak_ratios(samples, v_max, a_max)
    stretch = max(1.0, float(v_ratio.max()), float(np.sqrt(a_ratio.max()))) * (1.0 + LIMIT_MARGIN)
    samples = TrajectorySamples(times * stretch, q, v / stretch, a / stretch ** 2)
    coefficients = _quintic_coefficients(samples)
    segments = tuple(PolynomialSegment(float(t0), float(t1), c) for t0, t1, c in
                     zip(samples.times[:-1], samples.times[1:], coefficients))
    return TimeOptimalTrajectory(points, PiecewiseTrajectory(segments), samples, optimal, stretch,
                                 float(sample_period), grid + 1,
                                 v_ratio * v_max / stretch, a_ratio * a_max / stretch ** 2)
