"""PRM for the freeBody and the arm (report section 4), on the planning core's ``PRM``.

Kavraki, Svestka, Latombe & Overmars, "Probabilistic roadmaps for path planning in high-dimensional
configuration spaces", IEEE T-RA 12(4), 1996.  The steps, as the core names them
(``robot_3r_planners.core.prm``):

1. sample    draw a batch of uniform configurations and keep the collision-free ones (start and
             goal are vertices 0 and 1 of the roadmap; both are checked first)
2. connect   link every new vertex to its ``--k`` nearest vertices, found with a scipy cKDTree in the
             robot's metric (the heading / the arm's angles are periodic coordinates of the tree, so
             neighbours across +-pi are found), when the straight edge is free at ``--resolution``
3. query     A* over the roadmap from start to goal, heuristic = metric distance to the goal
             (admissible: no path is shorter than the straight distance)

Batches of ``--batch`` samples are added until the roadmap connects start and goal, ``--samples``
samples have been drawn (default 5000, the report's), or ``--time_limit`` seconds have passed.

Examples (from concepts/; both flag spellings work)::

    python prm.py -robot freeBody -start 0 0 0 -goal 16 10 0 -map Env3.txt
    python prm.py --robot arm --start 2 0 --goal -1.2 0.7 --map Env4.txt
"""

from __future__ import annotations

import math
import sys

import cs460  # first: it checks the environment (project_env)
import numpy as np

from robot_3r_planners.core import PRM



def make_planner(setup: cs460.Setup, seed: int, k: int = 10, batch: int = 500, connection: str = "k_nearest",
                 radius: float = 1.0) -> PRM:
    """The core PRM configured for one of the assignment's problems."""
    return PRM(setup.problem, setup.primitives, rng=seed, connection=connection, k=k, radius=radius, batch_size=batch,
               stop_at_first_solution=True)


def roadmap_edges(planner: PRM) -> np.ndarray:
    """(E, 2, d) configuration pairs of the roadmap's edges (each once)."""
    pairs = [(v, w) for v, links in enumerate(planner.adjacency) for w, _ in links if v < w]
    if not pairs:
        return np.zeros((0, 2, planner.states.shape[1]))
    pairs = np.asarray(pairs)
    return np.stack([planner.states[pairs[:, 0]], planner.states[pairs[:, 1]]], axis=1)


def main(argv=None) -> int:
    parser = cs460.make_parser(
        "prm.py",
        "Probabilistic roadmap (uniform samples, k nearest neighbours from a KD-tree, A* query) for the "
        "freeBody or the arm on a map; prints the path and its length; saves the roadmap (PNG) and the "
        "path animation (GIF) in the working directory.",
        "examples:\n"
        "  python prm.py -robot freeBody -start 0 0 0 -goal 16 10 0 -map Env3.txt\n"
        "  python prm.py --robot arm --start 2 0 --goal -1.2 0.7 --map Env4.txt --no_animation\n"
        "exit status: 0 path found, 1 no path within the limits, 2 usage error",
    )
    cs460.add_problem_flags(parser, robots=("freeBody", "arm"), goal_rad=0.0)
    cs460.add_flag(parser, "samples", type=cs460.positive_int, default=5000, metavar="N",
                   help="most samples drawn in all (default 5000)")
    cs460.add_flag(parser, "batch", type=cs460.positive_int, default=500, metavar="N",
                   help="samples added per roadmap growth step (default 500)")
    cs460.add_flag(parser, "k", type=cs460.positive_int, default=10, help="neighbours per vertex (default 10)")
    cs460.add_flag(parser, "connection", choices=("k_nearest", "star", "radius"), default="k_nearest",
                   help="k_nearest (fixed k), star (PRM*: k = e (1 + 1/d) ln n) or radius (all within --radius)")
    cs460.add_flag(parser, "radius", type=cs460.positive_float, default=2.0, help="connection radius for --connection radius")
    cs460.add_flag(parser, "time_limit", type=cs460.positive_float, default=60.0, metavar="S",
                   help="wall-clock limit in seconds (default 60)")
    args = parser.parse_args(cs460.normalise_argv(argv))
    cs460.use_backend(args.show)

    setup = cs460.setup_problem(parser, args)
    planner = make_planner(setup, args.seed, args.k, args.batch, args.connection, args.radius)

    def line(batch: int) -> str:
        return (f"Batch {batch}: roadmap of {len(planner.states)} vertices and {planner.num_edges} edges "
                f"({planner.samples_drawn} samples drawn)")

    printer = cs460.ProgressPrinter(1, line)
    max_batches = math.ceil(args.samples / args.batch)
    result = planner.solve(cs460.termination_for(max_batches, args.time_limit, printer))
    if printer.last != result.iterations:
        print(line(result.iterations))
    status = cs460.report_result(setup, result, "PRM")
    cs460.write_outputs(args, "prm", setup, result, roadmap_edges(planner), nodes=planner.states)
    return status


if __name__ == "__main__":
    from robot_3r_description import startup  # Ctrl+C and a closed pipe end quietly
    sys.exit(startup.run_main(lambda: main))
