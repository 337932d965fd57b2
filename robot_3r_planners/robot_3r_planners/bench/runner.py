"""Problems × planners × time budgets × seeds: build the tasks, run them in a process pool, collect records.

Problems are YAML files (``problems/*.yaml`` ship with the package; ``--problem my.yaml`` adds one):

.. code-block:: yaml

    name: dense_g1                 # used in file names and tables
    description: "..."
    kind: arm                      # the 3R arm (default) or "cs460" (robot_3r_planners.planar, the CS460 world)
    scene: dense                   # "sparse", "dense" or a scene YAML path (relative to this file)
    start: [0.0, 0.0, 0.0]         # numbers, angle expressions ("pi/2") or a named state ("arm_ready")
    goal: [-1.5, 1.5, 0.0]
    clearance: 0.1                 # m (the lab's min_obs_dist)
    bounds: urdf                   # or [[lo1, lo2, lo3], [hi1, hi2, hi3]] inside the URDF limits
    resolution: 0.1                # rad, largest per-joint step between checked states of an edge
    best_known_cost: 2.84          # optional; tables report best cost / best-known
    family: dense                  # optional; default: the name up to its first "_" (summary's per-family table)
    settings: {rrt_star: {...}, rrt: {...}, prm: {...}}   # optional settings of our planners

Every run is a worker process of its own, forked for it (:func:`run_tasks`): OMPL's random seed can only
be set before its generator is first used in a process, so a fresh process per run is what makes
``ompl.util.RNG.setSeed`` effective per run. Problems are built once in the parent; the forked
workers inherit them (no per-run rebuild of the collision checker). ``bench/cluster.py`` runs the
same tasks as Ray tasks instead (``--cluster``), one fresh worker process each (``max_calls=1``).
"""
from __future__ import annotations

import dataclasses
import importlib.util
import math
import multiprocessing
import multiprocessing.connection
import os
import platform
import resource
import signal
import socket
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable, Dict, List, Optional, Sequence

import numpy as np

from robot_3r_description.node_main import SPIN_PERIOD
from robot_3r_description.safe_yaml import InputFileError, brief, load_yaml_file

from .records import OMPL_STATUS, default_family, make_record, recheck_path

__all__ = ["ProblemSpec", "ProblemError", "BenchSetup", "Task", "OURS", "OMPL_PLANNERS", "OMPL_CHECKERS",
           "PROBLEMS_DIR", "builtin_problems", "load_problem", "build_setup", "planner_names", "applicable",
           "run_task", "run_tasks", "ompl_available"]

PROBLEMS_DIR = Path(__file__).resolve().parent / "problems"
#: Our planners (robot_3r_planners.core); names follow OMPL's class names.
OURS = ("ours.RRT", "ours.RRTConnect", "ours.RRTstar", "ours.InformedRRTstar", "ours.AnytimeInformedRRTstar",
        "ours.PRMstar")
#: OMPL's planners compared (PyPI ``ompl``, geometric planners).
OMPL_PLANNERS = ("RRTConnect", "RRTstar", "InformedRRTstar", "BITstar", "PRMstar")
#: How OMPL gets our checker: "state" = per-state validity checker + OMPL's DiscreteMotionValidator;
#: "edge" = a MotionValidator that checks each edge with one batched call of our checker.
OMPL_CHECKERS = ("state", "edge")
#: Planners that stop at their first solution (the rest are anytime and use the whole budget).
FIRST_SOLUTION_PLANNERS = ("ours.RRT", "ours.RRTConnect", "RRTConnect")


#: Largest problem file read (bytes); the shipped ones are under 1 kB.
MAX_PROBLEM_BYTES = 256 * 1024


class ProblemError(ValueError):
    """A problem file that cannot be used (one line naming the file and the reason)."""


