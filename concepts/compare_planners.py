"""Compare PRM, RRT and RRT* on the report's five problems (report section 6).

Each planner runs ``--trials`` times per problem (seeds ``--seed``, ``--seed`` + 1, ...; every seed
is printed and written to the CSV).  For each environment the script prints the report's table,
one row per trial: time (s), iterations, nodes, path length, success, and the averages (path
length averaged over the successful trials, as the report did).  It writes all rows to a CSV file
and a bar plot of mean time, mean path length and success rate, and finally prints the two
performance figures of the assignment's issue with the report's times for comparison:

* RRT* with 1000 iterations, arm, Env4: median time (target <= 1 s; the report's took 101.9 s);
* RRT to a first path, arm, Env4: median time (target <= 0.2 s; the report's took 16.2 s).

Column meanings: iterations = the planner's loop passes (for PRM: samples drawn, as in the report's
table); nodes = tree / roadmap vertices at the end; path = length in the robot's metric (rad for
the arm); success = 1 if a path was found within the limits.  Every path found is re-checked at a
resolution ten times finer than the planner's (column path_valid of the CSV).

Every trial is a run of the benchmark harness (``robot_3r_planners.bench.runner.run_task``, what
``robot_3r_bench`` runs): each problem becomes a benchmark problem (kind ``cs460``; the two arm
problems are the shipped ``cs460_env2_arm`` / ``cs460_env4_arm``) whose settings are those the
scripts prm.py, rrt.py and rrt_star.py give their planners, and the table rows are read from the
runner's records (its re-check is the path_valid column).

The five problems (``cs460.COMPARISON_PROBLEMS``)::

    Env1 -robot freeBody -start 0 0 0 -goal 10 10 0 -goal_rad 0.1 -map Env1.txt
    Env2 -robot arm -start 0 0 -goal 2 2 -goal_rad 0.1 -map Env2.txt
    Env3 -robot freeBody -start 2.5 2.5 0 -goal 2.5 15 0 -goal_rad 0.1 -map Env3.txt
    Env4 -robot arm -start 0 0 -goal -1.7 -1.5 -goal_rad 0.1 -map Env4.txt
    Env5 -robot freeBody -start 2.5 1 0 -goal 15 16.1 0 -goal_rad 0.1 -map Env5.txt

Examples::

    python compare_planners.py                              # 10 trials, all planners, all problems
    python compare_planners.py --trials 3 --envs 2 4 --planners rrt rrt_star
"""

from __future__ import annotations

import csv
import dataclasses
import math
import sys
import time
from pathlib import Path

import cs460  # first: it checks the environment (project_env)
import numpy as np

import prm
import rrt
import rrt_star
from robot_3r_planners.bench import runner

PLANNERS = ("prm", "rrt", "rrt_star")
LABELS = {"prm": "PRM", "rrt": "RRT", "rrt_star": "RRT*"}
#: The report's averages (section 6) where it printed them: (env, planner) -> seconds.
REPORT_TIMES = {(2, "rrt"): 3.129, (2, "rrt_star"): 34.0875, (3, "prm"): 0.0011, (3, "rrt"): 3.0988,
                (4, "rrt"): 16.1941, (4, "rrt_star"): 101.8808}
FIELDS = ("env", "robot", "planner", "trial", "seed", "time_s", "iterations", "nodes", "path_length", "waypoints",
          "success", "path_valid", "time_first_solution_s")


#: the benchmark runner's planner for each script
BENCH_PLANNERS = {"prm": "ours.PRM", "rrt": "ours.RRT", "rrt_star": "ours.RRTstar"}


def bench_setup(number: int, problem: cs460.Problem, args) -> runner.BenchSetup:
    """Comparison problem ``number`` as a benchmark problem, with the scripts' planner settings."""
    setup = cs460.build_problem(problem)
    settings = {"prm": prm.make_planner(setup, 0, k=args.prm_k, batch=args.prm_batch).settings,
                "rrt": rrt.make_planner(setup, 0).settings, "rrt_star": rrt_star.make_planner(setup, 0).settings}
    spec = runner.ProblemSpec(
        name=f"cs460_env{number}_{setup.robot.name.lower()}", path=f"compare_planners.py Env{number}",
        kind="cs460", description=cs460.COMPARISON_PROBLEMS[number - 1], start=list(problem.start),
        goal=list(problem.goal), resolution=setup.resolution, robot=problem.robot, map=problem.map,
        goal_rad=problem.goal_rad, settings={group: dataclasses.asdict(s) for group, s in settings.items()})
    return runner.build_setup(spec)


