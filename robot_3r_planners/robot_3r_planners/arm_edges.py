"""Edge checks of the 3R arm's planners: the core's primitives with the checker's refined edges.

The core's :class:`~robot_3r_planners.core.problem.Primitives` checks an edge on its states at
``resolution`` only. Paths hugging the clearance margin then dip below it between two checked
states, and fail the project's standard "every returned path is collision-free when re-checked at
a resolution 10x finer than the planner's". :class:`RefinedEdgePrimitives` hands every edge to
``ArmCollisionChecker.motions_valid``, which refines the steps next to configurations close to the
margin (see its docstring for the scheme and the measured dip bound).
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Optional

import numpy as np

from .collision import ArmCollisionChecker
from .core.problem import Primitives

__all__ = ["RefinedEdgePrimitives"]


@dataclass
class RefinedEdgePrimitives(Primitives):
    """Primitives whose edge checks are ``checker.motions_valid(starts, ends, resolution)``.

    State checks are unchanged (``valid_batch``, normally ``checker.valid``). ``state_checks``
    counts every configuration the edge refinement handed to the checker.
    """

    checker: Optional[ArmCollisionChecker] = field(default=None)

    def _inside(self, states: np.ndarray) -> np.ndarray:
        return np.all((states >= self.space.lower) & (states <= self.space.upper), axis=1)

    def motions_valid(self, starts: np.ndarray, ends: np.ndarray) -> np.ndarray:
        """Several edges: result[i] tells whether starts[i] → ends[i] is free (ends included)."""
        starts = np.atleast_2d(np.asarray(starts, float))
        ends = np.atleast_2d(np.asarray(ends, float))
        if len(starts) == 0 or len(ends) == 0:
            return np.zeros(0, bool)
        starts, ends = np.broadcast_arrays(starts, ends)
        self.motion_checks += len(starts)
        # an edge between two states inside the (convex) box stays inside it
        ok = self._inside(starts) & self._inside(ends)
        if ok.any():
            before = self.checker.checks
            ok[ok] = self.checker.motions_valid(starts[ok], ends[ok], self.resolution)
            self.state_checks += self.checker.checks - before
        return ok

    def is_motion_valid(self, a, b) -> bool:
        """Straight local path a → b, refined near the margin (one or a few batched calls)."""
        return bool(self.motions_valid(np.asarray(a, float), np.asarray(b, float))[0])
