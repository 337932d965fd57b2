"""robot_3r_bench: a tiny real run (records, summary, plots, OMPL log), the path re-check, bad input.

The OMPL parts need the optional ``ompl`` package (the ``bench`` extra); without it they are skipped
with that reason and everything about our own planners still runs. No timing is asserted.
"""
from __future__ import annotations

import importlib.util
import json
import math
import os
import sys

import numpy as np
import pytest

from robot_3r_planners.bench import runner
from robot_3r_planners.bench.ompl_log import RUN_PROPERTIES, read_log, write_ompl_logs
from robot_3r_planners.bench.records import RECORD_FIELDS, read_jsonl
from robot_3r_planners.core import make_primitives
from rosutil import run

HAS_OMPL = importlib.util.find_spec("ompl") is not None
OMPL_REASON = "the optional 'ompl' package (pip install ompl, extra 'bench') is not installed"

# a user problem: the dense scene, a goal outside the post ring whose straight line is blocked
USER_PROBLEM = """\
name: my_dense
description: "test problem: dense scene, straight line blocked"
scene: dense
start: [0.0, 0.0, 0.0]
goal: [-1.5, "pi/2 - 0.0708", 0.0]
clearance: 0.1
resolution: 0.1
best_known_cost: 2.33
settings:
  rrt_star: {expand_dist: 0.5, radius_rule: gamma, use_goal_biased_sampling: true,
             goal_sample_rate: 0.1, goal_noise_sigma: 0.05}
"""


@pytest.fixture(scope="module")
def tiny_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("bench")
    problem = out / "my_dense.yaml"
    problem.write_text(USER_PROBLEM)
    planners = ["ours.InformedRRTstar", "ours.RRT"] + (["ompl.RRTConnect/edge"] if HAS_OMPL else [])
    completed = run(["robot_3r_bench", "--problem", str(problem), "--planners", *planners, "--budgets", "0.3",
                     "--seeds", "2", "--jobs", "2", "--out", str(out), "--export-ompl-log", str(out / "my.log"),
                     "--no-progress"], timeout=120)
    assert completed.returncode == 0, completed.stderr
    return out, planners, completed


def test_tiny_run_writes_one_record_per_run_with_the_schema(tiny_run):
    out, planners, _ = tiny_run
    records = read_jsonl(out / "runs.jsonl")
    assert sorted((r["planner"], r["seed"]) for r in records) == sorted((p, s) for p in planners for s in (0, 1))
    for record in records:
        assert set(RECORD_FIELDS) <= set(record), set(RECORD_FIELDS) - set(record)
        assert record["problem"] == "my_dense" and record["time_limit"] == 0.3
        assert record["best_known_cost"] == 2.33
        assert record["collision_checks"] > 0
        assert record["status"] in ("Exact solution", "Timeout", "Approximate solution")
        assert record["solved"] == (record["status"] == "Exact solution")
        times = [t for t, _ in record["progress"]]
        costs = [c for _, c in record["progress"]]
        assert times == sorted(times)
        assert all(a >= b - 1e-12 for a, b in zip(costs, costs[1:])), "best cost increased"
        if record["solved"]:
            path = np.array(record["path"])
            assert path.shape[1] == 3
            assert np.allclose(path[0], [0, 0, 0]) and np.allclose(path[-1], [-1.5, math.pi / 2 - 0.0708, 0.0])
            length = float(np.sum(np.linalg.norm(np.diff(path, axis=0), axis=1)))
            assert record["solution_length"] == pytest.approx(length, rel=1e-5)
            assert record["best_cost"] == pytest.approx(length, rel=1e-5)
            assert record["best_cost"] <= record["cost_first_solution"] + 1e-9
            assert record["solution_segments"] == len(path) - 1
            assert record["valid"] == record["correct_solution_strict"]
            # the straight line is blocked here, so a solution is longer than it
            assert record["best_cost"] > 2.12
        else:
            assert record["path"] is None and record["best_cost"] is None and not record["valid"]