def run_trial(planner_name: str, setup: runner.BenchSetup, seed: int, args) -> dict:
    """One planner run on one problem (a benchmark task); returns a CSV row."""
    limits = {"prm": math.ceil(args.prm_samples / args.prm_batch), "rrt": args.rrt_max_iter,
              "rrt_star": args.rrt_star_iter}
    task = runner.Task(setup.spec.name, BENCH_PLANNERS[planner_name], args.time_limit, seed,
                       experiment="compare_planners", max_iterations=limits[planner_name])
    record = runner.run_task(task, setup)
    if record["status"] == "Crash":
        print(f"WARNING: {LABELS[planner_name]} on {setup.spec.name} seed {seed} crashed: {record['message']}",
              file=sys.stderr)
    solved = record["solved"]
    iterations = record["iterations"] or 0
    if planner_name == "prm":  # the report counts PRM's samples: batches x samples per batch
        iterations *= record["settings"]["batch_size"]
    return {
        "env": Path(setup.spec.map).stem, "robot": setup.spec.robot, "planner": planner_name, "seed": seed,
        "time_s": record["time"], "iterations": iterations, "nodes": record["graph_states"],
        "path_length": record["best_cost"] if solved else math.nan,
        "waypoints": len(record["path"]) if solved else 0, "success": int(solved), "path_valid": int(record["valid"]),
        "time_first_solution_s": math.nan if record["time_first_solution"] is None else record["time_first_solution"],
    }


class ProgressBar:
    """A one-line text progress bar on stderr (only when stderr is a terminal, or when forced)."""

    def __init__(self, total: int, enabled: bool, width: int = 30):
        self.total, self.done, self.width = total, 0, width
        self.enabled = enabled
        self.started = time.perf_counter()

    def step(self, label: str) -> None:
        self.done += 1
        if not self.enabled:
            return
        filled = int(self.width * self.done / self.total)
        elapsed = time.perf_counter() - self.started
        sys.stderr.write(f"\r[{'#' * filled}{'.' * (self.width - filled)}] {self.done}/{self.total} {elapsed:6.1f} s  {label:<28}")
        if self.done == self.total:
            sys.stderr.write("\n")
        sys.stderr.flush()


def mean_or_nan(values) -> float:
    values = [v for v in values if not math.isnan(v)]
    return float(np.mean(values)) if values else math.nan


def print_table(env: str, description: str, planner_name: str, rows) -> None:
    print(f"\n{env} ({description}) - {LABELS[planner_name]}")
    print(f"{'seed':>6} {'time':>9} {'Iterations':>11} {'Nodes':>7} {'Path':>9} {'Success':>8}")
    for row in rows:
        path = "" if math.isnan(row["path_length"]) else f"{row['path_length']:.3f}"
        print(f"{row['seed']:>6} {row['time_s']:>9.4f} {row['iterations']:>11} {row['nodes']:>7} {path:>9} {row['success']:>8}")
    averages = (mean_or_nan([r["time_s"] for r in rows]), mean_or_nan([r["iterations"] for r in rows]),
                mean_or_nan([r["nodes"] for r in rows]), mean_or_nan([r["path_length"] for r in rows]),
                mean_or_nan([r["success"] for r in rows]))
    path = "" if math.isnan(averages[3]) else f"{averages[3]:.3f}"
    print(f"{'Averages:':>6} {averages[0]:>6.4f} {averages[1]:>11.1f} {averages[2]:>7.1f} {path:>9} {averages[4]:>8.2f}")


def bar_plot(rows, filename: str, planners, envs) -> str:
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 3, figsize=(13, 4))
    width = 0.8 / len(planners)
    x = np.arange(len(envs))
    metrics = (("time_s", "mean time (s, log scale)"), ("path_length", "mean path length (successful runs)"),
               ("success", "success rate"))
    for ax, (key, title) in zip(axes, metrics):
        for p_index, planner_name in enumerate(planners):
            values = [mean_or_nan([r[key] for r in rows if r["env"] == env and r["planner"] == planner_name]) for env in envs]
            ax.bar(x + (p_index - (len(planners) - 1) / 2) * width, values, width, label=LABELS[planner_name])
        ax.set_xticks(x)
        ax.set_xticklabels(envs)
        ax.set_title(title, fontsize=9)
        if key == "time_s":
            ax.set_yscale("log")
        if key == "success":
            ax.set_ylim(0, 1.05)
    axes[0].legend(fontsize=8)
    fig.tight_layout()
    return cs460.finish_figure(fig, filename)


