"""Run a concept script's own code inside the test process, as ``python script.py ARGS`` would.

Why: a fresh interpreter spends about 0.9 s of CPU importing numpy, matplotlib and the robot_3r
packages before the script's first line; the concept tests run about 150 commands. In-process the
imports happen once per test worker; what runs is the same file with the same argv, working
directory, stdin (empty) and exit status. The suite still starts every script in a real
interpreter too (their ``--help`` tests, ``python -S``, and the Ctrl+C tests).

What the interpreter would do and this emulates: ``sys.exit(code)`` (an int, None → 0, a text →
that text on stderr and 1), an uncaught exception (its traceback on stderr, 1), Ctrl+C (130).
What would leak between runs is reset: open matplotlib figures, numpy's print options, warning
filters and the "shown once" registry.
"""
from __future__ import annotations

import contextlib
import io
import os
import runpy
import subprocess
import sys
import traceback
import warnings
from pathlib import Path
from typing import Sequence

import numpy as np


def run_script(script: Path, args: Sequence[str], cwd) -> subprocess.CompletedProcess:
    """Run ``script`` with ``args`` in ``cwd``; returncode, stdout and stderr as ``subprocess.run``."""
    import matplotlib  # here, not at import: only the workers that run scripts pay for it

    matplotlib.use("Agg")  # headless, as MPLBACKEND=Agg does for a subprocess
    argv = [str(script), *map(str, args)]
    out, err = io.StringIO(), io.StringIO()
    saved_argv, saved_path, saved_cwd, saved_stdin = sys.argv, list(sys.path), os.getcwd(), sys.stdin
    saved_print = np.get_printoptions()
    code = 0
    try:
        sys.argv = argv
        sys.path.insert(0, str(Path(script).parent))  # what the interpreter puts first
        sys.stdin = io.StringIO("")
        os.chdir(cwd)
        with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err), warnings.catch_warnings():
            warnings.simplefilter("default")
            try:
                runpy.run_path(str(script), run_name="__main__")
            except SystemExit as stop:
                if stop.code is None:
                    code = 0
                elif isinstance(stop.code, int):
                    code = stop.code
                else:
                    print(stop.code, file=sys.stderr)
                    code = 1
            except KeyboardInterrupt:
                traceback.print_exc()
                code = 130
            except Exception:  # what the interpreter prints for an uncaught exception
                traceback.print_exc()
                code = 1
    finally:
        sys.argv, sys.stdin = saved_argv, saved_stdin
        sys.path[:] = saved_path
        os.chdir(saved_cwd)
        np.set_printoptions(**saved_print)
        if "matplotlib.pyplot" in sys.modules:  # the script drew
            sys.modules["matplotlib.pyplot"].close("all")
    return subprocess.CompletedProcess(argv, code, out.getvalue(), err.getvalue())
