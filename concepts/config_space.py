#!/usr/bin/env python3
"""Estimate and plot the C-obstacle set Q_obs of the planar 2R arm (lab manual §2.1.3).

The C-space (θ1, θ2) inside the joint limits is discretised into M × M configurations (cell
centres ``linspace(lo, hi, M)`` per joint); each one is checked against the obstacle with the
collision test of coll_det.py, all at once.  The colliding cells approximate Q_obs, the rest
Q_free.  Left: the workspace with the arm at --thetas; right: Q_obs with --thetas marked.
"""

from __future__ import annotations

import sys

import lab2r  # first: it checks the environment (project_env)
import numpy as np

from robot_3r_description.expr import angle_type

EXAMPLES = """\
examples (run from concepts/):
  python3 config_space.py --link_lengths 1.0 1.0 --thetas np.pi/6 np.pi/4 \\
      --joint_limits " -np.pi/2" np.pi/2 --rect_params 0.05 1.25 0.75 0.9
  python3 config_space.py --thetas -np.pi/3 np.pi/4 --obstacle_type circle --M 200
  python3 config_space.py --link_lengths 0.5 0.45 --rect_params 0.05 1.25 0.75 0.9   # Question 3(b)

The figure is saved as cspace_obs_rect.png (or cspace_obs_circle.png) in the working directory
(--save_fig false to skip) and shown when a display is available (--show_fig false to skip).
"""


def build_parser():
    parser = lab2r.LabArgumentParser(prog="config_space.py", description=__doc__, epilog=EXAMPLES)
    lab2r.add_arm_flags(parser)
    parser.add_argument("--thetas", type=angle_type, nargs=2, default=[np.pi / 6, np.pi / 4],
                        metavar=("THETA1", "THETA2"),
                        help="configuration to draw and mark, rad (default np.pi/6 np.pi/4)")
    parser.add_argument("--M", type=lab2r.int_at_least(2, 2000), default=lab2r.M_GRID,
                        help="grid resolution: configurations per joint, 2..2000 (default 100)")
    lab2r.add_obstacle_flags(parser, lab2r.RECT_OBS)
    lab2r.add_figure_flags(parser, save_default=True, show_default=True)
    return parser


def main(argv=None) -> int:
    parser = build_parser()
    args = parser.parse_lab_args(argv)
    lab2r.check_common(parser, args)
    obstacle = lab2r.make_obstacle(args)
    theta, occupied = lab2r.cspace_grid(obstacle, args.link_lengths, args.joint_limits, args.M, args.margin)
    count = int(occupied.sum())
    print(f"Q_obs estimate for the {obstacle.describe()}: {count} of {args.M}x{args.M} configurations "
          f"collide ({100 * count / occupied.size:.1f} %), margin {args.margin} m")
    if count == 0:
        print("Q_obs is empty: no configuration within the joint limits brings a link near the obstacle.")
    q = np.array(args.thetas)
    low, high = args.joint_limits
    inside = bool(np.all((low < q) & (q < high)))
    state = "in Q_obs" if lab2r.in_collision(obstacle, q, args.link_lengths, args.margin)[0] else "in Q_free"
    print(f"q = [{q[0]:.4f}, {q[1]:.4f}] is {state}" + ("" if inside else " (outside the joint limits)"))
    if args.save_fig or args.show_fig:
        lab2r.finish_figures({f"cspace_obs_{obstacle.kind}": plot(obstacle, theta, occupied, q, args)}, args)
    return 0


def plot(obstacle, theta, occupied, q, args):
    plt = lab2r.pyplot()
    figure, (ax_w, ax_c) = plt.subplots(1, 2, figsize=(14, 7))
    lab2r.setup_workspace_axes(ax_w, args.link_lengths, "Workspace W", obstacle)
    lab2r.draw_obstacle(ax_w, obstacle, label="O")
    lab2r.draw_arm(ax_w, q, args.link_lengths, label="arm at q")
    ax_w.legend(loc="lower left")
    lab2r.draw_cspace(ax_c, theta, occupied, r"C-space Q: $Q_{obs}$ in gray")
    ax_c.plot(q[0], q[1], "o", color=lab2r.PATH_COLOR, markersize=10, label="q")
    ax_c.legend(loc="lower left")
    return figure


if __name__ == "__main__":
    from robot_3r_description import startup  # Ctrl+C and a closed pipe end quietly
    sys.exit(startup.run_main(lambda: main))
