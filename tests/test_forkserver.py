"""The tests' process harness (rosutil.py, forkserver.py). The fork server starts the same program
an exec would: same output, same exit status, same session, environment and working directory; and
it execs whatever it cannot start faithfully. A program that does not exit in time shows where."""
from __future__ import annotations

import os
import re
import signal
import subprocess

import pytest

import forkserver
from rosutil import NodeProcess, executable, run

pytestmark = pytest.mark.ros
#: with ROBOT_3R_TEST_FORK=0 every process is exec'd: only the switch itself is left to test
forking = pytest.mark.skipif(os.environ.get("ROBOT_3R_TEST_FORK", "1") == "0",
                             reason="ROBOT_3R_TEST_FORK=0: the fork server is switched off")

#: rcutils' log stamp, the one thing two runs of the same command print differently
STAMP = re.compile(r"\[\d+\.\d+\]")


@forking
@pytest.mark.parametrize("argv", [
    ["robot_3r_param", "--help"],
    ["robot_3r_param", "--frobnicate"],
    ["sampling_based_planner", "--ros-args", "-p", "rrts_expand_dist:=-1.0"],
    ["sampling_based_planner", "goal_config:=[1, 2, 3]"],
    ["robot_3r_render", "no_such_recording.mcap"],
], ids=["help", "bad-flag", "bad-parameter", "stray-argument", "unknown-file"])
def test_forked_and_execed_runs_print_and_exit_alike(argv, tmp_path):
    with NodeProcess(argv, cwd=str(tmp_path)) as forked:
        forked_code = forked.wait_exit(timeout=60)
    with NodeProcess(argv, cwd=str(tmp_path), fresh=True) as execed:
        execed_code = execed.wait_exit(timeout=60)
    assert isinstance(forked.proc, forkserver.ForkedProcess)
    assert isinstance(execed.proc, subprocess.Popen)
    assert forked_code == execed_code
    assert (forked_code == 0) == (argv[-1] == "--help")
    assert STAMP.sub("[t]", forked.output) == STAMP.sub("[t]", execed.output)
    assert forked.output  # something to compare
    # rosutil.run (stdout and stderr apart) agrees too
    completed, fresh = run(argv, cwd=str(tmp_path)), run(argv, cwd=str(tmp_path), fresh=True)
    assert (completed.returncode, STAMP.sub("[t]", completed.stdout), STAMP.sub("[t]", completed.stderr)) == \
        (fresh.returncode, STAMP.sub("[t]", fresh.stdout), STAMP.sub("[t]", fresh.stderr))


def _stat(pid: int) -> list[str]:
    with open(f"/proc/{pid}/stat") as f:
        return f.read().rsplit(")", 1)[1].split()  # after the name: state, ppid, pgrp, session ...


def _pipes_and_sockets(pid: int) -> set[str]:
    links = set()
    for fd in os.listdir(f"/proc/{pid}/fd"):
        try:
            links.add(os.readlink(f"/proc/{pid}/fd/{fd}"))
        except OSError:  # closed meanwhile
            pass
    return {link for link in links if link.startswith(("socket:", "pipe:"))}


@forking
def test_a_forked_node_has_its_own_session_environment_and_folder_and_stops_on_ctrl_c(tmp_path):
    # rcutils reads the format in rclpy.init: the C environment has the requested variables
    probe = {"RCUTILS_CONSOLE_OUTPUT_FORMAT": "[{severity}] fork probe: {message}"}
    with NodeProcess(["simple_obstacle_publisher"], env=probe, cwd=str(tmp_path)) as node:
        node.wait_for(r"^\[INFO\] fork probe: Published \d+ obstacle markers", timeout=60)
        pid = node.proc.pid
        assert isinstance(node.proc, forkserver.ForkedProcess)
        _state, _ppid, group, session = _stat(pid)[:4]
        assert int(group) == int(session) == pid  # start_new_session=True
        with open(f"/proc/{pid}/comm") as f:
            assert f.read().strip() == "simple_obstacle"  # the script's name, 15 bytes
        assert os.readlink(f"/proc/{pid}/cwd") == str(tmp_path)
        # none of the server's sockets and pipes (its request socket, its wake-up pipe, the status
        # channels of other children)
        assert {"0", "1", "2"} <= set(os.listdir(f"/proc/{pid}/fd"))
        server = forkserver._client._server
        assert server is not None
        assert not _pipes_and_sockets(pid) & _pipes_and_sockets(server.pid)
        assert node.proc.poll() is None
        node.proc.send_signal(signal.SIGINT)
        assert node.wait_exit(timeout=15) == 0  # a node's Ctrl+C status
    assert "Traceback" not in node.output


