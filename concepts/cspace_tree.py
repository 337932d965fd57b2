#!/usr/bin/env python3
"""Random C-space trees and paths for the planar 2R arm (lab manual §2.3 and §2.4).

The tree is grown by the planning core's RRT* (robot_3r_planners.core.rrt_star.RRTStar, the same
one the ROS planners use) over the 2R arm's C-space: joint limits as bounds, the collision test of
coll_det.py as validity check, and edges checked every --path_resolution rad.  Each iteration runs
the steps named in the manual: sample (the goal itself with probability --goal_sample_rate, else
uniform) → nearest → steer by at most --expand_dist → choose the cheapest collision-free parent
among the neighbours within r(n) = min(γ (ln n / n)^(1/d), η), γ = --connect_circle_dist →
add → rewire → try to connect to the goal.

The cost of a node is its cost-to-come: the sum of the Euclidean C-space lengths
‖q_i − q_parent‖ of the edges from the root (the manual's equation (1)).

Without --generate_path every one of the --max_iter iterations grows the tree; with it the search
stops at the first connection to the goal and prints the path.
"""

from __future__ import annotations

import sys

import lab2r  # first: it checks the environment (project_env)
import numpy as np

from robot_3r_description.expr import angle_type
from robot_3r_planners.core import PlanningProblem, RRTStar, RRTStarSettings, euclidean_space, iteration_limit
from robot_3r_planners.core import make_primitives

EXAMPLES = """\
examples (run from concepts/):
  python3 cspace_tree.py --qstart " -np.pi/6" " -np.pi/6" --qgoal 2*np.pi/5 " -2*np.pi/5" --max_iter 150
  python3 cspace_tree.py --qstart " -np.pi/6" " -np.pi/6" --qgoal 2*np.pi/5 " -2*np.pi/5" \\
      --max_iter 150 --generate_path --show_costs
  python3 cspace_tree.py --qstart np.pi/4 np.pi/4 --qgoal " -np.pi/6" " -np.pi/6" --max_iter 150
  python3 cspace_tree.py --qstart " -5*np.pi/12" " -np.pi/6" --qgoal 2*np.pi/5 " -2*np.pi/5" \\
      --generate_path --max_iter 30

The tree is random but reproducible: the same --seed gives the same tree.  The counts differ from
the manual's (96 nodes, depth 17, ...), which came from another random number stream and the
original's RRT* (whose rewire step was faulty); the behaviour the questions ask about is the same.
"""


def build_parser():
    parser = lab2r.LabArgumentParser(prog="cspace_tree.py", description=__doc__, epilog=EXAMPLES)
    parser.add_argument("--qstart", type=angle_type, nargs=2, default=[0.0, 0.0], metavar=("THETA1", "THETA2"),
                        help="start configuration (tree root) in rad (default 0 0)")
    parser.add_argument("--qgoal", type=angle_type, nargs=2, default=[np.pi / 6, np.pi / 4],
                        metavar=("THETA1", "THETA2"), help="goal configuration in rad (default np.pi/6 np.pi/4)")
    lab2r.add_arm_flags(parser)
    parser.add_argument("--obstacle_type", choices=("rect", "circle"), default="rect",
                        help="obstacle shape (default rect)")
    parser.add_argument("--obstacle_params", type=lab2r.finite_float, nargs="+", default=None, metavar="P",
                        help=f"rect: x y width height; circle: cx cy r, in m "
                             f"(default {lab2r.fmt(lab2r.RECT_OBS)} or {lab2r.fmt(lab2r.CIRC_OBS)})")
    parser.add_argument("--margin", type=lab2r.nonnegative_float, default=lab2r.EPS_OBS,
                        help=f"clearance margin in m (default {lab2r.EPS_OBS})")
    parser.add_argument("--expand_dist", type=lab2r.positive_float, default=0.3,
                        help="longest tree edge a steer step makes, rad (default 0.3)")
    parser.add_argument("--path_resolution", type=lab2r.positive_float, default=0.1,
                        help="edges are collision-checked every this many rad (default 0.1)")
    parser.add_argument("--max_iter", type=lab2r.int_at_least(0, 1000000), default=100,
                        help="number of iterations (default 100)")
    parser.add_argument("--connect_circle_dist", type=lab2r.positive_float, default=20.0,
                        help="gamma of the neighbour radius r(n) = min(gamma (ln n/n)^(1/2), expand_dist) (default 20)")
    parser.add_argument("--goal_sample_rate", type=lab2r.finite_float, default=0.3,
                        help="probability of sampling the goal itself, in [0, 1] (default 0.3)")
    parser.add_argument("--seed", type=lab2r.int_at_least(0), default=lab2r.SEED, help="random seed (default 42)")
    parser.add_argument("--M", type=lab2r.int_at_least(2, 1000), default=lab2r.M_WKSP,
                        help="C-obstacle grid cells per joint in the plot (default 50)")
    parser.add_argument("--show_costs", action="store_true", help="print the tree costs and label the nodes")
    parser.add_argument("--generate_path", action="store_true", help="stop at the first path to the goal and print it")
    parser.add_argument("--connect_start_to_goal", action="store_true",
                        help="first try the straight edge start -> goal (off, as in the manual, so the tree grows)")
    parser.add_argument("--verbose", action="store_true", help="also print the planner's summary line")
    lab2r.add_figure_flags(parser, save_default=False, show_default=True)
    return parser


