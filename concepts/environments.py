"""Generate, save, load and draw the assignment's environments (report section 1).

An environment is a list of obstacles, each a rotated rectangle ``(x, y, theta, width, height)`` in
the 20 m x 20 m world.  ``generate_environment(n)`` places n random rectangles one at a time and keeps
a candidate only if the Separating Axis Theorem finds it overlaps none of those already placed (the
report's generate_obstacle / getCorners / getProjection / checkCollision steps, here
:func:`generate_obstacle`, :meth:`cs460.Obstacle.corners`, :func:`cs460.project` and
:func:`check_collision`).

The shipped maps ``Env1.txt`` .. ``Env5.txt`` (1, 3, 8, 12 and 20 obstacles; package data of
``robot_3r_planners.planar``, in its ``maps/`` folder) come from
``python environments.py --make_maps --out_dir maps`` with the fixed seeds in :data:`MAP_SEEDS`; the
generator also keeps the start and goal poses of every command in the report free (with a margin), so
that all of them are valid on our maps.

Examples::

    python environments.py --num_obstacles 8 --seed 3 --out my_env.txt      # new map + my_env.png
    python environments.py --show_map Env3.txt                               # draw a map -> Env3.png
    python environments.py --make_maps --out_dir /tmp/maps                    # regenerate Env1..Env5
"""

from __future__ import annotations

import sys
from pathlib import Path

import cs460  # first: it checks the environment (project_env)
import numpy as np

from robot_3r_planners.planar import Obstacle, polygons_overlap, scene_from_file, scene_to_file  # the report names them here

#: Obstacle sides are drawn uniformly from this range (metres).
SIZE_RANGE = (0.5, 3.0)
#: Clearance kept around the report's start/goal poses when generating the shipped maps (metres).
KEEP_FREE_MARGIN = 0.3
#: Upper bound on the candidates one generate_environment call draws.
MAX_ATTEMPTS = 100_000
#: Largest --num_obstacles the command line accepts.
MAX_OBSTACLES = 500
#: Map number -> (number of obstacles, seed).  The seeds were picked once from a scan: on each map the
#: start and goal of every report problem are connected (a fine C-space grid said so; the planner tests
#: confirm it) and most straight-line motions of the report's arm and comparison problems are blocked,
#: so the planners have something to do.
MAP_SEEDS = {1: (1, 103), 2: (3, 200), 3: (8, 308), 4: (12, 414), 5: (20, 500)}


def generate_obstacle(rng: np.random.Generator, size_range=SIZE_RANGE) -> Obstacle:
    """One random rectangle: centre uniform in the world, rotation uniform in [-pi, pi), sides uniform
    in ``size_range``; the centre keeps half the largest possible side from the border."""
    margin = size_range[1] / 2.0
    x, y = rng.uniform(margin, cs460.WORLD_SIZE - margin, size=2)
    theta = rng.uniform(-np.pi, np.pi)
    width, height = rng.uniform(*size_range, size=2)
    return Obstacle(float(x), float(y), float(theta), float(width), float(height))


def check_collision(obstacle: Obstacle, env) -> bool:
    """True if ``obstacle`` overlaps any obstacle of ``env`` (a list or a :class:`cs460.ObstacleSet`):
    SAT on the rectangles' edge normals, batched over ``env`` (:func:`cs460.boxes_overlap`)."""
    placed = env if isinstance(env, cs460.ObstacleSet) else cs460.ObstacleSet(env)
    if len(placed) == 0:
        return False
    return bool(np.any(cs460.boxes_overlap([obstacle.x, obstacle.y], obstacle.theta, [obstacle.width / 2, obstacle.height / 2],
                                           placed.centres, placed.angles, placed.halves)))


def inflated_footprints(poses, margin: float) -> list[np.ndarray]:
    """Corner arrays of the robots' rectangles at the given (robot name, configuration) poses, each
    side grown by ``margin``: the regions a generated obstacle must not touch."""
    shapes = []
    for robot_name, q in poses:
        robot = cs460.make_robot(robot_name)
        centres, angles, halves = robot.footprint(np.atleast_2d(q))
        for c, a, h in zip(centres[0], angles[0], halves):
            shapes.append(cs460.rectangle_corners(c[0], c[1], a, 2 * h[0] + 2 * margin, 2 * h[1] + 2 * margin))
    return shapes


def generate_environment(n: int, rng: np.random.Generator | int | None = None, keep_free=(), margin: float = KEEP_FREE_MARGIN,
                         max_attempts: int | None = None) -> list[Obstacle]:
    """Place ``n`` random non-overlapping rectangles (rejection sampling with SAT).

    ``keep_free``: (robot name, configuration) poses that no obstacle may come within ``margin`` of.
    Raises ``RuntimeError`` if ``max_attempts`` candidates (default 1000 n, at most MAX_ATTEMPTS) do not
    yield n obstacles, so a crowded request fails within seconds instead of looping forever.
    """
    rng = rng if isinstance(rng, np.random.Generator) else np.random.default_rng(rng)
    forbidden = inflated_footprints(keep_free, margin)
    env: list[Obstacle] = []
    placed = cs460.ObstacleSet(env)  # arrays of the obstacles placed so far, for the batched SAT
    attempts = 0
    limit = max_attempts if max_attempts is not None else min(1000 * max(n, 1), MAX_ATTEMPTS)
    while len(env) < n:
        if attempts >= limit:
            raise RuntimeError(f"placed only {len(env)} of {n} obstacles in {limit} attempts")
        attempts += 1
        candidate = generate_obstacle(rng)
        if check_collision(candidate, placed):
            continue
        corners = candidate.corners()
        if any(polygons_overlap(corners, shape) for shape in forbidden):
            continue
        env.append(candidate)
        placed = cs460.ObstacleSet(env)
    return env


