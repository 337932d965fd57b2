"""Small synthetic planning problems for the planning-core tests (discs and boxes in 2-D / 3-D).

Each builder returns (problem, primitives, exact_check). The primitives see the obstacles grown by
half the edge resolution: a state between two checked states is at most resolution/2 from one of
them, so a path whose checked states are all free of the grown obstacles is provably free of the
real ones. ``exact_check`` tests the real obstacles, for re-checking returned paths finely.
"""
import numpy as np

from robot_3r_planners.core import PlanningProblem, euclidean_space, make_primitives


def disc_checker(centres, radii, margin=0.0):
    centres = np.asarray(centres, float)
    radii = np.asarray(radii, float) + margin

    def valid_batch(states):
        d = np.linalg.norm(states[:, None, :] - centres[None, :, :], axis=2)
        return np.all(d > radii, axis=1)

    return valid_batch


def box_checker(lows, highs, margin=0.0):
    lows = np.asarray(lows, float) - margin
    highs = np.asarray(highs, float) + margin

    def valid_batch(states):
        inside = np.all((states[:, None, :] >= lows[None]) & (states[:, None, :] <= highs[None]), axis=2)
        return ~inside.any(axis=1)

    return valid_batch


def disc_world(resolution=0.02):
    """2-D square [-3, 3]^2 with a unit disc between start (-2.5, 0) and goal (2.5, 0)."""
    space = euclidean_space([-3, -3], [3, 3])
    obstacles = ([[0.0, 0.0], [1.5, 1.0], [-1.5, -1.0]], [1.0, 0.6, 0.6])
    check = disc_checker(*obstacles)
    primitives = make_primitives(space, valid_batch=disc_checker(*obstacles, margin=resolution / 2),
                                 resolution=resolution)
    problem = PlanningProblem(start=[-2.5, 0.0], goal=[2.5, 0.0], lower=space.lower, upper=space.upper)
    return problem, primitives, check


def cluttered_world(resolution=0.02, seed=7, n=25):
    """2-D square [0, 10]^2 with n random axis-aligned boxes; start and goal in free corners."""
    # (box lows in [1, 8.5] keep the corners (0.5, 0.5) and (9.5, 9.5) free)
    rng = np.random.default_rng(seed)
    lows = rng.uniform(1.0, 8.5, (n, 2))
    highs = lows + rng.uniform(0.3, 1.2, (n, 2))
    check = box_checker(lows, highs)
    space = euclidean_space([0, 0], [10, 10])
    primitives = make_primitives(space, valid_batch=box_checker(lows, highs, resolution / 2), resolution=resolution)
    problem = PlanningProblem(start=[0.5, 0.5], goal=[9.5, 9.5], lower=space.lower, upper=space.upper)
    return problem, primitives, check


def walled_world(resolution=0.02):
    """Impossible: a wall x ∈ [-0.1, 0.1] spans the whole square between start and goal."""
    space = euclidean_space([-1, -1], [1, 1])
    check = box_checker([[-0.1, -2.0]], [[0.1, 2.0]])
    primitives = make_primitives(space, valid_batch=box_checker([[-0.1, -2.0]], [[0.1, 2.0]], resolution / 2),
                                 resolution=resolution)
    problem = PlanningProblem(start=[-0.8, 0.0], goal=[0.8, 0.0], lower=space.lower, upper=space.upper)
    return problem, primitives, check


def box_world_3d(resolution=0.05):
    """3-D cube [-π, π]^3 with a slab blocking the straight start → goal line (like a joint space)."""
    space = euclidean_space([-np.pi] * 3, [np.pi] * 3)
    slab = ([[-0.5, -2.0, -2.0]], [[0.5, 2.0, 2.0]])
    check = box_checker(*slab)
    primitives = make_primitives(space, valid_batch=box_checker(*slab, resolution / 2), resolution=resolution)
    problem = PlanningProblem(start=[-2.0, 0.0, 0.0], goal=[2.0, 0.5, -0.5], lower=space.lower, upper=space.upper)
    return problem, primitives, check