@dataclass
class ProblemSpec:
    name: str
    path: str
    kind: str
    description: str
    start: list
    goal: object
    resolution: float
    clearance: float = 0.1
    scene: object = None
    bounds: object = "urdf"
    best_known_cost: Optional[float] = None
    settings: Dict[str, dict] = field(default_factory=dict)
    #: problem family of the per-family aggregates (records.default_family(name) unless given)
    family: str = ""
    robot: str = "arm"  # cs460 only
    map: str = ""  # cs460 only
    goal_rad: float = 0.0  # cs460 only


def builtin_problems() -> Dict[str, Path]:
    """The shipped problem files by name."""
    return {path.stem: path for path in sorted(PROBLEMS_DIR.glob("*.yaml"))}


def _number(value, where: str) -> float:
    from robot_3r_description.expr import parse_angle

    if isinstance(value, bool):
        raise ProblemError(f"{where}: expected a number, got {brief(value)}")
    if isinstance(value, (int, float)):
        number = float(value)
    elif isinstance(value, str):
        try:
            number = parse_angle(value)
        except ValueError as error:
            raise ProblemError(f"{where}: {error}") from None
    else:
        raise ProblemError(f"{where}: expected a number, got {brief(value)}")
    if not math.isfinite(number):
        raise ProblemError(f"{where}: must be finite, got {brief(value)}")
    return number


def _configuration(value, where: str):
    if isinstance(value, str):
        return value  # a named state, resolved against the robot
    if not isinstance(value, (list, tuple)) or not value:
        raise ProblemError(f"{where}: expected a list of joint values or a named state, got {brief(value)}")
    return [_number(v, f"{where}[{i}]") for i, v in enumerate(value)]


def load_problem(name_or_path) -> ProblemSpec:
    """A shipped problem by name (``dense_g1``) or a YAML file path."""
    known = builtin_problems()
    path = known.get(str(name_or_path), Path(name_or_path))
    if not os.path.exists(path):
        raise ProblemError(f"unknown problem {brief(str(name_or_path))}: not a file and not one of "
                           f"{', '.join(known)}")
    try:  # size, nesting, aliases, binary and special files: robot_3r_description.safe_yaml
        data = load_yaml_file(path, max_bytes=MAX_PROBLEM_BYTES)
    except InputFileError as error:
        raise ProblemError(f"{path}: cannot read the problem: {error.reason}") from None
    if not isinstance(data, dict):
        raise ProblemError(f"{path}: a problem file is a mapping (name, scene, start, goal, ...)")
    known_keys = {"name", "description", "kind", "scene", "start", "goal", "clearance", "bounds", "resolution",
                  "best_known_cost", "settings", "robot", "map", "goal_rad", "family"}
    unknown = sorted(set(data) - known_keys)
    if unknown:
        raise ProblemError(f"{path}: unknown key(s) {', '.join(str(key)[:40] for key in unknown[:5])} "
                           f"(known: {', '.join(sorted(known_keys))})")
    where = str(path)
    kind = data.get("kind", "arm")
    if kind not in ("arm", "cs460"):
        raise ProblemError(f"{where}: kind must be 'arm' or 'cs460', got {brief(kind)}")
    for key in ("start", "goal") + (("scene",) if kind == "arm" else ("map",)):
        if key not in data:
            raise ProblemError(f"{where}: missing '{key}'")
    resolution = _number(data.get("resolution", 0.1 if kind == "arm" else 0.02), f"{where}: resolution")
    clearance = _number(data.get("clearance", 0.1), f"{where}: clearance")
    if resolution <= 0 or clearance < 0:
        raise ProblemError(f"{where}: resolution must be > 0 and clearance >= 0")
    best = data.get("best_known_cost")
    best = None if best is None else _number(best, f"{where}: best_known_cost")
    settings = data.get("settings") or {}
    if not isinstance(settings, dict) or not all(isinstance(v, dict) for v in settings.values()):
        raise ProblemError(f"{where}: settings must map rrt / rrt_star / prm to option mappings")
    unknown = sorted(set(settings) - {"rrt", "rrt_star", "prm"})
    if unknown:
        raise ProblemError(f"{where}: unknown settings group(s) {', '.join(unknown)} (known: rrt, rrt_star, prm)")
    name = str(data.get("name") or path.stem)
    family = data.get("family", default_family(name))
    if not isinstance(family, str) or not family.strip():
        raise ProblemError(f"{where}: family must be a non-empty name, got {brief(family)}")
    scene = data.get("scene")
    if isinstance(scene, str) and scene not in ("sparse", "dense"):
        scene_path = Path(scene)
        scene = str(scene_path if scene_path.is_absolute() else (path.parent / scene_path))
    return ProblemSpec(
        name=name, path=str(path), kind=kind, family=family.strip(),
        description=str(data.get("description", "")), start=_configuration(data["start"], f"{where}: start"),
        goal=_configuration(data["goal"], f"{where}: goal"), resolution=resolution, clearance=clearance,
        scene=scene, bounds=data.get("bounds", "urdf"), best_known_cost=best, settings=settings,
        robot=str(data.get("robot", "arm")), map=str(data.get("map", "")),
        goal_rad=_number(data.get("goal_rad", 0.0), f"{where}: goal_rad"))


