"""Benchmark of the planning core on the lab's arm problems (prints medians and ratios to targets).

Problems
--------
P1    sparse scene, start [0, 0, 0], goal arm_ready [1.5093, 0.6072, 1.4052], clearance 0.1 m,
      edge resolution 0.1 rad. With the URDF collision origins the straight joint-space line is
      free, so the optimum is its length c* = 2.1497 rad. Targets (the first rows of docs/benchmarks.md): first path ≤ 0.1 s
      (RRT*, stop at the first path), Informed RRT* within 1 % of c* within 0.2 s (medians over
      the seeds). Measured with the planners' straight start → goal check (the default) and
      without it, when the tree has to find the path by sampling (uniform, or goal-biased with
      the lab's ε = 0.3, σ = 0.05).
DENSE dense scene (10 posts on a 0.45 m ring), start [0, 0, 0] and three goals whose end effector
      lies outside the post ring and whose straight joint-space line is blocked:
        G1 [-1.5, 1.5, 0.0]    reaching out between posts, away from the goal of the lab
        G2 [2.0, -0.75, -1.0]  the other side, arm bent down
        G3 [-3.0, -1.25, -0.5] joint 1 almost half a turn, over the back
      Target: at a 1 s budget ≥ 9/10 seeds solved, median cost ≤ OMPL's. Costs at 0.25 s, 1 s and
      5 s are reported, with OMPL's RRTstar / InformedRRTstar side by side when ``ompl`` imports.

Planner settings: the lab's defaults for P1 (η = rrts_expand_dist 0.3, r = min(20 (ln n/n)^(1/3), η),
uniform sampling); for DENSE η = 1.5 rad, the γ radius rule, goal-biased sampling ε = 0.1,
σ = 0.05, and samples drawn 64 at a time with only the collision-free ones used (``sample_free``).
The lab's settings solve few dense seeds in 1 s: see the 'lab' rows.

Timings are wall-clock on a shared machine: the load average is printed with the results, and
the iteration counts show how much work fitted into each budget.

Duration: almost every run uses its whole budget, so the run takes about the sum of the budgets
(printed at the start: about 14 minutes for the defaults, 10 seeds with OMPL; about 10 s for
``--only p1``). A progress line on stderr after each table row says how much is done and how long
the rest should take.

One JSON line per run can be written with ``--jsonl`` (OMPL benchmark property names).
"""
from __future__ import annotations

import argparse
import json
import math
import os
import platform
import sys
import time
from typing import Dict, List

import numpy as np

P1_OPTIMUM = 2.1497
DENSE_GOALS = {"G1": (-1.5, 1.5, 0.0), "G2": (2.0, -0.75, -1.0), "G3": (-3.0, -1.25, -0.5)}
DENSE_SETTINGS = dict(expand_dist=1.5, radius_rule="gamma", use_goal_biased_sampling=True,
                      goal_sample_rate=0.1, goal_noise_sigma=0.05, sample_free=True, sample_batch=64)

EPILOG = """examples:
  bench_planners                         everything, 10 seeds (about 14 minutes with OMPL)
  bench_planners --only p1 --seeds 10    the lab problem P1 only (seconds)
  bench_planners --only dense --budgets 1 --seeds 10 --jsonl runs.jsonl
"""


def _median(values) -> float:
    values = [v for v in values if not (isinstance(v, float) and math.isnan(v))]
    return float(np.median(values)) if values else math.nan


def _time_to_within(result, target: float) -> float:
    """First progress time at which the best cost was ≤ target (nan if never)."""
    for t, _, cost in result.progress:
        if cost <= target:
            return t
    return math.nan


#: Expected seconds of one P1 seed on a quiet machine: three variants, each an RRT* to its first
#: path (milliseconds with the direct check or goal bias, up to ~0.5 s uniform) and an Informed
#: RRT* run of at most 0.2 s (none with the direct check: the straight line is the optimum).
P1_SECONDS_PER_SEED = 1.0


def planned_seconds(seeds: int, budgets: List[float], goals: int, only, with_ompl: bool) -> float:
    """The run's length if every run uses its whole budget (they nearly all do: the optimising
    planners search until the budget ends, and P1's first paths take milliseconds)."""
    total = 0.0
    if only in (None, "p1"):
        total += seeds * P1_SECONDS_PER_SEED
    if only in (None, "dense"):
        per_goal = sum((2 + (2 if with_ompl else 0)) * seeds * b for b in budgets)
        if 1.0 in budgets:
            per_goal += 2 * seeds * 1.0  # the lab-settings rows, at the 1 s budget only
        total += goals * per_goal
    return total


