"""Direct sampling of the informed set of Informed RRT* (Gammell, Srinivasa, Barfoot 2014).

Paper: J. D. Gammell, S. S. Srinivasa, T. D. Barfoot, "Informed RRT*: Optimal sampling-based path
planning focused via direct sampling of an admissible ellipsoidal heuristic", IROS 2014,
arXiv:1404.2334 (the lab manual's Exercise 1, equations (3)–(5)).

For path length, the states that can lie on a path cheaper than the best one found so far,
c_best, form the prolate hyperspheroid (PHS)

    X_f = { x : ‖x − x_start‖ + ‖x_goal − x‖ ≤ c_best },

with foci x_start and x_goal. It is sampled directly (no rejection from the whole space):

    c_min    = ‖x_goal − x_start‖                        (theoretical minimum cost)
    x_centre = (x_start + x_goal) / 2
    a_1      = (x_goal − x_start) / c_min
    U Σ Vᵀ   = SVD(a_1 · 1_1ᵀ)                            (1_1 = first column of the identity)
    R_align  = U · diag(1, …, 1, det U · det V) · Vᵀ     (rotation taking e_1 to a_1)
    b        = √(c_best² − c_min²) / 2
    L_scale  = diag(c_best / 2, b, …, b)
    x_ball   ~ uniform in the unit d-ball
    x_f      = R_align · L_scale · x_ball + x_centre

The same recipe is OMPL's ``ProlateHyperspheroid`` / ``PathLengthDirectInfSampler``; like OMPL,
:class:`InformedSampler` passes through to uniform sampling until a solution exists, samples the
box and keeps points inside the PHS when the PHS is larger than the box, and gives up after a
bounded number of attempts (returning ``None``) instead of looping.
"""
from __future__ import annotations

import math
from typing import Optional

import numpy as np

from .problem import Space, unit_ball_volume

__all__ = [
    "rotation_to_world_frame",
    "ellipsoid_transform",
    "sample_unit_ball",
    "ellipsoid_centre",
    "phs_measure",
    "in_informed_set",
    "InformedSampler",
]


def rotation_to_world_frame(start, goal) -> np.ndarray:
    """R_align: the rotation whose first column is the unit start→goal direction a_1.

    C = U · diag(1, …, 1, det(U)·det(V)) · Vᵀ with U Σ Vᵀ = SVD(a_1 · 1_1ᵀ)  (Gammell et al. 2014,
    eq. (5); the lab manual's eq. (4)). The determinant correction makes C a proper rotation.
    Returns the identity when start and goal coincide (OMPL uses a 1e-9 threshold too).
    """
    start = np.asarray(start, float)
    goal = np.asarray(goal, float)
    d = start.size
    c_min = float(np.linalg.norm(goal - start))
    if c_min < 1e-9:
        return np.eye(d)
    a1 = (goal - start) / c_min
    m = np.outer(a1, np.eye(d)[0])
    u, _, vt = np.linalg.svd(m)
    correction = np.ones(d)
    correction[-1] = np.linalg.det(u) * np.linalg.det(vt)
    return u @ np.diag(correction) @ vt


def ellipsoid_transform(c_best: float, c_min: float, dimension: int) -> np.ndarray:
    """L_scale = diag(c_best/2, b, …, b) with b = √(c_best² − c_min²)/2 (manual eq. (3)).

    c_best < c_min cannot happen for a real path; rounding errors are clamped to b = 0.
    """
    if not (c_best >= 0 and math.isfinite(c_best)):
        raise ValueError(f"c_best must be a finite cost, got {c_best}")
    b = 0.5 * math.sqrt(max(c_best * c_best - c_min * c_min, 0.0))
    return np.diag([0.5 * c_best] + [b] * (dimension - 1))


def sample_unit_ball(rng: np.random.Generator, dimension: int, n: Optional[int] = None) -> np.ndarray:
    """Uniform point(s) in the unit d-ball: a random direction (normalised Gaussian) scaled by U^(1/d)."""
    shape = (dimension,) if n is None else (int(n), dimension)
    x = rng.standard_normal(shape)
    norm = np.linalg.norm(x, axis=-1, keepdims=True)
    norm[norm == 0.0] = 1.0
    u = rng.random(shape[:-1] + (1,))
    return x / norm * u ** (1.0 / dimension)


def ellipsoid_centre(start, goal) -> np.ndarray:
    """x_centre = (x_start + x_goal) / 2."""
    return 0.5 * (np.asarray(start, float) + np.asarray(goal, float))


