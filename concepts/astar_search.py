#!/usr/bin/env python3
"""A* search on the C-grid of the planar 2R arm (lab manual §2.2).

The C-space inside the joint limits is discretised into M × M cells, cell (i, j) being the
configuration (θ[i], θ[j]) with θ = linspace(lo, hi, M).  A cell is an obstacle when the arm
collides there (a link within --margin metres of the obstacle).  A* (robot_3r_planners.core.astar:
a heap ordered by f = g + h, a closed set, lazy deletion of stale entries) then finds a minimum-cost
route of free cells: 4-connected moves of unit cost (each cell a square of side 1) and the Manhattan
heuristic, which never overestimates, so the first time the goal is popped its cost is optimal.
The cost is the number of moves, i.e. the cells of the route except the start.
"""

from __future__ import annotations

import sys

import lab2r  # first: it checks the environment (project_env)
import numpy as np

from robot_3r_planners.core.astar import astar, free_components

EXAMPLES = """\
examples (run from concepts/):
  python3 astar_search.py --start_idxs 33 33 --goal_idxs 89 10
  python3 astar_search.py --start_idxs 33 33 --goal_idxs 48 68            # goal in collision
  python3 astar_search.py --start_idxs 33 33 --goal_idxs 48 68 --check_collision False
  python3 astar_search.py --start_idxs 10 89 --goal_idxs 99 10 --rect_params 0.25 0.0 1.75 0.75

Why the first route differs from the manual's (100 cells, cost 99):
  The original script grew the rectangle by applying its tolerance 0.055 to the dimensionless
  Liang-Barsky clip parameters (overlap when u1 - 0.055 <= u2 + 0.055), so how far a link was kept
  from the rectangle depended on the link's length and direction instead of being a distance.  Here
  a link collides when its exact distance to the obstacle is at most --margin metres (default 0.055,
  the lab's number used as the distance it was meant to be).  For start (33, 33) and goal (89, 10)
  that gives a route of 98 cells and cost 97; --margin 0 (exact intersection) gives 94 cells and
  cost 93.  The default query (20, 50) -> (78, 50) costs 154 here (156 in the original).  The
  colliding goal (48, 68), the invalid cost-50 path with --check_collision False and the failure of
  Question 4 are the same as in the manual.

Exit code 0 when a route is found, 1 when none is (the reason is printed), 2 for bad arguments.
"""

# Cell codes of the grid figure (lab5 utils/params.py).
FREE, OBSTACLE, CLOSED, OPEN, START, GOAL, PATH = range(7)


def build_parser():
    parser = lab2r.LabArgumentParser(prog="astar_search.py", description=__doc__, epilog=EXAMPLES)
    lab2r.add_arm_flags(parser)
    parser.add_argument("--start_idxs", type=int, nargs=2, default=[20, 50], metavar=("I", "J"),
                        help="start cell indices (default 20 50)")
    parser.add_argument("--goal_idxs", type=int, nargs=2, default=[78, 50], metavar=("I", "J"),
                        help="goal cell indices (default 78 50)")
    parser.add_argument("--M", type=lab2r.int_at_least(2, 1000), default=lab2r.M_GRID,
                        help="grid cells per joint, 2..1000 (default 100)")
    lab2r.add_obstacle_flags(parser, lab2r.RECT_OBS_ASTAR)
    parser.add_argument("--connectivity", type=int, choices=(4, 8), default=4,
                        help="4: moves along one joint, cost 1, Manhattan heuristic (the manual's); "
                             "8: diagonal moves too, cost sqrt(2), octile heuristic (default 4)")
    lab2r.bool_flag(parser, "--verbose", True, "print every cell of the route")
    lab2r.add_figure_flags(parser, save_default=False, show_default=True)
    lab2r.bool_flag(parser, "--check_collision", True,
                    "treat colliding cells as obstacles; false searches the bare grid (the route may be invalid)")
    return parser


def check_indices(parser, args):
    for flag in ("start_idxs", "goal_idxs"):
        cell = getattr(args, flag)
        if any(not 0 <= index < args.M for index in cell):
            parser.error(f"--{flag}: cell indices must lie in 0..{args.M - 1}, got {cell[0]} {cell[1]}")


def explain_disconnection(obstacle, args, occupied, start, goal) -> str:
    """Why a free goal cannot be reached: start and goal lie in different free regions of the grid."""
    labels, count = free_components(occupied, diagonal=args.connectivity == 8)
    sizes = ", ".join(str(int((labels == k).sum())) for k in range(1, count + 1))
    low, high = args.joint_limits
    text = (f"The start cell {start} and the goal cell {goal} are both free but lie in different connected "
            f"regions of the free C-grid ({count} regions of {sizes} cells): the C-obstacle cuts the grid "
            f"from edge to edge, and within the joint limits ({low:.2f}, {high:.2f}) rad there is no way "
            f"around it (the joints stop at their limits, the grid does not wrap around).")
    # The same configurations over the full turn of both joints, where the grid does wrap around.
    cells = 2 * args.M
    full_theta = np.linspace(-np.pi, np.pi, cells, endpoint=False)
    _theta, full = lab2r.cspace_grid(obstacle, args.link_lengths, (-np.pi, np.pi - 2 * np.pi / cells), cells,
                                     args.margin)
    theta = lab2r.joint_grid(args.joint_limits, args.M)

    def nearest(cell):
        return tuple(int(np.argmin(np.abs(np.angle(np.exp(1j * (full_theta - theta[i])))))) for i in cell)

    full_start, full_goal = nearest(start), nearest(goal)
    if not (full[full_start] or full[full_goal]):
        full_labels, _ = free_components(full, diagonal=args.connectivity == 8, wrap=True)
        if full_labels[full_start] == full_labels[full_goal]:
            text += (" With the joints free to turn all the way round (-pi, pi] the two configurations "
                     "would be connected: it is the joint limits that block the way.")
    return text


