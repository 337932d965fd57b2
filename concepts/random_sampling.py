#!/usr/bin/env python3
"""Uniform random sampling of configurations inside the joint limits (lab manual §2.1.1).

Each joint value is drawn independently from the continuous uniform distribution on the joint's
range.  The limits define an *open* interval (lo, hi): the boundary configurations are not part of
the C-space the planners use (coll_det.py rejects them).  ``numpy.random.Generator.uniform`` draws
from the half-open [lo, hi), and lo + (hi − lo)·u is rounded to a float, so a draw can land exactly
on lo and, by rounding, even on hi.  The guard in :func:`sample_config` therefore rejects any sample
that is not strictly inside and draws again (Question 1), with a bounded number of attempts so an
empty interval is an error and not an endless loop.
"""

from __future__ import annotations

import sys

import lab2r  # first: it checks the environment (project_env)
import numpy as np


EXAMPLES = """\
examples (run from concepts/):
  python3 random_sampling.py
  python3 random_sampling.py --n 3 --num_samples 10 --seed 7
  python3 random_sampling.py --joint_limits " -np.pi" np.pi
"""


class SamplingError(RuntimeError):
    """No sample strictly inside the limits after the allowed number of attempts."""


def sample_config(rng, n=2, joint_limits=lab2r.JOINT_LIMITS, max_attempts=1000, report=print):
    """A configuration of ``n`` joints drawn uniformly from the open box (lo, hi)^n.

    ``rng`` is a ``numpy.random.Generator``.  Out-of-bounds draws are reported and redrawn.
    """
    low, high = joint_limits
    for _attempt in range(max_attempts):
        q = rng.uniform(low, high, size=n)
        if np.all((low < q) & (q < high)):  # strict: the limits bound an open interval
            return q
        report(f"Sample config out of bounds: [{low:.2f}, {high:.2f}]!\nResampling...")
    raise SamplingError(f"no sample strictly inside ({low}, {high}) after {max_attempts} attempts")


def main(argv=None) -> int:
    parser = lab2r.LabArgumentParser(prog="random_sampling.py", description=__doc__, epilog=EXAMPLES)
    parser.add_argument("--n", type=lab2r.int_at_least(1, 1000), default=2, help="number of joints (default 2)")
    parser.add_argument("--joint_limits", type=lab2r.angle_type, nargs=2, default=list(lab2r.JOINT_LIMITS),
                        metavar=("LOW", "HIGH"),
                        help='limits in rad, the same for every joint (default " -np.pi/2" np.pi/2)')
    parser.add_argument("--num_samples", type=lab2r.int_at_least(1, 1000000), default=5,
                        help="how many configurations to draw (default 5)")
    parser.add_argument("--seed", type=lab2r.int_at_least(0), default=lab2r.SEED, help="random seed (default 42)")
    args = parser.parse_lab_args(argv)
    lab2r.check_common(parser, args)
    low, high = args.joint_limits
    if np.nextafter(low, high) >= high:
        parser.error(f"--joint_limits: no number lies strictly between {low} and {high}")
    rng = np.random.default_rng(args.seed)
    for _ in range(args.num_samples):
        q = sample_config(rng, args.n, args.joint_limits)
        print("Sampled config: [" + " ".join(f"{value:.4f}" for value in q) + "]")
    return 0


if __name__ == "__main__":
    from robot_3r_description import startup  # Ctrl+C and a closed pipe end quietly
    sys.exit(startup.run_main(lambda: main))