def _minutes(seconds: float) -> str:
    return f"{seconds:.0f} s" if seconds < 90 else f"{seconds / 60:.1f} min"


class Progress:
    """Budgeted seconds done against planned, printed to stderr after each table row, so that a
    run of many minutes says where it is (stdout keeps only the tables)."""

    def __init__(self, planned: float):
        self.planned = max(planned, 1e-9)
        self.done = 0.0
        self.started = time.monotonic()

    def advance(self, seconds: float, what: str) -> None:
        self.done += seconds
        elapsed = time.monotonic() - self.started
        share = min(self.done / self.planned, 1.0)
        left = elapsed * (1.0 - share) / share if share > 0 else math.nan
        print(f"[progress] {what}: {100 * share:.0f} % done, {_minutes(elapsed)} elapsed, "
              f"about {_minutes(left)} left", file=sys.stderr, flush=True)


class Recorder:
    def __init__(self, path):
        self.file = open(path, "w") if path else None

    def write(self, experiment: str, seed: int, budget: float, result) -> None:
        if self.file is None:
            return
        row = {"experiment": experiment, "planner": result.planner, "seed": seed, "time_limit": budget,
               "time": result.time, "status": result.status.value, "solved": result.solved,
               "solution_length": result.cost if result.solved else None,
               "solution_segments": max(0, result.num_waypoints - 1), "graph_states": result.graph_states,
               "graph_motions": result.graph_motions, "iterations": result.iterations,
               "time_first_solution": None if math.isnan(result.time_first_solution) else result.time_first_solution,
               "cost_first_solution": result.cost_first_solution if result.solved else None,
               "collision_checks": result.state_checks, "motion_checks": result.motion_checks,
               "rewires": result.rewires, "progress": [list(p) for p in result.progress]}
        self.file.write(json.dumps(row) + "\n")

    def close(self):
        if self.file is not None:
            self.file.close()


def bench_p1(seeds: List[int], recorder: Recorder, progress: Progress) -> None:
    from ..arm_problem import make_arm_setup
    from ..core import InformedRRTStar, RRTStar, iteration_limit, time_limit

    setup = make_arm_setup("sparse", start=(0.0, 0.0, 0.0), goal="arm_ready", clearance=0.1, resolution=0.1)
    straight_free = setup.primitives.is_motion_valid(setup.problem.start, setup.problem.goal)
    c_min = setup.primitives.distance(setup.problem.start, setup.problem.goal)
    print(f"P1: sparse, start [0, 0, 0] -> arm_ready, straight line free: {straight_free}, "
          f"length {c_min:.4f} (optimum {P1_OPTIMUM})")
    print(f"{'variant':<34}{'first path s':>13}{'÷0.1 s':>8}{'cost@0.2 s':>12}{'÷c*':>8}"
          f"{'t(1 %) s':>10}{'iters':>8}")
    variants = [("direct check", dict(connect_start_to_goal=True)),
                ("no direct, uniform", dict(connect_start_to_goal=False)),
                ("no direct, goal bias 0.3", dict(connect_start_to_goal=False, use_goal_biased_sampling=True,
                                                  goal_sample_rate=0.3, goal_noise_sigma=0.05))]
    for label, settings in variants:
        firsts, costs, within, iterations = [], [], [], []
        for seed in seeds:
            rrt_star = RRTStar(setup.problem, setup.primitives, rng=seed, search_until_max_iter=False, **settings)
            first = rrt_star.solve(time_limit(5.0) | iteration_limit(100000))
            recorder.write(f"P1 RRT* first path, {label}", seed, 5.0, first)
            firsts.append(first.time_first_solution)
            informed = InformedRRTStar(setup.problem, setup.primitives, rng=seed, **settings)
            result = informed.solve(time_limit(0.2))
            recorder.write(f"P1 Informed RRT* 0.2 s, {label}", seed, 0.2, result)
            costs.append(result.cost)
            within.append(_time_to_within(result, P1_OPTIMUM * 1.01))
            iterations.append(result.iterations)
        first_median, cost_median = _median(firsts), _median(costs)
        print(f"{label:<34}{first_median:>13.4f}{first_median / 0.1:>8.3f}"
              f"{cost_median:>12.4f}{cost_median / P1_OPTIMUM:>8.4f}{_median(within):>10.4f}"
              f"{_median(iterations):>8.0f}")
        print(f"  within 1 % of c* after 0.2 s: {sum(c <= P1_OPTIMUM * 1.01 for c in costs)}/{len(seeds)} seeds",
              flush=True)
        progress.advance(len(seeds) * P1_SECONDS_PER_SEED / 3, f"P1 {label}")


