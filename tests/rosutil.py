"""Helpers for tests that run our real nodes as separate processes.

A :class:`NodeProcess` starts one of the project's console scripts (``robot_3r_sim``,
``sampling_based_planner``, ...) with the test run's ROS environment, collects its output
line by line in a background thread, lets a test wait for a line with a timeout (never a
fixed sleep), and stops the process with SIGINT, then SIGTERM, then SIGKILL.
"""
from __future__ import annotations

import os
import re
import shutil
import signal
import subprocess
import sys
import threading
import time
from typing import Iterable, Sequence

import forkserver
from robot_3r_description.processes import stop_process

LADDER_SIGNALS = (signal.SIGINT, signal.SIGTERM, signal.SIGKILL)
#: Environment of a process a test kills with SIGKILL: UDP only, no Fast DDS shared memory. A peer
#: that later writes to the shared-memory port of a process killed while it held the port's mutex
#: can block forever inside rcl_publish, with the GIL held (Fast DDS 2.14 port recovery, eProsima
#: Fast-DDS issue #6485; seen here as a test worker hung in Publisher.publish).
KILLABLE_ENV = {"FASTDDS_BUILTIN_TRANSPORTS": "UDPv4"}


def executable(name: str) -> str:
    """Absolute path of one of our console scripts in the running interpreter's environment."""
    candidate = os.path.join(os.path.dirname(sys.executable), name)
    if os.path.exists(candidate):
        return candidate
    found = shutil.which(name)
    if found is None:
        raise FileNotFoundError(f"console script {name!r} is not installed in {sys.prefix}")
    return found


class NodeProcess:
    """One running node (or any command) with captured, line-buffered output.

    A console script starts from this worker's fork server (forkserver.py: the same program with
    numpy, rclpy and the messages already imported); ``fresh=True`` execs it, for a test of the
    start-up itself or one that compares two processes' results."""

    def __init__(self, argv: Sequence[str], env: dict | None = None, cwd: str | None = None,
                 fresh: bool = False):
        cmd = list(argv)
        if not os.path.isabs(cmd[0]) and os.sep not in cmd[0]:
            cmd[0] = executable(cmd[0])
        full_env = dict(os.environ)
        full_env["PYTHONUNBUFFERED"] = "1"
        if env:
            full_env.update(env)
        self.argv = cmd
        self._faulthandler = bool(full_env.get("PYTHONFAULTHANDLER"))
        self.lines: list[str] = []
        self._cond = threading.Condition()
        self.proc = _start(cmd, full_env, cwd, fresh, merge_stderr=True)
        self._reader = threading.Thread(target=self._read, daemon=True)
        self._reader.start()

    def _read(self) -> None:
        assert self.proc.stdout is not None
        for line in self.proc.stdout:
            with self._cond:
                self.lines.append(line.rstrip("\n"))
                self._cond.notify_all()
        with self._cond:
            self._cond.notify_all()

    @property
    def output(self) -> str:
        with self._cond:
            return "\n".join(self.lines)

    def wait_for(self, pattern: str, timeout: float = 30.0, start: int = 0) -> re.Match:
        """Block until a line matches ``pattern`` (a regex); raise AssertionError on timeout or exit."""
        regex = re.compile(pattern)
        deadline = time.monotonic() + timeout
        index = start
        with self._cond:
            while True:
                while index < len(self.lines):
                    match = regex.search(self.lines[index])
                    if match:
                        return match
                    index += 1
                if self.proc.poll() is not None and not self._reader.is_alive():
                    raise AssertionError(
                        f"{os.path.basename(self.argv[0])} exited ({self.proc.returncode}) before "
                        f"printing /{pattern}/; output:\n{self.output_unlocked()}")
                remaining = deadline - time.monotonic()
                if remaining <= 0:
                    raise AssertionError(
                        f"timeout after {timeout:.0f} s waiting for /{pattern}/ from "
                        f"{os.path.basename(self.argv[0])}; output:\n{self.output_unlocked()}")
                self._cond.wait(min(remaining, 0.2))

    def output_unlocked(self) -> str:
        return "\n".join(self.lines)

    def wait_exit(self, timeout: float = 30.0) -> int:
        """Wait for the process to exit by itself; return its exit code."""
        try:
            code = self.proc.wait(timeout=timeout)
        except subprocess.TimeoutExpired as exc:
            self._dump_stacks()
            self.stop()
            raise AssertionError(
                f"{os.path.basename(self.argv[0])} did not exit within {timeout:.0f} s; "
                f"output:\n{self.output}") from exc
        self._reader.join(timeout=5)
        return code

    def _dump_stacks(self, timeout: float = 5.0) -> None:
        """Where a hung program is: SIGABRT makes faulthandler (PYTHONFAULTHANDLER, set by
        conftest) print every thread's Python stack into the output, even with the GIL held."""
        if not self._faulthandler or self.proc.poll() is not None:
            return
        try:
            os.kill(self.proc.pid, signal.SIGABRT)
            self.proc.wait(timeout=timeout)
        except (ProcessLookupError, subprocess.TimeoutExpired):
            pass
        self._reader.join(timeout=2)

    def stop(self, timeouts: Iterable[float] = (5.0, 3.0, 2.0)) -> int | None:
        """Stop with SIGINT, then SIGTERM, then SIGKILL (the project's one ladder); the exit code."""
        stop_process(self.proc, tuple(zip(LADDER_SIGNALS, timeouts)), group=True)
        self._reader.join(timeout=5)
        return self.proc.returncode

    def __enter__(self) -> "NodeProcess":
        return self

    def __exit__(self, *exc) -> None:
        self.stop()


