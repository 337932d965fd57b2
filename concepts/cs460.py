"""Shared plumbing of the CS460 planning-assignment scripts: command lines, plots, running a core planner.

The scripts ``environments.py``, ``nearest_neighbors.py``, ``collision_checking.py``, ``prm.py``,
``rrt.py``, ``rrt_star.py`` and ``compare_planners.py`` import this module. The planners (PRM, RRT,
RRT*) come from the planning core ``robot_3r_planners.core`` and the world they plan in (maps, SAT,
robots, collision checker, the report's problems) from the installed ``robot_3r_planners.planar``;
this file re-exports the world's names the scripts use (``cs460.Arm``, ``cs460.scene_from_file``)
and holds what only the scripts need:

* command-line parsing that accepts the report's single-dash long flags (``-robot arm``) as well as
  the usual double-dash ones (``--robot arm``), and turns every usage error into one line + exit 2;
* plotting and animation helpers (matplotlib; the scripts pick the Agg backend unless ``--show``);
* running a core planner from a script: progress lines, the report-style result, output files.
"""

from __future__ import annotations

import argparse
import math
import re
import sys
from pathlib import Path

import project_env

project_env.require()

import numpy as np  # after the environment check

# argparse types (one set for every CLI); the CS460 scripts use them as cs460.<name>
from robot_3r_description.cli_types import nonnegative_float as non_negative_float
from robot_3r_description.cli_types import nonnegative_int, positive_float, positive_int
from robot_3r_description.cli_types import probability as probability
from robot_3r_description.expr import angle_type, shield_negative_angles
from robot_3r_planners.core import PlanningProblem, PlanResult, Termination, any_of, iteration_limit, time_limit
# The CS460 world (installed library), under the names the scripts and their tests use as cs460.<name>.
from robot_3r_planners.planar import ASCII_NUMBER as ASCII_NUMBER
from robot_3r_planners.planar import COMPARISON_PROBLEMS as COMPARISON_PROBLEMS
from robot_3r_planners.planar import MAPS_DIR as MAPS_DIR
from robot_3r_planners.planar import MAX_TEXT_FILE_BYTES as MAX_TEXT_FILE_BYTES
from robot_3r_planners.planar import REPORT_PLANNER_COMMANDS as REPORT_PLANNER_COMMANDS
from robot_3r_planners.planar import ROBOT_NAMES, WORLD_SIZE, Arm, CollisionChecker, MapFormatError, Obstacle, Robot, Setup
from robot_3r_planners.planar import Car as Car
from robot_3r_planners.planar import FreeBody as FreeBody
from robot_3r_planners.planar import ObstacleSet as ObstacleSet
from robot_3r_planners.planar import Problem as Problem
from robot_3r_planners.planar import SATMotionValidator as SATMotionValidator
from robot_3r_planners.planar import boxes_overlap as boxes_overlap
from robot_3r_planners.planar import build_problem as build_problem
from robot_3r_planners.planar import densify, format_config, make_primitives, make_robot, resolve_map, scene_from_file
from robot_3r_planners.planar import parse_problem as parse_problem
from robot_3r_planners.planar import path_is_valid as path_is_valid
from robot_3r_planners.planar import path_length as path_length
from robot_3r_planners.planar import polygons_overlap as polygons_overlap
from robot_3r_planners.planar import project as project
from robot_3r_planners.planar import rectangle_corners as rectangle_corners
from robot_3r_planners.planar import scene_to_file as scene_to_file
from robot_3r_planners.planar import separated as separated
from robot_3r_planners.planar import wrap_angle as wrap_angle

#: The scripts' own data next to them: nearest_neighbors.py's configuration files (the shipped maps
#: Env1..Env5 are package data of robot_3r_planners.planar, in MAPS_DIR).
CONFIGS_DIR = Path(__file__).resolve().parent / "maps"


# --------------------------------------------------------------------------------------------------
# Command line