@forking
def test_a_child_starts_in_the_callers_folder_of_the_moment(tmp_path, monkeypatch):
    """As Popen: no cwd is the caller's current folder, a relative one is relative to it."""
    (tmp_path / "sub").mkdir()
    assert run(["robot_3r_param", "--help"]).returncode == 0  # the server runs, in another folder
    monkeypatch.chdir(tmp_path)
    for cwd, expected in ((None, tmp_path), ("sub", tmp_path / "sub")):
        with NodeProcess(["simple_obstacle_publisher"], cwd=cwd) as node:
            node.wait_for(r"Published \d+ obstacle markers", timeout=60)
            assert isinstance(node.proc, forkserver.ForkedProcess)
            assert os.readlink(f"/proc/{node.proc.pid}/cwd") == str(expected)


@forking
def test_a_killed_child_reports_the_signal_as_popen_does():
    with NodeProcess(["simple_obstacle_publisher"], env={"FASTDDS_BUILTIN_TRANSPORTS": "UDPv4"}) as node:
        node.wait_for(r"Published \d+ obstacle markers", timeout=60)
        os.kill(node.proc.pid, signal.SIGKILL)
        assert node.wait_exit(timeout=15) == -signal.SIGKILL
    with NodeProcess(["robot_3r_param", "--timeout", "30", "list", "/no_such_node"]) as waiting:
        with pytest.raises(subprocess.TimeoutExpired):  # wait(timeout) on a live one, as Popen's
            waiting.proc.wait(timeout=0.05)
        assert waiting.proc.poll() is None


@pytest.mark.parametrize("env", [{"OPENBLAS_NUM_THREADS": "2"}, {"PYTHONHASHSEED": "7"},
                                 {"ROBOT_3R_TEST_FORK": "0"}], ids=["blas", "hash-seed", "switched-off"])
def test_what_the_server_cannot_start_faithfully_is_execed(env, monkeypatch):
    if "ROBOT_3R_TEST_FORK" in env:
        monkeypatch.setenv("ROBOT_3R_TEST_FORK", "0")
    with NodeProcess(["robot_3r_param", "--help"], env=env) as proc:
        assert proc.wait_exit(timeout=60) == 0
    assert isinstance(proc.proc, subprocess.Popen)
    assert "usage: robot_3r_param" in proc.output


@forking
def test_only_this_interpreters_console_scripts_are_forked(tmp_path):
    assert forkserver.eligible([executable("robot_3r_sim")], None)
    assert not forkserver.eligible(["/bin/sh", "-c", "true"], None)
    assert not forkserver.eligible([executable("robot_3r_sim")], str(tmp_path / "missing"))
    other = tmp_path / "robot_3r_sim"
    other.write_text("#!/bin/sh\necho hi\n")
    assert not forkserver.eligible([str(other)], None)


@pytest.mark.parametrize("fresh", [False, True], ids=["forked", "execed"])
def test_a_program_that_does_not_exit_in_time_shows_its_stacks(fresh):
    """wait_exit's failure carries every thread's Python stack (faulthandler, on SIGABRT)."""
    with NodeProcess(["robot_3r_param", "--timeout", "60", "list", "/no_such_node"], fresh=fresh) as waiting:
        with pytest.raises(AssertionError, match="did not exit within 1 s") as failure:
            waiting.wait_exit(timeout=1.0)
    message = str(failure.value)
    assert "Fatal Python error: Aborted" in message
    assert re.search(r'Current thread 0x[0-9a-f]+ \(most recent call first\):\n  File "', message), message
    assert waiting.proc.returncode == -signal.SIGABRT
