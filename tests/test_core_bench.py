"""The planners' benchmark script: help text and usage errors (the figures themselves are not tested)."""
import pathlib
import subprocess

import pytest

ROOT = pathlib.Path(__file__).resolve().parent.parent
SCRIPT = ROOT / "scripts" / "bench_planners"


def _run(*args):
    return subprocess.run([str(SCRIPT), *args], capture_output=True, text=True, timeout=60)


def test_help_explains_the_flags_with_an_example():
    done = _run("--help")
    assert done.returncode == 0
    for flag in ("--seeds", "--only", "--budgets", "--jsonl", "--no-ompl"):
        assert flag in done.stdout
    assert "bench_planners --only p1" in done.stdout and "P1" in done.stdout


@pytest.mark.parametrize("args, message", [
    (["--seeds", "0"], "must be >= 1"),
    (["--budgets", "-1"], "a budget must be > 0 s"),
    (["--budgets", "fast"], "not a number of seconds"),
    (["--only", "mars"], "invalid choice"),
])
def test_bad_values_are_usage_errors(args, message):
    done = _run(*args)
    assert done.returncode == 2
    assert message in done.stderr and "Traceback" not in done.stderr


def test_unwritable_jsonl_is_one_line_error(tmp_path):
    done = _run("--only", "p1", "--jsonl", str(tmp_path / "missing" / "runs.jsonl"))
    assert done.returncode == 2 and "cannot write" in done.stderr
    assert len(done.stderr.strip().splitlines()) == 1
