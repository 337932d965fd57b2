"""Collision checking with the Separating Axis Theorem (report section 3).

Random poses of the freeBody (x, y, theta uniform in the world) or the arm (two uniform angles; base
at (10, 10)) are tested against every obstacle of a map.  For each pair of rectangles (the body, or
one arm link, against one obstacle) the SAT tries the edge normals of both as separating axes:
project both sets of corners on the axis; if the two intervals do not overlap on at least one axis,
the pair is apart, otherwise it collides (:func:`cs460.polygons_overlap`, the report's procedure).
The planners use the same test batched over many poses at once (:func:`cs460.separated`); this
script runs both and stops with an error if they ever disagree.

The figure draws colliding poses red (and outlines the obstacles they hit in red), free poses green.

Examples::

    python collision_checking.py                                   # both robots on Env1..Env5
    python collision_checking.py -robot freeBody -map Env3.txt
    python collision_checking.py --robot arm --map Env4.txt --num_poses 10 --seed 7
"""

from __future__ import annotations

import sys
import zlib
from pathlib import Path

import cs460  # first: it checks the environment (project_env)
import numpy as np



def check_poses(robot: cs460.Robot, obstacles, poses) -> np.ndarray:
    """(N, M) bool: pose i overlaps obstacle j, pair by pair with the report's SAT procedure."""
    hits = np.zeros((len(poses), len(obstacles)), dtype=bool)
    obstacle_corners = [o.corners() for o in obstacles]
    for i, q in enumerate(poses):
        robot_corners = robot.footprint_corners(q)
        for j, corners in enumerate(obstacle_corners):
            hits[i, j] = any(cs460.polygons_overlap(part, corners) for part in robot_corners)
    return hits


def plot_poses(robot, obstacles, poses, hits, filename, title, show=False):
    import matplotlib.pyplot as plt
    from matplotlib.patches import Polygon

    fig, ax = plt.subplots(figsize=(5.5, 5.5))
    cs460.setup_workspace_axes(ax, title)
    cs460.draw_obstacles(ax, obstacles)
    for j in np.flatnonzero(hits.any(axis=0)):
        ax.add_patch(Polygon(obstacles[j].corners(), closed=True, fill=False, edgecolor="tab:red", linewidth=1.5))
    for q, colliding in zip(poses, hits.any(axis=1)):
        cs460.draw_robot(ax, robot, q, color="tab:red" if colliding else "tab:green", alpha=0.85)
    if isinstance(robot, cs460.Arm):
        ax.plot(*robot.base, "ko", markersize=4)
    ax.plot([], [], "s", color="tab:red", label="colliding")
    ax.plot([], [], "s", color="tab:green", label="free")
    ax.legend(loc="upper right", fontsize=8)
    fig.tight_layout()
    return cs460.finish_figure(fig, filename, show)


def main(argv=None) -> int:
    parser = cs460.make_parser(
        "collision_checking.py",
        "Check random poses of the freeBody and/or the arm against a map's obstacles with the "
        "Separating Axis Theorem; print each pose's result and save a colour-coded figure per map and robot.",
        "examples:\n"
        "  python collision_checking.py                              # both robots, Env1..Env5, 10 poses each\n"
        "  python collision_checking.py -robot freeBody -map Env3.txt\n"
        "  python collision_checking.py --robot arm --map Env4.txt Env5.txt --seed 7",
    )
    cs460.add_flag(parser, "robot", choices=("freeBody", "arm", "both"), default="both", help="robot (default both)")
    cs460.add_flag(parser, "map", nargs="+", default=None, metavar="FILE",
                   help="map file(s) (default: the shipped Env1.txt..Env5.txt)")
    cs460.add_flag(parser, "num_poses", type=cs460.positive_int, default=10, metavar="N", help="poses per run (default 10)")
    cs460.add_flag(parser, "seed", type=cs460.nonnegative_int, default=0, help="seed of the random poses; a map and robot get the same poses whatever else runs (default 0)")
    cs460.add_flag(parser, "show", action="store_true", help="also open the figures in windows")
    args = parser.parse_args(cs460.normalise_argv(argv))
    cs460.use_backend(args.show)

    maps = args.map or [f"Env{i}.txt" for i in range(1, 6)]
    robots = ("freeBody", "arm") if args.robot == "both" else (args.robot,)
    loaded = [(name, cs460.load_map_or_exit(parser, name)) for name in maps]
    for map_name, obstacles in loaded:
        for robot_name in robots:
            robot = cs460.make_robot(robot_name)
            # one generator per (map, robot), so a map's poses do not depend on which others are run
            rng = np.random.default_rng([args.seed, zlib.crc32(f"{Path(map_name).name}/{robot_name}".encode())])
            poses = robot.sample(rng, args.num_poses)
            hits = check_poses(robot, obstacles, poses)
            batched = cs460.CollisionChecker(robot, obstacles).collisions(poses)
            if not np.array_equal(hits, batched):  # the two SAT implementations must agree
                print("collision_checking.py: internal error: batched SAT disagrees with the pairwise SAT", file=sys.stderr)
                return 1
            stem = Path(map_name).stem
            print(f"{stem}, {robot_name}: {int(hits.any(axis=1).sum())} of {len(poses)} poses collide")
            for i, (q, row) in enumerate(zip(poses, hits), start=1):
                which = ", ".join(f"#{j + 1}" for j in np.flatnonzero(row))
                print(f"  pose {i:2d} {cs460.format_config(q)}: " + (f"collides with obstacle {which}" if which else "free"))
            png = plot_poses(robot, obstacles, poses, hits, f"collision_{stem}_{robot_name}.png",
                             f"{stem}: {robot_name}, red = colliding, green = free", args.show)
            print(f"  figure saved to {png}")
    return 0


if __name__ == "__main__":
    from robot_3r_description import startup  # Ctrl+C and a closed pipe end quietly
    sys.exit(startup.run_main(lambda: main))
