"""Bind the 3R arm to the planning core: joint-space problem + primitives over the arm's checker.

The joint space is the box of the URDF joint limits (±3.14 rad) with the Euclidean metric, so path
cost is the lab's "Path cost" (sum of joint-space distances, rad). Validity is
``ArmCollisionChecker.valid`` (batched: many configurations per call). An edge is checked by the
motion validator ``arm_edges.RefinedMotionValidator``: on the core's discretisation
(``Space.edges_states``: equal steps of at most ``resolution`` rad in every joint, the lab's
``rrts_path_resolution``; ``step_norm="max"``), with the steps next to configurations close to the
clearance margin refined (``ArmCollisionChecker.motions_valid``), so that a returned path also
passes a re-check at a 10x finer resolution. Because every call of the checker has a fixed
overhead, the core hands it whole edges, or several edges, at once.

Example::

    setup = make_arm_setup("sparse", start=[0, 0, 0], goal="arm_ready")
    result = InformedRRTStar(setup.problem, setup.primitives, rng=42).solve(time_limit(0.2))
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Optional, Union

import numpy as np

from robot_3r_description.collision import ArmCollisionChecker
from robot_3r_description.model import RobotModel, load_robot

from .arm_edges import RefinedMotionValidator
from .core.problem import PlanningProblem, Primitives, Space, euclidean_space, make_primitives

__all__ = ["ArmSetup", "arm_space", "arm_primitives", "arm_problem", "make_arm_setup", "resolve_configuration"]


def arm_space(robot: Optional[RobotModel] = None) -> Space:
    """Joint space of robot_3r: the box of its joint limits, Euclidean metric (rad)."""
    robot = robot if robot is not None else load_robot()
    return euclidean_space(robot.lower, robot.upper)


def arm_primitives(checker: Optional[ArmCollisionChecker], resolution: float = 0.1,
                   robot: Optional[RobotModel] = None, space: Optional[Space] = None) -> Primitives:
    """Primitives over ``checker`` (``None``: no collision checks, joint limits only).

    With a checker, the motion validator is ``arm_edges.RefinedMotionValidator``: the steps next to
    configurations close to the margin are refined, so that returned paths also pass a re-check at
    a 10x finer resolution; without one, the core's discrete validator. ``space`` replaces the
    joint-limit box (e.g. the benchmark's narrower "bounds"; it must lie inside the limits).
    """
    robot = robot if robot is not None else (checker.robot if checker is not None else load_robot())
    space = space if space is not None else arm_space(robot)
    if checker is None:
        def valid_batch(states):
            return np.asarray(robot.within_limits(states), bool).reshape(-1)
    else:
        valid_batch = checker.valid
    # "max": steps of at most `resolution` rad in every joint, as collision.edge_configurations
    return make_primitives(space, valid_batch=valid_batch, resolution=resolution, step_norm="max",
                           motion_validator=None if checker is None else RefinedMotionValidator(checker))


def resolve_configuration(value: Union[str, np.ndarray, list, tuple], robot: RobotModel) -> np.ndarray:
    """A configuration given as 3 numbers or as a named SRDF state ("arm_ready", "arm_up")."""
    if isinstance(value, str):
        if value not in robot.named_states:
            known = ", ".join(sorted(robot.named_states))
            raise ValueError(f"unknown named state {value!r} (known: {known})")
        return np.array(robot.named_states[value], float)
    q = np.asarray(value, float).reshape(-1)
    if q.shape != (len(robot.joint_names),) or not np.all(np.isfinite(q)):
        raise ValueError(f"a configuration needs {len(robot.joint_names)} finite values, got {list(np.ravel(value))}")
    return q


def arm_problem(start, goal, robot: Optional[RobotModel] = None) -> PlanningProblem:
    robot = robot if robot is not None else load_robot()
    return PlanningProblem(start=resolve_configuration(start, robot), goal=resolve_configuration(goal, robot),
                           lower=robot.lower, upper=robot.upper)


@dataclass
class ArmSetup:
    problem: PlanningProblem
    primitives: Primitives
    checker: Optional[ArmCollisionChecker]


def make_arm_setup(scene="sparse", start=(0.0, 0.0, 0.0), goal="arm_ready", clearance: float = 0.1,
                   resolution: float = 0.1, self_collision: bool = True, robot: Optional[RobotModel] = None,
                   check_collision: bool = True) -> ArmSetup:
    """Problem, primitives and checker for one arm query (scene: a Scene, "sparse", "dense" or a path)."""
    robot = robot if robot is not None else load_robot()
    checker = (ArmCollisionChecker(scene, robot=robot, clearance=clearance, self_collision=self_collision)
               if check_collision else None)
    return ArmSetup(problem=arm_problem(start, goal, robot), primitives=arm_primitives(checker, resolution, robot),
                    checker=checker)