# -- problem setups -------------------------------------------------------------------------------

@dataclass
class BenchSetup:
    """What a run needs: the core problem and primitives, the checker, and the path re-checks."""

    spec: ProblemSpec
    problem: object  # core.PlanningProblem
    primitives: object  # core.Primitives at the problem's resolution
    checker: object
    #: validity of states / edges at 10× the problem's resolution (the strict re-check)
    fine_valid: Callable
    fine_motions_valid: Callable
    euclidean: bool
    check_count: Callable[[], int]
    #: the same fine re-check with clearance 0 (touching/overlap only): tells a real collision from
    #: a path that only dips under the clearance margin between the planner's checked states
    contact_valid: Optional[Callable] = None
    contact_motions_valid: Optional[Callable] = None

    def recheck(self, path, fine: bool = True, contact: bool = False):
        if contact:
            if self.contact_valid is None:
                return None, "no contact-only checker for this problem"
            valid, motions = self.contact_valid, self.contact_motions_valid
        elif fine:
            valid, motions = self.fine_valid, self.fine_motions_valid
        else:
            valid, motions = self.primitives.valid, self.primitives.motions_valid
        return recheck_path(valid, motions, path, self.problem.start, self.problem.goal,
                            self.problem.goal_tolerance, self.primitives.distance)


def build_setup(spec: ProblemSpec, scene=None) -> BenchSetup:
    """Checker, problem and primitives for one problem; invalid start/goal → ProblemError.

    ``scene`` (a loaded Scene) replaces ``spec.scene`` for building: a cluster task builds from what
    it was shipped, not from files on the worker.
    """
    if spec.kind == "cs460":
        return _build_cs460(spec)
    from robot_3r_description.model import load_robot
    from robot_3r_description.scene import SceneError

    from ..arm_problem import arm_primitives, resolve_configuration
    from robot_3r_description.collision import ArmCollisionChecker
    from ..core import PlanningProblem

    robot = load_robot()
    try:
        checker = ArmCollisionChecker(spec.scene if scene is None else scene, robot=robot,
                                      clearance=spec.clearance)
    except (SceneError, OSError, ValueError) as error:
        raise ProblemError(f"{spec.path}: scene: {error}") from None
    try:
        start = resolve_configuration(spec.start, robot)
        goal = resolve_configuration(spec.goal, robot)
    except ValueError as error:
        raise ProblemError(f"{spec.path}: {error}") from None
    lower, upper = robot.lower, robot.upper
    if spec.bounds != "urdf":
        try:
            lower, upper = (np.asarray(b, float).reshape(3) for b in spec.bounds)
        except (TypeError, ValueError):
            raise ProblemError(f"{spec.path}: bounds must be 'urdf' or [[3 lower], [3 upper]]") from None
        if np.any(lower < robot.lower - 1e-12) or np.any(upper > robot.upper + 1e-12) or np.any(upper <= lower):
            raise ProblemError(f"{spec.path}: bounds must lie inside the URDF limits with lower < upper")
    problem = PlanningProblem(start=start, goal=goal, lower=lower, upper=upper)
    from ..core import euclidean_space
    narrowed = not np.array_equal(lower, robot.lower) or not np.array_equal(upper, robot.upper)
    primitives = arm_primitives(checker, spec.resolution, robot, space=euclidean_space(lower, upper) if narrowed else None)
    # The re-checks are the plain discretised check at a 10x finer resolution (OMPL's "correct
    # solution strict"), independent of the planner's own refined edge check.
    from ..core import make_primitives
    fine = make_primitives(primitives.space, valid_batch=checker.valid,
                           resolution=spec.resolution / 10.0, step_norm="max")
    contact_checker = ArmCollisionChecker(checker.scene, robot=robot, clearance=0.0)
    contact = make_primitives(primitives.space, valid_batch=contact_checker.valid,
                              resolution=spec.resolution / 10.0, step_norm="max")
    for which, q in (("start", start), ("goal", goal)):
        if not primitives.is_valid(q):
            reason = checker.why_invalid(q) or "outside the bounds"
            raise ProblemError(f"{spec.path}: {which} {np.round(q, 4).tolist()} is invalid: {reason}")
    return BenchSetup(spec=spec, problem=problem, primitives=primitives, checker=checker,
                      fine_valid=fine.valid, fine_motions_valid=fine.motions_valid, euclidean=True,
                      check_count=lambda: checker.checks, contact_valid=contact.valid,
                      contact_motions_valid=contact.motions_valid)


