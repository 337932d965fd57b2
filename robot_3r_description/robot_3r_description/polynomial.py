"""Point-to-point polynomial trajectories in joint space (the lab manual's §4.1).

This is the maths of how a JointTrajectory is interpolated between its points (the linear, cubic
and quintic splines of ros2_control's joint_trajectory_controller). Both the trajectory generator
(robot_3r_trajectory) and the simulator (robot_3r_sim.execution) need it, so it lives here, below both.

A joint trajectory between two configurations is written as an m-th order polynomial
(manual, equation (6))::

    q(t) = a_0 + a_1 t + a_2 t^2 + ... + a_m t^m,        t in [t0, tf]

Its m + 1 coefficients follow from m + 1 boundary conditions, which form a linear system
``A x = b`` (manual, equation (7)) solved here with ``numpy.linalg.solve``:

* **cubic** (m = 3): position and velocity at both ends::

      [ 1  t0  t0^2   t0^3  ] [a0]   [q0]
      [ 0  1   2 t0   3 t0^2] [a1] = [v0]
      [ 1  tf  tf^2   tf^3  ] [a2]   [qf]
      [ 0  1   2 tf   3 tf^2] [a3]   [vf]

* **quintic** (m = 5): adds the accelerations at both ends::

      [ 1  t0  t0^2  t0^3    t0^4     t0^5   ] [a0]   [q0]
      [ 0  1   2 t0  3 t0^2  4 t0^3   5 t0^4 ] [a1]   [v0]
      [ 0  0   2     6 t0    12 t0^2  20 t0^3] [a2] = [α0]
      [ 1  tf  tf^2  tf^3    tf^4     tf^5   ] [a3]   [qf]
      [ 0  1   2 tf  3 tf^2  4 tf^3   5 tf^4 ] [a4]   [vf]
      [ 0  0   2     6 tf    12 tf^2  20 tf^3] [a5]   [αf]

Every joint shares the matrix A; only the right-hand side differs, so one call to
``numpy.linalg.solve`` with a right-hand side of shape (m + 1, n) solves all n joints at once.

Two ways in:

* :func:`cubic_coefficients` / :func:`quintic_coefficients` solve the manual's system exactly as
  printed, arguments in the order of its right-hand side (q0, v0, [α0,] qf, vf, [αf,] tf, t0 = 0);
  the coefficients multiply powers of the absolute time t, for teaching and checking by hand.
  With t0 = 0 (the default) ``tf`` is simply the segment duration; that is how the simulator's
  JTC-style spline interpolation (robot_3r_sim.execution) calls them, once per trajectory gap.
* :class:`PolynomialSegment` (``PolynomialSegment.cubic(q0, qf, t0, tf, v0=0, vf=0)``) solves the
  same system written in the local time τ = t − t0 (the matrix above with t0 = 0 and tf replaced
  by the duration T = tf − t0). Both give the same polynomial, but the local form stays well
  conditioned when a segment starts late in a long trajectory (t0 = 30 s puts 30^5 ≈ 2.4e7 next
  to 1 in the absolute matrix). The via-point trajectories (:mod:`robot_3r_trajectory.via_points`)
  are built from segments, joined by :class:`PiecewiseTrajectory`.

No rclpy here: plain numpy in, plain numpy out.
"""
from __future__ import annotations

from dataclasses import dataclass
from math import factorial

import numpy as np

__all__ = [
    "boundary_matrix",
    "cubic_coefficients",
    "quintic_coefficients",
    "batch_coefficients",
    "evaluate_coefficients",
    "PolynomialSegment",
    "TrajectorySamples",
    "PiecewiseTrajectory",
]


def _as_joint_vector(name: str, value, n: int | None = None) -> np.ndarray:
    """``value`` as a finite float vector of shape (n,); scalars are broadcast to n joints."""
    array = np.atleast_1d(np.asarray(value, dtype=float))
    if array.ndim != 1:
        raise ValueError(f"{name} must be a scalar or a 1-D array of joint values, got shape {array.shape}")
    if n is not None:
        if array.size == 1 and n != 1:
            array = np.full(n, float(array[0]))
        elif array.size != n:
            raise ValueError(f"{name} has {array.size} joint values, expected {n}")
    if not np.all(np.isfinite(array)):
        raise ValueError(f"{name} must be finite, got {array.tolist()}")
    return array


def _check_times(t0: float, tf: float) -> tuple[float, float]:
    t0, tf = float(t0), float(tf)
    if not (np.isfinite(t0) and np.isfinite(tf)):
        raise ValueError(f"times must be finite, got t0={t0}, tf={tf}")
    if not tf > t0:
        raise ValueError(f"the final time must come after the start time, got t0={t0}, tf={tf}")
    return t0, tf


