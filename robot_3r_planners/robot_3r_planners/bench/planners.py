"""Benchmark of the planning core on the lab's arm problems (prints medians and ratios to targets).

A thin caller of the benchmark harness (``robot_3r_bench``, bench/runner.py): the problems are its
shipped problem files, every run is a ``runner.Task`` run by ``runner.run_task`` (OMPL's in a
fresh process each, through ``runner.run_tasks``, as OMPL's seeding needs), and every figure below
is read from the runner's records: a path counts as found only when it passes the runner's
re-check at a 10× finer resolution. This script adds the lab's targets and P1's variants.

Problems
--------
P1    ``lab_p1``: sparse scene, start [0, 0, 0], goal arm_ready [1.5093, 0.6072, 1.4052],
      clearance 0.1 m, edge resolution 0.1 rad. With the URDF collision origins the straight
      joint-space line is free, so the optimum is its length c* = 2.1497 rad. Targets (the first rows of docs/benchmarks.md): first path ≤ 0.1 s
      (RRT*, stop at the first path), Informed RRT* within 1 % of c* within 0.2 s (medians over
      the seeds). Measured with the planners' straight start → goal check (the default) and
      without it, when the tree has to find the path by sampling (uniform, or goal-biased with
      the lab's ε = 0.3, σ = 0.05).
DENSE ``dense_g1`` … ``dense_g3``: dense scene (10 posts on a 0.45 m ring), start [0, 0, 0] and
      three goals whose end effector lies outside the post ring and whose straight joint-space
      line is blocked:
        G1 [-1.5, 1.5, 0.0]    reaching out between posts, away from the goal of the lab
        G2 [2.0, -0.75, -1.0]  the other side, arm bent down
        G3 [-3.0, -1.25, -0.5] joint 1 almost half a turn, over the back
      Target: at a 1 s budget ≥ 9/10 seeds solved, median cost ≤ OMPL's. Costs at 0.25 s, 1 s and
      5 s are reported, with OMPL's RRTstar / InformedRRTstar side by side when ``ompl`` imports
      (the runner's ``ompl.<planner>/state``: default settings, path length objective, our checker
      per state, OMPL's discrete motion check at 0.1 rad).

Planner settings: P1 uses the problem file's (the lab's defaults: η = rrts_expand_dist 0.3,
r = min(20 (ln n/n)^(1/3), η), uniform sampling); DENSE uses the problem files' ``settings``
(the bench's dense-scene settings, chosen by a sweep: docs/benchmarks.md), printed per goal. The
lab's settings solve few dense seeds in 1 s: see the 'lab' rows.

Timings are wall-clock on a shared machine: the load average is printed with the results, and
the iteration counts show how much work fitted into each budget.

Duration: almost every run uses its whole budget, so the run takes about the sum of the budgets
(printed at the start: about 14 minutes for the defaults, 10 seeds with OMPL; about 10 s for
``--only p1``). A progress line on stderr after each table row says how much is done and how long
the rest should take.

``--jsonl FILE`` writes the runner's record of every run, one JSON line each (OMPL benchmark
property names, the format of robot_3r_bench's runs.jsonl).
"""
from __future__ import annotations

import argparse
import dataclasses
import json
import math
import os
import platform
import sys
import time
from typing import Dict, List

import numpy as np

from robot_3r_description.cli_types import OneLineArgumentParser, checked
from robot_3r_description.cli_types import seed as seed_type

from . import runner

P1_OPTIMUM = 2.1497
#: the dense goals' problem files (bench/problems)
DENSE_GOALS = {"G1": "dense_g1", "G2": "dense_g2", "G3": "dense_g3"}
#: P1's variants: label, and what they change in the problem file's RRT* settings
P1_VARIANTS = (("direct check", dict(connect_start_to_goal=True)),
               ("no direct, uniform", dict(connect_start_to_goal=False)),
               ("no direct, goal bias 0.3", dict(connect_start_to_goal=False, use_goal_biased_sampling=True,
                                                 goal_sample_rate=0.3, goal_noise_sigma=0.05)))

