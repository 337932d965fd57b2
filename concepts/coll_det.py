#!/usr/bin/env python3
"""Collision detection for the planar 2R arm against a rectangle or a circle (lab manual §2.1.2).

Each link is a segment (base → elbow, elbow → tip).  The rectangle check answers the binary
question "does a link come within the margin of the rectangle?"; the circle check also reports the
minimum distance from the links to the circle's centre, as the manual prints it
("Min. dist to obstacle"), and the clearance to the circle's edge.
"""

from __future__ import annotations

import sys

import lab2r  # first: it checks the environment (project_env)
import numpy as np

from robot_3r_description.expr import angle_type

EXAMPLES = """\
examples (run from concepts/):
  python3 coll_det.py --link_lengths 1.0 1.0 --config np.pi/6 np.pi/4 \\
      --obstacle_type "rect" --rect_params 0.05 1.25 0.75 0.9 --verbose true
  python3 coll_det.py --config np.pi/6 2*np.pi/5 --obstacle_type circle --circ_params 0.425 1.625 0.5303
  python3 coll_det.py --config 5*np.pi/12 " -np.pi/4" --obstacle_type circle

Angles accept np.pi/6, 2*np.pi/5, 5pi/12, pi/3, π/3 and plain numbers; quote a negative one with a
leading space (" -np.pi/4") or write it as -np.pi/4.  A configuration must lie strictly inside the
joint limits (an open interval); otherwise the script prints "Joint angles out of bounds" and exits 1.
A link collides when it comes within --margin metres of the obstacle (default 0.055 m, the lab's
EPS_OBS; 0 is the exact intersection test).
"""


def build_parser():
    parser = lab2r.LabArgumentParser(prog="coll_det.py", description=__doc__, epilog=EXAMPLES)
    lab2r.add_arm_flags(parser)
    parser.add_argument("--config", type=angle_type, nargs=2, default=[np.pi / 6, np.pi / 4],
                        metavar=("THETA1", "THETA2"), help="configuration to check in rad (default np.pi/6 np.pi/4)")
    parser.add_argument("--M", type=lab2r.int_at_least(2, 100000), default=lab2r.M_GRID,
                        help="samples per joint for the --remediate scan (default 100)")
    lab2r.add_obstacle_flags(parser, lab2r.RECT_OBS)
    lab2r.bool_flag(parser, "--verbose", True, "also print each link's distance and the margin used")
    lab2r.add_figure_flags(parser, save_default=False, show_default=True)
    lab2r.bool_flag(parser, "--remediate", False,
                    "print, per joint, the collision-free range nearest to the requested angle "
                    "(the other joint held fixed, scanned at --M values in (-pi, pi))")
    return parser


def _colour(text, code):
    return f"\033[{code}m{text}\033[0m" if sys.stdout.isatty() else text


def format_q(q) -> str:
    return "[" + " ".join(f"{value:.4f}" for value in q) + "]"


def free_range_around(obstacle, q, joint, link_lengths, margin, samples):
    """Collision-free interval of joint ``joint`` (the other joint held at q) nearest to q[joint].

    The joint is scanned at ``samples`` values in the open interval (−π, π); the free samples form
    runs, and the run containing q[joint] (or else the closest one) is returned, None if all collide.
    """
    values = np.linspace(-np.pi, np.pi, samples + 2)[1:-1]
    configurations = np.tile(np.asarray(q, dtype=float), (samples, 1))
    configurations[:, joint] = values
    free = ~lab2r.in_collision(obstacle, configurations, link_lengths, margin)
    if not free.any():
        return None
    # Runs of consecutive free samples: starts where free switches on, ends where it switches off.
    padded = np.concatenate([[False], free, [False]]).astype(int)
    starts = np.flatnonzero(np.diff(padded) == 1)
    ends = np.flatnonzero(np.diff(padded) == -1) - 1
    gaps = np.maximum(values[starts] - q[joint], 0) + np.maximum(q[joint] - values[ends], 0)
    best = int(np.argmin(gaps))
    return (values[starts[best]], values[ends[best]])


