"""A generated problem family: seeded box scenes around the arm, start/goal pairs whose straight line is blocked.

The shipped problems are few, and settings tuned on them say little about a scene nobody tuned for.
:func:`generate` draws as many problems as asked, each with its own scene, from one seed:

1. **Scene.** 3-8 axis-aligned boxes (``robot_3r_description.scene.Box``) placed around the arm's
   reach: half of them posts (0.06-0.16 m wide, standing on the floor or on the 0.755 m platform,
   tops at 1.1-2.0 m), half floating blocks (0.08-0.30 m edges, centres 1.0-2.2 m high), at
   0.30-0.85 m from the base axis (the tool reaches about 0.8 m from it), never closer than 0.2 m
   to the axis (link1 turns there). The scene is kept if its obstacles leave between
   :data:`MIN_FREE_FRACTION` and :data:`MAX_FREE_FRACTION` of the joint space free (the empty
   scene leaves 80 %: self-collision with the platform and pedestal takes the rest).
2. **Which configurations connect.** The joint space (the URDF limits) is cut into 63³ cells of
   h ≈ 0.0997 rad and every cell centre is checked with the project's checker
   (:class:`~robot_3r_description.collision.ArmCollisionChecker`) at the clearance c + τ(h), τ(h) =
   ``EDGE_DIP_PER_RAD`` · h (0.01 m): the checker's own bound on how far the clearance dips
   between two configurations h apart (see ``ArmCollisionChecker.motions_valid``). Neighbouring
   free centres (one joint differs by h) are then joined by a valid edge at clearance c, so the
   face-connected components of free centres (``scipy.ndimage.label``) are sets of configurations
   joined by valid paths: a start and a goal in one component have a solution.
3. **Start and goal.** Two free centres of one component, each moved by a uniform jitter of ±h/2
   per joint and rounded to 4 decimals (the values written are the values checked); both valid at
   clearance c and within the joint limits, each joined to its centre by a valid edge, at least
   ``min_distance`` rad apart (Euclidean, the path cost), and the straight segment between them
   *touches* an obstacle or the arm itself (a configuration at the planner's resolution is in
   collision at clearance 0, not merely under the margin), so no planner gets the straight line.

Rejection sampling with caps: a scene is redrawn when its free fraction is out of range or
``max_pair_attempts`` pairs failed; after ``max_scene_attempts`` scenes :class:`GenerationError`
says which test kept failing. Every random number comes from ``numpy.random.default_rng`` seeded
with ``SeedSequence(seed, spawn_key=(k,))`` for problem k, so problem k is the same whatever the
number of problems asked for (``generate(2, s)`` is the first two of ``generate(20, s)``), and the
same seed writes byte-identical files.

The problems are held out: no setting of any planner was chosen on them (docs/benchmarks.md).
"""
from __future__ import annotations

import math
import os
from dataclasses import dataclass
from pathlib import Path
from typing import List, Optional, Sequence, Tuple

import numpy as np

from robot_3r_description.scene import Box, Scene, scene_to_yaml

__all__ = ["GENERATED_FAMILY", "FULL_MODE_SEED", "FULL_MODE_COUNT", "QUICK_MODE_COUNT", "GRID_CELLS",
           "MIN_FREE_FRACTION", "MAX_FREE_FRACTION", "GenerationError", "GeneratedProblem", "problem_name",
           "generate", "write_problems"]

#: The family name written into every generated problem file (``family:``).
GENERATED_FAMILY = "generated"
#: Seed and number of the generated problems of the full mode (and how many of them the quick mode
#: runs): fixed, documented, never used to choose settings.
FULL_MODE_SEED = 12
FULL_MODE_COUNT = 20
QUICK_MODE_COUNT = 2
#: Cells per joint of the connectivity grid: 6.28 rad / 63 = 0.0997 rad, below the 0.1 rad resolution.
GRID_CELLS = 63
#: Fraction of the grid's cell centres that must be free for a scene to be kept (empty scene: 0.80,
#: the lab's dense ring: 0.21).
MIN_FREE_FRACTION = 0.25
MAX_FREE_FRACTION = 0.72
#: Largest number of problems one call generates (each costs about a second).
MAX_PROBLEMS = 1000

_PLATFORM_HALF = 0.5  # m: the base box is 1 m x 1 m, 0.755 m high (URDF base_link)
_PLATFORM_TOP = 0.755
_AXIS_KEEP_OUT = 0.2  # m: no box nearer the base axis than this (link1 turns there)


class GenerationError(RuntimeError):
    """The caps of the rejection sampling were reached (one line: which test kept failing)."""


