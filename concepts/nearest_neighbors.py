"""k nearest configurations by linear search (report section 2), with each robot's metric.

* freeBody, C-space R^2 x S^1: d = sqrt(dx^2 + dy^2 + (0.5 wrap(dtheta))^2), Euclidean position plus
  the wrapped heading difference weighted by one half (orientation counts half as much as position).
* arm, C-space the torus S^1 x S^1: d = sqrt(wrap(dt1)^2 + wrap(dt2)^2).

wrap(a) = (a + pi) mod 2 pi - pi, the report's rule: two angles near +pi and -pi are close.  The
metric is the planners' (``cs460.Robot.distance`` = the core Space's), so what this script shows is
what PRM/RRT/RRT* use.

Linear search: compute the distance from the query to every configuration (one vectorised
expression), then sort; k smallest first (a stable sort keeps file order on ties).

Examples::

    python nearest_neighbors.py                                  # the report's figure 6 (arm)
    python nearest_neighbors.py --robot freeBody --target 0.5 0.5 0.79 --k 3
    python nearest_neighbors.py --robot arm --target 3.13 0.5 --k 2   # wrap-around: finds -3.10 0.50
"""

from __future__ import annotations

import sys
from pathlib import Path

import cs460  # first: it checks the environment (project_env)
import numpy as np
from robot_3r_description.safe_yaml import InputFileError, read_text_file


DEFAULT_CONFIGS = {"freeBody": "config1.txt", "arm": "config2arm.txt"}
DEFAULT_TARGETS = {"freeBody": (0.5, 0.5, 0.79), "arm": (0.79, 1.04)}


class ConfigFileError(ValueError):
    """A configurations file that cannot be read (one-line message naming the line)."""


def load_configurations(filename, robot: cs460.Robot) -> np.ndarray:
    """One configuration a line (numbers separated by spaces or commas, parentheses allowed, ``#``
    comments); every line must have the robot's number of values."""
    path = Path(filename)
    try:
        text = read_text_file(path, max_bytes=cs460.MAX_TEXT_FILE_BYTES)
    except InputFileError as error:
        raise ConfigFileError(str(error)) from None
    rows = []
    for number, line in enumerate(text.splitlines(), start=1):
        body = line.split("#", 1)[0].replace("(", " ").replace(")", " ").replace(",", " ").split()
        if not body:
            continue
        if not all(cs460.ASCII_NUMBER.fullmatch(v) for v in body):
            raise ConfigFileError(f"{path.name} line {number}: not a number in {line.strip()[:80]!r}")
        values = [float(v) for v in body]
        if len(values) != robot.dim or not np.all(np.isfinite(values)):
            raise ConfigFileError(f"{path.name} line {number}: expected {robot.dim} finite values "
                                  f"({' '.join(robot.labels)}) for {robot.name}, got {line.strip()[:80]!r}")
        rows.append(values)
    if not rows:
        raise ConfigFileError(f"{path.name}: no configurations")
    return np.array(rows, dtype=float)


def nearest_neighbors(robot: cs460.Robot, target, configs, k: int):
    """Indices and distances of the ``k`` configurations nearest to ``target`` (linear search)."""
    configs = np.atleast_2d(np.asarray(configs, dtype=float))
    distances = robot.distance(configs, np.asarray(target, dtype=float))
    order = np.argsort(distances, kind="stable")[:k]
    return order, distances[order]