class OneLineParser(argparse.ArgumentParser):
    """argparse with one-line errors (``prog: error: ...``, exit code 2) instead of usage + error."""

    def error(self, message):
        self.exit(2, f"{self.prog}: error: {message} (see --help)\n")


#: Dashes that PDFs make of "--": em dash and en dash (the report prints "—robot" and "–robot").
_TYPOGRAPHIC_DASHES = re.compile(r"^[\u2014\u2013]+")


def normalise_argv(argv) -> list[str]:
    """Prepare argv: typographic dashes at the start of a flag become ``--``; negative angle
    expressions (``-pi/2``) are shielded from argparse (robot_3r_description.expr)."""
    argv = list(sys.argv[1:] if argv is None else argv)
    argv = [_TYPOGRAPHIC_DASHES.sub("--", a) if _TYPOGRAPHIC_DASHES.match(a) and len(a) > 1 else a for a in argv]
    return shield_negative_angles(argv)


def make_parser(prog: str, description: str, example: str) -> OneLineParser:
    return OneLineParser(
        prog=prog,
        description=description,
        epilog=example,
        formatter_class=argparse.RawDescriptionHelpFormatter,
        allow_abbrev=False,
    )


def add_flag(parser: argparse.ArgumentParser, name: str, **kwargs):
    """Add a long flag under both spellings, ``-name`` (the report's) and ``--name``."""
    return parser.add_argument(f"-{name}", f"--{name}", dest=name, **kwargs)


def add_problem_flags(parser, robots=ROBOT_NAMES, goal_rad: float | None = 0.1):
    """Flags shared by the planners: robot, start, goal, map, goal radius, seed, output options."""
    add_flag(parser, "robot", choices=robots, required=True, help="robot: " + " | ".join(robots))
    add_flag(parser, "start", nargs="+", type=angle_type, required=True, metavar="V",
             help="start configuration: freeBody x y theta | arm theta1 theta2 | car x y theta steering "
                  "(angles in rad; expressions like pi/2 allowed)")
    add_flag(parser, "goal", nargs="+", type=angle_type, required=True, metavar="V",
             help="goal configuration, same format as --start")
    add_flag(parser, "map", required=True, metavar="FILE",
             help="map file (a path, or a shipped map Env1.txt .. Env5.txt, e.g. Env3.txt)")
    if goal_rad is not None:
        add_flag(parser, "goal_rad", type=non_negative_float, default=goal_rad, metavar="R",
                 help=f"goal radius in the robot's metric (default {goal_rad})")
    add_flag(parser, "seed", type=nonnegative_int, default=0, help="seed of the random generator (default 0)")
    add_flag(parser, "resolution", type=positive_float, default=None, metavar="RES",
             help="edge collision-check resolution in metric units (default: freeBody/car 0.05, arm 0.02)")
    add_output_flags(parser)


def add_output_flags(parser):
    add_flag(parser, "no_animation", action="store_true", help="do not write the GIF animation")
    add_flag(parser, "show", action="store_true", help="also open the figures in a window (default: headless, files only)")
    add_flag(parser, "out_prefix", default=None, metavar="NAME",
             help="prefix of the files written in the working directory (default: derived from script, map and robot)")
    add_flag(parser, "frames", type=positive_int, default=60, metavar="N",
             help="maximum number of animation frames (default 60; the GIF stays small)")
    add_flag(parser, "save_path", default=None, metavar="FILE",
             help="also write the path (the car: its simulated trajectory) to FILE, one configuration per line, full precision")


def check_configuration(parser, checker: CollisionChecker, values, which: str) -> np.ndarray:
    """Validate a start/goal from the command line: count, bounds, collisions -> parser.error (exit 2)."""
    robot = checker.robot
    if len(values) != robot.dim:
        parser.error(f"--{which} takes {robot.dim} values for {robot.name} ({' '.join(robot.labels)}), got {len(values)}")
    q = robot.canonical(np.asarray(values, dtype=float))
    if not checker.is_valid(q):
        parser.error(f"{which} configuration {format_config(values)} is invalid: {checker.why_invalid(q)}")
    return q