def _build_cs460(spec: ProblemSpec) -> BenchSetup:
    """A CS460 planar-world problem (robot_3r_planners.planar, as the concept scripts build it)."""
    from .. import planar

    try:
        setup = planar.build_problem(planar.Problem(robot=spec.robot, start=tuple(spec.start), goal=tuple(spec.goal),
                                                    map=spec.map, goal_rad=spec.goal_rad), resolution=spec.resolution)
    except (ValueError, OSError) as error:
        raise ProblemError(f"{spec.path}: {error}") from None
    checker = setup.checker
    fine_resolution = spec.resolution / 10.0

    def fine_motions_valid(starts, ends):
        return checker.motions_valid(starts, ends, fine_resolution, conservative=False)

    return BenchSetup(spec=spec, problem=setup.problem, primitives=setup.primitives, checker=checker,
                      fine_valid=checker.valid, fine_motions_valid=fine_motions_valid,
                      euclidean=setup.primitives.space.is_euclidean, check_count=lambda: checker.checks)


# -- planners -------------------------------------------------------------------------------------

def ompl_available() -> bool:
    """Whether the ``ompl`` Python bindings are installed (checked without importing them)."""
    return importlib.util.find_spec("ompl") is not None


def planner_names(include_ompl: bool = True, checkers: Sequence[str] = OMPL_CHECKERS) -> List[str]:
    """All planner labels: ours.X, then ompl.X/state, ompl.X/edge."""
    names = list(OURS)
    if include_ompl:
        names += [f"ompl.{p}/{c}" for p in OMPL_PLANNERS for c in checkers]
    return names


def expand_planner_names(requested: Sequence[str], checkers: Sequence[str] = OMPL_CHECKERS) -> List[str]:
    """Accept ours.X, ompl.X (both checkers), ompl.X/state|edge, and the short forms 'ours', 'ompl'."""
    result: List[str] = []
    for name in requested:
        if name == "ours":
            expanded = list(OURS)
        elif name == "ompl":
            expanded = [f"ompl.{p}/{c}" for p in OMPL_PLANNERS for c in checkers]
        elif name in OURS:
            expanded = [name]
        elif name.startswith("ompl."):
            base, _, checker = name[5:].partition("/")
            if base not in OMPL_PLANNERS:
                raise ValueError(f"unknown OMPL planner {base!r} (known: {', '.join(OMPL_PLANNERS)})")
            if checker and checker not in OMPL_CHECKERS:
                raise ValueError(f"unknown OMPL checker mode {checker!r} in {name!r} (known: state, edge)")
            expanded = [f"ompl.{base}/{c}" for c in ([checker] if checker else checkers)]
        else:
            raise ValueError(f"unknown planner {name!r} (known: {', '.join(OURS)}, ompl.<{'|'.join(OMPL_PLANNERS)}>"
                             f"[/state|/edge], ours, ompl)")
        result += [n for n in expanded if n not in result]
    return result


