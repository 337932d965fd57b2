"""The 3R arm's motion validator: the core's seam filled with the checker's refined edges.

The core's :class:`~robot_3r_planners.core.problem.DiscreteMotionValidator` checks an edge on its
states at ``resolution`` only. Paths hugging the clearance margin then dip below it between two
checked states, and fail the project's standard "every returned path is collision-free when
re-checked at a resolution 10x finer than the planner's". :class:`RefinedMotionValidator` hands
every edge to ``ArmCollisionChecker.motions_valid``, which checks the same states
(``Space.edges_states``, max-norm steps) and refines the steps next to configurations close to the
margin (see its docstring for the scheme and the measured dip bound). It is what
``arm_problem.arm_primitives`` installs, as OMPL's ``SpaceInformation::setMotionValidator`` would.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from robot_3r_description.collision import ArmCollisionChecker

from .core.problem import MotionValidator, Primitives

__all__ = ["RefinedMotionValidator"]


@dataclass(frozen=True)
class RefinedMotionValidator(MotionValidator):
    """Edges decided by ``checker.motions_valid(starts, ends, primitives.resolution)``.

    State checks are the primitives' own (``valid_batch``, normally ``checker.valid``); every
    configuration the edge refinement handed to the checker is added to ``state_checks``.
    """

    checker: ArmCollisionChecker

    def motions_valid(self, primitives: Primitives, starts: np.ndarray, ends: np.ndarray) -> np.ndarray:
        # an edge between two states inside the (convex) planning box stays inside it
        ok = primitives.inside(starts) & primitives.inside(ends)
        if ok.any():
            before = self.checker.checks
            ok[ok] = self.checker.motions_valid(starts[ok], ends[ok], primitives.resolution)
            primitives.count_state_checks(self.checker.checks - before)
        return ok