def _derivative_row(t: float, order: int, derivative: int) -> np.ndarray:
    """Row of the boundary matrix: the ``derivative``-th time derivative of [1, t, ..., t^order].

    d^k/dt^k t^p = p! / (p − k)! · t^(p − k) for p ≥ k, else 0.
    """
    row = np.zeros(order + 1)
    for power in range(derivative, order + 1):
        row[power] = factorial(power) / factorial(power - derivative) * t ** (power - derivative)
    return row


def boundary_matrix(t0: float, tf: float, order: int) -> np.ndarray:
    """The matrix A of the manual's linear system (7) for a cubic (order 3) or quintic (order 5).

    Rows are the boundary conditions in the order [q(t0), q'(t0), (q''(t0)), q(tf), q'(tf), (q''(tf))],
    columns the coefficients a_0 … a_m (see the module docstring for the printed matrices).
    """
    if order not in (3, 5):
        raise ValueError(f"order must be 3 (cubic) or 5 (quintic), got {order}")
    t0, tf = _check_times(t0, tf)
    derivatives = range((order + 1) // 2)  # 0, 1 for the cubic; 0, 1, 2 for the quintic
    rows = [_derivative_row(t0, order, k) for k in derivatives]
    rows += [_derivative_row(tf, order, k) for k in derivatives]
    return np.array(rows)


def _solve(t0, tf, order, start_conditions, end_conditions) -> np.ndarray:
    """Solve A x = b for all joints; ``*_conditions`` are lists of (n,) vectors [q, v, (α)]."""
    b = np.vstack(list(start_conditions) + list(end_conditions))  # (order + 1, n)
    return np.linalg.solve(boundary_matrix(t0, tf, order), b)


def cubic_coefficients(q0, v0, qf, vf, tf: float, t0: float = 0.0) -> np.ndarray:
    """Cubic coefficients a_0..a_3 (rows) for every joint (columns).

    Solves the manual's 4×4 system (7) for the boundary conditions in the order of its right-hand
    side, q(t0) = q0, q'(t0) = v0, q(tf) = qf, q'(tf) = vf. ``q0``/``qf`` have shape (n,);
    ``v0``/``vf`` are (n,) or a scalar (0 for rest). The coefficients multiply powers of the
    absolute time t; with the default t0 = 0, ``tf`` is the segment duration and t is the time
    since the segment's start. Returns an array of shape (4, n) with q_j(t) = Σ_k a[k, j] t^k.
    """
    q0 = _as_joint_vector("q0", q0)
    n = q0.size
    qf = _as_joint_vector("qf", qf, n)
    v0 = _as_joint_vector("v0", v0, n)
    vf = _as_joint_vector("vf", vf, n)
    return _solve(t0, tf, 3, [q0, v0], [qf, vf])


def quintic_coefficients(q0, v0, a0, qf, vf, af, tf: float, t0: float = 0.0) -> np.ndarray:
    """Quintic coefficients a_0..a_5 (rows) for every joint (columns).

    Solves the 6×6 system with position, velocity and acceleration (α in the manual) given at
    both ends, in the order q(t0) = q0, q'(t0) = v0, q''(t0) = a0, q(tf) = qf, q'(tf) = vf,
    q''(tf) = af. Times as in :func:`cubic_coefficients`. Returns an array of shape (6, n).
    """
    q0 = _as_joint_vector("q0", q0)
    n = q0.size
    qf = _as_joint_vector("qf", qf, n)
    v0, vf = _as_joint_vector("v0", v0, n), _as_joint_vector("vf", vf, n)
    a0, af = _as_joint_vector("a0", a0, n), _as_joint_vector("af", af, n)
    return _solve(t0, tf, 5, [q0, v0, a0], [qf, vf, af])


def batch_coefficients(order: int, durations, start_conditions, end_conditions) -> np.ndarray:
    """Coefficients of many segments at once, each in its local time τ = t − t0: shape (S, m + 1, n).

    ``durations`` (S,) are the segment durations T; ``start_conditions``/``end_conditions`` are the
    lists [q, v] (cubic, m = 3) or [q, v, α] (quintic, m = 5) of (S, n) arrays. Order 1 is the
    straight line q0 + (qf − q0) τ / T.

    Why it is one solve: written in the normalised time s = τ/T ∈ [0, 1], the manual's system (7)
    has the same matrix A for every segment (t0 = 0, tf = 1), and the conditions scale as
    dq/ds = T·q', d²q/ds² = T²·q''. So ``numpy.linalg.solve`` runs once, with all S·n right-hand
    sides as columns, and the local-time coefficients follow as c_k = b_k / T^k. The unit interval
    also keeps A well conditioned for the 10 ms segments of a dense trajectory (in τ, T^5 = 1e-10
    would sit next to 1).
    """
    durations = np.asarray(durations, dtype=float)
    if durations.ndim != 1 or not np.all(np.isfinite(durations)) or np.any(durations <= 0):
        raise ValueError("durations must be a 1-D array of finite positive segment durations")
    starts = [np.asarray(c, dtype=float) for c in start_conditions]
    ends = [np.asarray(c, dtype=float) for c in end_conditions]
    num_segments, n = starts[0].shape
    if order == 1:
        return np.stack([starts[0], (ends[0] - starts[0]) / durations[:, None]], axis=1)
    if order not in (3, 5) or len(starts) != (order + 1) // 2 or len(ends) != len(starts):
        raise ValueError(f"order {order} needs {(order + 1) // 2} start and end conditions")
    # Right-hand side in s: the k-th derivative scales by T^k.
    scale = durations[:, None] ** np.arange(len(starts))[None, :]          # (S, conditions)
    rows = [c * scale[:, k, None] for k, c in enumerate(starts)]
    rows += [c * scale[:, k, None] for k, c in enumerate(ends)]
    b = np.stack(rows, axis=0).reshape(order + 1, num_segments * n)        # (m + 1, S·n)
    unit = np.linalg.solve(boundary_matrix(0.0, 1.0, order), b).reshape(order + 1, num_segments, n)
    powers = durations[None, :] ** np.arange(order + 1)[:, None]           # (m + 1, S)
    return np.moveaxis(unit / powers[:, :, None], 0, 1)


def evaluate_coefficients(coefficients, times, derivative: int = 0) -> np.ndarray:
    """Evaluate the ``derivative``-th time derivative of polynomials at ``times``.

    ``coefficients`` has shape (m + 1, n) (column j = joint j, row k = coefficient of t^k);
    ``times`` is a scalar or any 1-D array. Returns shape (len(times), n). Uses Horner's rule on
    the differentiated coefficients.
    """
    coefficients = np.asarray(coefficients, dtype=float)
    if coefficients.ndim == 1:
        coefficients = coefficients[:, None]
    t = np.atleast_1d(np.asarray(times, dtype=float))
    order = coefficients.shape[0] - 1
    if derivative > order:
        return np.zeros((t.size, coefficients.shape[1]))
    # Coefficients of the derivative: p!/(p−k)! · a_p for powers p ≥ k.
    powers = np.arange(derivative, order + 1)
    scale = np.array([factorial(p) / factorial(p - derivative) for p in powers])
    derived = coefficients[derivative:] * scale[:, None]
    result = np.zeros((t.size, coefficients.shape[1]))
    for row in derived[::-1]:
        result = result * t[:, None] + row
    return result


@dataclass(frozen=True)
class TrajectorySamples:
    """Sampled trajectory: ``times`` (N,), ``positions``/``velocities``/``accelerations`` (N, n)."""

    times: np.ndarray
    positions: np.ndarray
    velocities: np.ndarray
    accelerations: np.ndarray

    def __len__(self) -> int:
        return int(self.times.size)


@dataclass(frozen=True)
class PolynomialSegment:
    """One polynomial piece q(t) = Σ_k c_k (t − t0)^k on [t0, tf], for n joints at once.

    ``coefficients`` has shape (m + 1, n) and multiplies powers of the local time τ = t − t0.
    Build one with :meth:`cubic` or :meth:`quintic`. Evaluation works at any time (a polynomial
    extrapolates outside [t0, tf]; :class:`PiecewiseTrajectory` holds the end points instead).
    """

    t0: float
    tf: float
    coefficients: np.ndarray

    @classmethod
    def cubic(cls, q0, qf, t0: float, tf: float, v0=0.0, vf=0.0) -> "PolynomialSegment":
        """Cubic through (t0, q0, v0) and (tf, qf, vf): the manual's system (7) in τ = t − t0."""
        t0, tf = _check_times(t0, tf)
        return cls(t0, tf, cubic_coefficients(q0, v0, qf, vf, tf - t0))

    @classmethod
    def quintic(cls, q0, qf, t0: float, tf: float, v0=0.0, vf=0.0, a0=0.0, af=0.0) -> "PolynomialSegment":
        """Quintic through (t0, q0, v0, a0) and (tf, qf, vf, af), solved in τ = t − t0."""
        t0, tf = _check_times(t0, tf)
        return cls(t0, tf, quintic_coefficients(q0, v0, a0, qf, vf, af, tf - t0))

    @property
    def order(self) -> int:
        return self.coefficients.shape[0] - 1

    @property
    def num_joints(self) -> int:
        return self.coefficients.shape[1]

    @property
    def duration(self) -> float:
        return self.tf - self.t0

    def _local(self, times) -> np.ndarray:
        return np.atleast_1d(np.asarray(times, dtype=float)) - self.t0

    def position(self, times) -> np.ndarray:
        """q(t) at each time: shape (len(times), n)."""
        return evaluate_coefficients(self.coefficients, self._local(times), 0)

    def velocity(self, times) -> np.ndarray:
        """q'(t) at each time: shape (len(times), n)."""
        return evaluate_coefficients(self.coefficients, self._local(times), 1)

    def acceleration(self, times) -> np.ndarray:
        """q''(t) at each time: shape (len(times), n)."""
        return evaluate_coefficients(self.coefficients, self._local(times), 2)

    def evaluate(self, times) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(positions, velocities, accelerations) at ``times``, each of shape (len(times), n)."""
        return self.position(times), self.velocity(times), self.acceleration(times)

    def sample(self, num_points: int) -> TrajectorySamples:
        """``num_points`` samples evenly spaced over [t0, tf], both ends included.

        This is the manual's f_cubic(q_i, q_{i+1}, t0, tf, N) of equation (8) for a cubic segment.
        """
        num_points = int(num_points)
        if num_points < 2:
            raise ValueError(f"a segment needs at least 2 sample points (its two ends), got {num_points}")
        times = np.linspace(self.t0, self.tf, num_points)
        q, v, a = self.evaluate(times)
        return TrajectorySamples(times, q, v, a)


@dataclass(frozen=True)
class PiecewiseTrajectory:
    """Polynomial segments joined end to start in time: segment i covers [t_i, t_{i+1}].

    Evaluation at any array of times picks each time's segment (a time on a breakpoint belongs
    to the later segment; both agree there when the trajectory is continuous). Before the first
    segment the trajectory holds its start and after the last it holds its end, with zero velocity
    and acceleration, as a joint trajectory controller does once the last point is reached.
    """

    segments: tuple

    def __post_init__(self):
        segments = tuple(self.segments)
        if not segments:
            raise ValueError("a piecewise trajectory needs at least one segment")
        n = segments[0].num_joints
        for before, after in zip(segments, segments[1:]):
            if after.num_joints != n:
                raise ValueError("all segments must move the same number of joints")
            if not np.isclose(before.tf, after.t0, rtol=0.0, atol=1e-9):
                raise ValueError(f"segments must be contiguous in time: one ends at {before.tf}, "
                                 f"the next starts at {after.t0}")
        object.__setattr__(self, "segments", segments)

    @property
    def breakpoints(self) -> np.ndarray:
        """Segment boundary times [t_0, t_1, ..., t_K] (K segments, K + 1 times)."""
        return np.array([self.segments[0].t0] + [s.tf for s in self.segments])

    @property
    def t0(self) -> float:
        return self.segments[0].t0

    @property
    def tf(self) -> float:
        return self.segments[-1].tf

    @property
    def num_joints(self) -> int:
        return self.segments[0].num_joints

    def evaluate(self, times) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(positions, velocities, accelerations) at ``times``, each (len(times), n)."""
        t = np.atleast_1d(np.asarray(times, dtype=float))
        n = self.num_joints
        q, v, a = (np.zeros((t.size, n)) for _ in range(3))
        # Index of the segment that holds each time; clamped times are handled below.
        index = np.searchsorted(self.breakpoints[1:-1], t, side="right")
        for i in np.unique(index):
            mask = index == i
            q[mask], v[mask], a[mask] = self.segments[i].evaluate(t[mask])
        before, after = t < self.t0, t > self.tf
        if before.any():
            q[before] = self.segments[0].position(self.t0)
            v[before] = a[before] = 0.0
        if after.any():
            q[after] = self.segments[-1].position(self.tf)
            v[after] = a[after] = 0.0
        return q, v, a

    def position(self, times) -> np.ndarray:
        return self.evaluate(times)[0]

    def velocity(self, times) -> np.ndarray:
        return self.evaluate(times)[1]

    def acceleration(self, times) -> np.ndarray:
        return self.evaluate(times)[2]