EPILOG = """examples:
  bench_planners                         everything, 10 seeds (about 14 minutes with OMPL)
  bench_planners --only p1 --seeds 10    the lab problem P1 only (seconds)
  bench_planners --only dense --budgets 1 --seeds 10 --jsonl runs.jsonl
"""


def _median(values) -> float:
    values = [math.nan if v is None else v for v in values]
    values = [v for v in values if not (isinstance(v, float) and math.isnan(v))]
    return float(np.median(values)) if values else math.nan


def _cost(record) -> float:
    """The run's best cost if it found a path that passed the re-check, else ∞ (as the bench's tables)."""
    return record["best_cost"] if record["valid"] else math.inf


def _time_to_within(record, target: float) -> float:
    """First progress time at which the best cost was ≤ target (nan if never)."""
    if not record["valid"]:
        return math.nan
    for t, cost in record["progress"]:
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


class Runs:
    """Runs one table row (a planner × the seeds) through the runner and keeps its records."""

    def __init__(self, seeds: List[int], jsonl=None):
        self.seeds = seeds
        self.jsonl = jsonl

    def run(self, setup: "runner.BenchSetup", planner: str, budget: float, experiment: str,
            max_iterations=None) -> List[dict]:
        """The records of ``planner`` on ``setup`` for every seed, in seed order, one run at a time
        (the planners run alone on a core, as the targets assume).

        OMPL's runs go through ``runner.run_tasks`` (a fresh process per run: OMPL's seed takes
        effect once per process). Ours run in this process with ``runner.run_task``: a freshly
        forked process adds 1-40 ms of cold memory to a run, which P1's millisecond first paths
        would measure instead of the planner."""
        tasks = [runner.Task(setup.spec.name, planner, budget, seed, experiment=experiment,
                             max_iterations=max_iterations) for seed in self.seeds]
        if planner.startswith("ompl."):
            records: List[dict] = []
            runner.register_setups({setup.spec.name: setup})  # the forked workers inherit it
            runner.run_tasks(tasks, 1, records.append, progress=False)
            records.sort(key=lambda r: r["seed"])
        else:
            records = [runner.run_task(task, setup) for task in tasks]
        for record in records:  # a crash is a record (unsolved in the tables): say so
            if record["status"] == "Crash":
                print(f"bench_planners: {planner} on {setup.spec.name}, seed {record['seed']} crashed: "
                      f"{record['message']}", file=sys.stderr)
        if self.jsonl is not None:
            for record in records:
                self.jsonl.write(json.dumps(record, allow_nan=False) + "\n")
            self.jsonl.flush()
        return records


def variant(setup: "runner.BenchSetup", name: str, rrt_star: dict) -> "runner.BenchSetup":
    """The setup under another problem name with other RRT* settings (checker and problem shared)."""
    spec = dataclasses.replace(setup.spec, name=name, settings=dict(setup.spec.settings, rrt_star=rrt_star))
    return dataclasses.replace(setup, spec=spec)


def bench_p1(runs: Runs, progress: Progress) -> None:
    setup = runner.build_setup(runner.load_problem("lab_p1"))
    problem, primitives = setup.problem, setup.primitives
    straight_free = primitives.is_motion_valid(problem.start, problem.goal)
    c_min = primitives.distance(problem.start, problem.goal)
    print(f"P1 (lab_p1): sparse, start [0, 0, 0] -> arm_ready, straight line free: {straight_free}, "
          f"length {c_min:.4f} (optimum {P1_OPTIMUM})")
    print(f"{'variant':<34}{'first path s':>13}{'÷0.1 s':>8}{'cost@0.2 s':>12}{'÷c*':>8}"
          f"{'t(1 %) s':>10}{'iters':>8}")
    seeds = runs.seeds
    lab = setup.spec.settings.get("rrt_star", {})
    for index, (label, changes) in enumerate(P1_VARIANTS):
        anytime = dict(lab, **changes)
        # RRT* to its first path: stop there (5 s / 100000 iterations only bound a failing seed)
        first_setup = variant(setup, f"lab_p1.{index}.first", dict(anytime, search_until_max_iter=False))
        firsts = runs.run(first_setup, "ours.RRTstar", 5.0, f"P1 RRT* first path, {label}", max_iterations=100000)
        informed = runs.run(variant(setup, f"lab_p1.{index}", anytime), "ours.InformedRRTstar", 0.2,
                            f"P1 Informed RRT* 0.2 s, {label}")
        costs = [_cost(r) for r in informed]
        first_median, cost_median = _median([r["time_first_solution"] for r in firsts]), _median(costs)
        print(f"{label:<34}{first_median:>13.4f}{first_median / 0.1:>8.3f}"
              f"{cost_median:>12.4f}{cost_median / P1_OPTIMUM:>8.4f}"
              f"{_median([_time_to_within(r, P1_OPTIMUM * 1.01) for r in informed]):>10.4f}"
              f"{_median([r['iterations'] for r in informed]):>8.0f}")
        print(f"  within 1 % of c* after 0.2 s: {sum(c <= P1_OPTIMUM * 1.01 for c in costs)}/{len(seeds)} seeds",
              flush=True)
        progress.advance(len(seeds) * P1_SECONDS_PER_SEED / 3, f"P1 {label}")