def phs_measure(c_best: float, c_min: float, dimension: int) -> float:
    """Volume of the PHS: ζ_d · (c_best/2) · b^(d−1) (OMPL: c_best·(c_best²−c_min²)^((d−1)/2)·ζ_d/2^d)."""
    b = 0.5 * math.sqrt(max(c_best * c_best - c_min * c_min, 0.0))
    return unit_ball_volume(dimension) * 0.5 * c_best * b ** (dimension - 1)


def in_informed_set(states, start, goal, c_best: float) -> np.ndarray:
    """Boolean mask: ‖x − x_start‖ + ‖x_goal − x‖ ≤ c_best (with a tiny tolerance)."""
    states = np.atleast_2d(states)
    f = np.linalg.norm(states - start, axis=1) + np.linalg.norm(states - goal, axis=1)
    return f <= c_best * (1.0 + 1e-12) + 1e-12


class InformedSampler:
    """Uniform sampling of the space until ``c_best`` is finite, then direct PHS sampling.

    Attributes carry the manual's names in snake_case: ``c_min``, ``c_best``, ``b``, ``centre``,
    ``r_align`` (R_align) and ``l_scale`` (L_scale); ``informed_samples`` and ``rejected`` count
    the ellipsoid samples drawn and those that fell outside the bounds.
    """

    def __init__(self, space: Space, start, goal, max_attempts: int = 100):
        if not space.is_euclidean:
            raise ValueError("informed sampling needs a Euclidean space (no wrapped angles or weights)")
        self.space = space
        self.start = np.asarray(start, float)
        self.goal = np.asarray(goal, float)
        self.dimension = space.dimension
        self.max_attempts = int(max_attempts)
        self.c_min = float(np.linalg.norm(self.goal - self.start))
        self.centre = ellipsoid_centre(self.start, self.goal)
        self.r_align = rotation_to_world_frame(self.start, self.goal)  # R_align, built once
        self.c_best = math.inf
        self.b = math.inf
        self.l_scale = None  # L_scale, rebuilt whenever c_best improves
        self._transform = None
        self.informed_samples = 0
        self.rejected = 0

    @property
    def active(self) -> bool:
        return math.isfinite(self.c_best)

    def update(self, c_best: float) -> None:
        """Rebuild R_align · L_scale for a new best cost."""
        if c_best >= self.c_best:
            return
        self.c_best = float(c_best)
        self.b = 0.5 * math.sqrt(max(self.c_best ** 2 - self.c_min ** 2, 0.0))
        self.l_scale = ellipsoid_transform(self.c_best, self.c_min, self.dimension)
        self._transform = self.r_align @ self.l_scale

    def measure(self) -> float:
        """Measure of the set actually sampled: min(μ(X), λ(PHS))."""
        if not self.active:
            return self.space.measure
        return min(self.space.measure, phs_measure(self.c_best, self.c_min, self.dimension))

    def sample_ellipsoid(self, rng: np.random.Generator, n: Optional[int] = None) -> np.ndarray:
        """x_f = R_align · L_scale · x_ball + x_centre (no bounds check)."""
        ball = sample_unit_ball(rng, self.dimension, n)
        return ball @ self._transform.T + self.centre

    def sample_many(self, rng: np.random.Generator, n: int) -> np.ndarray:
        """Up to n samples of X_f ∩ bounds in one go (those that miss are dropped, not retried)."""
        if not self.active:
            return self.space.sample_many(rng, n)
        self.informed_samples += n
        if self.space.measure < phs_measure(self.c_best, self.c_min, self.dimension):
            q = self.space.sample_many(rng, n)
            keep = in_informed_set(q, self.start, self.goal, self.c_best)
        else:
            q = self.sample_ellipsoid(rng, n)
            keep = np.all((q >= self.space.lower) & (q <= self.space.upper), axis=1)
        self.rejected += int(n - np.count_nonzero(keep))
        return q[keep]

    def sample(self, rng: np.random.Generator) -> Optional[np.ndarray]:
        """One sample of X_f ∩ bounds, uniform; ``None`` after ``max_attempts`` failed tries."""
        if not self.active:
            return self.space.sample(rng)
        self.informed_samples += 1
        box_is_smaller = self.space.measure < phs_measure(self.c_best, self.c_min, self.dimension)
        for _ in range(self.max_attempts):
            if box_is_smaller:  # sample the box, keep the points inside the PHS
                q = self.space.sample(rng)
                if in_informed_set(q, self.start, self.goal, self.c_best)[0]:
                    return q
            else:  # sample the PHS, keep the points inside the box
                q = self.sample_ellipsoid(rng)
                if self.space.contains(q):
                    return q
            self.rejected += 1
        return None