def applicable(planner: str, setup: BenchSetup) -> Optional[str]:
    """None if the planner can run on the problem, else the reason it is skipped."""
    if planner in ("ours.InformedRRTstar", "ours.AnytimeInformedRRTstar") and not setup.euclidean:
        return "informed sampling needs a Euclidean joint space (this one wraps around)"
    if planner.startswith("ompl.") and setup.spec.kind != "arm":
        return "OMPL runs are set up for the 3R arm's Euclidean joint space only"
    return None


def _run_ours(planner: str, setup: BenchSetup, seed: int, budget: float, max_iterations: Optional[int] = None) -> dict:
    from ..core import (PRM, PRMStar, RRT, AnytimeInformedRRTStar, InformedRRTStar, RRTConnect, RRTStar, any_of,
                        iteration_limit, time_limit)

    settings = setup.spec.settings
    if planner == "ours.RRT":
        options = dict(settings.get("rrt", {}))
        instance = RRT(setup.problem, setup.primitives, rng=seed, **options)
    elif planner == "ours.RRTConnect":  # no settings group: its defaults come from the space
        options = {}
        instance = RRTConnect(setup.problem, setup.primitives, rng=seed)
    elif planner == "ours.AnytimeInformedRRTstar":  # RRT-Connect, simplify, Informed RRT*: all defaults
        options = {}
        instance = AnytimeInformedRRTStar(setup.problem, setup.primitives, rng=seed)
    elif planner in ("ours.RRTstar", "ours.InformedRRTstar"):
        options = dict(settings.get("rrt_star", {}))
        cls = RRTStar if planner == "ours.RRTstar" else InformedRRTStar
        instance = cls(setup.problem, setup.primitives, rng=seed, **options)
    elif planner == "ours.PRM":  # fixed-k PRM of concepts/compare_planners.py (not in OURS)
        options = dict(settings.get("prm", {}))
        instance = PRM(setup.problem, setup.primitives, rng=seed, **options)
    else:
        options = dict(stop_at_first_solution=False, **settings.get("prm", {}))
        instance = PRMStar(setup.problem, setup.primitives, rng=seed, **options)
    # an iteration limit makes a run independent of the machine's speed (same seed -> same record)
    termination = time_limit(budget) if max_iterations is None else any_of(time_limit(budget),
                                                                            iteration_limit(max_iterations))
    result = instance.solve(termination)
    used = instance.resolved_settings()  # with the values derived from the problem (e.g. expand_dist)
    status = {"exact solution": "Exact solution", "approximate solution": "Approximate solution",
              "timeout": "Timeout", "invalid start": "Invalid start", "invalid goal": "Invalid goal",
              "infeasible": "Infeasible", "abort": "Abort"}[result.status.value]
    return dict(
        status=status, solved=result.solved, time=result.time, path=result.path,
        time_first_solution=result.time_first_solution, cost_first_solution=result.cost_first_solution,
        best_cost=result.cost if result.solved else math.inf, iterations=result.iterations,
        graph_states=result.graph_states, graph_motions=result.graph_motions,
        motion_checks=result.motion_checks, progress=[[t, c] for t, _, c in result.progress],
        approximate_solution=False, rewires=getattr(result, "rewires", 0), message=result.message,
        settings={k: (v if isinstance(v, (int, float, str, bool, type(None))) else str(v))
                  for k, v in (dataclasses.asdict(used) if dataclasses.is_dataclass(used) else options).items()})


@dataclass(frozen=True)
class Task:
    problem: str
    planner: str
    time_limit: float
    seed: int
    experiment: str = "robot_3r_bench"
    #: our planners also stop after this many iterations (--iterations); one value per sweep, so it
    #: takes no part in a task's identity
    max_iterations: Optional[int] = field(default=None, compare=False)


