"""RRT* for the freeBody and the arm (report section 5), on the planning core's ``RRTStar``.

Karaman & Frazzoli, "Sampling-based algorithms for optimal motion planning", IJRR 2011
(arXiv:1105.1186).  The steps of one iteration, as the core names them
(``robot_3r_planners.core.rrt_star``):

1. sample            q_rand, uniform, or the goal with probability ``--goal_bias``
2. nearest           q_nearest = argmin_v d(v, q_rand)
3. steer             q_new = q_nearest moved toward q_rand by at most ``--step_size``
4. choose_parent     among the vertices within r(n) of q_new, the one with the least cost-to-come
                     cost(v) + d(v, q_new) over a free edge ("finds the best parent instead of just
                     the closest"); falls back to q_nearest's edge like the report
5. add               q_new joins the tree
6. rewire            a neighbour v with cost(q_new) + d(q_new, v) < cost(v) and a free edge gets
                     q_new as parent; the change is pushed down v's subtree (the report's "update all
                     the descendant costs")
7. try_connect_goal  q_new within the step of the goal and a free edge: a goal path; the best one is
                     re-read every iteration, so rewiring shortens it too

The radius shrinks as the tree grows: r(n) = min(gamma (ln n / n)^(1/d), step), with
gamma = 1.1 (2 (1 + 1/d) mu(X) / zeta_d)^(1/d) from the C-space measure mu(X) by default
(``--gamma`` sets gamma directly, the report's tuning parameter).  The search keeps improving until
``--max_iter`` iterations (default 1000, as in the report) or ``--time_limit`` seconds.

Examples (from concepts/; both flag spellings work)::

    python rrt_star.py -robot freeBody -start 2.5 1 0 -goal 17.5 17.5 0 -goal_rad 0.1 -map Env3.txt
    python rrt_star.py --robot arm --start 0 0 --goal -1.7 1 --goal_rad 0.1 --map Env4.txt
"""

from __future__ import annotations

import sys

import cs460  # first: it checks the environment (project_env)
from robot_3r_planners.core import RRTStar



def make_planner(setup: cs460.Setup, seed: int, step_size: float | None = None, goal_bias: float = 0.05,
                 gamma: float | None = None, first_solution: bool = False) -> RRTStar:
    """The core RRT* configured for one of the assignment's problems."""
    step = step_size or setup.robot.default_step_size
    radius = dict(radius_rule="lab", connect_circle_dist=gamma) if gamma else dict(radius_rule="gamma")
    return RRTStar(setup.problem, setup.primitives, rng=seed, expand_dist=step,
                   use_goal_biased_sampling=goal_bias > 0, goal_sample_rate=goal_bias, goal_noise_sigma=0.0,
                   search_until_max_iter=not first_solution, **radius)


def main(argv=None) -> int:
    parser = cs460.make_parser(
        "rrt_star.py",
        "RRT* (asymptotically optimal RRT: best parent within a shrinking radius, rewiring) for the "
        "freeBody or the arm on a map; prints progress, the path and its length; saves the tree (PNG) "
        "and the path animation (GIF) in the working directory.",
        "examples:\n"
        "  python rrt_star.py -robot freeBody -start 2.5 1 0 -goal 17.5 17.5 0 -goal_rad 0.1 -map Env3.txt\n"
        "  python rrt_star.py --robot arm --start 0 0 --goal -1.8 -1.8 --goal_rad 0.1 --map Env4.txt --no_animation\n"
        "exit status: 0 path found, 1 no path within the limits, 2 usage error",
    )
    cs460.add_problem_flags(parser, robots=("freeBody", "arm"))
    cs460.add_flag(parser, "max_iter", type=cs460.positive_int, default=1000, metavar="N", help="iterations (default 1000)")
    cs460.add_flag(parser, "time_limit", type=cs460.positive_float, default=60.0, metavar="S",
                   help="wall-clock limit in seconds (default 60)")
    cs460.add_flag(parser, "step_size", type=cs460.positive_float, default=None, metavar="ETA",
                   help="longest tree edge (default freeBody 2.0, arm 0.5 rad)")
    cs460.add_flag(parser, "goal_bias", type=cs460.probability, default=0.05, metavar="P",
                   help="probability of sampling the goal (default 0.05)")
    cs460.add_flag(parser, "gamma", type=cs460.positive_float, default=None,
                   help="radius constant: r(n) = min(gamma (ln n / n)^(1/d), step) (default: from the C-space measure)")
    cs460.add_flag(parser, "first_solution", action="store_true", help="stop at the first path (plain RRT behaviour)")
    cs460.add_flag(parser, "progress_every", type=cs460.nonnegative_int, default=100, metavar="N",
                   help="print progress every N iterations (0: never; default 100)")
    args = parser.parse_args(cs460.normalise_argv(argv))
    cs460.use_backend(args.show)

    setup = cs460.setup_problem(parser, args)
    planner = make_planner(setup, args.seed, args.step_size, args.goal_bias, args.gamma, args.first_solution)
    printer = cs460.ProgressPrinter(args.progress_every, cs460.tree_progress(planner, setup.problem.goal))
    result = planner.solve(cs460.termination_for(args.max_iter, args.time_limit, printer))
    status = cs460.report_result(setup, result, "RRT*")
    if result.solved:
        print(f"rewires: {result.rewires}; first path after {result.iterations_first_solution} iterations "
              f"({result.time_first_solution:.3f} s), length {result.cost_first_solution:.3f}; final length {result.cost:.3f}")
    cs460.write_outputs(args, "rrt_star", setup, result, cs460.tree_edges(planner.tree))
    return status


if __name__ == "__main__":
    from robot_3r_description import startup  # Ctrl+C and a closed pipe end quietly
    sys.exit(startup.run_main(lambda: main))
