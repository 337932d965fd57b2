#!/usr/bin/env python3
"""The cost of an edge between two C-space samples (lab manual §2.3, equation (1)).

The cost of moving from q_1 to q_2 is their Euclidean distance in C-space::

    ||q_1 - q_2||_2 = sqrt( sum_i (q_1,i - q_2,i)^2 )          computed as np.linalg.norm(q_1 - q_2)

The manual's snippet computes ``np.linalg.norm([q_1, q_2])`` instead.  That stacks the two samples
into a 2 × n array and returns its Frobenius norm, sqrt(||q_1||² + ||q_2||²): how far *both*
samples are from q = 0, not from each other.  It is not a distance: it is not zero when
q_1 == q_2 (the first axiom of a metric fails), and it changes when both samples are shifted by
the same amount, so it says nothing about how far apart they are.  This script prints both so the
difference is visible.
"""

from __future__ import annotations

import sys

import lab2r  # first: it checks the environment (project_env)
import numpy as np


EXAMPLES = """\
examples (run from concepts/):
  python3 tree_cost.py
  python3 tree_cost.py --num_pairs 5 --seed 3
  python3 tree_cost.py --n 3 --joint_limits " -np.pi" np.pi
"""


def edge_cost(q_1, q_2) -> float:
    """Euclidean C-space distance ||q_1 - q_2||_2 (the manual's equation (1))."""
    return float(np.linalg.norm(np.asarray(q_1, dtype=float) - np.asarray(q_2, dtype=float)))


def stacked_norm(q_1, q_2) -> float:
    """What ``np.linalg.norm([q_1, q_2])`` returns: sqrt(||q_1||² + ||q_2||²) (not a distance)."""
    return float(np.linalg.norm([q_1, q_2]))


def main(argv=None) -> int:
    parser = lab2r.LabArgumentParser(prog="tree_cost.py", description=__doc__, epilog=EXAMPLES)
    parser.add_argument("--n", type=lab2r.int_at_least(1, 1000), default=2, help="number of joints (default 2)")
    parser.add_argument("--joint_limits", type=lab2r.angle_type, nargs=2, default=list(lab2r.JOINT_LIMITS),
                        metavar=("LOW", "HIGH"), help='limits in rad (default " -np.pi/2" np.pi/2)')
    parser.add_argument("--num_pairs", type=lab2r.int_at_least(1, 1000000), default=3,
                        help="how many pairs of samples to draw (default 3)")
    parser.add_argument("--seed", type=lab2r.int_at_least(0), default=lab2r.SEED, help="random seed (default 42)")
    args = parser.parse_lab_args(argv)
    lab2r.check_common(parser, args)
    rng = np.random.default_rng(args.seed)
    low, high = args.joint_limits

    def show(q):
        return "[" + " ".join(f"{value:.4f}" for value in q) + "]"

    for _ in range(args.num_pairs):
        q_1 = rng.uniform(low, high, size=args.n)
        q_2 = rng.uniform(low, high, size=args.n)
        print(f"q_1 = {show(q_1)}, q_2 = {show(q_2)}")
        print(f"  Cost ||q_1 - q_2||: {edge_cost(q_1, q_2):.4f}")
        print(f"  np.linalg.norm([q_1, q_2]): {stacked_norm(q_1, q_2):.4f}  (not a distance)")
    q = rng.uniform(low, high, size=args.n)
    print(f"Same sample twice, q_1 = q_2 = {show(q)}: the cost is {edge_cost(q, q):.4f}, but "
          f"np.linalg.norm([q_1, q_2]) = {stacked_norm(q, q):.4f} = sqrt(||q_1||^2 + ||q_2||^2), "
          f"the size of the samples, not the distance between them.")
    return 0


if __name__ == "__main__":
    from robot_3r_description import startup  # Ctrl+C and a closed pipe end quietly
    sys.exit(startup.run_main(lambda: main))