def plot_neighbors(robot, target, configs, neighbours, filename, show=False):
    """Workspace figure (and the C-space torus for the arm): query red, neighbours green, others grey."""
    import matplotlib.pyplot as plt

    others = [i for i in range(len(configs)) if i not in set(neighbours.tolist())]
    if isinstance(robot, cs460.Arm):
        fig, (ax_c, ax) = plt.subplots(1, 2, figsize=(10, 5))
        ax_c.scatter(configs[others, 0], configs[others, 1], c="0.6", label="configurations")
        ax_c.scatter(configs[neighbours, 0], configs[neighbours, 1], c="tab:green", label="nearest")
        q = robot.canonical(target)
        ax_c.scatter([q[0]], [q[1]], c="tab:red", marker="*", s=150, label="query")
        ax_c.set_xlim(-np.pi, np.pi)
        ax_c.set_ylim(-np.pi, np.pi)
        ax_c.set_aspect("equal")
        ax_c.set_xlabel("theta1 (rad)")
        ax_c.set_ylabel("theta2 (rad)")
        ax_c.set_title("C-space (a torus: opposite edges meet)", fontsize=9)
        ax_c.legend(fontsize=8, loc="lower left")
        ax.set_xlim(10 - 4, 10 + 4)
        ax.set_ylim(10 - 4, 10 + 4)
        ax.set_aspect("equal")
        ax.set_xlabel("x (m)")
        ax.set_ylabel("y (m)")
    else:
        fig, ax = plt.subplots(figsize=(6, 6))
        lo = np.minimum(configs[:, :2].min(axis=0), np.asarray(target)[:2]) - 1.0
        hi = np.maximum(configs[:, :2].max(axis=0), np.asarray(target)[:2]) + 1.0
        side = float(max(hi - lo))
        ax.set_xlim(lo[0], lo[0] + side)
        ax.set_ylim(lo[1], lo[1] + side)
        ax.set_aspect("equal")
        ax.set_xlabel("x (m)")
        ax.set_ylabel("y (m)")
    for i in others:
        cs460.draw_robot(ax, robot, configs[i], color="0.7", alpha=0.5)
    for i in neighbours:
        cs460.draw_robot(ax, robot, configs[i], color="tab:green", alpha=0.8)
    cs460.draw_robot(ax, robot, target, color="tab:red", alpha=0.9)
    ax.set_title(f"query {cs460.format_config(target)}: red; {len(neighbours)} nearest: green", fontsize=9)
    fig.tight_layout()
    return cs460.finish_figure(fig, filename, show)


def main(argv=None) -> int:
    parser = cs460.make_parser(
        "nearest_neighbors.py",
        "Find the k configurations nearest to a query by linear search, with the robot's metric "
        "(freeBody: position + half-weighted wrapped heading; arm: wrapped angles on the torus), print "
        "them and plot query and neighbours.",
        "examples:\n"
        "  python nearest_neighbors.py                      # arm, query 0.79 1.04, k 3, maps/config2arm.txt\n"
        "  python nearest_neighbors.py -robot freeBody -target 2.0 0.5 1.04 -k 3\n"
        "  python nearest_neighbors.py --robot arm --target 3.13 0.5 --k 2 --configs maps/config2arm.txt",
    )
    cs460.add_flag(parser, "robot", choices=("freeBody", "arm"), default="arm", help="robot (default arm)")
    cs460.add_flag(parser, "target", nargs="+", type=cs460.angle_type, default=None, metavar="V",
                   help="query configuration: freeBody x y theta | arm theta1 theta2 "
                        "(default: the report's query for the robot)")
    cs460.add_flag(parser, "k", type=cs460.positive_int, default=3, help="number of neighbours (default 3)")
    cs460.add_flag(parser, "configs", default=None, metavar="FILE",
                   help="configurations file, one per line (default maps/config1.txt for freeBody, "
                        "maps/config2arm.txt for arm; a bare name is also looked up in concepts/maps/)")
    cs460.add_flag(parser, "out", default=None, metavar="PNG", help="figure file (default nearest_<robot>.png)")
    cs460.add_flag(parser, "show", action="store_true", help="also open the figure in a window")
    args = parser.parse_args(cs460.normalise_argv(argv))
    cs460.use_backend(args.show)

    robot = cs460.make_robot(args.robot)
    target = np.asarray(args.target if args.target is not None else DEFAULT_TARGETS[args.robot], dtype=float)
    if len(target) != robot.dim:
        parser.error(f"--target takes {robot.dim} values for {robot.name} ({' '.join(robot.labels)}), got {len(target)}")
    name = args.configs or DEFAULT_CONFIGS[args.robot]
    path = next((p for p in (Path(name), cs460.CONFIGS_DIR / name) if p.exists()), None)
    if path is None:
        parser.error(f"configurations file {name!r} not found (looked in the working directory and {cs460.CONFIGS_DIR})")
    try:
        configs = load_configurations(path, robot)
    except (ConfigFileError, UnicodeDecodeError) as error:
        parser.error(str(error))
    k = min(args.k, len(configs))
    indices, distances = nearest_neighbors(robot, target, configs, k)
    print(f"Query: {cs460.format_config(target)} ({robot.name}, {len(configs)} configurations in {path.name})")
    print("Nearest configurations: [" + ", ".join(cs460.format_config(configs[i]) for i in indices) + "]")
    for rank, (i, d) in enumerate(zip(indices, distances), start=1):
        print(f"  {rank}. {cs460.format_config(configs[i])}  distance {d:.4f}")
    png = plot_neighbors(robot, target, configs, indices, args.out or f"nearest_{robot.name}.png", args.show)
    print(f"figure saved to {png}")
    return 0


if __name__ == "__main__":
    from robot_3r_description import startup  # Ctrl+C and a closed pipe end quietly
    sys.exit(startup.run_main(lambda: main))
