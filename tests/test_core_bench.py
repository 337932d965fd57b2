"""The planners' benchmark script: help text and usage errors (the figures themselves are not tested)."""
import pathlib
import subprocess

import pytest

ROOT = pathlib.Path(__file__).resolve().parent.parent
SCRIPT = ROOT / "scripts" / "bench_planners"


def _run(*args):
    return subprocess.run([str(SCRIPT), *args], capture_output=True, text=True, timeout=60)


@pytest.mark.parametrize("args, message", [
    (["--seeds", "0"], "must be >= 1"),
    (["--budgets", "-1"], "a budget must be > 0 s"),
    (["--budgets", "fast"], "not a number of seconds"),
    (["--only", "mars"], "invalid choice"),
    (["--seed", "-1"], "expected an integer >= 0"),
])
def test_bad_values_are_usage_errors(args, message):
    done = _run(*args)
    assert done.returncode == 2
    assert message in done.stderr and "Traceback" not in done.stderr


def test_unwritable_jsonl_is_one_line_error(tmp_path):
    done = _run("--only", "p1", "--jsonl", str(tmp_path / "missing" / "runs.jsonl"))
    assert done.returncode == 2 and "cannot write" in done.stderr
    assert len(done.stderr.strip().splitlines()) == 1


def test_jsonl_holds_the_bench_runners_records(tmp_path):
    # bench_planners is a caller of robot_3r_bench's runner: --jsonl writes its records (the
    # runs.jsonl format), one per run: P1's three variants x (first path, Informed RRT* 0.2 s)
    import json

    from robot_3r_planners.bench.records import RECORD_FIELDS

    path = tmp_path / "runs.jsonl"
    done = _run("--only", "p1", "--seeds", "1", "--jsonl", str(path))
    assert done.returncode == 0, done.stderr
    records = [json.loads(line) for line in path.read_text().splitlines()]
    assert [(r["experiment"], r["planner"]) for r in records] == [
        (f"P1 {run}, {variant}", planner)
        for variant in ("direct check", "no direct, uniform", "no direct, goal bias 0.3")
        for run, planner in (("RRT* first path", "ours.RRTstar"), ("Informed RRT* 0.2 s", "ours.InformedRRTstar"))]
    assert all(set(RECORD_FIELDS) <= set(r) for r in records)
    assert {r["scene"] for r in records} == {"sparse"} and {r["seed"] for r in records} == {0}
    # the direct check finds the straight line, the optimum; the first-path runs stop there
    direct_first, direct_informed = records[0], records[1]
    assert direct_first["valid"] and direct_first["best_cost"] == pytest.approx(2.1497, abs=1e-4)
    assert direct_first["settings"]["search_until_max_iter"] is False and direct_first["time_limit"] == 5.0
    assert direct_informed["settings"]["search_until_max_iter"] is True and direct_informed["time_limit"] == 0.2
    assert records[4]["settings"]["use_goal_biased_sampling"] and records[4]["settings"]["goal_sample_rate"] == 0.3
    # the table row is read from these records
    row = next(line for line in done.stdout.splitlines() if line.startswith("direct check"))
    assert row.split()[4] == "2.1497" and "within 1 % of c* after 0.2 s: 1/1 seeds" in done.stdout