@dataclass(frozen=True)
class GeneratedProblem:
    """One generated problem: its scene, start and goal, and what the generator measured."""

    name: str
    seed: int
    index: int
    scene: Scene
    start: Tuple[float, float, float]
    goal: Tuple[float, float, float]
    clearance: float
    resolution: float
    #: ‖goal − start‖ (rad), the straight line's cost: a lower bound of any path's cost
    straight_distance: float
    #: free fraction of the connectivity grid at the inflated clearance
    free_fraction: float
    #: scenes drawn before this one was kept (1 = the first)
    scene_attempts: int

    def scene_yaml(self) -> str:
        """The scene in the documented scene format (robot_3r_description/scenes/README.md)."""
        return scene_to_yaml(self.scene)

    def problem_yaml(self, scene_file: str) -> str:
        """The problem in the documented problem format; ``scene_file`` relative to the problem file."""
        def seq(values):
            return "[" + ", ".join(repr(float(v)) for v in values) + "]"
        return "\n".join([
            f"# Generated by robot_3r_bench --generate (bench/generate.py): seed {self.seed}, problem {self.index}.",
            "# Held out: no planner setting was chosen on the generated problems (docs/benchmarks.md).",
            f"name: {self.name}",
            f"family: {GENERATED_FAMILY}",
            f'description: "generated seed {self.seed} #{self.index}: {len(self.scene)} boxes, straight line '
            f'{self.straight_distance:.4f} rad blocked, {100 * self.free_fraction:.0f} % of the joint space free"',
            "kind: arm",
            f"scene: {scene_file}",
            f"start: {seq(self.start)}",
            f"goal: {seq(self.goal)}",
            f"clearance: {self.clearance!r}",
            "bounds: urdf",
            f"resolution: {self.resolution!r}",
            "best_known_cost: null",
        ]) + "\n"


def problem_name(seed: int, index: int) -> str:
    """File and table name of generated problem ``index`` of ``seed``: generated_s<seed>_<index>."""
    return f"{GENERATED_FAMILY}_s{seed}_{index:03d}"


def _check_count(value, what: str, lowest: int) -> int:
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < lowest:
        raise ValueError(f"{what} must be an integer >= {lowest}, got {value!r}")
    return int(value)


def _draw_box(rng: np.random.Generator, box_id: int) -> Box:
    """One post or floating block around the arm, its values rounded to millimetres."""
    while True:  # redraw until it keeps out of link1's circle (rarely more than one draw)
        angle = rng.uniform(0.0, 2.0 * math.pi)
        radius = rng.uniform(0.30, 0.85)
        x, y = radius * math.cos(angle), radius * math.sin(angle)
        if rng.random() < 0.5:  # a post, standing on the platform or on the floor
            sx, sy = rng.uniform(0.06, 0.16, size=2)
            top = rng.uniform(1.1, 2.0)
            bottom = _PLATFORM_TOP if max(abs(x), abs(y)) < _PLATFORM_HALF else 0.0
            size = np.array([sx, sy, top - bottom])
            center = np.array([x, y, 0.5 * (top + bottom)])
        else:  # a floating block (a shelf, a lamp, a part on a fixture)
            size = rng.uniform(0.08, 0.30, size=3)
            center = np.array([x, y, rng.uniform(1.0, 2.2)])
        center, size = np.round(center, 3), np.round(size, 3)
        # nearest point of the box's footprint to the base axis
        gap = np.maximum(np.abs(center[:2]) - 0.5 * size[:2], 0.0)
        if float(np.hypot(*gap)) >= _AXIS_KEEP_OUT:
            return Box(box_id, center, size)


def _grid_centres(lower: np.ndarray, upper: np.ndarray, cells: int) -> Tuple[np.ndarray, float]:
    """Cell centres of a cells³ grid over [lower, upper] (per-joint axes) and the largest cell width."""
    widths = (upper - lower) / cells
    axes = [lower[j] + widths[j] * (np.arange(cells) + 0.5) for j in range(3)]
    return np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, 3), float(np.max(widths))