def main(argv=None) -> int:
    parser = build_parser()
    args = parser.parse_lab_args(argv)
    lab2r.check_common(parser, args)
    check_indices(parser, args)
    obstacle = lab2r.make_obstacle(args)
    theta, occupied = lab2r.cspace_grid(obstacle, args.link_lengths, args.joint_limits, args.M, args.margin)
    start, goal = tuple(args.start_idxs), tuple(args.goal_idxs)
    searched = occupied if args.check_collision else np.zeros_like(occupied)
    result = astar(searched, start, goal, diagonal=args.connectivity == 8)

    exit_code = 0
    if result.found:
        print(f"The route found covers {len(result.path)} grid cells.")
        if args.verbose:
            for i, j in result.path:
                print(f"  Cell: (i, j) = ({i}, {j}) -> (theta1, theta2) = ({theta[i]:.2f}, {theta[j]:.2f}) rad")
        cost = f"{result.cost:.0f}" if args.connectivity == 4 else f"{result.cost:.3f}"
        print(f"Minimum cost from start to goal: {cost}")
        print(f"A* closed {result.expanded} cells and put {int(result.opened.sum())} on the open list "
              f"(of {occupied.size}); collision margin {args.margin} m.")
        if not args.check_collision:
            bad = sum(bool(occupied[cell]) for cell in result.path)
            if bad:
                print(f"Warning: collision checking is off and {bad} of the route's cells are in collision: "
                      f"the path is invalid.")
    else:
        exit_code = 1
        if result.message.startswith(("Start", "Goal")):
            print(f"{result.message} No path found!")
        else:
            print("No path found!")
            print(explain_disconnection(obstacle, args, occupied, start, goal))

    if args.save_fig or args.show_fig:
        lab2r.finish_figures(plot(obstacle, theta, occupied, result, start, goal, args), args)
    return exit_code


def plot(obstacle, theta, occupied, result, start, goal, args):
    plt = lab2r.pyplot()
    from matplotlib.colors import ListedColormap

    kind = obstacle.kind
    route_color = lab2r.VALID_PATH_COLOR
    if result.found and any(occupied[cell] for cell in result.path):
        route_color = lab2r.INVALID_PATH_COLOR
    route = np.array(result.path) if result.found else np.empty((0, 2), dtype=int)
    q_route = theta[route] if len(route) else np.empty((0, 2))
    figures = {}

    # Workspace: the arm along the route (a few snapshots) and the tool's trace.
    figure, ax = plt.subplots(figsize=(7, 7))
    lab2r.setup_workspace_axes(ax, args.link_lengths, "A* route in the workspace", obstacle)
    lab2r.draw_obstacle(ax, obstacle)
    if len(q_route):
        for q in q_route[:: max(1, len(q_route) // 8)]:
            lab2r.draw_arm(ax, q, args.link_lengths, color=route_color, alpha=0.25, linewidth=2)
        tips = lab2r.forward_kinematics(q_route, args.link_lengths)[:, 2]
        ax.plot(tips[:, 0], tips[:, 1], "-", color=lab2r.PATH_COLOR, linewidth=2, label="tool path")
    lab2r.draw_arm(ax, theta[list(start)], args.link_lengths, label="start")
    lab2r.draw_arm(ax, theta[list(goal)], args.link_lengths, color="green", label="goal")
    ax.legend(loc="lower left")
    figures[f"astar_path_{kind}"] = figure

    # C-space in radians with the route.
    figure, ax = plt.subplots(figsize=(7, 7))
    lab2r.draw_cspace(ax, theta, occupied, "C-space with the A* route")
    if len(q_route):
        ax.plot(q_route[:, 0], q_route[:, 1], "-", color=route_color, linewidth=3, label="route")
    ax.plot(*theta[list(start)], "o", color="red", markersize=10, label="start")
    ax.plot(*theta[list(goal)], "s", color="blue", markersize=10, label="goal")
    ax.legend(loc="lower left")
    figures[f"cspace_with_route_{kind}"] = figure

    # The grid A* searched: obstacles, closed and open sets, the route.
    codes = np.where(occupied, OBSTACLE, FREE)
    if result.closed is not None:
        codes[result.opened & ~occupied] = OPEN
        codes[result.closed & ~occupied] = CLOSED
    for cell in result.path or []:
        codes[cell] = PATH
    codes[start], codes[goal] = START, GOAL
    colors = ["white", lab2r.OBSTACLE_COLOR, "#cfe8ff", "#ffe9a8", "red", "blue", route_color]
    figure, ax = plt.subplots(figsize=(7, 7))
    ax.imshow(codes.T, origin="lower", cmap=ListedColormap(colors), vmin=0, vmax=len(colors) - 1,
              interpolation="nearest")
    ax.set_xlabel("i (theta1 cell)")
    ax.set_ylabel("j (theta2 cell)")
    ax.set_title("C-grid: obstacle gray, closed light blue, open yellow, route")
    figures[f"grid_with_route_{kind}"] = figure
    return figures


if __name__ == "__main__":
    from robot_3r_description import startup  # Ctrl+C and a closed pipe end quietly
    sys.exit(startup.run_main(lambda: main))
