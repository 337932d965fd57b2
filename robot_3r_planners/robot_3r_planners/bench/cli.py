"""robot_3r_bench: our planners against OMPL's on one collision checker (problems × planners × budgets × seeds).

Writes into --out (default out/bench): runs.jsonl (one JSON record per run, OMPL property names in
snake_case), summary.md (tables), cost_vs_time_<problem>.png (median/quartiles of the best cost over
time and the success rate over time, per planner), and with --export-ompl-log FILE OMPL benchmark
logs for ompl_benchmark_statistics.py / Planner Arena. Every returned path is re-checked at 10× the
problem's resolution; a failing path marks the run invalid. The runs go to a local process pool, or
with --cluster to a Ray cluster (bench/cluster.py, the optional 'cluster' extra). See docs/benchmarks.md.
"""
from __future__ import annotations

import argparse
import math
import os
import sys
import time

from robot_3r_description import startup
from robot_3r_description.cli_types import checked

EPILOG = """modes:
  (default)  full mode: lab P1 problems at 0.2/1 s, the dense problems at 0.25/1/5 s (OMPL's
             per-state-checker variants at 0.25/1 s only), the CS460 arm problems at 1 s, and
             20 generated problems (seed 12, held out, written to OUT/generated) at 1 s with ours
             and OMPL's /edge planners; 10 seeds; about 30 min on 2 cores
  --quick    2 seeds, 0.25 s, problems lab_p1, dense_g1, cs460_env4_arm and the first 2 generated
             problems: under 2 min on 2 cores (written to out/bench_quick unless --out is given)
  --generate N [--seed S]
             write N generated problems (a box scene each, start and goal with the straight line
             blocked) as OUT/scenes/*.yaml and OUT/problems/*.yaml (default OUT out/generated), then
             exit; run them with --problem OUT/problems/*.yaml

planners: ours.RRT ours.RRTConnect ours.RRTstar ours.InformedRRTstar ours.PRMstar, ompl.<RRTConnect|RRTstar|
  InformedRRTstar|BITstar|PRMstar>[/state|/edge] (no suffix: both checker modes), 'ours', 'ompl'

examples:
  robot_3r_bench --quick
  robot_3r_bench                                              # the full mode of docs/benchmarks.md
  robot_3r_bench --problems dense_g2 --planners ours.InformedRRTstar ompl.BITstar/edge \\
                 --budgets 1 5 --seeds 10 --out out/bench_g2 --export-ompl-log out/bench_g2/g2.log
  robot_3r_bench --problem my_problem.yaml --planners ours ompl.RRTstar --budgets 1 --seeds 5
  robot_3r_bench --quick --cluster ray                        # the runs as Ray tasks, local instance
  robot_3r_bench --cluster ray://auto                         # on the Ray cluster this machine joined
  robot_3r_bench --planners ours --budgets 5 --iterations 2000  # same records on any machine
  robot_3r_bench --generate 5 --seed 3 --out out/gen3       # then: --problem out/gen3/problems/*.yaml
  robot_3r_bench --list
"""

SPARSE = ["lab_p1", "lab_p1_manual_goal"]
DENSE = ["dense_g1", "dense_g2", "dense_g3"]
CS460 = ["cs460_env2_arm", "cs460_env4_arm"]
#: The generated family's planners: ours and OMPL's on the batched edge check (OMPL's per-state
#: variants find the same paths more slowly, docs/benchmarks.md); the quick mode a few of them.
GENERATED_PLANNERS = ["ours", "ompl.RRTConnect/edge", "ompl.RRTstar/edge", "ompl.InformedRRTstar/edge",
                      "ompl.BITstar/edge", "ompl.PRMstar/edge"]
QUICK_GENERATED_PLANNERS = ["ours.RRTConnect", "ours.InformedRRTstar", "ompl.RRTConnect/edge", "ompl.BITstar/edge"]


class OneLineParser(argparse.ArgumentParser):
    """argparse whose usage errors are one line and exit status 2."""

    def error(self, message):
        self.exit(2, f"{self.prog}: error: {message} (see --help)\n")


_positive_float = checked(float, lambda v: v > 0 and math.isfinite(v),
                          "must be a positive number of seconds, got {text!r}", "not a number of seconds: {text!r}")