def test_tiny_run_summary_and_plot(tiny_run):
    out, planners, _ = tiny_run
    summary = (out / "summary.md").read_text()
    assert "### my_dense" in summary and "**time limit 0.3 s**" in summary
    for planner in planners:
        assert f"| {planner} | " in summary
    assert "configurations/s" in summary  # the batched vs per-state checking ratio
    png = out / "cost_vs_time_my_dense.png"
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_ompl_log_export_parses(tiny_run):
    out, planners, _ = tiny_run
    log = read_log(out / "my.log")
    assert log["experiment"] == "my_dense_0.3s" and log["time_limit"] == 0.3
    assert log["enums"]["status"][6] == "Exact solution"
    assert list(log["planners"]) == planners
    records = read_jsonl(out / "runs.jsonl")
    for name, planner in log["planners"].items():
        assert [p for p, _ in planner["properties"]] == [label.replace(" ", "_") for _, label, _ in RUN_PROPERTIES]
        assert len(planner["runs"]) == 2 and len(planner["progress"]) == 2
        column = {p: i for i, (p, _) in enumerate(planner["properties"])}
        mine = sorted((r for r in records if r["planner"] == name), key=lambda r: r["seed"])
        for run_values, record, progress in zip(planner["runs"], mine, planner["progress"]):
            assert run_values[column["solved"]] == float(record["solved"])
            assert run_values[column["seed"]] == record["seed"]
            if record["solved"]:
                assert run_values[column["solution_length"]] == pytest.approx(record["solution_length"])
                assert progress[-1][1] == pytest.approx(record["best_cost"])
            else:
                assert run_values[column["solution_length"]] is None  # NULL, as the statistics script reads it


def test_ompl_log_one_file_per_experiment(tmp_path, tiny_run):
    out, _, _ = tiny_run
    records = read_jsonl(out / "runs.jsonl")
    other = [dict(r, time_limit=1.0) for r in records]
    written = write_ompl_logs(records + other, tmp_path / "all.log")
    assert sorted(p.name for p in written) == ["all_my_dense_0.3s.log", "all_my_dense_1s.log"]
    assert read_log(written[1])["time_limit"] == 1.0


@pytest.mark.skipif(not HAS_OMPL, reason=OMPL_REASON)
def test_ompls_own_statistics_script_reads_the_export(tiny_run, tmp_path):
    """OMPL's ompl_benchmark_statistics (shipped with the PyPI package) loads the log into its sqlite tables."""
    import sqlite3

    out, planners, _ = tiny_run
    script = os.path.join(os.path.dirname(sys.executable), "ompl_benchmark_statistics")
    if not os.path.exists(script):
        pytest.skip(f"{script} is not installed with this ompl package")
    database = tmp_path / "bench.db"
    completed = run([script, str(out / "my.log"), "-d", str(database)], timeout=60)
    assert completed.returncode == 0, completed.stderr
    connection = sqlite3.connect(database)
    try:
        names = [row[0] for row in connection.execute("SELECT name FROM plannerConfigs ORDER BY id")]
        assert names == planners
        assert connection.execute("SELECT name, timelimit FROM experiments").fetchall() == [("my_dense_0.3s", 0.3)]
        rows = connection.execute("SELECT plannerConfigs.name, runs.seed, runs.solved, runs.solution_length "
                                  "FROM runs JOIN plannerConfigs ON runs.plannerid = plannerConfigs.id").fetchall()
    finally:
        connection.close()
    records = {(r["planner"], r["seed"]): r for r in read_jsonl(out / "runs.jsonl")}
    assert len(rows) == len(records)
    for planner, seed, solved, length in rows:
        record = records[(planner, int(seed))]
        assert bool(solved) == record["solved"]
        assert (length is None) == (record["solution_length"] is None)


@pytest.mark.skipif(not HAS_OMPL, reason=OMPL_REASON)
def test_ompl_planner_used_our_checker(tiny_run):
    out, _, _ = tiny_run
    for record in read_jsonl(out / "runs.jsonl"):
        if record["planner"] == "ompl.RRTConnect/edge":
            assert record["library"] == "ompl" and record["checker"] == "edge"
            assert record["collision_checks"] > 0  # every check went through our ArmCollisionChecker
            assert record["ompl_seed"] == record["seed"] + 1
            assert record["settings"]["checker"] == "edge"


def test_recheck_detects_a_colliding_path():
    setup = runner.build_setup(runner.load_problem("dense_g1"))
    start, goal = setup.problem.start, setup.problem.goal
    # the straight line start → goal is blocked by a post
    ok, reason = setup.recheck(np.vstack([start, goal]))
    assert not ok and reason == "edge 0 -> 1 collides"
    # ... and really touches a post (the re-check with clearance 0 fails too)
    ok, reason = setup.recheck(np.vstack([start, goal]), contact=True)
    assert ok is False and reason == "edge 0 -> 1 collides"
    # a waypoint inside an obstacle (the first blocked state on the straight line)
    blocked = next(q for q in np.linspace(start, goal, 60) if not setup.primitives.is_valid(q))
    ok, reason = setup.recheck(np.vstack([start, blocked, goal]))
    assert not ok and reason == "waypoint 1 is in collision"
    # a path that does not end at the goal
    ok, reason = setup.recheck(np.vstack([start, start + 0.05]))
    assert not ok and "not at the goal" in reason


