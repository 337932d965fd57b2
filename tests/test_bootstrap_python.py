"""scripts/bootstrap: PYTHON may name a command on PATH or give a path; bad values are one clear error.

The script runs from a copy in an empty folder, so it only ever makes a .venv there (and stops at
the next step, which needs the project's pyproject.toml), never touches the repository's venv.
"""
import os
import pathlib
import shutil
import subprocess
import sys

import pytest

ROOT = pathlib.Path(__file__).resolve().parent.parent


@pytest.fixture
def bare_copy(tmp_path):
    (tmp_path / "scripts").mkdir()
    shutil.copy2(ROOT / "scripts" / "bootstrap", tmp_path / "scripts" / "bootstrap")
    return tmp_path


def bootstrap(root, python, timeout=240):
    env = {k: v for k, v in os.environ.items() if k not in ("VIRTUAL_ENV", "ROS_DISTRO")}
    env["PYTHON"] = python
    return subprocess.run(["bash", str(root / "scripts" / "bootstrap")], cwd=root, env=env,
                          capture_output=True, text=True, timeout=timeout)


def errors(result):
    return [line for line in result.stderr.splitlines() if line.startswith("[bootstrap] ")]


@pytest.mark.parametrize("python, error, fix", [
    ("/nonexistent/bin/python3", "PYTHON=/nonexistent/bin/python3 is not an executable file",
     "set PYTHON to the path of a Python 3.10-3.13 interpreter"),
    ("python3.99-nowhere", "PYTHON=python3.99-nowhere is not a command on PATH",
     "give its path instead (PYTHON=/path/to/python3.13)"),
    ("/bin/true", "PYTHON=/bin/true is not a working Python",
     "set PYTHON to python3.10, python3.11, python3.12 or python3.13"),
])
def test_bad_python_is_one_error_and_one_fix(bare_copy, python, error, fix):
    result = bootstrap(bare_copy, python)
    assert result.returncode == 1
    lines = errors(result)
    assert len(lines) == 2 and error in lines[0] and fix in lines[1], result.stderr
    assert not (bare_copy / ".venv").exists()


@pytest.mark.slow  # makes a real venv (ensurepip): tens of seconds on a loaded machine
def test_a_path_to_an_interpreter_makes_the_venv_with_it(bare_copy):
    interpreter = os.path.realpath(sys.executable)  # the base Python behind this venv's symlink
    result = bootstrap(bare_copy, interpreter)
    assert f"[bootstrap] python: creating .venv with {interpreter} (Python " in result.stdout, \
        result.stdout + result.stderr
    made = subprocess.run([str(bare_copy / ".venv" / "bin" / "python"), "-c",
                           "import sys; print(sys.version_info[:3])"], capture_output=True, text=True, timeout=30)
    assert made.stdout.strip() == str(tuple(sys.version_info[:3]))