def _int_at_least(lowest: int):
    """argparse type: an integer >= ``lowest``, with a one-line message otherwise."""
    return checked(int, lambda v: v >= lowest, f"must be >= {lowest}, got {{text!r}}", "not an integer: {text!r}")


_positive_int = _int_at_least(1)
_non_negative_int = _int_at_least(0)


def _cluster_address(text: str) -> str:
    from .cluster import parse_cluster

    try:
        return parse_cluster(text)
    except ValueError as error:
        raise argparse.ArgumentTypeError(str(error).partition(": ")[2]) from None


def make_parser() -> OneLineParser:
    from .generate import FULL_MODE_SEED  # (numpy: after main() set the thread variables)

    parser = OneLineParser(prog="robot_3r_bench", description=__doc__.split("\n\n")[0], epilog=EPILOG,
                           formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--quick", action="store_true", help="few seeds, short budgets (< 2 min on 2 cores)")
    parser.add_argument("--out", metavar="DIR", help="output folder (default out/bench; with --quick out/bench_quick)")
    parser.add_argument("--problems", nargs="+", metavar="NAME",
                        help="shipped problems to run (default: those of the mode; see --list)")
    parser.add_argument("--problem", action="extend", nargs="+", default=[], metavar="FILE.yaml",
                        help="add your own problem files (one or more, e.g. out/generated/problems/*.yaml; "
                        "repeatable; format in docs/benchmarks.md)")
    parser.add_argument("--planners", nargs="+", metavar="NAME", help="planners to run (default: all)")
    parser.add_argument("--ompl-checkers", nargs="+", choices=("state", "edge"), default=["state", "edge"],
                        help="how OMPL gets our checker when a planner has no /state or /edge suffix")
    parser.add_argument("--budgets", nargs="+", type=_positive_float, metavar="S",
                        help="time limits per run in seconds (default: those of the mode)")
    parser.add_argument("--seeds", type=_positive_int, metavar="N", help="runs per planner and budget (seeds "
                        "first-seed .. first-seed+N-1; default 10, --quick 2)")
    parser.add_argument("--first-seed", type=_non_negative_int, default=0, metavar="K", help="first seed (default 0)")
    parser.add_argument("--jobs", type=_positive_int, metavar="N",
                        help="worker processes (default: the cores available to this process); with "
                        "--cluster ray the CPUs of the local Ray instance")
    parser.add_argument("--cluster", type=_cluster_address, metavar="ray[://ADDRESS]",
                        help="run every run as a Ray task: 'ray' starts a local Ray instance (stopped at the "
                        "end), ray://auto joins the cluster this machine is a node of, ray://HOST:PORT the "
                        "cluster whose head is at HOST:PORT (needs the 'cluster' extra: pip install ray)")
    parser.add_argument("--cluster-logs", action="store_true",
                        help="with --cluster: show Ray's log lines and the workers' output (default: Ray's "
                        "log files only)")
    parser.add_argument("--iterations", type=_positive_int, metavar="N",
                        help="our planners also stop after N iterations (whichever of N and the time limit "
                        "comes first): with a time limit that N iterations never reach, a run's record "
                        "(path, cost, iterations) depends on its seed only, not on the machine; OMPL "
                        "planners keep the time limit only")
    parser.add_argument("--export-ompl-log", metavar="FILE",
                        help="also write OMPL benchmark logs (one per problem and budget when several)")
    parser.add_argument("--no-plots", action="store_true", help="skip the PNG plots")
    parser.add_argument("--no-progress", action="store_true", help="no progress bar")
    parser.add_argument("--from-runs", metavar="FILE.jsonl",
                        help="run nothing: rebuild summary.md, plots (and --export-ompl-log) in --out from a runs.jsonl")
    parser.add_argument("--list", action="store_true", help="list the shipped problems and the planners, then exit")
    parser.add_argument("--generate", type=_positive_int, metavar="N",
                        help="run nothing: write N generated problems (scene and problem YAML files) into --out "
                        "(default out/generated) and exit (bench/generate.py, docs/benchmarks.md)")
    parser.add_argument("--seed", type=_non_negative_int, metavar="S",
                        help=f"with --generate: the generator's seed (default {FULL_MODE_SEED}, the full mode's "
                        "held-out problems); not the planners' seeds (--seeds, --first-seed)")
    return parser


def _groups(args, shipped, generated=()):
    """Experiment groups (problems, planners, budgets, seeds) of the mode, with the flags applied.

    ``generated``: the problem files of the generated family (full mode: 20, quick mode: 2), run
    with our planners and OMPL's on the batched edge check (GENERATED_PLANNERS).
    """
    seeds = list(range(args.first_seed, args.first_seed + (args.seeds or (2 if args.quick else 10))))
    if args.quick:
        groups = [dict(problems=["lab_p1", "dense_g1", "cs460_env4_arm"], planners=["ours", "ompl"], budgets=[0.25])]
        if generated:
            groups.append(dict(problems=list(generated), planners=QUICK_GENERATED_PLANNERS, budgets=[0.25]))
    else:
        groups = [dict(problems=SPARSE, planners=["ours", "ompl"], budgets=[0.2, 1.0]),
                  dict(problems=DENSE, planners=["ours", "ompl"], budgets=[0.25, 1.0]),
                  dict(problems=DENSE, planners=["ours", "ompl.RRTConnect", "ompl.RRTstar/edge",
                                                 "ompl.InformedRRTstar/edge", "ompl.BITstar/edge",
                                                 "ompl.PRMstar/edge"], budgets=[5.0]),
                  dict(problems=CS460, planners=["ours"], budgets=[1.0])]
        if generated:
            groups.append(dict(problems=list(generated), planners=GENERATED_PLANNERS, budgets=[1.0]))
    requested = list(args.problems or [])
    if requested or args.problem:
        wanted = requested + list(args.problem)
        kept = []
        for group in groups:
            problems = [p for p in group["problems"] if p in requested]
            if problems:
                kept.append(dict(group, problems=problems))
        leftover = [p for p in wanted if not any(p in g["problems"] for g in kept)]
        if leftover:
            template = dict(groups[0]) if not kept else dict(kept[0])
            kept.append(dict(template, problems=leftover,
                             budgets=sorted({b for g in groups for b in g["budgets"]}) if not args.quick else [0.25]))
        groups = kept
    for group in groups:
        if args.planners:
            group["planners"] = list(args.planners)
        if args.budgets:
            group["budgets"] = list(args.budgets)
        group["seeds"] = seeds
    return groups


def _cores() -> int:
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # not Linux
        return max(1, os.cpu_count() or 1)


def main(argv=None) -> int:
    # one numpy/BLAS thread per process (before numpy is imported; robot_3r_bench's guard has done
    # it already, an in-process caller may not have): the pool uses the cores
    startup.one_math_thread()
    parser = make_parser()
    args = parser.parse_args(argv)
    if args.seed is not None and args.generate is None:
        parser.error("--seed is the generator's seed and needs --generate N (the planners' seeds: --seeds, --first-seed)")
    if args.generate is not None:
        return _generate(parser, args)
    if args.out is None:
        args.out = "out/bench_quick" if args.quick else "out/bench"

    from . import runner

    shipped = runner.builtin_problems()
    if args.list:
        print("problems (robot_3r_planners/bench/problems):")
        for name in shipped:
            spec = runner.load_problem(name)
            print(f"  {name:<22} {spec.description}")
        print("planners: " + " ".join(runner.planner_names()))
        return 0
    if args.from_runs:
        return _from_runs(parser, args, runner, shipped)
    if args.cluster:
        from .cluster import ray_missing

        missing = ray_missing()
        if missing:
            parser.exit(2, f"robot_3r_bench: error: {missing}\n")
    for name in args.problems or []:
        if name not in shipped:
            parser.error(f"unknown problem {name!r} (known: {', '.join(shipped)}; a file goes with --problem)")
    try:
        planners_check = runner.expand_planner_names(args.planners or ["ours"], args.ompl_checkers)
    except ValueError as error:
        parser.error(str(error))
    del planners_check
    generated = []
    if not (args.problems or args.problem):  # the mode's own problems: with the generated family
        from .generate import FULL_MODE_COUNT, FULL_MODE_SEED, QUICK_MODE_COUNT, GenerationError, generate, \
            write_problems

        count = QUICK_MODE_COUNT if args.quick else FULL_MODE_COUNT
        folder = os.path.join(os.path.abspath(args.out), "generated")
        try:
            written = write_problems(generate(count, FULL_MODE_SEED), folder)
        except GenerationError as error:
            print(f"robot_3r_bench: error: generated problems: {error}", file=sys.stderr)
            return 1
        except OSError as error:
            print(f"robot_3r_bench: cannot write into {folder}: {error.strerror}", file=sys.stderr)
            return 1
        generated = [str(path) for path in written if path.parent.name == "problems"]
        print(f"robot_3r_bench: {len(generated)} generated problems (seed {FULL_MODE_SEED}, held out) in "
              f"{os.path.join(folder, 'problems')}", flush=True)
    groups = _groups(args, shipped, generated)

    # problems: load and build every one up front (a bad file is one line + exit 2, before any run)
    specs, setups, skipped = {}, {}, {}
    for name in dict.fromkeys(p for g in groups for p in g["problems"]):
        try:
            spec = runner.load_problem(name)
            if spec.name in specs and specs[spec.name].path != spec.path:
                parser.error(f"two problems are named {spec.name!r}: {specs[spec.name].path} and {spec.path}")
            setup = runner.build_setup(spec)
        except runner.ProblemError as error:
            parser.error(str(error))
        specs[spec.name], setups[spec.name] = spec, setup
        for group in groups:
            group["problems"] = [spec.name if p == name else p for p in group["problems"]]
    has_ompl = runner.ompl_available()
    tasks = []
    for group in groups:
        planners = runner.expand_planner_names(group["planners"], args.ompl_checkers)
        for problem in group["problems"]:
            for planner in planners:
                reason = runner.applicable(planner, setups[problem])
                if reason is None and planner.startswith("ompl.") and not has_ompl:
                    reason = "the 'ompl' Python package is not installed (pip install ompl, the 'bench' extra)"
                if reason:
                    skipped[(problem, planner)] = reason
                    continue
                for budget in group["budgets"]:
                    for seed in group["seeds"]:
                        tasks.append(runner.Task(problem, planner, budget, seed, max_iterations=args.iterations))
    tasks = list(dict.fromkeys(tasks))
    if not tasks:
        parser.error("nothing to run: every requested planner is skipped on these problems")
    jobs = args.jobs or _cores()
    out = os.path.abspath(args.out)  # (default set in main)
    try:
        os.makedirs(out, exist_ok=True)
        runs_path = os.path.join(out, "runs.jsonl")
        stream = open(runs_path, "w", encoding="utf-8")
    except OSError as error:
        print(f"robot_3r_bench: cannot write into {out}: {error.strerror}", file=sys.stderr)
        return 1
    if not has_ompl:
        print("robot_3r_bench: 'ompl' is not installed: OMPL planners skipped (pip install ompl)", file=sys.stderr)
    total_budget = sum(t.time_limit for t in tasks)

    def announce(workers, where=""):
        print(f"robot_3r_bench: {len(tasks)} runs ({len(specs)} problems), {total_budget:.0f} s of planning on "
              f"{workers} worker(s){where}: about {total_budget / max(1, workers) / 60:.1f} min; writing {runs_path}",
              flush=True)

    import json

    from .records import write_jsonl

    runner.register_setups(setups)
    records = []
    load_before = os.getloadavg()
    started = time.perf_counter()

    def keep(record):
        records.append(record)
        stream.write(json.dumps(record, allow_nan=False) + "\n")
        stream.flush()  # a record on disk as soon as its run ends: nothing lost on Ctrl-C

    from . import cluster  # (Ray itself is imported only with --cluster)

    where = None
    try:
        if args.cluster:
            where = cluster.describe_cluster(args.cluster)

            def started_on(cpus):
                nonlocal jobs
                jobs = cpus
                announce(cpus, f" of {where}")

            payloads = {name: cluster.make_payload(specs[name], setups[name]) for name in {t.problem for t in tasks}}
            cluster.run_tasks(tasks, payloads, args.cluster, keep, progress=not args.no_progress, cpus=jobs,
                              logs=args.cluster_logs, on_start=started_on)
        else:
            announce(jobs)
            runner.run_tasks(tasks, jobs, keep, progress=not args.no_progress)
    except KeyboardInterrupt:
        stream.close()
        print(f"\nrobot_3r_bench: interrupted; {len(records)} finished runs are in {runs_path}", file=sys.stderr)
        return 130
    except cluster.ClusterError as error:
        stream.close()
        print(f"robot_3r_bench: error: --cluster: {error}", file=sys.stderr)
        return 2
    stream.close()
    elapsed = time.perf_counter() - started
    load_after = os.getloadavg()
    # the runs finish out of order: write them back sorted, so files diff well
    order = {t: i for i, t in enumerate(tasks)}
    records.sort(key=lambda r: order.get(runner.Task(r["problem"], r["planner"], r["time_limit"], r["seed"]), 0))
    write_jsonl(runs_path, records)

    info = dict(runs=len(tasks), jobs=jobs, elapsed=elapsed, load=(load_before[0], load_after[0]), source=None,
                where=where)
    dense = [p for p in specs if specs[p].kind == "arm" and specs[p].scene == "dense"]
    return _write_outputs(args, records, out, list(specs), setups.get(dense[0]) if dense else None, skipped, info)


def _write_outputs(args, records, out, problems, speed_setup, skipped, info) -> int:
    """summary.md, the plots and the OMPL logs from the records."""
    from . import plots, runner

    speed = []
    if speed_setup is not None:
        # 0.5 rad: our dense-scene steer range; 2.0 rad: about OMPL's default range (0.2 x extent)
        speed = [dict(runner.checking_speed(speed_setup, edge_length=length), problem=speed_setup.spec.name)
                 for length in (0.5, 2.0)]
    header = _summary_header(args, info, skipped, speed, records)
    summary = plots.summary_markdown(records, header)
    dense_scene = {r["problem"] for r in records if r.get("scene") == "dense"}
    dense = [p for p in problems if p in DENSE or p in dense_scene]
    if dense:
        summary += "\n## Ours vs OMPL's best planner (dense problems, same checker)\n\n" + plots.target_table(records, dense)
    summary += ("\n## Per family: solved, cost ÷ OMPL's best planner, first-path time ÷ OMPL's RRTConnect\n\n"
                "Per problem, medians over the seeds (unsolved = ∞): the planner's best cost ÷ that of the "
                "OMPL planner with the lowest median on the problem, and its time to the first path ÷ "
                "ompl.RRTConnect/edge's; then the median over the family's problems (those where the reference "
                "solved; ∞: the planner's median is unsolved). solved = valid runs ÷ all runs of the family.\n\n"
                + plots.family_table(records))
    summary += ("\n### Per problem: our planners\n\nThe per-problem ratios behind the medians above (families of "
                "two or more problems), with OMPL's best planner on each problem named.\n\n"
                + plots.problem_table(records))
    with open(os.path.join(out, "summary.md"), "w", encoding="utf-8") as handle:
        handle.write(summary)
    if not args.no_plots:
        for problem in problems:
            plots.plot_cost_vs_time(records, problem, os.path.join(out, f"cost_vs_time_{problem}.png"))
    if args.export_ompl_log:
        from .ompl_log import write_ompl_logs

        try:
            # without the wall clock of the run (--from-runs), the planners' own time is the best figure
            total = info["elapsed"] or sum(r.get("time") or 0.0 for r in records)
            written = write_ompl_logs(records, args.export_ompl_log, total_time=total)
        except OSError as error:
            print(f"robot_3r_bench: cannot write the OMPL log: {error}", file=sys.stderr)
            return 1
        print(f"robot_3r_bench: OMPL logs: {', '.join(map(str, written))}")
    invalid = sum(1 for r in records if r["solved"] and not r["valid"])
    print(f"robot_3r_bench: {len(records)} runs, {sum(r['valid'] for r in records)} solved with a valid path, "
          f"{invalid} invalid paths; tables in {os.path.join(out, 'summary.md')}")
    return 0


def _generate(parser, args) -> int:
    """--generate N [--seed S]: write the generated problems' scene and problem files, one line per file."""
    from .generate import FULL_MODE_SEED, MAX_PROBLEMS, GenerationError, generate, write_problems

    if args.generate > MAX_PROBLEMS:
        parser.error(f"argument --generate: at most {MAX_PROBLEMS} problems, got {args.generate}")
    seed = FULL_MODE_SEED if args.seed is None else args.seed
    out = os.path.abspath(args.out or "out/generated")
    try:
        written = write_problems(generate(args.generate, seed), out)
    except GenerationError as error:
        print(f"robot_3r_bench: error: --generate: {error}", file=sys.stderr)
        return 1
    except OSError as error:
        print(f"robot_3r_bench: cannot write into {out}: {error.strerror or error}", file=sys.stderr)
        return 1
    for path in written:
        print(path)
    return 0


def _from_runs(parser, args, runner, shipped) -> int:
    from .records import read_jsonl

    try:
        records = read_jsonl(args.from_runs)
    except (OSError, ValueError) as error:
        parser.error(f"--from-runs: {getattr(error, 'strerror', None) or error}")
    if not records or not all(isinstance(r, dict) and "problem" in r and "planner" in r for r in records):
        parser.error(f"--from-runs: {args.from_runs} holds no benchmark records")
    out = os.path.abspath(args.out)
    os.makedirs(out, exist_ok=True)
    problems = list(dict.fromkeys(r["problem"] for r in records))
    speed_setup = None
    for name in problems:
        if name in DENSE and name in shipped:
            speed_setup = runner.build_setup(runner.load_problem(name))
            break
    info = dict(runs=len(records), jobs=None, elapsed=None, load=None, source=args.from_runs)
    return _write_outputs(args, records, out, problems, speed_setup, {}, info)


def _summary_header(args, info, skipped, speed, records) -> str:
    import platform

    dates = sorted(r.get("date") or "" for r in records)
    versions = records[0].get("versions") or {} if records else {}
    lines = ["# robot_3r_bench summary", ""]
    if info["source"]:
        lines.append(f"{info['runs']} runs read from {info['source']} (run {dates[0]} .. {dates[-1]})")
    else:
        on = f"{info['jobs']} worker process(es)" + (f" ({info['where']}, one Ray task per run)" if info.get("where") else "")
        lines += [f"{info['runs']} runs on {on}, {info['elapsed']:.0f} s wall clock, "
                  f"{dates[0] if dates else ''} .. {dates[-1] if dates else ''}",
                  f"load average (1 min) before/after: {info['load'][0]:.1f} / {info['load'][1]:.1f} "
                  "(timings are wall clock: other processes on the machine slow every planner alike)"]
    lines += ["", f"python {versions.get('python', platform.python_version())}, numpy {versions.get('numpy', '?')}"
              + (f", ompl {versions['ompl']}" if versions.get("ompl") else ""), "",
              "Command: `robot_3r_bench " + " ".join(sys.argv[1:]) + "`", ""]
    if speed:
        lines += ["## Collision checking speed (configurations/s, one core, same edges both ways)", "",
                  f"problem {speed[0]['problem']}, {speed[0]['edges']} random edges from valid states; the per-state "
                  "path makes one valid(q) call per configuration (what a per-state validity checker does), "
                  "the batched path one valid(Q) call per edge:", "",
                  "| edge length rad | states per edge | batched edge check | per-state check | ratio |",
                  "|---|---|---|---|---|"]
        lines += [f"| {s['edge_length']:g} | {s['states_per_edge']:.1f} | {s['batched']:.0f} | {s['per_state']:.0f} | "
                  f"{s['batched'] / s['per_state']:.1f} |" for s in speed]
        lines.append("")
    if skipped:
        lines += ["## Skipped", ""]
        lines += [f"- {planner} on {problem}: {reason}" for (problem, planner), reason in sorted(skipped.items())]
        lines.append("")
    lines += ["## Tables", "",
              "solved = a path that passed the re-check at 10× finer resolution; invalid = a path that failed it "
              "(in brackets: of those, paths that really touch an obstacle, re-checked with clearance 0; the rest "
              "only dip under the clearance margin between the planner's checked states); "
              "medians/quartiles over all seeds with unsolved = ∞ (— when fewer than half solved). "
              "checks/s = collision checks ÷ run time."]
    return "\n".join(lines)


if __name__ == "__main__":
    sys.exit(main())