#: problem name → setup, filled in the parent before the workers fork (they inherit it)
_SETUPS: Dict[str, BenchSetup] = {}


def register_setups(setups: Dict[str, BenchSetup]) -> None:
    _SETUPS.clear()
    _SETUPS.update(setups)


def _versions() -> dict:
    versions = {"python": platform.python_version(), "numpy": np.__version__}
    try:
        from importlib.metadata import version
        versions["ompl"] = version("ompl")
    except Exception:  # not installed: leave it out
        pass
    return versions


#: the untimed warm-up run of our planners before a timed one: its iterations and its seed offset
WARM_UP_ITERATIONS = 5
WARM_UP_SEED_OFFSET = 1_000_003


def warm_up(task: Task, setup: BenchSetup) -> None:
    """Untimed work before a run, so that its times measure planning, not a cold process.

    A pool worker is a fresh fork (one per run, for OMPL's seeding): the first time it touches the
    checker's and the planner's Python objects it copies their memory pages from the parent, and a
    first RRT-Connect path took 1.7× as long as the same search again in the same process (median of
    30 runs on generated problems). Both sides first check the start state and the straight start →
    goal edge (the checker's code and data); ours then run their planner for WARM_UP_ITERATIONS
    iterations with another seed (task seed + WARM_UP_SEED_OFFSET; PRM*: one batch), since their
    planning code is Python too, while OMPL's is compiled and set up before its timed ``solve``.
    Nothing of it is counted in the record, and no planner's random numbers are drawn: records stay
    the same per seed.
    """
    try:
        setup.primitives.valid(np.asarray(setup.problem.start, float)[None, :])
        setup.primitives.motions_valid(setup.problem.start, setup.problem.goal)
        if task.planner.startswith("ours."):
            iterations = 1 if "PRM" in task.planner else WARM_UP_ITERATIONS
            _run_ours(task.planner, setup, task.seed + WARM_UP_SEED_OFFSET, task.time_limit, iterations)
    except Exception:  # a warm-up that fails changes nothing: the timed run reports the problem
        pass