def load_map_or_exit(parser, name: str) -> list[Obstacle]:
    try:
        return scene_from_file(resolve_map(name))
    except FileNotFoundError as error:
        parser.error(str(error).strip('"'))
    except MapFormatError as error:
        parser.error(f"malformed map: {error}")
    except (OSError, UnicodeDecodeError) as error:
        parser.error(f"cannot read map {name!r}: {error}")


# --------------------------------------------------------------------------------------------------
# Plotting


def use_backend(show: bool) -> None:
    """Headless (Agg) unless the user asked for windows; called by each script's main()."""
    import matplotlib

    if not show:
        matplotlib.use("Agg")


def draw_obstacles(ax, obstacles, color="0.35"):
    from matplotlib.patches import Polygon

    for o in obstacles:
        ax.add_patch(Polygon(o.corners(), closed=True, facecolor=color, edgecolor="black", linewidth=0.6, alpha=0.9))


def setup_workspace_axes(ax, title: str = ""):
    ax.set_xlim(0, WORLD_SIZE)
    ax.set_ylim(0, WORLD_SIZE)
    ax.set_aspect("equal")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    if title:
        ax.set_title(title, fontsize=9)


def draw_robot(ax, robot: Robot, q, color="tab:blue", alpha=0.8, linewidth=0.8):
    """Draw the robot's rectangles at configuration q; returns the patches."""
    from matplotlib.patches import Polygon

    patches = []
    for corners in robot.footprint_corners(q):
        patch = Polygon(corners, closed=True, facecolor=color, edgecolor="black", linewidth=linewidth, alpha=alpha)
        ax.add_patch(patch)
        patches.append(patch)
    return patches


def cspace_segments(robot: Robot, pairs) -> np.ndarray:
    """Line segments (S, 2, 2) that draw C-space edges (first two coordinates).  On the torus an edge
    that wraps is drawn twice, from each end along the shortest way: the axes limits clip the parts
    that leave [-pi, pi), so the edge appears split at the border, as it is on the torus."""
    pairs = np.asarray(pairs, dtype=float).reshape(-1, 2, robot.dim)
    a, b = pairs[:, 0], pairs[:, 1]
    delta = robot.difference(a, b)
    out = [np.stack([a[:, :2], (a + delta)[:, :2]], axis=1)]
    wraps = np.any(np.abs((a + delta) - b)[:, :2] > 1e-9, axis=1)
    if wraps.any():
        out.append(np.stack([(b - delta)[wraps, :2], b[wraps, :2]], axis=1))
    return np.concatenate(out)


def workspace_point(robot: Robot, Q) -> np.ndarray:
    """Where to draw configurations in the workspace: the arm's tip, else the position."""
    Q = np.atleast_2d(Q)
    if isinstance(robot, Arm):
        return robot.joints(Q)[:, 2]
    return Q[:, :2]


def save_figure(fig, filename: str) -> str:
    path = Path(filename).resolve()
    fig.savefig(path, dpi=100)
    return str(path)


def finish_figure(fig, filename: str | None, show: bool = False) -> str | None:
    """Save ``fig`` (when ``filename`` is given), open it in a window when ``show``, then close it so
    that long runs do not pile up figures.  Returns the absolute file name, or None when not saved."""
    import matplotlib.pyplot as plt

    saved = save_figure(fig, filename) if filename else None
    if show:
        plt.show()
    plt.close(fig)
    return saved