def main(argv=None) -> int:
    parser = cs460.make_parser(
        "compare_planners.py",
        "Run PRM, RRT and RRT* on the report's five problems for N trials each; print the report's table "
        "per environment (time, iterations, nodes, path length, success, averages), write a CSV and a bar "
        "plot, and print the performance figures (RRT* 1000 iterations and RRT first path, arm on Env4).",
        "examples:\n"
        "  python compare_planners.py\n"
        "  python compare_planners.py --trials 3 --envs 2 4 --planners rrt rrt_star --csv small.csv",
    )
    cs460.add_flag(parser, "trials", type=cs460.positive_int, default=10, metavar="N", help="trials per planner and problem (default 10)")
    cs460.add_flag(parser, "seed", type=cs460.nonnegative_int, default=0, help="seed of the first trial; trial i uses seed + i (default 0)")
    cs460.add_flag(parser, "planners", nargs="+", choices=PLANNERS, default=list(PLANNERS), help="planners to run (default all)")
    cs460.add_flag(parser, "envs", nargs="+", type=int, choices=range(1, 6), default=[1, 2, 3, 4, 5], metavar="K",
                   help="comparison problems to run, by environment number 1..5 (default all)")
    cs460.add_flag(parser, "time_limit", type=cs460.positive_float, default=30.0, metavar="S", help="per run (default 30 s)")
    cs460.add_flag(parser, "rrt_star_iter", type=cs460.positive_int, default=1000, metavar="N", help="RRT* iterations (default 1000)")
    cs460.add_flag(parser, "rrt_max_iter", type=cs460.positive_int, default=5000, metavar="N", help="RRT iteration limit (default 5000)")
    cs460.add_flag(parser, "prm_samples", type=cs460.positive_int, default=5000, metavar="N", help="PRM sample limit (default 5000)")
    cs460.add_flag(parser, "prm_batch", type=cs460.positive_int, default=500, metavar="N", help="PRM samples per batch (default 500)")
    cs460.add_flag(parser, "prm_k", type=cs460.positive_int, default=10, metavar="K", help="PRM neighbours (default 10)")
    cs460.add_flag(parser, "csv", default="compare_planners.csv", metavar="FILE", help="CSV output (default compare_planners.csv)")
    cs460.add_flag(parser, "plot", default="compare_planners.png", metavar="FILE", help="bar plot (default compare_planners.png)")
    cs460.add_flag(parser, "no_plot", action="store_true", help="skip the bar plot")
    cs460.add_flag(parser, "progress", choices=("auto", "always", "never"), default="auto",
                   help="progress bar on stderr: auto = only on a terminal (default)")
    args = parser.parse_args(cs460.normalise_argv(argv))
    cs460.use_backend(False)

    problems = [(k, cs460.parse_problem(cs460.COMPARISON_PROBLEMS[k - 1])) for k in sorted(set(args.envs))]
    seeds = [args.seed + i for i in range(args.trials)]
    print(f"Comparing {', '.join(LABELS[p] for p in args.planners)} on {len(problems)} problem(s), "
          f"{args.trials} trial(s) each, seeds {seeds[0]}..{seeds[-1]}; limits: RRT* {args.rrt_star_iter} iterations, "
          f"RRT {args.rrt_max_iter} iterations, PRM {args.prm_samples} samples, {args.time_limit:g} s per run")
    enabled = args.progress == "always" or (args.progress == "auto" and sys.stderr.isatty())
    bar = ProgressBar(len(problems) * len(args.planners) * len(seeds), enabled)
    rows = []
    for number, problem in problems:
        description = cs460.COMPARISON_PROBLEMS[number - 1]
        setup = bench_setup(number, problem, args)
        for planner_name in args.planners:
            table = []
            for trial, seed in enumerate(seeds):
                row = run_trial(planner_name, setup, seed, args)
                row["trial"] = trial
                table.append(row)
                bar.step(f"{LABELS[planner_name]} Env{number} seed {seed}")
            rows += table
            if enabled:
                sys.stderr.write("\r" + " " * 80 + "\r")
            print_table(f"Env{number}", description, planner_name, table)

    with open(args.csv, "w", newline="", encoding="utf-8") as stream:
        writer = csv.DictWriter(stream, fieldnames=FIELDS)
        writer.writeheader()
        writer.writerows(rows)
    print(f"\nCSV written to {Path(args.csv).resolve()}")
    if not args.no_plot:
        envs = [f"Env{number}" for number, _ in problems]
        print(f"bar plot saved to {bar_plot(rows, args.plot, args.planners, envs)}")

    print("\nPerformance (medians over the trials; the report's averages for comparison):")
    for (number, planner_name), reported in sorted(REPORT_TIMES.items()):
        times = [r["time_s"] for r in rows if r["env"] == f"Env{number}" and r["planner"] == planner_name]
        if times:
            median = float(np.median(times))
            print(f"  {LABELS[planner_name]:>5} Env{number}: median {median:.4f} s, report {reported:g} s "
                  f"(report / ours = {reported / max(median, 1e-9):.3g})")
    env4 = [r for r in rows if r["env"] == "Env4"]
    if env4:
        star = [r["time_s"] for r in env4 if r["planner"] == "rrt_star"]
        first = [r["time_s"] for r in env4 if r["planner"] == "rrt" and r["success"]]
        if star:
            print(f"  target: RRT* {args.rrt_star_iter} iterations, arm, Env4: median {np.median(star):.3f} s (target <= 1 s)")
        if first:
            print(f"  target: RRT first path, arm, Env4: median {np.median(first):.4f} s (target <= 0.2 s)")
    invalid = [r for r in rows if r["success"] and not r["path_valid"]]
    if invalid:
        print(f"WARNING: {len(invalid)} path(s) failed the re-check at 10x finer resolution")
        return 1
    return 0


if __name__ == "__main__":
    from robot_3r_description import startup  # Ctrl+C and a closed pipe end quietly
    sys.exit(startup.run_main(lambda: main))
