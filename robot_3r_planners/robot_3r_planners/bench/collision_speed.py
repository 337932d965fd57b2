"""How many configurations per second the 3R collision checker handles: batched vs a plain loop.

Three ways to check the same seeded random configurations (uniform in the joint limits):

batched        ``ArmCollisionChecker.valid(Q)``: batched FK + AABB / separating-axis / exact box
               distance stages on numpy arrays (collision.py).
fcl-distance   the lab's "proximity" checker: per configuration, FK, then one python-fcl signed
               distance query per (link, obstacle) pair, invalid if below the clearance; plus
               fcl.collide for the self-collision pairs.
fcl-collide    the cheapest python-fcl loop: fcl.collide per pair, the clearance margin ignored
               (what a loop costs even when it answers an easier question).

Each is run repeatedly for about ``--seconds`` and reported as configurations/s with its ratio to
the batched path. Also printed: how often fcl-distance disagrees with the batched (exact) answer,
which is python-fcl's box-distance error near the margin (fcl issue #508), the batched
throughput for small batches (the size of one edge), where numpy's per-call overhead dominates,
and edges/s near obstacles of the plain edge check (states at 0.1 rad) and of the refined one
(``motions_valid``, see collision.py), with how many of their accepted edges fail at 0.01 rad.

Targets (issue 2): on one core, batched ≥ 10x the plain loop (~7 k configurations/s); aim for
≥ 200 k configurations/s in the dense scene. Timings depend on the machine and its load: this script
prints numbers and ratios, tests never assert them.
"""
from __future__ import annotations

import argparse
import sys
import time

import numpy as np

from robot_3r_description.cli_types import OneLineArgumentParser
from robot_3r_description.cli_types import nonnegative_float as _non_negative_float
from robot_3r_description.cli_types import nonnegative_int as _non_negative_int
from robot_3r_description.cli_types import positive_float as _positive_float
from robot_3r_description.cli_types import positive_int as _positive_int

EPILOG = """examples:
  bench_collision                          both lab scenes, 20000 configurations, ~2 s per row
  bench_collision --scene dense --n 50000 --seconds 5
  bench_collision --scene my_scene.yaml --clearance 0.05 --batch-sizes 1 10 100
  bench_collision --scene dense --edges 1000   plain vs refined edge checks near obstacles
"""


def build_parser() -> argparse.ArgumentParser:
    parser = OneLineArgumentParser(
        prog="bench_collision",
        description="Configurations checked per second: the batched 3R collision checker side by "
                    "side with a plain per-configuration python-fcl loop, with their ratio.",
        epilog=EPILOG, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--scene", nargs="+", default=["sparse", "dense"], metavar="SCENE",
                        help="scene names (sparse, dense) or YAML paths (default: sparse dense)")
    parser.add_argument("--n", type=_positive_int, default=20000,
                        help="random configurations per batched call (default: 20000)")
    parser.add_argument("--seconds", type=_positive_float, default=2.0,
                        help="approximate time spent on each measurement (default: 2.0)")
    parser.add_argument("--clearance", type=_non_negative_float, default=0.1,
                        help="obstacle clearance margin min_obs_dist in m (default: 0.1)")
    parser.add_argument("--seed", type=int, default=0,
                        help="seed of the numpy Generator drawing the configurations (default: 0)")
    parser.add_argument("--batch-sizes", type=_positive_int, nargs="*", default=[1, 8, 64, 512],
                        metavar="K", help="also time batched calls of these sizes (default: 1 8 64 "
                                          "512; give none to skip)")
    parser.add_argument("--edges", type=_non_negative_int, default=300, metavar="E",
                        help="also time edge checks on E random 0.05-0.3 rad edges starting 0.1-0.2 m "
                             "from an obstacle: plain (states at 0.1 rad) vs refined "
                             "(ArmCollisionChecker.motions_valid); 0 skips (default: 300)")
    parser.add_argument("--no-self-collision", action="store_true",
                        help="check obstacles and joint limits only")
    return parser


def configurations_per_second(run, count: int, seconds: float, warm_up: bool = True) -> float:
    """Configurations/s of ``run()`` (which checks ``count`` configurations): a warm-up call, then
    calls until ``seconds`` have passed (at least one). The one timing loop of the checker figures:
    this script's and robot_3r_bench's (``runner.checking_speed``)."""
    if warm_up:
        run()  # first-call allocations, caches
    done, start = 0, time.perf_counter()
    while True:
        run()
        done += count
        elapsed = time.perf_counter() - start
        if elapsed >= seconds:
            return done / elapsed