def generate(n: int, seed: int, *, clearance: float = 0.1, resolution: float = 0.1, min_distance: float = 1.5,
             max_scene_attempts: int = 40, max_pair_attempts: int = 300, robot=None) -> List[GeneratedProblem]:
    """``n`` problems from ``seed`` (a pure function: the same arguments give the same problems).

    ``clearance`` (m) and ``resolution`` (rad) are those of the problems (the lab's 0.1 and 0.1);
    ``min_distance`` (rad) is the shortest straight line accepted. Raises ValueError for bad
    arguments and :class:`GenerationError` when the caps are reached.
    """
    from scipy import ndimage

    from robot_3r_description.model import load_robot

    from robot_3r_description.collision import EDGE_DIP_PER_RAD, ArmCollisionChecker, edge_configurations

    n = _check_count(n, "the number of problems", 1)
    if n > MAX_PROBLEMS:
        raise ValueError(f"the number of problems must be at most {MAX_PROBLEMS}, got {n}")
    seed = _check_count(seed, "the seed", 0)
    for what, value in (("clearance", clearance), ("resolution", resolution), ("min_distance", min_distance)):
        if not (isinstance(value, (int, float)) and math.isfinite(value) and value >= 0):
            raise ValueError(f"{what} must be a finite number >= 0, got {value!r}")
    if resolution <= 0:
        raise ValueError(f"resolution must be > 0, got {resolution!r}")
    max_scene_attempts = _check_count(max_scene_attempts, "max_scene_attempts", 1)
    max_pair_attempts = _check_count(max_pair_attempts, "max_pair_attempts", 1)
    robot = robot if robot is not None else load_robot()
    lower, upper = np.asarray(robot.lower, float), np.asarray(robot.upper, float)
    centres, width = _grid_centres(lower, upper, GRID_CELLS)
    # free centres at c + tau(h) are joined to their free neighbours by edges valid at c
    inflated = clearance + EDGE_DIP_PER_RAD * width
    # joint limits and self-collision do not depend on the scene: checked once (about a third of a
    # full pass over the grid), then each scene's boxes only where the arm is free of itself
    self_free = np.flatnonzero(ArmCollisionChecker(Scene("empty"), robot=robot, clearance=inflated).valid(centres))
    problems = []
    for index in range(n):
        rng = np.random.default_rng(np.random.SeedSequence(seed, spawn_key=(index,)))
        failures = {"free fraction out of range": 0, "no valid pair": 0}
        for attempt in range(1, max_scene_attempts + 1):
            scene = Scene(problem_name(seed, index),
                          tuple(_draw_box(rng, k) for k in range(1, int(rng.integers(3, 9)) + 1)),
                          description=f"generated by robot_3r_bench --generate, seed {seed}, problem {index}")
            boxes_only = ArmCollisionChecker(scene, robot=robot, clearance=inflated, self_collision=False)
            free = np.zeros(len(centres), dtype=bool)
            free[self_free] = boxes_only.valid(centres[self_free])
            fraction = float(free.mean())
            if not MIN_FREE_FRACTION <= fraction <= MAX_FREE_FRACTION:
                failures["free fraction out of range"] += 1
                continue
            labels, _ = ndimage.label(free.reshape((GRID_CELLS,) * 3))
            labels = labels.reshape(-1)
            checker = ArmCollisionChecker(scene, robot=robot, clearance=clearance)
            contact = ArmCollisionChecker(scene, robot=robot, clearance=0.0)
            pair = _draw_pair(rng, centres, width, labels, checker, contact, resolution, min_distance,
                              max_pair_attempts, lower, upper, edge_configurations)
            if pair is None:
                failures["no valid pair"] += 1
                continue
            start, goal = pair
            problems.append(GeneratedProblem(
                name=scene.name, seed=seed, index=index, scene=scene, start=tuple(start.tolist()),
                goal=tuple(goal.tolist()), clearance=float(clearance), resolution=float(resolution),
                straight_distance=float(np.linalg.norm(goal - start)), free_fraction=fraction,
                scene_attempts=attempt))
            break
        else:
            reasons = ", ".join(f"{count} {why}" for why, count in failures.items() if count)
            raise GenerationError(f"problem {index} of seed {seed}: no scene found in {max_scene_attempts} "
                                  f"attempts ({reasons}; {max_pair_attempts} pairs tried per scene, "
                                  f"min_distance {min_distance} rad)")
    return problems


def _draw_pair(rng, centres, width, labels, checker, contact, resolution, min_distance, attempts, lower, upper,
               edge_configurations) -> Optional[Tuple[np.ndarray, np.ndarray]]:
    """A start and a goal in one free component, straight line touching an obstacle; None after ``attempts``."""
    free_cells = np.flatnonzero(labels)
    members = {}
    for _ in range(attempts):
        first = free_cells[rng.integers(free_cells.size)]
        label = labels[first]
        if label not in members:
            members[label] = np.flatnonzero(labels == label)
        second = members[label][rng.integers(members[label].size)]
        cells = centres[[first, second]]
        ends = np.round(cells + rng.uniform(-0.5 * width, 0.5 * width, size=(2, 3)), 4)
        ends = np.clip(ends, lower, upper)
        start, goal = ends
        if float(np.linalg.norm(goal - start)) < min_distance:
            continue
        if not checker.valid(ends).all() or not checker.motions_valid(ends, cells, resolution).all():
            continue
        if contact.valid(edge_configurations(start, goal, resolution)).all():
            continue  # the straight line is free of contact: too easy
        return start, goal
    return None


def write_problems(problems: Sequence[GeneratedProblem], out) -> List[Path]:
    """Write ``out/scenes/<name>.yaml`` and ``out/problems/<name>.yaml``; the files written, in order."""
    out = Path(out)
    scenes, folder = out / "scenes", out / "problems"
    scenes.mkdir(parents=True, exist_ok=True)
    folder.mkdir(parents=True, exist_ok=True)
    written = []
    for problem in problems:
        scene_path = scenes / f"{problem.name}.yaml"
        problem_path = folder / f"{problem.name}.yaml"
        scene_path.write_text(problem.scene_yaml(), encoding="utf-8")
        problem_path.write_text(problem.problem_yaml(os.path.relpath(scene_path, folder)), encoding="utf-8")
        written += [scene_path, problem_path]
    return written