#: a PRM* path of a long dense_g3 run: free when checked every 0.1 rad (the planner's resolution), but
#: its edge 4 -> 5 comes closer than the 0.1 m margin to a post between those checked states
GRAZING_G3_PATH = [[0.0, 0.0, 0.0], [-1.7807, -0.536, -0.2309], [-2.13, -0.6336, -0.2981], [-2.6394, -0.7464, -0.3189],
                   [-2.7223, -0.7521, -0.3149], [-2.844, -1.0046, -0.3279], [-3.0, -1.25, -0.5]]


def test_recheck_at_10x_finer_resolution_catches_what_the_planner_resolution_misses():
    setup = runner.build_setup(runner.load_problem("dense_g3"))
    path = np.array(GRAZING_G3_PATH)
    # A plain check every 0.1 rad (the planner's resolution) accepts the path ...
    plain = make_primitives(setup.primitives.space, valid_batch=setup.checker.valid,
                            resolution=0.1, step_norm="max")
    assert runner.recheck_path(plain.valid, plain.motions_valid, path, setup.problem.start,
                               setup.problem.goal, setup.problem.goal_tolerance,
                               plain.distance) == (True, "")
    # ... the 10x finer re-check does not, and neither does the planners' refined edge check.
    assert setup.recheck(path, fine=True) == (False, "edge 4 -> 5 collides")
    assert setup.recheck(path, fine=False) == (False, "edge 4 -> 5 collides")


def test_recheck_accepts_a_planned_path_and_run_task_records_it():
    setup = runner.build_setup(runner.load_problem("lab_p1"))
    record = runner.run_task(runner.Task("lab_p1", "ours.RRTstar", 0.2, 3), setup)
    assert record["solved"] and record["valid"] and record["correct_solution"] and record["correct_solution_strict"]
    assert record["best_cost"] == pytest.approx(2.1497, abs=1e-4)  # the straight line is free on P1
    assert setup.recheck(np.array(record["path"]))[0]
    json.dumps(record, allow_nan=False)  # JSON-safe


def test_problem_files_and_planner_names():
    shipped = runner.builtin_problems()
    assert {"lab_p1", "lab_p1_manual_goal", "dense_g1", "dense_g2", "dense_g3"} <= set(shipped)
    for name in ("dense_g1", "dense_g2", "dense_g3"):
        setup = runner.build_setup(runner.load_problem(name))
        assert not setup.primitives.is_motion_valid(setup.problem.start, setup.problem.goal)
        assert setup.spec.best_known_cost is not None and setup.spec.best_known_cost > \
            setup.primitives.distance(setup.problem.start, setup.problem.goal)
    manual = runner.load_problem("lab_p1_manual_goal")
    assert manual.goal == [1.51, 0.61, 1.41]
    assert runner.expand_planner_names(["ompl.BITstar"]) == ["ompl.BITstar/state", "ompl.BITstar/edge"]
    with pytest.raises(ValueError, match="unknown planner"):
        runner.expand_planner_names(["RRTfoo"])


def _main_exit(argv, capsys):
    """Run the CLI in this process (argparse errors raise SystemExit); returns (code, stderr lines)."""
    from robot_3r_planners.bench.cli import main

    with pytest.raises(SystemExit) as raised:
        main(argv)
    return raised.value.code, capsys.readouterr().err.strip().splitlines()


@pytest.mark.parametrize("argv, message", [
    (["--budgets", "-1"], "must be a positive number of seconds"),
    (["--seeds", "zero"], "not an integer"),
    (["--planners", "ours.Dijkstra"], "unknown planner 'ours.Dijkstra'"),
    (["--planners", "ompl.RRTstar/grid"], "unknown OMPL checker mode 'grid'"),
    (["--problems", "nope"], "unknown problem 'nope'"),
    (["--problem", "/nonexistent/p.yaml"], "unknown problem '/nonexistent/p.yaml'"),
    (["--frobnicate"], "unrecognized arguments: --frobnicate"),
    (["--iterations", "0"], "argument --iterations: must be >= 1, got '0'"),
    (["--cluster", "spark://head:7077"], "argument --cluster: expected ray, ray://auto or ray://HOST:PORT"),
    (["--from-runs", "/dev/zero"], "--from-runs: /dev/zero: is a device, not a regular file"),
    (["--from-runs", "/"], "--from-runs: /: is a directory, not a file"),
])
def test_bad_flags_are_one_line_and_exit_2(argv, message, tmp_path, capsys):
    code, lines = _main_exit(["--out", str(tmp_path), *argv], capsys)
    assert code == 2
    assert len(lines) == 1 and message in lines[0], lines