class OmplRunner:
    """OMPL's RRTstar / InformedRRTstar (PyPI ``ompl``) on the same problem, with OUR checker as the
    state validity checker (one Python call per state, as OMPL asks) and a motion resolution of
    0.1 rad (longest valid segment, Euclidean). OMPL seeds one global RNG per process
    (``RNG.setSeed``), so its runs are reproducible only as a whole sequence."""

    seeded = False

    def __init__(self, setup, seed: int):
        import ompl.base as ob
        import ompl.geometric as og
        import ompl.util as ou

        ou.setLogLevel(ou.LOG_WARN)
        if not OmplRunner.seeded:  # OMPL allows this once, before its first random number
            ou.RNG.setSeed(int(seed) + 1)  # (and rejects seed 0)
            OmplRunner.seeded = True
        self.ob, self.og = ob, og
        problem = setup.problem
        space = ob.RealVectorStateSpace(3)
        bounds = ob.RealVectorBounds(3)
        for i in range(3):
            bounds.setLow(i, float(problem.lower[i]))
            bounds.setHigh(i, float(problem.upper[i]))
        space.setBounds(bounds)
        self.space = space
        self.checker = setup.checker
        self.start = self._state(problem.start)
        self.goal = self._state(problem.goal)

    def _state(self, q):
        state = self.space.allocState()
        for i, v in enumerate(q):
            state[i] = float(v)
        return state

    def solve(self, planner_name: str, budget: float):
        ob, og = self.ob, self.og
        setup = og.SimpleSetup(self.space)
        checker = self.checker

        def is_valid(state) -> bool:
            return bool(checker.is_valid((state[0], state[1], state[2])))

        setup.setStateValidityChecker(is_valid)
        info = setup.getSpaceInformation()
        info.setStateValidityCheckingResolution(0.1 / self.space.getMaximumExtent())
        setup.setStartAndGoalStates(self.start, self.goal)
        setup.setOptimizationObjective(ob.PathLengthOptimizationObjective(info))
        setup.setPlanner(getattr(og, planner_name)(info))
        started = time.perf_counter()
        setup.solve(budget)
        elapsed = time.perf_counter() - started
        solved = bool(setup.haveExactSolutionPath())
        cost = float(setup.getSolutionPath().length()) if solved else math.inf
        return solved, cost, elapsed


def _ompl_available() -> bool:
    try:
        import ompl.geometric  # noqa: F401
    except ImportError:
        return False
    return True


def bench_dense(seeds: List[int], budgets: List[float], recorder: Recorder, goals: Dict[str, tuple],
                progress: Progress, with_ompl: bool = False) -> None:
    from ..arm_problem import make_arm_setup
    from ..core import InformedRRTStar, RRTStar, time_limit

    print(f"\nDENSE: start [0, 0, 0], settings {DENSE_SETTINGS}, {_load()}")
    if with_ompl:
        print("OMPL: RRTstar and InformedRRTstar (default settings, path length objective) with our checker; "
              "'÷OMPL' = our median cost / OMPL's (same planner kind, same budget)")
    print(f"{'goal':<5}{'planner':<18}{'budget s':>9}{'solved':>8}{'median cost':>13}{'first s':>9}"
          f"{'iters':>8}{'informed÷RRT*':>15}{'÷OMPL':>8}")
    for name, goal in goals.items():
        setup = make_arm_setup("dense", start=(0.0, 0.0, 0.0), goal=goal, clearance=0.1, resolution=0.1)
        blocked = not setup.primitives.is_motion_valid(setup.problem.start, setup.problem.goal)
        assert setup.primitives.is_valid(setup.problem.goal), f"dense goal {name} {goal} is in collision"
        c_min = setup.primitives.distance(setup.problem.start, setup.problem.goal)
        print(f"{name} {list(goal)}: straight line blocked: {blocked}, c_min {c_min:.3f}")
        variants = [("RRT*", RRTStar, DENSE_SETTINGS), ("Informed RRT*", InformedRRTStar, DENSE_SETTINGS),
                    ("RRT* lab", RRTStar, {}), ("Informed lab", InformedRRTStar, {})]
        ompl = OmplRunner(setup, seeds[0]) if with_ompl else None
        for budget in budgets:
            medians = {}
            ompl_medians = {}
            if ompl is not None:
                for label, planner_name, ours in (("OMPL RRTstar", "RRTstar", "RRT*"),
                                                  ("OMPL Informed", "InformedRRTstar", "Informed RRT*")):
                    runs = [ompl.solve(planner_name, budget) for _ in seeds]
                    cost = _median([c for _, c, _ in runs])
                    ompl_medians[ours] = cost
                    print(f"{name:<5}{label:<18}{budget:>9.2f}{sum(ok for ok, _, _ in runs):>5}/{len(seeds):<2}"
                          f"{cost:>13.3f}{'':>9}{'':>8}{'':>15}", flush=True)
                    progress.advance(len(seeds) * budget, f"{name} {label} {budget:g} s")
            for label, planner_class, settings in variants:
                if label.endswith("lab") and budget != 1.0:
                    continue  # the lab's settings only at the 1 s target budget
                results = []
                for seed in seeds:
                    planner = planner_class(setup.problem, setup.primitives, rng=seed, **settings)
                    result = planner.solve(time_limit(budget))
                    recorder.write(f"DENSE {name} {label}", seed, budget, result)
                    results.append(result)
                solved = sum(r.solved for r in results)
                cost = _median([r.cost for r in results])
                medians[label] = cost
                ratio = ""
                if label == "Informed RRT*" and math.isfinite(cost) and math.isfinite(medians.get("RRT*", math.inf)):
                    ratio = f"{cost / medians['RRT*']:.3f}"
                vs_ompl = ""
                if label in ompl_medians:
                    theirs = ompl_medians[label]
                    vs_ompl = f"{cost / theirs:.3f}" if math.isfinite(theirs) and math.isfinite(cost) else (
                        "ours" if math.isfinite(cost) else "-")
                print(f"{name:<5}{label:<18}{budget:>9.2f}{solved:>5}/{len(seeds):<2}{cost:>13.3f}"
                      f"{_median([r.time_first_solution for r in results]):>9.3f}"
                      f"{_median([r.iterations for r in results]):>8.0f}{ratio:>15}{vs_ompl:>8}", flush=True)
                progress.advance(len(seeds) * budget, f"{name} {label} {budget:g} s")