def run_task(task: Task, setup: Optional[BenchSetup] = None) -> dict:
    """Run one task and return its record (never raises: a crash becomes status "Crash").

    The run is preceded by :func:`warm_up` (untimed, uncounted)."""
    setup = setup if setup is not None else _SETUPS[task.problem]
    warm_up(task, setup)
    checks0 = setup.check_count()
    started = time.time()
    try:
        if task.planner.startswith("ours."):
            outcome = _run_ours(task.planner, setup, task.seed, task.time_limit, task.max_iterations)
            library, checker = "robot_3r", "batched"
        else:
            from .ompl_planners import run_ompl

            base, _, checker = task.planner[5:].partition("/")
            outcome = run_ompl(base, checker, setup, task.seed, task.time_limit)
            library = "ompl"
    except Exception as error:  # a planner crash is data (OMPL's "Crash" status), not a lost run
        outcome = dict(status="Crash", solved=False, time=time.time() - started, path=None,
                       message=f"{type(error).__name__}: {error}")
        library = "ompl" if task.planner.startswith("ompl.") else "robot_3r"
        checker = task.planner.partition("/")[2] or "batched"
    checks = setup.check_count() - checks0
    path = outcome.get("path")
    correct = strict = False
    reason = ""
    contact_free = None
    if path is not None and outcome.get("solved"):
        correct, reason_coarse = setup.recheck(path, fine=False)
        strict, reason = setup.recheck(path, fine=True)
        reason = reason or reason_coarse
        if not strict:
            contact_free = setup.recheck(path, contact=True)[0]
    solved = bool(outcome.get("solved")) and path is not None
    valid = solved and strict
    cost = setup.primitives.space.distance  # path cost in the problem's metric
    length = (float(sum(cost(a, b) for a, b in zip(path[:-1], path[1:]))) if path is not None and len(path) > 1
              else (0.0 if path is not None else math.inf))
    motions = outcome.get("valid_motions"), outcome.get("invalid_motions")
    fraction = (motions[0] / (motions[0] + motions[1]) if motions[0] is not None and (motions[0] + motions[1]) > 0
                else None)
    message = outcome.get("message", "")
    if solved and not strict:
        kind = ("dips under the clearance margin, no contact" if contact_free
                else "collides (contact)" if contact_free is False else "fails")
        message = f"INVALID: path fails the re-check at 10x finer resolution: {reason}; {kind}"
    best_known = setup.spec.best_known_cost
    status = outcome.get("status", "Unknown status")
    return make_record(
        experiment=task.experiment, problem=task.problem, family=setup.spec.family or default_family(task.problem),
        scene=str(setup.spec.scene) if setup.spec.kind == "arm" else setup.spec.map, planner=task.planner, library=library, checker=checker,
        seed=task.seed, time_limit=task.time_limit, solved=solved, valid=valid,
        status=status, status_index=OMPL_STATUS.index(status) if status in OMPL_STATUS else 0,
        time=outcome.get("time"), memory=resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0,
        time_first_solution=outcome.get("time_first_solution") if solved else None,
        cost_first_solution=outcome.get("cost_first_solution") if solved else None,
        best_cost=length if solved else None, best_known_cost=best_known,
        iterations=outcome.get("iterations"), graph_states=outcome.get("graph_states"),
        graph_motions=outcome.get("graph_motions"), collision_checks=checks,
        motion_checks=outcome.get("motion_checks"),
        approximate_solution=bool(outcome.get("approximate_solution", False)),
        solution_length=length if path is not None else None,
        solution_segments=(len(path) - 1) if path is not None else None,
        solution_difference=outcome.get("solution_difference", 0.0 if solved else None),
        correct_solution=correct, correct_solution_strict=strict, valid_segment_fraction=fraction,
        contact_free_strict=(True if strict else contact_free) if solved else None,
        progress=[[float(t), float(c)] for t, c in outcome.get("progress", []) if math.isfinite(c)],
        path=None if path is None else np.round(np.asarray(path, float), 6).tolist(),
        settings=outcome.get("settings", {}), message=message, rewires=outcome.get("rewires"),
        resolution=setup.spec.resolution, ompl_seed=outcome.get("ompl_seed"), max_iterations=task.max_iterations,
        host=socket.gethostname(), date=time.strftime("%Y-%m-%dT%H:%M:%S", time.localtime(started)),
        versions=_versions())


def _worker_init() -> None:
    # Ctrl-C is the parent's business (it terminates the pool): no traceback from every worker
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    # (one numpy thread per worker comes from the parent: a forked worker has its parent's NumPy,
    # loaded under startup.one_math_thread's setting; setting it here would be too late)


def _worker(task: Task) -> dict:
    return run_task(task)


class ProgressBar:
    """A plain-text progress bar on stderr: one rewritten line on a terminal, a line per 10 % otherwise."""

    def __init__(self, total: int, stream=None, width: int = 30):
        self.total, self.done, self.width = total, 0, width
        self.stream = stream or sys.stderr
        self.tty = hasattr(self.stream, "isatty") and self.stream.isatty()
        self.started = time.perf_counter()
        self.last_decile = -1

    def update(self, label: str = "") -> None:
        self.done += 1
        elapsed = time.perf_counter() - self.started
        eta = elapsed / self.done * (self.total - self.done)
        filled = int(self.width * self.done / max(1, self.total))
        line = (f"[{'#' * filled}{'.' * (self.width - filled)}] {self.done}/{self.total} runs, "
                f"{elapsed:.0f} s elapsed, ~{eta:.0f} s left {label}")
        if self.tty:
            self.stream.write("\r" + line[:110].ljust(110))
            if self.done == self.total:
                self.stream.write("\n")
        else:
            decile = 10 * self.done // max(1, self.total)
            if decile != self.last_decile or self.done == self.total:
                self.last_decile = decile
                self.stream.write(line + "\n")
        self.stream.flush()