def animate_path(robot: Robot, obstacles, path, filename: str, max_frames: int = 60, title: str = "",
                 trajectory=None, fps: int = 10) -> str:
    """Write a small GIF of the robot following ``path`` (densified), or ``trajectory`` when given
    (the car's simulated states).  Returns the absolute file name."""
    import matplotlib.pyplot as plt
    from matplotlib.animation import FuncAnimation, PillowWriter

    frames = np.asarray(trajectory if trajectory is not None else densify(robot, path, robot.default_step_size / 5), dtype=float)
    if len(frames) > max_frames:
        frames = frames[np.unique(np.linspace(0, len(frames) - 1, max_frames).round().astype(int))]
    fig, ax = plt.subplots(figsize=(4, 4))
    setup_workspace_axes(ax, title)
    draw_obstacles(ax, obstacles)
    trace = workspace_point(robot, frames)
    ax.plot(trace[:, 0], trace[:, 1], color="tab:green", linewidth=1)
    draw_robot(ax, robot, frames[0], color="tab:purple", alpha=0.4)
    draw_robot(ax, robot, frames[-1], color="tab:orange", alpha=0.4)
    fig.tight_layout()
    moving = []

    def update(i):
        for patch in moving:
            patch.remove()
        moving.clear()
        moving.extend(draw_robot(ax, robot, frames[i], color="tab:blue", alpha=0.9))
        return moving

    animation = FuncAnimation(fig, update, frames=len(frames), blit=False)
    path_out = Path(filename).resolve()
    animation.save(path_out, writer=PillowWriter(fps=fps), dpi=80)
    plt.close(fig)
    return str(path_out)


# --------------------------------------------------------------------------------------------------
# Running a core planner from a script (shared by prm.py, rrt.py, rrt_star.py, compare_planners.py)

#: Exit status when the planner ran but found no path (usage errors exit with 2).
EXIT_NO_PATH = 1
#: What a path length measures, per robot.
PATH_UNITS = {"freeBody": "m + 0.5 rad metric", "arm": "rad", "car": "m driven"}


def setup_problem(parser, args, robot: Robot | None = None) -> Setup:
    """Map, robot, validated start/goal (one-line error + exit 2 otherwise), core problem and primitives."""
    obstacles = load_map_or_exit(parser, args.map)
    robot = robot or make_robot(args.robot)
    checker = CollisionChecker(robot, obstacles)
    start = check_configuration(parser, checker, args.start, "start")
    goal = check_configuration(parser, checker, args.goal, "goal")
    resolution = args.resolution or robot.default_resolution
    coarsest = 2.0 * CollisionChecker.MAX_MARGIN / robot.point_speed_bound
    if resolution > coarsest:
        parser.error(f"--resolution {resolution:g} is too coarse for {robot.name} (at most {coarsest:.3g}: the edge "
                     f"check grows the robot by {robot.point_speed_bound:.3g} x resolution / 2)")
    problem = PlanningProblem(start=start, goal=goal, lower=robot.lower(), upper=robot.upper(),
                              goal_tolerance=float(getattr(args, "goal_rad", 0.0) or 0.0))
    return Setup(robot, obstacles, checker, make_primitives(checker, resolution), problem, Path(args.map).stem, resolution)


class ProgressPrinter(Termination):
    """A termination condition that never stops the search but prints its progress.

    The core planners evaluate their termination condition once per iteration; combined first in
    ``any_of(printer, limits...)`` this prints ``line(iteration)`` every ``every`` iterations
    without touching the planners' code.
    """

    description = "progress printer"

    def __init__(self, every: int, line, stream=None):
        self.every = int(every)
        self.line = line
        self.stream = stream or sys.stdout
        self.last = -1  # last iteration printed

    def __call__(self) -> bool:
        iteration = self.progress.iterations
        if self.every > 0 and iteration > 0 and iteration % self.every == 0 and iteration != self.last:
            self.last = iteration
            print(self.line(iteration), file=self.stream, flush=True)
        return False