def _load() -> str:
    try:
        return "load average %.2f %.2f %.2f" % os.getloadavg()
    except OSError:
        return "load average unknown"


def _budget(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not a number of seconds: {text!r}") from None
    if not (value > 0 and math.isfinite(value)):
        raise argparse.ArgumentTypeError(f"a budget must be > 0 s, got {text}")
    return value


def _positive_int(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not an integer: {text!r}") from None
    if value < 1:
        raise argparse.ArgumentTypeError(f"must be >= 1, got {value}")
    return value


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(
        prog="bench_planners", description=__doc__,
        epilog=EPILOG, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--seeds", type=_positive_int, default=10, help="runs per planner and problem (default 10)")
    parser.add_argument("--seed", type=int, default=0, help="first seed; runs use seed, seed+1, ... (default 0)")
    parser.add_argument("--only", choices=("p1", "dense"), help="run one problem set only")
    parser.add_argument("--budgets", type=_budget, nargs="+", default=[0.25, 1.0, 5.0],
                        help="dense-scene time budgets in seconds (default 0.25 1 5)")
    parser.add_argument("--goals", nargs="+", choices=sorted(DENSE_GOALS), default=sorted(DENSE_GOALS),
                        help="dense-scene goals to run (default all)")
    parser.add_argument("--jsonl", metavar="FILE", help="write one JSON line per run (OMPL property names)")
    parser.add_argument("--no-ompl", action="store_true",
                        help="skip OMPL's RRTstar/InformedRRTstar (run only when the ompl package imports)")
    args = parser.parse_args(argv)
    seeds = list(range(args.seed, args.seed + args.seeds))
    try:
        recorder = Recorder(args.jsonl)
    except OSError as error:
        parser.exit(2, f"bench_planners: cannot write {args.jsonl}: {error.strerror}\n")
    with_ompl = args.only != "p1" and not args.no_ompl and _ompl_available()
    planned = planned_seconds(len(seeds), args.budgets, len(args.goals), args.only, with_ompl)
    print(f"bench_planners: {len(seeds)} seeds from {args.seed}, python {platform.python_version()}, "
          f"numpy {np.__version__}, {time.strftime('%Y-%m-%d %H:%M:%S')}, {_load()}")
    print(f"expected duration: about {_minutes(planned)} (the sum of the time budgets; one core, "
          f"longer on a loaded machine); progress on stderr", flush=True)
    progress = Progress(planned)
    try:
        if args.only in (None, "p1"):
            bench_p1(seeds, recorder, progress)
        if args.only in (None, "dense"):
            if not args.no_ompl and not with_ompl:
                print("(ompl does not import: OMPL comparison skipped; pip install ompl)")
            bench_dense(seeds, args.budgets, recorder, {g: DENSE_GOALS[g] for g in args.goals}, progress,
                        with_ompl)
    except KeyboardInterrupt:
        print("interrupted", file=sys.stderr)
        return 130
    finally:
        recorder.close()
    return 0


if __name__ == "__main__":
    sys.exit(main())
