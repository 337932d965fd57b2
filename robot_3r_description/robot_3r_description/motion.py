"""Straight local paths cut into states: the project's one edge discretiser.

Every part that looks *between* two configurations takes its states from :func:`edges_states`: the
planning core's ``Space.edges_states`` (and so its motion validators and the re-checks of returned
paths), the arm checker's edge refinement (``collision.ArmCollisionChecker.motions_valid``), the
drawing of a path (:func:`densify_path`: the renderer, the planner's end-effector curve) and the
CS460 world. It lives in the bottom layer because the world checker needs it as much as the
planners do. Plain numpy: coordinate differences, wrapping and metric weights are handed in, so a
space with angles that wrap (the core's ``Space``) passes its own.
"""
from __future__ import annotations

from typing import Callable, Optional

import numpy as np

__all__ = ["STEP_NORMS", "edge_steps", "edges_states", "densify_path"]

#: How an edge's length is measured for its step count: "metric" = the space's (weighted) Euclidean
#: distance (OMPL's ``validSegmentCount``), "max" = the largest single-coordinate change (the lab's
#: "radians per cell side length", the 3R arm's ``rrts_path_resolution``).
STEP_NORMS = ("metric", "max")


def edge_steps(delta: np.ndarray, resolution: float, step_norm: str = "metric",
               weights: Optional[np.ndarray] = None) -> np.ndarray:
    """Number of equal steps n per edge so that each step is ≤ ``resolution``: n = max(1, ⌈L / r⌉).

    ``delta`` (E, d) (or (d,)) is each edge's coordinate difference end − start; L is measured as
    ``step_norm`` says (:data:`STEP_NORMS`), with ``weights`` (d,) on the metric one.
    """
    delta = np.asarray(delta, float)
    if step_norm == "max":
        span = np.max(np.abs(delta), axis=-1)
    elif step_norm == "metric":
        weighted = delta if weights is None else delta * np.asarray(weights, float)
        span = np.sqrt(np.sum(weighted ** 2, axis=-1))
    else:
        raise ValueError(f"step_norm must be one of {list(STEP_NORMS)}, got {step_norm!r}")
    # the relative slack keeps 0.3 / 0.1 = 3.0000000000000004 from adding a needless step
    return np.maximum(1, np.ceil(span / resolution * (1.0 - 1e-12))).astype(int)


def edges_states(starts, ends, resolution: float, step_norm: str = "metric", *,
                 difference: Optional[Callable] = None, wrap: Optional[Callable] = None,
                 weights: Optional[np.ndarray] = None):
    """Discretise many straight local paths at once: (states (Σn, d), n per edge (E,)), edge after edge.

    ``starts`` and ``ends`` are (E, d), or one of them (d,) against the other's E rows.
    ``difference(a, b)`` gives b − a (default plain subtraction; a space with angles passes the
    short way round), ``wrap(q)`` maps states back into the space (default: none), ``weights``
    the metric weights of :func:`edge_steps`.

    Edge i gets n_i equal steps (:func:`edge_steps`), so its states are at t = 1/n_i, 2/n_i, …, 1
    of the way (``starts[i]`` excluded: a motion validator assumes it valid, as OMPL's does).

    Why the resolution matters: only these states are checked, so an obstacle thinner than one
    step can sit between two of them and the edge is accepted through it. A finer resolution
    misses less and costs proportionally more checks (LaValle, *Planning Algorithms*, 2006,
    sec. 5.3.4); an edge test that proves the continuous motion free needs more than states: a
    bound on what happens between them (the arm's refinement near the clearance margin, the CS460
    world's grown footprint).
    """
    starts, ends = np.broadcast_arrays(np.atleast_2d(np.asarray(starts, float)),
                                       np.atleast_2d(np.asarray(ends, float)))  # one start, many ends
    delta = ends - starts if difference is None else np.asarray(difference(starts, ends), float)
    steps = edge_steps(delta, resolution, step_norm, weights)
    edge = np.repeat(np.arange(len(steps)), steps)
    first = np.cumsum(steps) - steps
    t = (np.arange(edge.size) - first[edge] + 1) / steps[edge]
    states = starts[edge] + t[:, None] * delta[edge]
    return (states if wrap is None else wrap(states)), steps


def densify_path(path, step: float, step_norm: str = "metric") -> np.ndarray:
    """The path with configurations every ≤ ``step`` along each straight edge (joint space, no wrapping).

    The first waypoint, then :func:`edges_states` of every edge (an edge of length L gets
    ⌈L / step⌉ sub-segments, ending on its waypoint). Used to draw the end-effector curve the arm
    really traces between waypoints, and to re-check a path at a finer resolution.
    """
    path = np.asarray(path, dtype=float)
    if path.shape[0] < 2:
        return path.copy()
    states, _ = edges_states(path[:-1], path[1:], step, step_norm)
    return np.vstack([path[:1], states])
