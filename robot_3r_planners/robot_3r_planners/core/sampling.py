"""State samplers shared by the tree planners.

* :class:`UniformSampler`: q ~ U(lower, upper) per coordinate.
* :class:`GoalBiasedSampler`: the lab manual's equation (2),

      q_rand = q_goal + N(0, σ² I), clipped to the limits,   with probability ε
      q_rand ~ U(lower, upper),                             with probability 1 − ε

  with ε = ``rrts_goal_sample_rate`` and σ = ``goal_noise_sigma``. σ = 0 gives OMPL's plain
  goal bias (the goal itself). Wrapped angles are wrapped instead of clipped. With a goal region
  of several members, q_goal is one of them, drawn uniformly (OMPL draws from a
  ``GoalSampleableRegion`` the same way).

Every sampler draws only from the ``numpy.random.Generator`` it is handed.
"""
from __future__ import annotations

import numpy as np

from .problem import Space

__all__ = ["UniformSampler", "GoalBiasedSampler"]


class UniformSampler:
    """Uniform samples of the space's bounding box."""

    def __init__(self, space: Space):
        self.space = space

    def sample(self, rng: np.random.Generator) -> np.ndarray:
        return self.space.sample(rng)

    def sample_many(self, rng: np.random.Generator, n: int) -> np.ndarray:
        return self.space.sample_many(rng, n)


class GoalBiasedSampler:
    """Manual eq. (2): the goal plus Gaussian noise with probability ε, else uniform."""

    def __init__(self, space: Space, goal, rate: float, sigma: float):
        """``goal``: one state (d,) or the members of a goal region (K, d)."""
        if not 0.0 <= rate <= 1.0:
            raise ValueError(f"goal sample rate must lie in [0, 1], got {rate}")
        if not sigma >= 0.0:
            raise ValueError(f"goal noise sigma must be >= 0, got {sigma}")
        self.space = space
        self.goals = np.atleast_2d(np.asarray(goal, float))
        self.goal = self.goals[0]
        self.rate = float(rate)
        self.sigma = float(sigma)
        self.goal_samples = 0

    def sample(self, rng: np.random.Generator) -> np.ndarray:
        if rng.random() < self.rate:
            self.goal_samples += 1
            goal = self.goal if len(self.goals) == 1 else self.goals[rng.integers(len(self.goals))]
            noisy = goal + rng.normal(0.0, self.sigma, goal.shape) if self.sigma > 0 else goal
            return self.space.enforce_bounds(noisy)
        return self.space.sample(rng)

    def sample_many(self, rng: np.random.Generator, n: int) -> np.ndarray:
        """n draws of eq. (2) at once."""
        pick_goal = rng.random(n) < self.rate
        samples = self.space.sample_many(rng, n)
        k = int(np.count_nonzero(pick_goal))
        if k:
            goals = self.goal if len(self.goals) == 1 else self.goals[rng.integers(len(self.goals), size=k)]
            noisy = goals + (rng.normal(0.0, self.sigma, (k, self.goal.size)) if self.sigma > 0 else 0.0)
            samples[pick_goal] = self.space.enforce_bounds(noisy)
            self.goal_samples += k
        return samples
