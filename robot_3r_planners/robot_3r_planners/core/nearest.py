"""Nearest-neighbour search for trees and roadmaps.

* :class:`LinearNeighbors` keeps the states in one numpy array that grows by doubling (amortised
  O(1) insertion) and answers nearest / radius / k-nearest queries with one vectorised distance
  evaluation over all states. For the few thousand states a Python RRT* builds this beats a tree
  structure that must be rebuilt as states arrive. States can be removed (pruning): they are
  masked out, not moved, so indices stay valid.
* :func:`kd_tree` builds a scipy ``cKDTree`` over a fixed set of states (PRM), honouring the
  space's metric weights and wrapped (periodic) coordinates.
"""
from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from .problem import Space

if TYPE_CHECKING:
    from scipy.spatial import cKDTree

__all__ = ["LinearNeighbors", "kd_tree", "kd_coordinates"]


class LinearNeighbors:
    """A growing set of states with vectorised nearest / radius / k-nearest queries."""

    def __init__(self, space: Space, capacity: int = 256):
        self.space = space
        self._states = np.empty((max(1, int(capacity)), space.dimension))
        self._alive = np.zeros(len(self._states), bool)
        self.size = 0  # slots used (alive or removed)

    def __len__(self) -> int:
        return self.size

    @property
    def states(self) -> np.ndarray:
        """View of the states added so far (removed ones included), shape (size, d)."""
        return self._states[: self.size]

    @property
    def alive(self) -> np.ndarray:
        return self._alive[: self.size]

    def add(self, q) -> int:
        if self.size == len(self._states):  # amortised doubling
            grown = np.empty((2 * len(self._states), self.space.dimension))
            grown[: self.size] = self._states[: self.size]
            self._states = grown
            alive = np.zeros(len(grown), bool)
            alive[: self.size] = self._alive[: self.size]
            self._alive = alive
        index = self.size
        self._states[index] = q
        self._alive[index] = True
        self.size += 1
        return index

    def remove(self, indices) -> None:
        self._alive[np.asarray(indices, int)] = False

    def distances(self, q) -> np.ndarray:
        """Distance from ``q`` to every slot (removed slots get +inf)."""
        d = self.space.distances(self.states, q)
        d[~self.alive] = np.inf
        return d

    def nearest(self, q) -> int:
        """Index of the nearest live state (first one on ties)."""
        return int(np.argmin(self.distances(q)))

    def within(self, q, radius: float, distances=None):
        """Indices of live states with distance ≤ radius, and those distances."""
        d = self.distances(q) if distances is None else distances
        indices = np.flatnonzero(d <= radius)
        return indices, d[indices]

    def k_nearest(self, q, k: int, distances=None):
        """Indices of the k nearest live states (sorted by distance) and their distances."""
        d = self.distances(q) if distances is None else distances
        live = int(np.count_nonzero(np.isfinite(d)))
        k = min(int(k), live)
        if k <= 0:
            return np.zeros(0, int), np.zeros(0)
        if k < len(d):
            indices = np.argpartition(d, k - 1)[:k]
        else:
            indices = np.arange(len(d))
        indices = indices[np.argsort(d[indices], kind="stable")]
        return indices, d[indices]


def kd_coordinates(space: Space, states: np.ndarray):
    """Coordinates and box sizes that make a Euclidean ``cKDTree`` use the space's metric.

    Weighted coordinates are scaled by their weight; wrapped ones are shifted into [0, period)
    and declared periodic (cKDTree ``boxsize``), so neighbours across ±π are found.
    """
    states = np.atleast_2d(np.asarray(states, float))
    coords = (states - np.where(space.wrapped, space.lower, 0.0)) * space.weights
    if not space.wrapped.any():
        return coords, None
    box = np.where(space.wrapped, space.period * space.weights, 0.0)
    wrapped_columns = np.flatnonzero(space.wrapped)
    coords[:, wrapped_columns] = np.mod(coords[:, wrapped_columns], box[wrapped_columns])
    return coords, box


def kd_tree(space: Space, states: np.ndarray) -> cKDTree:
    """A ``cKDTree`` over ``states`` in the space's metric; query it with :func:`kd_coordinates`."""
    from scipy.spatial import cKDTree  # here: scipy.spatial is 0.3 s of every planner node's start

    coords, box = kd_coordinates(space, states)
    return cKDTree(coords, boxsize=box)
