#!/usr/bin/env python3
"""Point-to-point cubic joint trajectory for the 3R arm (lab manual §4.1).

q(t) = a_0 + a_1 t + a_2 t² + a_3 t³ per joint, with the coefficients solved from q(0) = q0,
q'(0) = 0, q(tf) = qf, q'(tf) = 0 by numpy.linalg.solve (robot_3r_description.polynomial).  The
velocity q'(t) = a_1 + 2 a_2 t + 3 a_3 t² is a parabola; its extremum is where the acceleration
2 a_2 + 6 a_3 t vanishes, t* = −a_2 / (3 a_3), which for rest-to-rest motion is tf/2, with the peak
velocity 3 (qf − q0) / (2 tf) (Question 8).  The plot shows position and velocity of each joint,
with the --numpoints sampled points on the curves.
"""

from __future__ import annotations

import sys

import lab2r  # first: it checks the environment (project_env)
import numpy as np

from robot_3r_description.polynomial import PolynomialSegment

EXAMPLES = """\
examples (run from concepts/):
  python3 cubic_trajectory.py --numpoints 50 --tf 6.0
  python3 cubic_trajectory.py --tf 8            # Question 8: peaks at t = 4 s
  python3 cubic_trajectory.py --q0 0 0 0 --qf np.pi/2 " -np.pi/4" 1 --tf 5
"""


def peak_velocities(segment):
    """Time and value of each joint's extreme velocity from the coefficients (in local time τ = t − t0)."""
    c = segment.coefficients  # rows: powers 0..3 of τ, columns: joints
    times = np.empty(c.shape[1])
    for joint in range(c.shape[1]):
        if c[3, joint] != 0.0:
            tau = -c[2, joint] / (3.0 * c[3, joint])  # root of the acceleration 2 c_2 + 6 c_3 τ
        else:  # no motion (q0 == qf): the velocity is 0 throughout
            tau = 0.0
        times[joint] = segment.t0 + min(max(tau, 0.0), segment.tf - segment.t0)
    values = np.array([segment.velocity(t)[0, joint] for joint, t in enumerate(times)])
    return times, values


def main(argv=None) -> int:
    parser = lab2r.LabArgumentParser(prog="cubic_trajectory.py", description=__doc__, epilog=EXAMPLES)
    parser.add_argument("--numpoints", type=lab2r.int_at_least(2, 1000000), default=100,
                        help="number of points sampled on [0, tf] (default 100)")
    parser.add_argument("--tf", type=lab2r.positive_float, default=8.0, help="final time in s (default 8.0)")
    parser.add_argument("--q0", type=lab2r.angle_type, nargs=3, default=[0.0, 0.5, 1.0], metavar="Q",
                        help="start configuration in rad (default 0.0 0.5 1.0)")
    parser.add_argument("--qf", type=lab2r.angle_type, nargs=3, default=[1.0, 1.0, 0.5], metavar="Q",
                        help="final configuration in rad (default 1.0 1.0 0.5)")
    lab2r.add_figure_flags(parser, save_default=False, show_default=True)
    args = parser.parse_lab_args(argv)

    segment = PolynomialSegment.cubic(q0=np.array(args.q0), qf=np.array(args.qf), t0=0.0, tf=args.tf)
    samples = segment.sample(args.numpoints)
    times, values = peak_velocities(segment)
    print(f"Cubic trajectory q0 = {args.q0} -> qf = {args.qf} in tf = {args.tf:g} s, {len(samples)} points")
    for joint, (t, v) in enumerate(zip(times, values), start=1):
        print(f"Joint {joint}: peak velocity {v:.5g} rad/s at t = {t:.4g} s")
    if args.save_fig or args.show_fig:
        lab2r.finish_figures({"cubic_trajectory": plot(segment, samples, times, values, args)}, args)
    return 0


def plot(segment, samples, peak_times, peak_values, args):
    plt = lab2r.pyplot()
    dense = np.linspace(segment.t0, segment.tf, 400)
    figure, (ax_q, ax_v) = plt.subplots(2, 1, figsize=(9, 8), sharex=True)
    colors = ("tab:blue", "tab:orange", "tab:green")
    for joint in range(segment.coefficients.shape[1]):
        label = f"joint {joint + 1}"
        ax_q.plot(dense, segment.position(dense)[:, joint], color=colors[joint], label=label)
        ax_q.plot(samples.times, samples.positions[:, joint], ".", color=colors[joint], markersize=5)
        ax_v.plot(dense, segment.velocity(dense)[:, joint], color=colors[joint], label=label)
        ax_v.plot(samples.times, samples.velocities[:, joint], ".", color=colors[joint], markersize=5)
        ax_v.plot(peak_times[joint], peak_values[joint], "x", color="black", markersize=9)
    ax_q.set_ylabel("position (rad)")
    ax_v.set_ylabel("velocity (rad/s)")
    ax_v.set_xlabel("t (s)")
    ax_q.set_title("Cubic Polynomial Joint Trajectory for a 3R Robot")
    for ax in (ax_q, ax_v):
        ax.grid(True, alpha=0.3)
        ax.legend(loc="best")
    return figure


if __name__ == "__main__":
    from robot_3r_description import startup  # Ctrl+C and a closed pipe end quietly
    sys.exit(startup.run_main(lambda: main))