def bench_dense(runs: Runs, budgets: List[float], goals: Dict[str, str], progress: Progress,
                with_ompl: bool = False) -> None:
    seeds = runs.seeds
    print(f"\nDENSE: start [0, 0, 0], our settings from the problem files, {_load()}")
    if with_ompl:
        print("OMPL: RRTstar and InformedRRTstar (default settings, path length objective) with our checker; "
              "'÷OMPL' = our median cost / OMPL's (same planner kind, same budget)")
    print("solved = a path that passed the re-check at 10x finer resolution (as in robot_3r_bench)")
    print(f"{'goal':<5}{'planner':<18}{'budget s':>9}{'solved':>8}{'median cost':>13}{'first s':>9}"
          f"{'iters':>8}{'informed÷RRT*':>15}{'÷OMPL':>8}")
    for name, problem_name in goals.items():
        setup = runner.build_setup(runner.load_problem(problem_name))  # an invalid goal is a ProblemError
        problem, primitives = setup.problem, setup.primitives
        blocked = not primitives.is_motion_valid(problem.start, problem.goal)
        c_min = primitives.distance(problem.start, problem.goal)
        print(f"{name} {np.round(problem.goal, 4).tolist()} ({problem_name}): straight line blocked: {blocked}, "
              f"c_min {c_min:.3f}, our settings {setup.spec.settings.get('rrt_star', {})}")
        lab = variant(setup, f"{problem_name}.lab", {})  # the core's defaults = the lab's settings
        variants = [("RRT*", "ours.RRTstar", setup), ("Informed RRT*", "ours.InformedRRTstar", setup),
                    ("RRT* lab", "ours.RRTstar", lab), ("Informed lab", "ours.InformedRRTstar", lab)]
        for budget in budgets:
            medians = {}
            ompl_medians = {}
            if with_ompl:
                for label, planner, ours in (("OMPL RRTstar", "ompl.RRTstar/state", "RRT*"),
                                             ("OMPL Informed", "ompl.InformedRRTstar/state", "Informed RRT*")):
                    records = runs.run(setup, planner, budget, f"DENSE {name} {label}")
                    cost = _median([_cost(r) for r in records])
                    ompl_medians[ours] = cost
                    print(f"{name:<5}{label:<18}{budget:>9.2f}{sum(r['valid'] for r in records):>5}/{len(seeds):<2}"
                          f"{cost:>13.3f}{'':>9}{'':>8}{'':>15}", flush=True)
                    progress.advance(len(seeds) * budget, f"{name} {label} {budget:g} s")
            for label, planner, planner_setup in variants:
                if label.endswith("lab") and budget != 1.0:
                    continue  # the lab's settings only at the 1 s target budget
                records = runs.run(planner_setup, planner, budget, f"DENSE {name} {label}")
                cost = _median([_cost(r) for r in records])
                medians[label] = cost
                ratio = ""
                if label == "Informed RRT*" and math.isfinite(cost) and math.isfinite(medians.get("RRT*", math.inf)):
                    ratio = f"{cost / medians['RRT*']:.3f}"
                vs_ompl = ""
                if label in ompl_medians:
                    theirs = ompl_medians[label]
                    vs_ompl = f"{cost / theirs:.3f}" if math.isfinite(theirs) and math.isfinite(cost) else (
                        "ours" if math.isfinite(cost) else "-")
                print(f"{name:<5}{label:<18}{budget:>9.2f}{sum(r['valid'] for r in records):>5}/{len(seeds):<2}"
                      f"{cost:>13.3f}{_median([r['time_first_solution'] for r in records]):>9.3f}"
                      f"{_median([r['iterations'] for r in records]):>8.0f}{ratio:>15}{vs_ompl:>8}", flush=True)
                progress.advance(len(seeds) * budget, f"{name} {label} {budget:g} s")


