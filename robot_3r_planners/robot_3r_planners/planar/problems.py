"""The course report's problems and the builder that turns one into a planning setup.

:data:`REPORT_PLANNER_COMMANDS` are the 25 planner commands the report prints,
:data:`COMPARISON_PROBLEMS` its section 6 comparison problems; :func:`parse_problem` reads one into a
:class:`Problem` and :func:`build_problem` makes the map, robot, checker, core problem and primitives
of it (a :class:`Setup`). The concept scripts and the benchmark (``kind: cs460`` problems) both use it.
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from pathlib import Path

from ..core import PlanningProblem, Primitives
from .checker import CollisionChecker, make_primitives
from .robots import Robot, make_robot
from .world import resolve_map, scene_from_file

#: The report's planner commands, as printed (single- and double-dash spellings both occur).
REPORT_PLANNER_COMMANDS = (
    # 4 PRM (figures 21-28)
    "prm.py -robot freeBody -start 0 0 0 -goal 16 10 0 -map Env3.txt",
    "prm.py -robot freeBody -start 2 10 0 -goal 9 16 0 -map Env3.txt",
    "prm.py -robot arm -start 1.5 0 -goal 1.7 1 -map Env3.txt",
    "prm.py -robot arm -start 2 0 -goal 1.2 0.7 -map Env3.txt",
    "prm.py -robot freeBody -start 0 0 0 -goal 16 12 0 -map Env4.txt",
    "prm.py -robot freeBody -start 2 10 0 -goal 9 16 0 -map Env4.txt",
    "prm.py -robot arm -start 0 0 -goal 1.7 0 -map Env4.txt",
    "prm.py --robot arm --start 2 0 --goal -1.2 0.7 --map Env4.txt",
    # 4.1 RRT (figures 29-42)
    "rrt.py --robot freeBody --start 5 2.5 0 --goal 15 10 0 --goal_rad 0.1 --map Env3.txt",
    "rrt.py -robot freeBody -start 5 15 0 -goal 15 1 0 -goal_rad 0.1 -map Env3.txt",
    "rrt.py -robot arm -start 1.5 0 -goal 1.7 1 -goal_rad 0.1 -map Env3.txt",
    "rrt.py -robot arm -start 1.5 0 -goal -7 1 -goal_rad 0.1 -map Env3.txt",
    "rrt.py -robot freeBody -start 2.5 7.5 0 -goal 15 15 0 -goal_rad 0.1 -map Env4.txt",
    "rrt.py -robot freeBody -start 2.5 7.5 0 -goal 16 5 0 -goal_rad 0.1 -map Env4.txt",
    "rrt.py --robot arm --start 0 0 --goal 1.7 1 --goal_rad 0.1 --map Env4.txt",
    "rrt.py --robot arm --start 0 0 --goal -1.8 -1.8 --goal_rad 0.1 --map Env4.txt",
    # 5 RRT* (figures 43-50)
    "rrt_star.py -robot freeBody -start 2.5 1 0 -goal 17.5 17.5 0 -goal_rad 0.1 -map Env3.txt",
    "rrt_star.py -robot freeBody -start 2.5 1 0 -goal 12.5 5 0 -goal_rad 0.1 -map Env3.txt",
    "rrt_star.py --robot arm --start 0 0 --goal -1.7 1 --goal_rad 0.1 --map Env4.txt",
    "rrt_star.py -robot arm -start 0 0 -goal -1.8 -1.8 -goal_rad 0.1 -map Env4.txt",
    # 7 car-like robot (figures 66-75)
    "rrt.py -robot car -start 0 0 0 0 -goal 10 10 0 0 -goal_rad 0.5 -map Env1.txt",
    "rrt.py -robot car -start 0 0 0 0 -goal 15 10 0 0 -goal_rad 0.5 -map Env2.txt",
    "rrt.py -robot car -start 2.5 2.5 0 0 -goal 15 15 0 0 -goal_rad 0.5 -map Env3.txt",
    "rrt.py -robot car -start 5 1 0 0 -goal 15 15 0 0 -goal_rad 0.5 -map Env4.txt",
    "rrt.py -robot car -start 2.5 1 0 0 -goal 15 13 0 0 -goal_rad 0.5 -map Env5.txt",
)

#: Section 6's five comparison problems (each run with PRM, RRT and RRT*).
COMPARISON_PROBLEMS = (
    "-robot freeBody -start 0 0 0 -goal 10 10 0 -goal_rad 0.1 -map Env1.txt",
    "-robot arm -start 0 0 -goal 2 2 -goal_rad 0.1 -map Env2.txt",
    "-robot freeBody -start 2.5 2.5 0 -goal 2.5 15 0 -goal_rad 0.1 -map Env3.txt",
    "-robot arm -start 0 0 -goal -1.7 -1.5 -goal_rad 0.1 -map Env4.txt",
    "-robot freeBody -start 2.5 1 0 -goal 15 16.1 0 -goal_rad 0.1 -map Env5.txt",
)


@dataclass(frozen=True)
class Problem:
    """A planning problem in the report's terms."""

    robot: str
    start: tuple[float, ...]
    goal: tuple[float, ...]
    map: str
    goal_rad: float = 0.1


def parse_problem(command: str) -> Problem:
    """Read robot, start, goal, goal radius and map out of a report command line (no script needed)."""
    tokens = command.split()
    if tokens and tokens[0].endswith(".py"):
        tokens = tokens[1:]
    values: dict[str, list[str]] = {}
    key = None
    for token in tokens:
        if re.match(r"^--?[A-Za-z_]", token):
            key = token.lstrip("-")
            values[key] = []
        elif key is not None:
            values[key].append(token)
    return Problem(
        robot=values["robot"][0],
        start=tuple(float(v) for v in values["start"]),
        goal=tuple(float(v) for v in values["goal"]),
        map=values["map"][0],
        goal_rad=float(values.get("goal_rad", ["0.1"])[0]),
    )


@dataclass
class Setup:
    """Everything a planner needs for one problem (a script or the benchmark)."""

    robot: Robot
    obstacles: list
    checker: CollisionChecker
    primitives: Primitives
    problem: PlanningProblem
    map_name: str
    resolution: float


def format_config(q) -> str:
    """A configuration as ``(v1, v2, ...)`` with 3 significant digits (messages, progress lines)."""
    return "(" + ", ".join(f"{float(v):.3g}" for v in q) + ")"


def build_problem(problem: Problem, robot: Robot | None = None, resolution: float | None = None) -> Setup:
    """Setup for a report problem (no command line; errors raise ValueError)."""
    obstacles = scene_from_file(resolve_map(problem.map))
    robot = robot or make_robot(problem.robot)
    checker = CollisionChecker(robot, obstacles)
    start, goal = robot.canonical(problem.start), robot.canonical(problem.goal)
    for which, q in (("start", start), ("goal", goal)):
        if not checker.is_valid(q):
            raise ValueError(f"{which} {format_config(q)} of {problem} is invalid: {checker.why_invalid(q)}")
    resolution = resolution or robot.default_resolution
    planning = PlanningProblem(start=start, goal=goal, lower=robot.lower(), upper=robot.upper(), goal_tolerance=problem.goal_rad)
    return Setup(robot, obstacles, checker, make_primitives(checker, resolution), planning, Path(problem.map).stem, resolution)