def _start(cmd: list, env: dict, cwd, fresh: bool, merge_stderr: bool):
    """A running ``cmd`` with its output on pipes (text): from the fork server when it can be,
    else ``subprocess.Popen``; either way in a session of its own."""
    if not fresh:
        out_r, out_w = os.pipe()
        err_r, err_w = (None, out_w) if merge_stderr else os.pipe()
        try:
            with open(os.devnull, "rb") as devnull:
                proc = forkserver.popen(cmd, env, cwd, devnull.fileno(), out_w, err_w)
        finally:
            os.close(out_w)
            if err_r is not None:
                os.close(err_w)
        if proc is not None:
            # text as Popen(text=True) reads it: the locale's encoding, universal newlines
            proc.stdout = open(out_r)
            proc.stderr = None if err_r is None else open(err_r)
            return proc
        os.close(out_r)
        if err_r is not None:
            os.close(err_r)
    return subprocess.Popen(
        cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT if merge_stderr else subprocess.PIPE,
        stdin=subprocess.DEVNULL, env=env, cwd=cwd, text=True, bufsize=1, start_new_session=True)


def run(argv: Sequence[str], timeout: float = 120.0, env: dict | None = None,
        cwd: str | None = None, fresh: bool = False) -> subprocess.CompletedProcess:
    """Run a command to completion with the test environment; output captured as text.
    A console script starts from the fork server unless ``fresh`` (see :class:`NodeProcess`)."""
    cmd = list(argv)
    if not os.path.isabs(cmd[0]) and os.sep not in cmd[0] and cmd[0] != sys.executable:
        try:
            cmd[0] = executable(cmd[0])
        except FileNotFoundError:
            pass
    full_env = dict(os.environ)
    if env:
        full_env.update(env)
    proc = _start(cmd, full_env, cwd, fresh, merge_stderr=False)
    try:
        out, err = _communicate(proc, timeout)
    except subprocess.TimeoutExpired:
        stop_process(proc, ((signal.SIGKILL, 5.0),), group=True)
        raise
    finally:
        for pipe in (proc.stdout, proc.stderr):
            pipe.close()
    return subprocess.CompletedProcess(cmd, proc.returncode, out, err)


def _communicate(proc, timeout: float) -> tuple[str, str]:
    """Both pipes read to their end and the exit awaited, within ``timeout`` s in all."""
    if isinstance(proc, subprocess.Popen):
        return proc.communicate(timeout=timeout)
    texts: dict = {}
    readers = [threading.Thread(target=lambda k=k, f=f: texts.__setitem__(k, f.read()), daemon=True)
               for k, f in (("out", proc.stdout), ("err", proc.stderr))]
    deadline = time.monotonic() + timeout
    for reader in readers:
        reader.start()
    proc.wait(timeout=timeout)
    for reader in readers:
        reader.join(max(0.0, deadline - time.monotonic()))
        if reader.is_alive():  # a grandchild holds the pipe open
            raise subprocess.TimeoutExpired(proc.args, timeout)
    return texts["out"], texts["err"]