def tree_progress(planner, goal, goal_distances=None):
    """Progress line of a core tree planner: iteration, nodes, distance of the newest vertex to the
    goal and of the closest one.  ``goal_distances(states)`` defaults to the robot's metric."""

    def line(iteration: int) -> str:
        tree = planner.tree
        d = goal_distances(tree.states) if goal_distances else tree.nn.distances(goal)
        return (f"Iteration {iteration}, nodes: {len(tree)}, distance to goal: {float(d[tree.nn.size - 1]):.3f} "
                f"(closest {float(np.min(d)):.3f})")

    return line


def termination_for(max_iter: int, time_limit_s: float, printer: ProgressPrinter | None = None) -> Termination:
    """Iteration limit OR wall-clock limit (the printer first, so it sees every iteration)."""
    limits = [iteration_limit(max_iter), time_limit(time_limit_s)]
    return any_of(printer, *limits) if printer is not None else any_of(*limits)


def report_result(setup: Setup, result: PlanResult, planner_name: str) -> int:
    """Print the outcome (report-style last line) and return the exit status."""
    print(f"Iteration: {result.iterations}, Nodes: {result.graph_states}")
    if result.solved:
        print(f"{planner_name}: path found with {len(result.path)} waypoints, length {result.cost:.3f} "
              f"({PATH_UNITS[setup.robot.name]}), in {result.time:.3f} s "
              f"({result.state_checks} configurations collision-checked)")
        for q in result.path:
            print(f"  waypoint {format_config(q)}")
        return 0
    print(f"No path found: {planner_name} stopped after {result.iterations} iterations and {result.time:.2f} s "
          f"({result.message})", flush=True)
    return EXIT_NO_PATH


def output_name(args, script: str, setup: Setup, kind: str, extension: str) -> str:
    prefix = args.out_prefix or f"{script}_{setup.map_name}_{setup.robot.name}"
    return f"{prefix}_{kind}.{extension}"


def draw_cspace_obstacles(ax, checker: CollisionChecker, cells: int = 200):
    """Shade the arm's C-obstacle (a grid of configurations checked in one batched call)."""
    grid = np.linspace(-math.pi, math.pi, cells, endpoint=False) + math.pi / cells
    t1, t2 = np.meshgrid(grid, grid, indexing="xy")
    free = checker.collision_free(np.stack([t1.ravel(), t2.ravel()], axis=1)).reshape(cells, cells)
    ax.imshow(~free, origin="lower", extent=(-math.pi, math.pi, -math.pi, math.pi), cmap="Greys", vmin=0, vmax=2.5,
              interpolation="nearest")