def make_obstacle(parser, args):
    expected = 4 if args.obstacle_type == "rect" else 3
    if args.obstacle_params is None:
        params = lab2r.RECT_OBS if expected == 4 else lab2r.CIRC_OBS
    else:
        params = args.obstacle_params
        if len(params) != expected:
            parser.error(f"--obstacle_params: a {args.obstacle_type} takes {expected} numbers, got {len(params)}")
    if expected == 4 and not (params[2] > 0 and params[3] > 0):
        parser.error(f"--obstacle_params: width and height must be > 0, got {lab2r.fmt(params)}")
    if expected == 3 and not params[2] > 0:
        parser.error(f"--obstacle_params: radius must be > 0, got {lab2r.fmt(params)}")
    return lab2r.Rect(*params) if expected == 4 else lab2r.Circle(*params)


def tree_metadata(tree):
    """(live vertex indices, their depths, their costs-to-come)."""
    alive = np.flatnonzero(tree.nn.alive)
    depth = np.zeros(tree.slots, dtype=int)
    for vertex in alive:  # parents are added before their children, so one pass in index order works
        parent = tree.parent[vertex]
        depth[vertex] = 0 if parent < 0 else depth[parent] + 1
    return alive, depth[alive], tree.cost[alive]


def main(argv=None) -> int:
    parser = build_parser()
    args = parser.parse_lab_args(argv)
    lab2r.check_common(parser, args)
    if not 0.0 <= args.goal_sample_rate <= 1.0:
        parser.error(f"--goal_sample_rate must lie in [0, 1], got {args.goal_sample_rate}")
    obstacle = make_obstacle(parser, args)
    low, high = args.joint_limits
    qstart, qgoal = np.array(args.qstart), np.array(args.qgoal)
    for name, q in (("Start", qstart), ("Goal", qgoal)):
        if not np.all((low <= q) & (q <= high)):
            print(f"{name} configuration [{q[0]:.3f}, {q[1]:.3f}] is out of bounds: [{low:.2f}, {high:.2f}]!")
            return 1
    for name, q in (("Start", qstart), ("Goal", qgoal)):
        if lab2r.in_collision(obstacle, q, args.link_lengths, args.margin)[0]:
            print(f"{name} configuration is in collision!")
            return 1

    space = euclidean_space([low, low], [high, high])

    def valid_batch(states):
        return ~lab2r.in_collision(obstacle, states, args.link_lengths, args.margin)

    primitives = make_primitives(space, valid_batch=valid_batch, resolution=args.path_resolution)
    problem = PlanningProblem(start=qstart, goal=qgoal, lower=space.lower, upper=space.upper)
    settings = RRTStarSettings(
        expand_dist=args.expand_dist,
        radius_rule="lab",
        connect_circle_dist=args.connect_circle_dist,
        use_goal_biased_sampling=True,
        goal_sample_rate=args.goal_sample_rate,
        goal_noise_sigma=0.0,  # the exact goal, as in the manual
        search_until_max_iter=not args.generate_path,  # build the whole tree unless a path is asked for
        stop_at_lower_bound=False,
        connect_start_to_goal=args.connect_start_to_goal,
    )
    planner = RRTStar(problem, primitives, settings, rng=args.seed)
    result = planner.solve(iteration_limit(args.max_iter))
    alive, depths, costs = tree_metadata(planner.tree)

    print("---  Tree Metadata ---")
    print(f"Total nodes in tree: {len(alive)}")
    print(f"Maximum tree depth: {int(depths.max())}")
    if args.show_costs:
        print(f"Total tree cost: {costs.sum():.3f}")
        print(f"Average node cost: {costs.mean():.3f}")
    path = None
    if args.generate_path:
        if result.solved:
            path = result.path
            print("Path found: Yes")
            print(f"Path length: {len(path)} waypoints")
            print(f"Path cost: {result.cost:.3f}")
            print("-" * 23)
            print("Path waypoints:")
            for index, q in enumerate(path):
                print(f"Waypoint {index}: [{q[0]:.3f}, {q[1]:.3f}]")
        else:
            print(f"No path found. (after {result.iterations} iterations; try a larger --max_iter)")
    if args.verbose:
        print(result.summary())

    if args.save_fig or args.show_fig:
        stem = "cspace_tree_path" if args.generate_path else "cspace_tree"
        lab2r.finish_figures({stem: plot(obstacle, planner.tree, alive, costs, path, qstart, qgoal, args)}, args)
    return 0


def plot(obstacle, tree, alive, costs, path, qstart, qgoal, args):
    plt = lab2r.pyplot()
    from matplotlib.collections import LineCollection

    theta, occupied = lab2r.cspace_grid(obstacle, args.link_lengths, args.joint_limits, args.M, args.margin)
    figure, ax = plt.subplots(figsize=(9, 9))
    lab2r.draw_cspace(ax, theta, occupied, "C-space tree" + (" and path" if path is not None else ""))
    states = tree.states
    edges = [(states[tree.parent[v]], states[v]) for v in alive if tree.parent[v] >= 0]
    if edges:
        ax.add_collection(LineCollection(edges, colors="green", linewidths=1.5, label="tree edges"))
    ax.plot(states[alive, 0], states[alive, 1], "o", color="black", markersize=3, label="nodes")
    if args.show_costs:
        for vertex, cost in zip(alive, costs):
            ax.annotate(f"{cost:.2f}", states[vertex], fontsize=6, xytext=(2, 2), textcoords="offset points")
    if path is not None:
        ax.plot(path[:, 0], path[:, 1], "-", color=lab2r.PATH_COLOR, linewidth=4, label="path")
    ax.plot(*qstart, "o", color="red", markersize=12, label="start")
    ax.plot(*qgoal, "s", color="blue", markersize=12, label="goal")
    ax.legend(loc="lower left")
    return figure


if __name__ == "__main__":
    from robot_3r_description import startup  # Ctrl+C and a closed pipe end quietly
    sys.exit(startup.run_main(lambda: main))
