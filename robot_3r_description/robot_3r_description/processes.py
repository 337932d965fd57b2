"""Stopping child processes: the one stop ladder (SIGINT, wait, SIGTERM, wait, SIGKILL).

A ROS node treats SIGINT as Ctrl+C and shuts down cleanly (destroys its nodes, closes its files);
SIGTERM is what ``ros2 launch`` and systemd send next; SIGKILL cannot be refused. Each rung goes to
every process still running at the same time, then waits for all of them up to the rung's time, so
stopping N children takes about as long as the slowest one, not the sum.

``group=True`` signals each child's whole process group (``os.killpg``): for children started with
``start_new_session=True`` that have children of their own (the demo's bringup, a test's stack).
"""
from __future__ import annotations

import os
import signal
import subprocess
import time
from typing import Iterable, Sequence

#: (signal, seconds to wait after it): the demo's and the tests' ladder
LADDER = ((signal.SIGINT, 5.0), (signal.SIGTERM, 3.0), (signal.SIGKILL, 2.0))


def _send(proc: subprocess.Popen, sig: int, group: bool) -> None:
    try:
        if group:
            os.killpg(proc.pid, sig)
        else:
            proc.send_signal(sig)
    except (ProcessLookupError, PermissionError):  # gone already (or its group is)
        pass


def stop_processes(procs: Iterable[subprocess.Popen], steps: Sequence = LADDER,
                   group: bool = False) -> list:
    """Stop every process in ``procs`` with the ``steps`` ladder; their return codes (None for one
    that survived even the last rung's wait)."""
    procs = list(procs)
    for sig, limit in steps:
        running = [p for p in procs if p.poll() is None]
        if not running:
            break
        for p in running:
            _send(p, sig, group)
        deadline = time.monotonic() + limit
        for p in running:
            try:
                p.wait(timeout=max(0.0, deadline - time.monotonic()))
            except subprocess.TimeoutExpired:
                pass
    return [p.poll() for p in procs]


def stop_process(proc: subprocess.Popen, steps: Sequence = LADDER, group: bool = False):
    """:func:`stop_processes` for one process; its return code."""
    return stop_processes([proc], steps, group)[0]