def main(argv=None) -> int:
    parser = build_parser()
    args = parser.parse_lab_args(argv)
    lab2r.check_common(parser, args)
    obstacle = lab2r.make_obstacle(args)
    q = np.array(args.config)
    low, high = args.joint_limits

    if args.remediate:
        ranges = [free_range_around(obstacle, q, joint, args.link_lengths, args.margin, args.M) for joint in (0, 1)]
        text = " and ".join(
            ("none" if r is None else f"[{r[0]:.2f}, {r[1]:.2f}]") + f" for theta{joint + 1}"
            for joint, r in enumerate(ranges))
        print(_colour(f"Recommended joint limits to avoid collision: {text}", "93"))

    # The joint limits bound an open interval: a configuration on the boundary is outside Q.
    if not np.all((low < q) & (q < high)):
        print(_colour(f"Joint angles out of bounds: [{low:.2f}, {high:.2f}]!", "91"))
        return 1

    distances = lab2r.link_distances(obstacle, q, args.link_lengths)[0]
    collides = bool(np.min(distances) <= args.margin)
    if collides:
        print(_colour(f"Collision with {obstacle.label} obstacle at q={format_q(q)}!", "91"))
    else:
        print(_colour(f"No collision with {obstacle.label} obstacle at q={format_q(q)}", "92"))
    if obstacle.kind == "circle":
        centre = lab2r.link_distances(obstacle, q, args.link_lengths, centre=True)[0]
        print(f"Min. dist to obstacle: {np.min(centre):.4f} m")
    if args.verbose:
        if obstacle.kind == "circle":
            edge = np.min(centre) - obstacle.r
            where = (f"the clearance to its edge is {edge:.4f} m" if edge >= 0
                     else f"a link reaches {-edge:.4f} m inside its edge")
            print(f"  (from the links to the circle's centre; radius {obstacle.r} m, so {where})")
        print(f"  link 1: {distances[0]:.4f} m, link 2: {distances[1]:.4f} m from the {obstacle.describe()}; "
              f"a link within {args.margin} m collides")

    if args.save_fig or args.show_fig:
        figure = plot(obstacle, q, args, collides)
        stem = f"wksp_{obstacle.kind}_{'coll' if collides else 'nocoll'}"
        lab2r.finish_figures({stem: figure}, args)
    return 0


def plot(obstacle, q, args, collides):
    plt = lab2r.pyplot()
    from matplotlib.patches import Circle, FancyBboxPatch

    figure, ax = plt.subplots(figsize=(7, 7))
    state = "collision" if collides else "no collision"
    lab2r.setup_workspace_axes(ax, args.link_lengths,
                               f"2R arm at q = {format_q(q)} rad: {state}", obstacle)
    lab2r.draw_obstacle(ax, obstacle)
    if args.margin > 0:  # the obstacle grown by the margin: a link entering it collides
        style = dict(fill=False, linestyle="--", edgecolor="black", alpha=0.6, label=f"margin {args.margin} m")
        if obstacle.kind == "rect":
            ax.add_patch(FancyBboxPatch((obstacle.x, obstacle.y), obstacle.width, obstacle.height,
                                        boxstyle=f"round,pad={args.margin}", **style))
        else:
            ax.add_patch(Circle((obstacle.cx, obstacle.cy), obstacle.r + args.margin, **style))
    lab2r.draw_arm(ax, q, args.link_lengths, color=lab2r.INVALID_PATH_COLOR if collides else None, label="arm")
    if obstacle.kind == "circle":
        points = lab2r.forward_kinematics(q, args.link_lengths)[0]
        centre = np.array([obstacle.cx, obstacle.cy])
        best = None
        for a, b in ((points[0], points[1]), (points[1], points[2])):
            t = np.clip(np.dot(centre - a, b - a) / np.dot(b - a, b - a), 0, 1)
            closest = a + t * (b - a)
            if best is None or np.linalg.norm(closest - centre) < np.linalg.norm(best - centre):
                best = closest
        ax.plot([centre[0], best[0]], [centre[1], best[1]], ":", color="black",
                label=f"min. dist {np.linalg.norm(best - centre):.4f} m")
    ax.legend(loc="lower left")
    return figure


if __name__ == "__main__":
    from robot_3r_description import startup  # Ctrl+C and a closed pipe end quietly
    sys.exit(startup.run_main(lambda: main))