def report_poses(map_name: str) -> list[tuple[str, tuple[float, ...]]]:
    """Start and goal poses of every report command (planners and comparison) that uses ``map_name``."""
    commands = list(cs460.REPORT_PLANNER_COMMANDS) + list(cs460.COMPARISON_PROBLEMS)
    poses = []
    for command in commands:
        problem = cs460.parse_problem(command)
        if problem.map == map_name:
            poses += [(problem.robot, problem.start), (problem.robot, problem.goal)]
    return poses


def make_maps(out_dir) -> list[Path]:
    """Regenerate Env1.txt .. Env5.txt in ``out_dir`` from :data:`MAP_SEEDS`."""
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    written = []
    for number, (count, seed) in MAP_SEEDS.items():
        name = f"Env{number}.txt"
        env = generate_environment(count, np.random.default_rng(seed), keep_free=report_poses(name))
        header = (f"Env{number}: {count} obstacle(s), made by `python environments.py --make_maps` (seed {seed})")
        written.append(scene_to_file(env, out_dir / name, header=header))
    return written


def visualize_scene(env, filename=None, title: str = "", show: bool = False):
    """Draw the obstacles (rotated rectangles) in the world; save a PNG when ``filename`` is given."""
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(5, 5))
    cs460.setup_workspace_axes(ax, title)
    cs460.draw_obstacles(ax, env)
    fig.tight_layout()
    return cs460.finish_figure(fig, filename, show)


def main(argv=None) -> int:
    parser = cs460.make_parser(
        "environments.py",
        "Generate random environments of rotated rectangles (SAT keeps them apart), save them in the map "
        "text format (one 'x y theta width height' line per obstacle), draw them.",
        "examples:\n"
        "  python environments.py --num_obstacles 8 --seed 3 --out my_env.txt\n"
        "  python environments.py --show_map Env3.txt\n"
        "  python environments.py --make_maps --out_dir maps      # the shipped Env1..Env5",
    )
    mode = parser.add_mutually_exclusive_group()
    cs460.add_flag(mode, "num_obstacles", type=cs460.positive_int, default=None, metavar="N",
                   help="generate a map with N obstacles (written to --out, drawn to the same name .png)")
    cs460.add_flag(mode, "show_map", metavar="FILE", default=None, help="draw an existing map (a path, or a shipped map such as Env3.txt)")
    cs460.add_flag(mode, "make_maps", action="store_true", help="regenerate Env1.txt..Env5.txt with the fixed seeds")
    cs460.add_flag(parser, "seed", type=cs460.nonnegative_int, default=0, help="seed for --num_obstacles (default 0)")
    cs460.add_flag(parser, "out", default="environment.txt", metavar="FILE", help="map file written by --num_obstacles")
    cs460.add_flag(parser, "out_dir", default=".", metavar="DIR", help="folder for --make_maps (default: working directory)")
    cs460.add_flag(parser, "show", action="store_true", help="also open the figure in a window")
    args = parser.parse_args(cs460.normalise_argv(argv))
    cs460.use_backend(args.show)

    if args.make_maps:
        for path in make_maps(args.out_dir):
            env = scene_from_file(path)
            png = visualize_scene(env, path.with_suffix(".png"), f"{path.stem}: {len(env)} obstacles", args.show)
            print(f"wrote {path.resolve()} ({len(env)} obstacles) and {png}")
        return 0
    if args.show_map:
        env = cs460.load_map_or_exit(parser, args.show_map)
        name = Path(args.show_map).stem
        png = visualize_scene(env, f"{name}.png", f"{name}: {len(env)} obstacles", args.show)
        print(f"{name}: {len(env)} obstacles; figure saved to {png}")
        return 0
    count = args.num_obstacles if args.num_obstacles is not None else 5
    if count > MAX_OBSTACLES:
        parser.error(f"--num_obstacles must be at most {MAX_OBSTACLES}, got {count}")
    try:
        env = generate_environment(count, np.random.default_rng(args.seed))
    except RuntimeError as error:
        print(f"environments.py: error: {error}; try fewer obstacles", file=sys.stderr)
        return 1
    path = scene_to_file(env, args.out, header=f"{count} obstacle(s), seed {args.seed}")
    png = visualize_scene(env, path.with_suffix(".png"), f"{path.stem}: {count} obstacles", args.show)
    print(f"wrote {path.resolve()} ({count} obstacles); figure saved to {png}")
    return 0


if __name__ == "__main__":
    from robot_3r_description import startup  # Ctrl+C and a closed pipe end quietly
    sys.exit(startup.run_main(lambda: main))