def _load() -> str:
    try:
        return "load average %.2f %.2f %.2f" % os.getloadavg()
    except OSError:
        return "load average unknown"


_budget = checked(float, lambda v: v > 0 and math.isfinite(v), "a budget must be > 0 s, got {text}",
                  "not a number of seconds: {text!r}")
_positive_int = checked(int, lambda v: v >= 1, "must be >= 1, got {value}", "not an integer: {text!r}")


def main(argv=None) -> int:
    parser = OneLineArgumentParser(
        prog="bench_planners", description=__doc__,
        epilog=EPILOG, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--seeds", type=_positive_int, default=10, help="runs per planner and problem (default 10)")
    parser.add_argument("--seed", type=seed_type, default=0, help="first seed; runs use seed, seed+1, ... (default 0)")
    parser.add_argument("--only", choices=("p1", "dense"), help="run one problem set only")
    parser.add_argument("--budgets", type=_budget, nargs="+", default=[0.25, 1.0, 5.0],
                        help="dense-scene time budgets in seconds (default 0.25 1 5)")
    parser.add_argument("--goals", nargs="+", choices=sorted(DENSE_GOALS), default=sorted(DENSE_GOALS),
                        help="dense-scene goals to run (default all)")
    parser.add_argument("--jsonl", metavar="FILE", help="write the runner's record of every run, one JSON line each (robot_3r_bench's runs.jsonl format)")
    parser.add_argument("--no-ompl", action="store_true",
                        help="skip OMPL's RRTstar/InformedRRTstar (run only when the ompl package imports)")
    args = parser.parse_args(argv)
    seeds = list(range(args.seed, args.seed + args.seeds))
    try:
        jsonl = open(args.jsonl, "w", encoding="utf-8") if args.jsonl else None
    except OSError as error:
        parser.exit(2, f"bench_planners: cannot write {args.jsonl}: {error.strerror}\n")
    with_ompl = args.only != "p1" and not args.no_ompl and runner.ompl_available()
    planned = planned_seconds(len(seeds), args.budgets, len(args.goals), args.only, with_ompl)
    print(f"bench_planners: {len(seeds)} seeds from {args.seed}, python {platform.python_version()}, "
          f"numpy {np.__version__}, {time.strftime('%Y-%m-%d %H:%M:%S')}, {_load()}")
    print(f"expected duration: about {_minutes(planned)} (the sum of the time budgets; one core, "
          f"longer on a loaded machine); progress on stderr", flush=True)
    progress = Progress(planned)
    runs = Runs(seeds, jsonl)
    try:
        if args.only in (None, "p1"):
            bench_p1(runs, progress)
        if args.only in (None, "dense"):
            if not args.no_ompl and not with_ompl:
                print("(ompl does not import: OMPL comparison skipped; pip install ompl)")
            bench_dense(runs, args.budgets, {g: DENSE_GOALS[g] for g in args.goals}, progress, with_ompl)
    except KeyboardInterrupt:
        print("interrupted", file=sys.stderr)
        return 130
    except runner.ProblemError as error:  # a shipped problem file that does not build (one line)
        print(f"bench_planners: {error}", file=sys.stderr)
        return 2
    finally:
        if jsonl is not None:
            jsonl.close()
    return 0


if __name__ == "__main__":
    sys.exit(main())