def plot_search(setup: Setup, edges, path, filename: str, title: str, nodes=None, trajectories=None, show=False) -> str:
    """Roadmap or tree with the path: the workspace for freeBody/car, the C-space torus (and the
    workspace) for the arm.  ``edges`` (E, 2, d) pairs of configurations; ``trajectories`` (car) a
    list of (K, 4) state arrays drawn instead of straight edges."""
    import matplotlib.pyplot as plt
    from matplotlib.collections import LineCollection

    robot = setup.robot
    path = None if path is None else np.asarray(path, dtype=float)
    if isinstance(robot, Arm):
        fig, (ax, ax_w) = plt.subplots(1, 2, figsize=(11, 5.5))
        draw_cspace_obstacles(ax, setup.checker)
        if len(edges):
            ax.add_collection(LineCollection(cspace_segments(robot, edges), colors="tab:blue", linewidths=0.5, alpha=0.6))
        if nodes is not None and len(nodes):
            ax.plot(nodes[:, 0], nodes[:, 1], ".", color="tab:blue", markersize=2)
        if path is not None and len(path) > 1:
            pairs = np.stack([path[:-1], path[1:]], axis=1)
            ax.add_collection(LineCollection(cspace_segments(robot, pairs), colors="tab:green", linewidths=2.0))
        ax.plot(*setup.problem.start, "o", color="tab:purple", label="start")
        ax.plot(*setup.problem.goal, "*", color="tab:orange", markersize=12, label="goal")
        ax.set_xlim(-math.pi, math.pi)
        ax.set_ylim(-math.pi, math.pi)
        ax.set_aspect("equal")
        ax.set_xlabel("theta1 (rad)")
        ax.set_ylabel("theta2 (rad)")
        ax.set_title(title + "\nC-space (grey: C-obstacle; the torus wraps at the edges)", fontsize=9)
        ax.legend(loc="lower left", fontsize=8)
        setup_workspace_axes(ax_w, "workspace: arm along the path")
        draw_obstacles(ax_w, setup.obstacles)
        if path is not None:
            for q in path:
                draw_robot(ax_w, robot, q, color="tab:green", alpha=0.35, linewidth=0.4)
        draw_robot(ax_w, robot, setup.problem.start, color="tab:purple", alpha=0.9)
        draw_robot(ax_w, robot, setup.problem.goal, color="tab:orange", alpha=0.9)
    else:
        fig, ax = plt.subplots(figsize=(6, 6))
        setup_workspace_axes(ax, title)
        draw_obstacles(ax, setup.obstacles)
        if trajectories is not None:
            ax.add_collection(LineCollection([t[:, :2] for t in trajectories], colors="tab:blue", linewidths=0.5, alpha=0.6))
        elif len(edges):
            ax.add_collection(LineCollection(np.asarray(edges)[:, :, :2], colors="tab:blue", linewidths=0.5, alpha=0.6))
        if nodes is not None and len(nodes):
            ax.plot(nodes[:, 0], nodes[:, 1], ".", color="tab:blue", markersize=2)
        if path is not None:
            ax.plot(path[:, 0], path[:, 1], "-", color="tab:green", linewidth=2.0)
        draw_robot(ax, robot, setup.problem.start, color="tab:purple", alpha=0.9)
        draw_robot(ax, robot, setup.problem.goal, color="tab:orange", alpha=0.9)
    fig.tight_layout()
    return finish_figure(fig, filename, show)


def tree_edges(tree) -> np.ndarray:
    """(E, 2, d) parent/child configuration pairs of a core Tree's live vertices."""
    alive = tree.nn.alive
    children = [i for i in range(tree.slots) if alive[i] and tree.parent[i] >= 0]
    if not children:
        return np.zeros((0, 2, tree.states.shape[1]))
    parents = [tree.parent[i] for i in children]
    return np.stack([tree.states[parents], tree.states[children]], axis=1)


def write_outputs(args, script: str, setup: Setup, result: PlanResult, edges, nodes=None, trajectories=None,
                  animation_frames=None, title_extra: str = "") -> None:
    """Save the search figure (PNG) and, unless --no_animation, the path animation (GIF); print where."""
    title = (f"{script}: {setup.robot.name} on {setup.map_name}, iteration {result.iterations}, "
             f"nodes {result.graph_states}{title_extra}")
    drawn_path = animation_frames if animation_frames is not None else result.path  # the car's path is its trajectory
    if args.save_path and result.solved:
        np.savetxt(args.save_path, drawn_path, fmt="%.17g",
                   header=f"{script} {setup.robot.name} on {setup.map_name}: " + " ".join(setup.robot.labels))
        print(f"path written to {Path(args.save_path).resolve()}")
    png = plot_search(setup, edges, drawn_path, output_name(args, script, setup, "search", "png"), title,
                      nodes=nodes, trajectories=trajectories, show=args.show)
    print(f"search figure saved to {png}")
    if result.solved and not args.no_animation:
        gif = animate_path(setup.robot, setup.obstacles, result.path, output_name(args, script, setup, "path", "gif"),
                           max_frames=args.frames, title=f"{setup.robot.name} on {setup.map_name}",
                           trajectory=animation_frames)
        print(f"path animation saved to {gif}")