def test_bad_flags_from_the_console_script(tmp_path):
    completed = run(["robot_3r_bench", "--out", str(tmp_path), "--budgets", "0"], timeout=60)
    assert completed.returncode == 2
    assert completed.stderr.strip() == ("robot_3r_bench: error: argument --budgets: must be a positive number of "
                                        "seconds, got '0' (see --help)")


def test_bad_problem_file_is_one_line(tmp_path, capsys):
    problem = tmp_path / "bad.yaml"
    problem.write_text(USER_PROBLEM.replace('goal: [-1.5, "pi/2 - 0.0708", 0.0]', "goal: [0.0, 0.0, 3.5]"))
    code, lines = _main_exit(["--problem", str(problem), "--planners", "ours.RRT", "--out", str(tmp_path)], capsys)
    assert code == 2 and len(lines) == 1
    assert "bad.yaml" in lines[0] and "goal [0.0, 0.0, 3.5] is invalid" in lines[0]
    problem.write_text(USER_PROBLEM.replace("resolution: 0.1", "resolution: 0.1\nspeed: fast"))
    code, lines = _main_exit(["--problem", str(problem), "--out", str(tmp_path)], capsys)
    assert code == 2 and len(lines) == 1 and "unknown key(s) speed" in lines[0]
    problem.write_text("goal: [1, 2\n")
    code, lines = _main_exit(["--problem", str(problem), "--out", str(tmp_path)], capsys)
    assert code == 2 and len(lines) == 1 and "cannot read the problem" in lines[0]


@pytest.mark.slow
def test_iteration_limit_makes_records_independent_of_the_pool(tmp_path):
    """--iterations: the same seed gives the same path, cost and iterations on 1 or 2 workers, any load."""
    problem = tmp_path / "my_dense.yaml"
    problem.write_text(USER_PROBLEM)
    planners = ["ours.RRTstar", "ours.PRMstar"]
    records = []
    for jobs in ("1", "2"):
        out = tmp_path / f"jobs{jobs}"
        completed = run(["robot_3r_bench", "--problem", str(problem), "--planners", *planners, "--budgets", "120",
                         "--iterations", "2", "--seeds", "2", "--jobs", jobs, "--out", str(out), "--no-plots",
                         "--no-progress"], timeout=300, fresh=True)  # a hash seed each (rosutil.run)
        assert completed.returncode == 0, completed.stderr
        records.append({(r["planner"], r["seed"]): r for r in read_jsonl(out / "runs.jsonl")})
    one, two = records
    assert set(one) == set(two) == {(p, s) for p in planners for s in (0, 1)}
    for key, record in one.items():
        assert record["max_iterations"] == 2 and record["iterations"] == 2, record["message"]
        for name in ("path", "best_cost", "iterations", "solved", "graph_states", "status"):
            assert record[name] == two[key][name], (key, name)
    assert all(one[("ours.PRMstar", s)]["graph_states"] > 2 for s in (0, 1))  # it did grow its roadmap


def test_a_worker_that_dies_without_a_record_is_one_line_and_the_sweep_goes_on(monkeypatch, capsys):
    """run_tasks forks a process per run: one that dies before it sends its record (as a crash in
    C would) is reported on stderr with its exit status, and the other runs' records still come."""
    def worker(task):
        if task.seed == 1:
            os._exit(3)  # the forked child ends here, without a record
        return {"problem": task.problem, "planner": task.planner, "seed": task.seed}

    monkeypatch.setattr(runner, "_worker", worker)  # the forked children inherit it
    tasks = [runner.Task("p", "ours.RRT", 0.1, seed) for seed in range(4)]
    records = []
    runner.run_tasks(tasks, jobs=2, on_record=records.append, progress=False)
    assert sorted(r["seed"] for r in records) == [0, 2, 3]
    assert capsys.readouterr().err.splitlines() == [
        "robot_3r_bench: the run of ours.RRT on p (seed 1) ended with exit status 3 and no record"]