def _run_in_child(task: Task, connection) -> None:
    """A forked worker's whole life: one run, its record back to the parent."""
    _worker_init()
    connection.send(_worker(task))
    connection.close()


def run_tasks(tasks: Sequence[Task], jobs: int, on_record: Callable[[dict], None], progress: bool = True) -> None:
    """Run the tasks on ``jobs`` worker processes (fork, one task per process); records as they finish.

    Each run is a process of its own, forked from this one and ended when it has sent its record,
    rather than a multiprocessing.Pool with maxtasksperchild=1: Pool.terminate() can deadlock when
    a fresh worker waits on the empty task queue while holding its read lock (CPython issues
    #73945 and #78178), and a Ctrl+C then left the bench running (seen once: still there 60 s after
    the signal). Here an interrupt kills the running workers and waits for them, nothing else.
    """
    bar = ProgressBar(len(tasks)) if progress else None
    # longest budgets first keeps both cores busy until the end
    waiting = sorted(tasks, key=lambda t: -t.time_limit)[::-1]  # popped from the end
    context = multiprocessing.get_context("fork")
    running: dict = {}  # the parent's end of each worker's pipe -> (worker, task)
    try:
        while waiting or running:
            while waiting and len(running) < max(1, jobs):
                task = waiting.pop()
                receive, send = context.Pipe(duplex=False)
                worker = context.Process(target=_run_in_child, args=(task, send), daemon=True)
                worker.start()
                send.close()  # the child's end: a worker that dies gives EOF
                running[receive] = (worker, task)
            # bounded waits, so that a Ctrl+C one of this process's threads took is seen
            for receive in multiprocessing.connection.wait(list(running), timeout=SPIN_PERIOD):
                worker, task = running.pop(receive)
                try:
                    record = receive.recv()
                except EOFError:
                    record = None
                receive.close()
                worker.join()
                if record is None:  # the run's process died before its record (a crash in C)
                    print(f"robot_3r_bench: the run of {task.planner} on {task.problem} (seed {task.seed}) "
                          f"ended with exit status {worker.exitcode} and no record", file=sys.stderr)
                    continue
                on_record(record)
                if bar is not None:
                    bar.update(f"({record['problem']} {record['planner']})")
    except BaseException:
        for worker, _ in running.values():
            worker.kill()
        for worker, _ in running.values():
            worker.join()
        raise


def checking_speed(setup: BenchSetup, edges: int = 400, edge_length: float = 0.5, seed: int = 0) -> dict:
    """Configurations/s of our checker fed edge by edge (one batched call per edge) vs state by state.

    The per-state path is what a per-state validity checker (OMPL's StateValidityChecker +
    DiscreteMotionValidator) does: one ``valid`` call per configuration; the batched path is what our
    planners and the ``edge`` OMPL variant do: one call per edge. Same edges, same configurations,
    timed by scripts/bench_collision's loop, one pass each without a warm-up (as the summary's figures
    always were; it keeps the bench short).
    """
    from .collision_speed import configurations_per_second

    rng = np.random.default_rng(seed)
    primitives = setup.primitives
    starts, ends = [], []
    while len(starts) < edges:
        a = primitives.sample(rng)
        direction = rng.normal(size=a.shape)
        b = np.clip(a + edge_length * direction / np.linalg.norm(direction), primitives.space.lower,
                    primitives.space.upper)
        if primitives.is_valid(a):
            starts.append(a)
            ends.append(b)
    edge_states = [primitives.edge_states(a, b) for a, b in zip(starts, ends)]
    total = sum(len(e) for e in edge_states)
    valid = setup.checker.valid

    def edge_by_edge():
        for states in edge_states:
            valid(states)

    def state_by_state():
        for states in edge_states:
            for q in states:
                valid(q[None, :])

    return dict(edges=edges, edge_length=edge_length, states_per_edge=total / edges,
                batched=configurations_per_second(edge_by_edge, total, 0.0, warm_up=False),
                per_state=configurations_per_second(state_by_state, total, 0.0, warm_up=False))