def bench_scene(scene, args, rng, out=sys.stdout) -> dict:
    """Measure one scene and print its rows; returns the figures."""
    from robot_3r_description.collision import ArmCollisionChecker, FclLoopChecker

    self_collision = not args.no_self_collision
    checker = ArmCollisionChecker(scene, clearance=args.clearance, self_collision=self_collision)
    robot = checker.robot
    qs = rng.uniform(robot.lower, robot.upper, size=(args.n, 3))
    batched = configurations_per_second(lambda: checker.valid(qs), args.n, args.seconds)
    answers = checker.valid(qs)

    loop_n = min(args.n, 2000)
    loops = {}
    disagree = 0
    for mode, clearance in (("distance", args.clearance), ("collide", 0.0)):
        loop = FclLoopChecker(scene, clearance=clearance, self_collision=self_collision, mode=mode)
        loops[mode] = configurations_per_second(lambda loop=loop: loop.valid(qs[:loop_n]), loop_n, args.seconds)
        if mode == "distance":
            disagree = int(np.count_nonzero(loop.valid(qs[:loop_n]) != answers[:loop_n]))

    name = checker.scene.name
    print(f"scene {name}: {len(checker.scene)} obstacles, {len(checker.pairs)} box pairs, "
          f"clearance {args.clearance} m, {100.0 * answers.mean():.1f} % of the configurations valid",
          file=out)
    print(f"  {'method':<34}{'configurations/s':>18}{'batched / method':>18}", file=out)
    print(f"  {'batched ArmCollisionChecker.valid':<34}{batched:>18,.0f}{1.0:>18.1f}", file=out)
    print(f"  {'plain loop, fcl signed distance':<34}{loops['distance']:>18,.0f}"
          f"{batched / loops['distance']:>18.1f}", file=out)
    print(f"  {'plain loop, fcl.collide only':<34}{loops['collide']:>18,.0f}"
          f"{batched / loops['collide']:>18.1f}", file=out)
    print(f"  fcl signed distance disagrees with the exact answer on {disagree} of {loop_n} "
          f"configurations (fcl issue #508 near the margin)", file=out)
    small = {}
    for k in args.batch_sizes:
        part = qs[:k]
        small[k] = configurations_per_second(lambda part=part: checker.valid(part), len(part), min(args.seconds, 1.0))
    if small:
        row = ", ".join(f"{k}: {rate:,.0f}/s" for k, rate in small.items())
        print(f"  batched, small calls (batch size: configurations/s): {row}", file=out)
    edges = bench_edges(checker, args, rng, out) if args.edges > 0 else None
    return {"scene": name, "batched": batched, "fcl_distance": loops["distance"],
            "fcl_collide": loops["collide"], "disagree": disagree, "small": small, "edges": edges}


def bench_edges(checker, args, rng, out=sys.stdout, resolution: float = 0.1) -> dict | None:
    """Edges/s of the plain and the refined edge check, one edge per call as RRT* mostly does, and
    how many accepted edges fail a re-check at resolution/10 (states only, at the same clearance)."""
    from robot_3r_description.collision import edge_configurations

    robot = checker.robot
    q = rng.uniform(robot.lower, robot.upper, size=(60 * args.edges, 3))
    q = q[checker.valid(q) & ~checker.valid(q, clearance=checker.min_obs_dist + 0.1)][:args.edges]
    if len(q) == 0:
        print("  edges: no configurations 0.1-0.2 m from an obstacle in this scene", file=out)
        return None
    direction = rng.normal(size=q.shape)
    direction /= np.max(np.abs(direction), axis=1, keepdims=True)
    ends = np.clip(q + rng.uniform(0.05, 0.3, (len(q), 1)) * direction, robot.lower, robot.upper)

    def plain(a, b, r=resolution):
        return bool(checker.valid(edge_configurations(a, b, r)).all())

    def run_plain():
        for a, b in zip(q, ends):
            plain(a, b)

    def run_refined():
        for a, b in zip(q, ends):
            checker.is_motion_valid(a, b, resolution)

    seconds = min(args.seconds, 1.0)
    rate_plain = configurations_per_second(run_plain, len(q), seconds)
    rate_refined = configurations_per_second(run_refined, len(q), seconds)
    accepted_plain = np.array([plain(a, b) for a, b in zip(q, ends)])
    accepted_refined = checker.motions_valid(q, ends, resolution)
    fine = np.array([plain(a, b, resolution / 10.0) for a, b in zip(q, ends)])
    print(f"  edges near obstacles ({len(q)}, one per call, {resolution} rad): plain {rate_plain:,.0f}/s, "
          f"refined {rate_refined:,.0f}/s (refined / plain {rate_refined / rate_plain:.2f}); accepted "
          f"{np.count_nonzero(accepted_plain)} / {np.count_nonzero(accepted_refined)}, failing the "
          f"{resolution / 10.0:g} rad re-check {np.count_nonzero(accepted_plain & ~fine)} / "
          f"{np.count_nonzero(accepted_refined & ~fine)}", file=out)
    return {"plain": rate_plain, "refined": rate_refined}


def main(argv=None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    from robot_3r_description.scene import SceneError, load_scene

    scenes = []
    for text in args.scene:
        try:
            scenes.append(load_scene(text))
        except SceneError as exc:
            parser.error(str(exc))
    rng = np.random.default_rng(args.seed)
    print(f"bench_collision: {args.n} random configurations per batch, seed {args.seed}, "
          f"~{args.seconds} s per measurement, numpy {np.__version__}")
    for scene in scenes:
        bench_scene(scene, args, rng)
    return 0


if __name__ == "__main__":
    sys.exit(main())
