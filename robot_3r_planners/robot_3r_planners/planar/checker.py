"""Collision checking in the CS460 world: batched SAT for states, conservative edges, the motion validator.

:class:`CollisionChecker` answers for one robot among one map's obstacles; :class:`SATMotionValidator`
plugs it into the core's motion-validator seam (OMPL ``setMotionValidator``); :func:`make_primitives`
binds both to the core's planner interface. The path metrics used by the scripts and the bench
re-check (:func:`path_length`, :func:`path_is_valid`, :func:`densify`) close the module.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..core import Primitives
from ..core.problem import MotionValidator
from .robots import Arm, Car, Robot
from .sat import ObstacleSet, separated
from .world import WORLD_SIZE


class CollisionChecker:
    """Validity of configurations and motions of one robot among one map's obstacles (batched SAT).

    ``valid(Q)`` checks many configurations in one vectorised SAT call (N configurations x K robot
    rectangles x M obstacles); ``motions_valid`` discretises many edges at a resolution (the core's
    ``Space.edges_states``, the robot's metric) and checks all their configurations in one such call.
    ``checks`` counts the configurations checked.

    Motions are checked conservatively: between two checked states of an edge (at most ``resolution``
    apart) no point of the robot strays further than L * resolution / 2 from where it is at the nearer
    of the two (L = ``robot.point_speed_bound``), so checking the states with the robot's rectangles
    grown by that margin proves the whole continuous motion free, at any finer resolution too
    (:func:`edge_margin`).  States themselves (start, goal, samples) are checked exactly.
    """

    #: Largest margin the arm's obstacle prefilter allows for (metres).
    MAX_MARGIN = 0.5

    def __init__(self, robot: Robot, obstacles):
        self.robot = robot
        self.obstacles = obstacles if isinstance(obstacles, ObstacleSet) else ObstacleSet(obstacles)
        self.checks = 0
        # The arm never leaves the disc of radius `reach` around its base: obstacles beyond that disc
        # (plus the link half width) cannot collide, so they are left out of every check.
        if isinstance(robot, Arm) and len(self.obstacles):
            gap = np.linalg.norm(self.obstacles.centres - robot.base, axis=1) - self.obstacles.radii
            self._near = self.obstacles.subset(gap <= robot.reach + robot.halves[0, 1] + self.MAX_MARGIN)
        else:
            self._near = self.obstacles
        halves = robot.halves
        self._h1, self._h2 = halves[:, 0:1], halves[:, 1:2]  # (K, 1): broadcast against (N, K, M)
        self._robot_radii = np.hypot(halves[:, 0], halves[:, 1])

    def collisions(self, Q) -> np.ndarray:
        """(N, M) bool: which obstacles each configuration's footprint overlaps (all obstacles)."""
        return self._collisions(np.atleast_2d(np.asarray(Q, dtype=float)), self.obstacles)

    def _collisions(self, Q, obstacles: ObstacleSet, margin: float = 0.0) -> np.ndarray:
        """(N, M) overlaps of the robot's K rectangles at Q, each side grown by ``margin``, with the
        obstacles (batched SAT)."""
        cx, cy, c, s = self.robot.footprint_cs(Q)
        # Robot rectangles (N, K, 1) against obstacles (M,) -> (N, K, M).
        dx = obstacles.x - cx[..., None]
        dy = obstacles.y - cy[..., None]
        # Broad phase: bounding circles that do not meet cannot overlap; skip the SAT when no pair is close.
        reach = (self._robot_radii + margin * math.sqrt(2.0))[:, None] + obstacles.radii
        close = dx * dx + dy * dy <= reach * reach
        if not close.any():
            return np.zeros((len(Q), len(obstacles)), dtype=bool)
        sep = separated(dx, dy, c[..., None], s[..., None], self._h1 + margin, self._h2 + margin,
                        obstacles.cos, obstacles.sin, obstacles.h1, obstacles.h2)
        return (close & ~sep).any(axis=1)

    def collision_free(self, Q, margin: float = 0.0) -> np.ndarray:
        """(N,) bool: no obstacle overlaps (the robot grown by ``margin``); bounds are not checked
        (the core's Primitives check them)."""
        Q = np.atleast_2d(np.asarray(Q, dtype=float))
        self.checks += len(Q)
        if not len(self._near):
            return np.ones(len(Q), dtype=bool)
        if margin > self.MAX_MARGIN:
            raise ValueError(f"margin {margin} exceeds {self.MAX_MARGIN}: use a finer resolution")
        return ~self._collisions(Q, self._near, margin).any(axis=1)

    def valid(self, Q) -> np.ndarray:
        """(N,) bool: in bounds and collision-free."""
        Q = np.atleast_2d(np.asarray(Q, dtype=float))
        self.checks += len(Q)
        ok = self.robot.in_bounds(Q)
        if len(self._near) and ok.any():
            ok[ok] = ~self._collisions(Q[ok], self._near).any(axis=1)
        return ok

    def is_valid(self, q) -> bool:
        return bool(self.valid(q)[0])

    def why_invalid(self, q) -> str:
        """Human explanation of why ``q`` is invalid ('' when it is valid)."""
        q = np.asarray(q, dtype=float)
        if not self.robot.in_bounds(q)[0]:
            if isinstance(self.robot, Car) and abs(q[3]) > self.robot.max_steering:
                return f"steering {q[3]:g} exceeds the maximum steering angle {self.robot.max_steering:g} rad"
            return f"position ({q[0]:g}, {q[1]:g}) is outside the {WORLD_SIZE:g} m x {WORLD_SIZE:g} m world"
        hits = np.flatnonzero(self.collisions(q)[0])
        if len(hits):
            listed = ", ".join(f"#{i + 1} at ({self.obstacles.obstacles[i].x:.2f}, {self.obstacles.obstacles[i].y:.2f})" for i in hits)
            return f"it collides with obstacle {listed} of the map"
        return ""

    def edge(self, q_from, q_to, resolution: float) -> np.ndarray:
        """Configurations along the shortest motion, at most ``resolution`` apart, both ends included."""
        configs, _ = self.robot.space.edges_states(q_from, q_to, resolution)
        return np.vstack([np.asarray(q_from, dtype=float), configs])

    def is_motion_valid(self, q_from, q_to, resolution: float) -> bool:
        return bool(self.motions_valid(np.asarray(q_from, dtype=float)[None], np.asarray(q_to, dtype=float)[None], resolution)[0])

    def motions_valid(self, starts, ends, resolution: float, conservative: bool = True) -> np.ndarray:
        """(N,) bool: validity of the motions starts[i] -> ends[i] (the starts are not re-checked).

        ``conservative`` grows the robot by :func:`edge_margin` (a proof for the continuous motion);
        without it the discrete states are checked exactly (what a finer re-check does)."""
        starts = np.atleast_2d(np.asarray(starts, dtype=float))
        ends = np.atleast_2d(np.asarray(ends, dtype=float))
        if len(starts) == 0 or len(ends) == 0:
            return np.zeros(0, dtype=bool)
        configs, counts = self.robot.space.edges_states(starts, ends, resolution)
        margin = edge_margin(self.robot, resolution) if conservative else 0.0
        ok = self.robot.in_bounds(configs) & self.collision_free(configs, margin)
        # An edge is free when none of its configurations collides.
        return np.logical_and.reduceat(ok, np.cumsum(counts) - counts)


def edge_margin(robot: Robot, resolution: float) -> float:
    """Growth of the robot's rectangles that makes a discrete edge check conservative: a state between
    two checked states at most ``resolution`` apart is within resolution / 2 of one of them, so no
    robot point is further than L * resolution / 2 from that state's footprint (L the robot's
    ``point_speed_bound``); growing each rectangle side by that much covers it."""
    return 0.5 * robot.point_speed_bound * resolution


@dataclass(frozen=True)
class SATMotionValidator(MotionValidator):
    """The CS460 world's motion validator (the core's seam, OMPL ``setMotionValidator``): conservative edges.

    An edge's states are the core's (``Space.edges_states`` at ``primitives.resolution``), checked
    with the robot grown by :func:`edge_margin` (``CollisionChecker.motions_valid``), so an accepted
    edge is free along its whole length, not only at its states. Every edge of a call goes to the
    checker in one batched SAT call.
    """

    checker: CollisionChecker

    def motions_valid(self, primitives: Primitives, starts, ends) -> np.ndarray:
        before = self.checker.checks
        ok = self.checker.motions_valid(starts, ends, primitives.resolution)
        primitives.count_state_checks(self.checker.checks - before)
        return ok

    def motion_states_valid(self, primitives: Primitives, states) -> np.ndarray:
        """States along a motion (the car's simulated trajectory): bounds, and the conservative (grown)
        collision test."""
        primitives.count_state_checks(len(states))
        inside = primitives.inside(states)
        ok = np.zeros(len(states), dtype=bool)
        if inside.any():
            ok[inside] = self.checker.collision_free(states[inside], edge_margin(self.checker.robot, primitives.resolution))
        return ok


def make_primitives(checker: CollisionChecker, resolution: float) -> Primitives:
    """Bind a map's collision checker to the core's planner interface (states exact, edges conservative)."""
    return Primitives(space=checker.robot.space, valid_batch=checker.collision_free, resolution=float(resolution),
                      motion_validator=SATMotionValidator(checker))


def path_length(robot: Robot, path) -> float:
    """Sum of the robot-metric distances between consecutive configurations of a path."""
    path = np.asarray(path, dtype=float)
    if len(path) < 2:
        return 0.0
    return float(np.sum(robot.distance(path[:-1], path[1:])))


def path_is_valid(checker: CollisionChecker, path, resolution: float) -> bool:
    """Every configuration of ``path`` and every motion between consecutive ones is valid at
    ``resolution`` (the tests pass a resolution 10x finer than the planner's)."""
    path = np.asarray(path, dtype=float)
    if len(path) == 0 or not checker.valid(path).all():
        return False
    if len(path) == 1:
        return True
    return bool(np.all(checker.motions_valid(path[:-1], path[1:], resolution, conservative=False)))


def densify(robot: Robot, path, resolution: float) -> np.ndarray:
    """The path with intermediate configurations at most ``resolution`` apart (for animation)."""
    path = np.atleast_2d(np.asarray(path, dtype=float))
    if len(path) < 2:
        return path
    configs, _ = robot.space.edges_states(path[:-1], path[1:], resolution)
    return np.vstack([path[:1], configs])
