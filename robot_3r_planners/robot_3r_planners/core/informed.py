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

Goal regions (several goal states g_1 … g_K, each with a ball of radius τ around it). The
admissible cost-to-go of x is the distance to the *nearest* member, h(x) = min_k ‖g_k − x‖ − τ
(OMPL's ``GoalStates::distanceGoal``), so the informed set is

    X_f = { x : ‖x − x_start‖ + min_k ‖g_k − x‖ ≤ c_best + τ } = ∪_k PHS(x_start, g_k, c_best + τ),

one PHS per member (those with ‖g_k − x_start‖ < c_best + τ; a path ending anywhere in a ball of
radius τ passes inside the PHS about the ball's centre with transverse diameter c_best + τ, by the
triangle inequality). c_min = min_k ‖g_k − x_start‖, R_align, b and L_scale are those of the
member nearest to the start. The union is sampled uniformly as OMPL's
``PathLengthDirectInfSampler`` does for several goals: pick a PHS with probability proportional
to its measure, sample it directly, and keep the sample with probability 1 / (number of the PHSs
that contain it), which undoes the over-weighting of their overlaps. With one member and τ = 0 this
is exactly the single-PHS recipe above.
"""
from __future__ import annotations

import math
from typing import List, Optional, Tuple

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
    """Boolean mask: ‖x − x_start‖ + ‖x_goal − x‖ ≤ c_best (with a tiny tolerance).

    ``goal`` may hold several goal states (K, d): the nearest one counts, min_k ‖g_k − x‖.
    """
    states = np.atleast_2d(states)
    goals = np.atleast_2d(goal)
    to_goal = np.min(np.stack([np.linalg.norm(states - g, axis=1) for g in goals]), axis=0)
    f = np.linalg.norm(states - start, axis=1) + to_goal
    return f <= c_best * (1.0 + 1e-12) + 1e-12


class InformedSampler:
    """Uniform sampling of the space until ``c_best`` is finite, then direct PHS sampling.

    Attributes carry the manual's names in snake_case: ``c_min``, ``c_best``, ``b``, ``centre``,
    ``r_align`` (R_align) and ``l_scale`` (L_scale); ``informed_samples`` and ``rejected`` count
    the ellipsoid samples drawn and those that fell outside the bounds.

    ``goal`` is one state (d,) or the members of a goal region (K, d), ``goal_tolerance`` τ the
    radius of the ball around each; then X_f is the union of one PHS per member (module
    docstring) and the manual's attributes describe the PHS of the member nearest to the start.
    """

    def __init__(self, space: Space, start, goal, max_attempts: int = 100, goal_tolerance: float = 0.0):
        if not space.is_euclidean:
            raise ValueError("informed sampling needs a Euclidean space (no wrapped angles or weights)")
        self.space = space
        self.start = np.asarray(start, float)
        self.goals = np.atleast_2d(np.asarray(goal, float))
        self.goal_tolerance = float(goal_tolerance)
        self.dimension = space.dimension
        self.max_attempts = int(max_attempts)
        # one PHS per member: foci start and g_k, minimum transverse diameter c_min_k = ‖g_k − start‖
        self.member_c_min = np.linalg.norm(self.goals - self.start, axis=1)
        self.nearest_member = int(np.argmin(self.member_c_min))
        self.goal = self.goals[self.nearest_member]
        self.c_min = float(self.member_c_min[self.nearest_member])
        self.centre = ellipsoid_centre(self.start, self.goal)
        self.r_align = rotation_to_world_frame(self.start, self.goal)  # R_align, built once
        self._member_frames = [(ellipsoid_centre(self.start, g), rotation_to_world_frame(self.start, g))
                               for g in self.goals] if len(self.goals) > 1 else None
        self.c_best = math.inf
        self.b = math.inf
        self.l_scale: Optional[np.ndarray] = None  # L_scale, rebuilt whenever c_best improves
        self._transform: Optional[np.ndarray] = None  # R_align · L_scale
        #: (centre, transform, measure) of every non-empty member PHS
        self._phs: List[Tuple[np.ndarray, np.ndarray, float]] = []
        self.informed_samples = 0
        self.rejected = 0

    @property
    def active(self) -> bool:
        return math.isfinite(self.c_best)

    @property
    def transverse_diameter(self) -> float:
        """c_best + τ: the PHS size that holds every path into a goal ball of radius τ."""
        return self.c_best + self.goal_tolerance

    def update(self, c_best: float) -> None:
        """Rebuild R_align · L_scale (of every member's PHS) for a new best cost."""
        if c_best >= self.c_best:
            return
        self.c_best = float(c_best)
        diameter = self.transverse_diameter
        self.b = 0.5 * math.sqrt(max(diameter ** 2 - self.c_min ** 2, 0.0))
        self.l_scale = ellipsoid_transform(diameter, self.c_min, self.dimension)
        self._transform = self.r_align @ self.l_scale
        if self._member_frames is None:
            self._phs = [(self.centre, self._transform, phs_measure(diameter, self.c_min, self.dimension))]
            return
        self._phs = []
        for (centre, r_align), c_min in zip(self._member_frames, self.member_c_min):
            if c_min < diameter:  # a member farther than c_best + τ cannot be reached more cheaply
                transform = r_align @ ellipsoid_transform(diameter, float(c_min), self.dimension)
                self._phs.append((centre, transform, phs_measure(diameter, float(c_min), self.dimension)))

    def contains(self, states) -> np.ndarray:
        """Boolean mask of the states inside X_f (all True before a solution exists)."""
        states = np.atleast_2d(states)
        if not self.active:
            return np.ones(len(states), bool)
        return in_informed_set(states, self.start, self.goals, self.transverse_diameter)

    def _phs_measure(self) -> float:
        """λ of the union of the member PHSs, bounded above by the sum of their measures."""
        return float(sum(m for _, _, m in self._phs))

    def measure(self) -> float:
        """Measure of the set actually sampled: min(μ(X), λ(PHS))."""
        if not self.active:
            return self.space.measure
        return min(self.space.measure, self._phs_measure())

    def sample_ellipsoid(self, rng: np.random.Generator, n: Optional[int] = None) -> np.ndarray:
        """x_f = R_align · L_scale · x_ball + x_centre (no bounds check; the nearest member's PHS)."""
        if self._transform is None:
            raise RuntimeError("no informed set yet: call update(c_best) with a finite cost first")
        ball = sample_unit_ball(rng, self.dimension, n)
        return ball @ self._transform.T + self.centre

    def _sample_union(self, rng: np.random.Generator, n: int) -> np.ndarray:
        """n draws of the union of the member PHSs; the over-weighted overlap draws are dropped."""
        if len(self._phs) == 1:
            return self.sample_ellipsoid(rng, n)
        weights = np.array([m for _, _, m in self._phs])
        which = rng.choice(len(self._phs), size=n, p=weights / weights.sum())
        ball = sample_unit_ball(rng, self.dimension, n)
        q = np.empty((n, self.dimension))
        for k, (centre, transform, _) in enumerate(self._phs):
            rows = which == k
            q[rows] = ball[rows] @ transform.T + centre
        diameter = self.transverse_diameter * (1.0 + 1e-12) + 1e-12
        to_start = np.linalg.norm(q - self.start, axis=1)
        inside = sum((to_start + np.linalg.norm(q - 2.0 * centre + self.start, axis=1) <= diameter).astype(int)
                     for centre, _, _ in self._phs)  # g_k = 2·centre_k − start
        keep = rng.random(n) * np.maximum(inside, 1) < 1.0
        return q[keep]

    def sample_many(self, rng: np.random.Generator, n: int) -> np.ndarray:
        """Up to n samples of X_f ∩ bounds in one go (those that miss are dropped, not retried)."""
        if not self.active:
            return self.space.sample_many(rng, n)
        self.informed_samples += n
        if not self._phs:
            self.rejected += n
            return np.empty((0, self.dimension))
        if self.space.measure < self._phs_measure():
            q = self.space.sample_many(rng, n)
            keep = self.contains(q)
        else:
            q = self._sample_union(rng, n)
            keep = np.all((q >= self.space.lower) & (q <= self.space.upper), axis=1)
        self.rejected += int(n - np.count_nonzero(keep))
        return q[keep]

    def sample(self, rng: np.random.Generator) -> Optional[np.ndarray]:
        """One sample of X_f ∩ bounds, uniform; ``None`` after ``max_attempts`` failed tries."""
        if not self.active:
            return self.space.sample(rng)
        self.informed_samples += 1
        if not self._phs:
            self.rejected += 1
            return None
        box_is_smaller = self.space.measure < self._phs_measure()
        for _ in range(self.max_attempts):
            if box_is_smaller:  # sample the box, keep the points inside the PHS
                q = self.space.sample(rng)
                if self.contains(q)[0]:
                    return q
            else:  # sample the PHS, keep the points inside the box
                drawn = (self.sample_ellipsoid(rng)[None, :] if len(self._phs) == 1
                         else self._sample_union(rng, 1))
                if len(drawn) and self.space.contains(drawn[0]):
                    return drawn[0]
            self.rejected += 1
        return None
