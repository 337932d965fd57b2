"""scripts/bench_planners states its expected duration and reports progress while it runs."""
import pathlib
import re
import subprocess

import pytest

from robot_3r_planners.bench.planners import planned_seconds

SCRIPT = pathlib.Path(__file__).resolve().parent.parent / "scripts" / "bench_planners"


def test_planned_duration_is_the_sum_of_the_budgets():
    # defaults: 3 goals x (0.25 + 1 + 5) s x (2 ours + 2 OMPL) x 10 seeds, the lab rows at 1 s
    # (2 x 10 x 1 s per goal) and P1 (1 s per seed)
    assert planned_seconds(10, [0.25, 1.0, 5.0], 3, None, True) == pytest.approx(750 + 60 + 10)
    assert planned_seconds(10, [0.25, 1.0, 5.0], 3, None, False) == pytest.approx(375 + 60 + 10)
    assert planned_seconds(4, [2.0], 1, "dense", True) == pytest.approx(4 * 4 * 2.0)
    assert planned_seconds(5, [0.25, 1.0, 5.0], 3, "p1", True) == pytest.approx(5.0)


def test_a_run_states_its_duration_and_reports_progress():
    done = subprocess.run([str(SCRIPT), "--only", "p1", "--seeds", "1"], capture_output=True, text=True,
                          timeout=180)
    assert done.returncode == 0, done.stderr
    assert re.search(r"^expected duration: about 1 s \(the sum of the time budgets", done.stdout, re.MULTILINE)
    lines = [line for line in done.stderr.splitlines() if line.startswith("[progress]")]
    assert [re.match(r"\[progress\] (P1 [^:]+): (\d+) % done", line).groups() for line in lines] == [
        ("P1 direct check", "33"), ("P1 no direct, uniform", "67"), ("P1 no direct, goal bias 0.3", "100")]
    assert "about 0 s left" in lines[-1]
