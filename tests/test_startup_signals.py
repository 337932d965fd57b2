"""Ctrl+C and SIGTERM at any moment of start-up and shutdown (issue 13 item 7), and output into a
closed pipe (issue 16 item 9), for every executable, as real processes.

Each case starts an executable in a session of its own, waits until the start-up guard
(robot_3r_description/startup.py) is in place, signals it after a seeded random delay and then
checks: exit within a generous bound, the promised exit status, no traceback on stdout or stderr
and no process of its session left behind (bringup, the demo, the benchmark pool and bench_sim
start children).

Moments are counted from the guard's installation, seen as SIGTERM turning up in the process's
caught-signal mask (/proc/PID/status SigCgt; Python alone does not catch SIGTERM). Before that the
interpreter itself is starting (exec, ``site`` and the venv's .pth hooks: tens of ms); a signal
there is Python's business, not ours (see startup.py). A table of every case is written to
artifacts/startup_signals.md.
"""
from __future__ import annotations

import concurrent.futures
import os
import random
import re
import signal
import subprocess
import sys
import threading
import time
from dataclasses import dataclass, field

import pytest

pytest.importorskip("rclpy")

from rosutil import NodeProcess, executable

pytestmark = pytest.mark.ros

SEED = int(os.environ.get("ROBOT_3R_SIGNAL_SEED", "13"))  # the moments below come from it
STOP_BOUND = 8.0   # s from the signal to the exit that the tests accept (target: under 2 s; the
                   # start-up cases take 0.0-1.5 s even at load 20, a running demo stops 4 nodes)
PARALLEL = 3       # independent processes signalled at the same time
ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
SIGTERM_BIT = 1 << (signal.SIGTERM - 1)
BAD_OUTPUT = ("Traceback", "Fatal Python error", "Exception ignored", "KeyboardInterrupt")


@dataclass
class Outcome:
    name: str
    moment: str
    sig: int
    rc: int | None = None
    guard_after: float = float("nan")  # s from spawn to the guard's handlers
    exit_after: float = float("nan")   # s from the (first) signal to the exit
    exited_before_signal: bool = False
    leftovers: list = field(default_factory=list)
    output: str = ""


def _signal_mask(status_path: str, field: str) -> int:
    """A signal mask (``SigCgt``, ``SigBlk`` ...) from a /proc status file; 0 when it is gone."""
    try:
        with open(status_path) as f:
            for line in f:
                if line.startswith(field + ":"):
                    return int(line.split()[1], 16)
    except OSError:
        pass
    return 0


def _guard_installed(pid: int) -> bool:
    return bool(_signal_mask(f"/proc/{pid}/status", "SigCgt") & SIGTERM_BIT)


def _session(sid: int) -> list[str]:
    """'pid command' of every live process in session ``sid``."""
    found = []
    for entry in os.listdir("/proc"):
        if not entry.isdigit():
            continue
        try:
            with open(f"/proc/{entry}/stat") as f:
                stat = f.read()
        except OSError:
            continue
        fields = stat[stat.rindex(")") + 2:].split()  # state ppid pgrp session ...
        if int(fields[3]) == sid and fields[0] != "Z":
            found.append(f"{entry} {stat[stat.index('(') + 1:stat.rindex(')')]}")
    return found


def interrupt(name: str, argv: list[str], delay: float, sig: int = signal.SIGINT,
              after_line: str | None = None, again_after: float | None = None,
              env: dict | None = None, cwd: str | None = None) -> Outcome:
    """Start ``argv``, signal it ``delay`` s after its guard is in place (or after a line matching
    ``after_line``), again ``again_after`` s later if given; wait for the exit."""
    full_env = dict(os.environ, PYTHONUNBUFFERED="1", **(env or {}))
    outcome = Outcome(name, f"{'after /' + after_line + '/ ' if after_line else ''}+{delay:.2f} s"
                      + (f", again +{again_after:.2f} s" if again_after is not None else ""), sig)
    spawned = time.monotonic()
    proc = subprocess.Popen(argv, stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                            stdin=subprocess.DEVNULL, env=full_env, cwd=cwd, text=True,
                            start_new_session=True)
    lines: list[str] = []
    seen = threading.Event()

    def read():
        for line in proc.stdout:
            lines.append(line.rstrip("\n"))
            if after_line and re.search(after_line, line):
                seen.set()

    reader = threading.Thread(target=read, daemon=True)
    reader.start()
    try:
        deadline = time.monotonic() + 60
        while not _guard_installed(proc.pid) and proc.poll() is None and time.monotonic() < deadline:
            time.sleep(0.001)
        outcome.guard_after = time.monotonic() - spawned
        if after_line:
            seen.wait(120)
        time.sleep(delay)
        outcome.exited_before_signal = proc.poll() is not None
        signalled = time.monotonic()
        if not outcome.exited_before_signal:
            proc.send_signal(sig)
            if again_after is not None:
                time.sleep(again_after)
                if proc.poll() is None:
                    proc.send_signal(sig)
        try:
            outcome.rc = proc.wait(timeout=60)
        except subprocess.TimeoutExpired:
            outcome.rc = None
        outcome.exit_after = time.monotonic() - signalled
        quiet = time.monotonic() + 5  # children stopping right after the parent is fine
        while _session(proc.pid) and time.monotonic() < quiet:
            time.sleep(0.05)
        outcome.leftovers = _session(proc.pid)
    finally:
        try:
            os.killpg(proc.pid, signal.SIGKILL)
        except (ProcessLookupError, PermissionError):
            pass
        proc.wait()
        reader.join(5)
    outcome.output = "\n".join(lines)
    return outcome


#: the line a tool prints when all its work is done: a signal that comes after it (while the
#: process is exiting) rightly ends with main's own status 0, not 130
FINISHED = {"robot_3r_render": re.compile(r"^wrote \S+\.(gif|mp4)$", re.M)}


def _finished_before_signal(outcome: Outcome) -> bool:
    pattern = FINISHED.get(outcome.name)
    return outcome.rc == 0 and pattern is not None and pattern.search(outcome.output) is not None


def _problems(outcome: Outcome, allowed: set[int]) -> list[str]:
    found = []
    if outcome.rc is None:
        found.append("did not exit within 60 s")
    elif outcome.rc not in allowed and not outcome.exited_before_signal \
            and not _finished_before_signal(outcome):
        found.append(f"exit status {outcome.rc}, expected {sorted(allowed)}")
    if outcome.exit_after > STOP_BOUND and not outcome.exited_before_signal:
        found.append(f"exit {outcome.exit_after:.2f} s after the signal")
    for word in BAD_OUTPUT:
        if word in outcome.output:
            found.append(f"{word!r} in the output")
    if outcome.leftovers:
        found.append(f"left behind: {outcome.leftovers}")
    return found


_TABLE: list[tuple[Outcome, list[str]]] = []


def run_cases(cases, allowed_by_name: dict[str, set[int]]) -> list[Outcome]:
    """Run the ``interrupt`` argument tuples ``cases``, PARALLEL at a time; assert every outcome."""
    with concurrent.futures.ThreadPoolExecutor(PARALLEL) as pool:
        outcomes = list(pool.map(lambda kw: interrupt(**kw), cases))
    failures = []
    for outcome in outcomes:
        problems = _problems(outcome, allowed_by_name[outcome.name])
        _TABLE.append((outcome, problems))
        if problems:
            failures.append(f"{outcome.name} {signal.Signals(outcome.sig).name} at "
                            f"{outcome.moment}: {'; '.join(problems)}\n"
                            + "\n".join(outcome.output.splitlines()[-15:]))
    assert not failures, "\n\n".join(failures)
    return outcomes


@pytest.fixture(scope="module", autouse=True)
def table(artifacts_dir):
    yield
    rows = ["| executable | signal | moment | guard after spawn (s) | exit after signal (s) "
            "| status | result |", "|---|---|---|---|---|---|---|"]
    for o, problems in _TABLE:
        result = "; ".join(problems) if problems else (
            "exited before the signal" if o.exited_before_signal else "ok")
        rows.append(f"| {o.name} | {signal.Signals(o.sig).name} | {o.moment} | {o.guard_after:.2f} "
                    f"| {o.exit_after:.2f} | {o.rc} | {result} |")
    interrupted = [o for o, _ in _TABLE if not o.exited_before_signal]
    if interrupted:
        slowest = max(interrupted, key=lambda o: o.exit_after)
        rows.append(f"\n{len(_TABLE)} cases, {sum(not p for _, p in _TABLE)} passed; slowest exit "
                    f"{slowest.exit_after:.2f} s ({slowest.name}, {slowest.moment}); load "
                    f"{os.getloadavg()[0]:.1f}")
    (artifacts_dir / "startup_signals.md").write_text("\n".join(rows) + "\n")


def _exe(name: str) -> list[str]:
    return [os.path.join(ROOT, "scripts", name[len("scripts/"):])] if name.startswith("scripts/") \
        else [executable(name)]


# --- robot_3r_bringup: 12 SIGINT moments in 0-3 s, SIGTERM, and during the shutdown ---------------

@pytest.mark.slow
def test_bringup_stops_cleanly_whenever_ctrl_c_comes():
    """0 and 0.05 s after the guard, then one seeded moment in each 0.3 s of the first 3 s
    (stratified: 20 uniform moments before put several into the same phase of the start-up, each
    a whole stack started for no new code path), SIGTERM twice, and after "running": SIGTERM and
    a second Ctrl+C while the first one's shutdown runs (twice)."""
    rng = random.Random(SEED)
    bringup = _exe("robot_3r_bringup")
    moments = [0.0, 0.05] + [round(rng.uniform(0.3 * i, 0.3 * (i + 1)), 2) for i in range(10)]
    cases = [dict(name="robot_3r_bringup", argv=bringup, delay=t) for t in moments]
    cases += [dict(name="robot_3r_bringup", argv=bringup, delay=round(rng.uniform(0.0, 3.0), 2),
                   sig=signal.SIGTERM) for _ in range(2)]
    ready = r"^robot_3r_bringup: running "
    cases += [dict(name="robot_3r_bringup", argv=bringup, delay=0.0, sig=signal.SIGTERM,
                   after_line=ready)]
    # a second Ctrl+C while the first one's shutdown runs (a terminal and `ros2 launch` both send one)
    cases += [dict(name="robot_3r_bringup", argv=bringup, delay=round(rng.uniform(0.0, 0.5), 2),
                   after_line=ready, again_after=round(rng.uniform(0.0, 0.3), 2)) for _ in range(2)]
    outcomes = run_cases(cases, {"robot_3r_bringup": {0}})
    assert sum(not o.exited_before_signal for o in outcomes) == len(cases)
    # The signals that came after start-up really stopped a running stack.
    assert all("robot_3r_bringup: stopped" in o.output for o in outcomes[-3:])


# --- every other executable: a few moments each, 0.05 s among them --------------------------------

def _short_recording(path) -> None:
    """A few seconds of the running stack, recorded by robot_3r_record (for robot_3r_render)."""
    from recording import Recording

    rec = Recording(path, None, ["--discovery-period", "0.05"])
    try:
        with NodeProcess(["robot_3r_bringup"]) as stack:
            stack.wait_for(r"robot_3r_sim ready", timeout=90)
            rec.wait_for_topic("/joint_states")
            rec.wait_for_message("/joint_states")  # matched is not written: render needs states
            rec.wait_for_message("/obstacle_markers")
        rec.stop()
    finally:
        rec.process.stop()


def _other_cases(tmp_path):
    """(name, argv, statuses it may exit with when interrupted, extra cases after a line)."""
    mcap_dir = tmp_path / "rec"
    mcap_dir.mkdir()
    recording = tmp_path / "short.mcap"
    _short_recording(recording)
    return [
        # ROS nodes: "0 on success or Ctrl+C" (README)
        ("robot_3r_sim", [], {0}, r"robot_3r_sim ready"),
        ("simple_obstacle_publisher", [], {0}, r"Published \d+ obstacle markers"),
        ("robot_geom_publisher", [], {0}, r"Publishing robot geometry"),
        # {case}: each case its own file (the cases run in parallel; one file is one recorder's)
        ("robot_3r_record", ["-o", str(mcap_dir / "run{case}.mcap")], {0}, r"^Recording to "),
        ("sampling_based_planner", [], {0}, None),
        ("informed_rrts_planner", [], {0}, None),
        # 1 = interrupted before the goal succeeded (via_point_node.py's exit status); 0 before
        # its rclpy context exists (the guard: nothing started yet)
        ("via_point_trajectory", [], {0, 1}, None),
        # tools: 130 = 128 + SIGINT when interrupted
        ("robot_3r_param", ["--timeout", "20", "list", "/no_such_node"], {130}, None),
        ("robot_3r_render", [str(recording), "-o", str(tmp_path / "render")], {130}, None),
        ("robot_3r_bench", ["--quick", "--no-progress", "--out", str(tmp_path / "bench")], {130},
         r"^robot_3r_bench: \d+ runs"),
        # its children (bringup, recorder, planner, via_point_trajectory) start right after this
        # line; Ctrl+C while the planner plans is test_planner_nodes' business
        ("scripts/demo", ["--out", str(tmp_path / "demo"), "--no-animation"], {130},
         r"^\[demo\] scene "),
        # this worker's ROS domain: bench_sim's own default (1 + pid % 100) may be another worker's
        ("scripts/bench_sim", ["--duration", "5", "--goals", "1", "--domain-id",
                               os.environ["ROS_DOMAIN_ID"]], {130}, None),
    ]


@pytest.mark.slow
def test_every_executable_stops_cleanly_whenever_ctrl_c_comes(tmp_path):
    rng = random.Random(SEED + 1)
    cases, allowed = [], {}
    for name, args, statuses, running_line in _other_cases(tmp_path):
        allowed[name] = statuses

        def argv(name=name, args=args):
            return _exe(name) + [a.replace("{case}", str(len(cases))) for a in args]

        for delay in (0.05, round(rng.uniform(0.1, 1.0), 2), round(rng.uniform(1.0, 2.5), 2)):
            cases.append(dict(name=name, argv=argv(), delay=delay))
        cases.append(dict(name=name, argv=argv(), delay=round(rng.uniform(0.1, 2.5), 2),
                          sig=signal.SIGTERM))
        if running_line:  # once it really runs (children started, file open, pool busy)
            cases.append(dict(name=name, argv=argv(), delay=round(rng.uniform(0.0, 0.5), 2),
                              after_line=running_line))
    outcomes = run_cases(cases, allowed)
    for name in allowed:  # every executable was really interrupted, not only finished early
        assert any(o.name == name and not o.exited_before_signal for o in outcomes), name
    # The recorder's file is complete after its Ctrl+C (it closes with a summary).
    recorded = [o for o in outcomes if o.name == "robot_3r_record" and "Wrote " in o.output]
    assert recorded, "no recorder case reached 'Wrote N messages'"


# --- output into a closed pipe: quiet, status 141 (or 0 when everything fit before the reader left)

def _pipe(command: str) -> subprocess.CompletedProcess:
    """Run ``command`` in bash; stdout is the pipeline's, the last line the writer's status."""
    return subprocess.run(["bash", "-c", command + '; echo "status=${PIPESTATUS[0]}"'],
                          capture_output=True, text=True, timeout=180, cwd=ROOT,
                          env=dict(os.environ, PYTHONUNBUFFERED="1"))


def _status(result: subprocess.CompletedProcess) -> int:
    return int(result.stdout.strip().splitlines()[-1].split("=")[1])


@pytest.mark.slow
def test_closed_pipe_ends_quietly():
    param = executable("robot_3r_param")
    with NodeProcess(["simple_obstacle_publisher"], fresh=True) as node:
        node.wait_for(r"Published \d+ obstacle markers", timeout=60)
        head = _pipe(f"{param} list /simple_obstacle_publisher | head -1")
        gone = _pipe(f"{param} list /simple_obstacle_publisher | true")  # reader gone before
        dump = _pipe(f"{param} dump /simple_obstacle_publisher | head -c 10")
    assert head.stdout.splitlines()[0] == "  is_dense", head.stdout
    assert _status(head) in (0, 141) and _status(dump) in (0, 141)
    assert _status(gone) == 141
    for result in (head, gone, dump):
        assert result.stderr == "", result.stderr
    # Printing executables that do not need a running node (--help via print, --list).
    for command in ("robot_3r_bench --list", "sampling_based_planner --help",
                    "via_point_trajectory --help"):
        name, _, args = command.partition(" ")
        result = _pipe(f"{executable(name)} {args} | true")
        assert _status(result) == 141 and result.stderr == "", (command, result.stderr)


def test_concept_script_into_a_closed_pipe_ends_quietly():
    """A concept script run as ``python script.py`` (not a console script) gets the same handling."""
    script = os.path.join(ROOT, "concepts", "random_sampling.py")
    result = _pipe(f"{sys.executable} {script} --num_samples 200000 | head -1")
    assert result.stdout.startswith("Sampled config: ["), result.stdout
    assert _status(result) == 141, result.stdout
    assert "Traceback" not in result.stderr and "BrokenPipeError" not in result.stderr, result.stderr


# --- a signal the kernel hands to a thread other than the main thread ---------------------------
# A process-directed signal goes to any thread that does not block it, and Python runs its handler
# in the main thread only: a main thread blocked in a wait without a timeout never sees it.

TGKILL = 234  # the x86-64 syscall number: a signal to one thread of another process


def _threads_taking(pid: int, sig: int) -> list[int]:
    """The threads of ``pid`` other than its main thread that do not block ``sig``."""
    return [tid for tid in sorted(int(t) for t in os.listdir(f"/proc/{pid}/task"))
            if tid != pid and not _signal_mask(f"/proc/{pid}/task/{tid}/status", "SigBlk") & (1 << (sig - 1))]


def _main_thread_waits(pid: int, settle: float, timeout: float = 30.0) -> None:
    """Return ``settle`` s from now, once the main thread of ``pid`` is seen in a futex wait (a
    signal that comes while it still runs Python is handled there, whatever thread took it)."""
    time.sleep(settle)
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        with open(f"/proc/{pid}/task/{pid}/wchan") as f:
            if "futex" in f.read():
                return
        time.sleep(0.01)
    raise AssertionError(f"the main thread of {pid} never waited")


def _signal_every_other_thread(proc: NodeProcess, settle: float, sig: int = signal.SIGINT) -> None:
    import ctypes

    _main_thread_waits(proc.proc.pid, settle)
    threads = _threads_taking(proc.proc.pid, sig)
    assert threads, f"every other thread blocks {sig}"
    libc = ctypes.CDLL(None, use_errno=True)
    for tid in threads:  # whichever of them the kernel would choose: none is the main thread
        libc.syscall(TGKILL, proc.proc.pid, tid, sig)


needs_x86_64 = pytest.mark.skipif(os.uname().machine != "x86_64",
                                  reason="tgkill's syscall number here is the x86-64 one")


@needs_x86_64
def test_bringup_stops_when_another_thread_takes_the_ctrl_c():
    """--launch_planning_nodes false: the main thread only waits for the stop (it waited without a
    timeout, and then never stopped: test_bringup's rare "did not exit within 10 s")."""
    with NodeProcess(["robot_3r_bringup", "--launch_planning_nodes", "false"], fresh=True) as proc:
        proc.wait_for(r"^robot_3r_bringup: running ", timeout=30)
        _signal_every_other_thread(proc, settle=1.0)
        assert proc.wait_exit(timeout=10) == 0, proc.output
        proc.wait_for(r"^robot_3r_bringup: stopped", timeout=5)


def test_bench_waits_for_its_workers_in_the_only_thread_that_takes_the_ctrl_c(tmp_path):
    """The main thread waits for the workers' records: one 60 s run (dense G1: RRT* refines until
    the time limit), interrupted at once. With multiprocessing.Pool a pool thread could take the
    signal, and the bench ran on until the record came; now no other thread exists to take it."""
    argv = ["robot_3r_bench", "--problems", "dense_g1", "--planners", "ours.RRTstar", "--budgets", "60",
            "--seeds", "1", "--jobs", "1", "--no-progress", "--no-plots", "--out", str(tmp_path)]
    with NodeProcess(argv, fresh=True) as proc:
        proc.wait_for(r"^robot_3r_bench: \d+ runs", timeout=60)
        time.sleep(1.0)  # the run is under way in its worker
        assert _threads_taking(proc.proc.pid, signal.SIGINT) == []
        proc.proc.send_signal(signal.SIGINT)
        assert proc.wait_exit(timeout=10) == 130, proc.output
    assert "robot_3r_bench: interrupted; 0 finished runs are in" in proc.output
    assert "Traceback" not in proc.output


# --- the guard's other start-up setting: one BLAS thread per process ------------------------------

@pytest.mark.parametrize("setting, expected", [(None, "1"), ("2", "2")], ids=["unset", "user_value"])
def test_a_guarded_program_gets_one_math_thread_unless_the_environment_names_a_number(setting, expected):
    """Every console script imports the guard first; NumPy, imported by the program after it, then
    starts no OpenBLAS thread of its own (only the main thread runs) unless the user said so."""
    from robot_3r_description.startup import MATH_THREAD_VARIABLES as names

    program = ("import os, sys\n"
               "from robot_3r_description import startup\n"
               "def main():\n"
               "    import numpy\n"
               f"    print(*[os.environ.get(n) for n in {names}], len(os.listdir('/proc/self/task')))\n"
               "sys.exit(startup.run_main(lambda: main))\n")
    env = {k: v for k, v in os.environ.items() if k not in names}
    if setting is not None:
        env.update(dict.fromkeys(names, setting))
    result = subprocess.run([sys.executable, "-c", program], env=env, capture_output=True, text=True,
                            timeout=60, cwd=ROOT)
    assert result.returncode == 0, result.stderr
    *values, threads = result.stdout.split()
    assert values == [expected] * 3
    if setting is None:
        assert threads == "1"


@pytest.mark.parametrize("program_disables", [False, True], ids=["default", "program_turned_it_off"])
def test_the_import_phase_runs_without_the_cyclic_collector_and_its_objects_are_frozen(program_disables):
    """The guard imports the program with the collector off, freezes what the import made, and
    switches it on again for main(); a program that switched it off itself keeps it off."""
    program = ("import gc, sys\n"
               "from robot_3r_description import startup\n"
               f"if {program_disables}:\n"
               "    gc.disable()\n"
               "during = []\n"
               "gc.callbacks.append(lambda phase, info: during.append(phase))\n"
               "def load():\n"
               "    import numpy, json, email.mime.text  # modules that make many objects\n"
               "    print('import', gc.isenabled(), len(during), flush=True)\n"
               "    return main\n"
               "def main():\n"
               "    print('main', gc.isenabled(), gc.get_freeze_count() > 10000, flush=True)\n"
               "sys.exit(startup.run_main(load))\n")
    result = subprocess.run([sys.executable, "-c", program], capture_output=True, text=True,
                            timeout=60, cwd=ROOT)
    assert result.returncode == 0, result.stderr
    if program_disables:
        assert result.stdout.split("\n")[:2] == ["import False 0", "main False False"]
    else:  # no automatic collection ran while the modules were imported
        assert result.stdout.split("\n")[:2] == ["import False 0", "main True True"]


# --- a Ctrl+C that a library turns into an error of its own ---------------------------------------

def test_ctrl_c_inside_rclpy_deserialisation_exits_130_without_a_traceback():
    """A SIGINT while rclpy's C++ bindings build a message (its Python setters run) raises the
    KeyboardInterrupt in there, and pybind11 reports it as "TypeError: Unable to convert function
    return value ..." (robot_3r_render exited 1 with that traceback when interrupted while it
    decoded a recording). Nearly all of this program's time is spent in that conversion."""
    program = ("import sys\n"
               "from robot_3r_description import startup\n"
               "def main():\n"
               "    from rclpy.serialization import deserialize_message, serialize_message\n"
               "    from visualization_msgs.msg import Marker, MarkerArray\n"
               "    data = serialize_message(MarkerArray(markers=[Marker(id=i) for i in range(200)]))\n"
               "    print('decoding', flush=True)\n"
               "    while True:\n"
               "        deserialize_message(data, MarkerArray)\n"
               "sys.exit(startup.run_main(lambda: main))\n")
    for _ in range(3):
        proc = subprocess.Popen([sys.executable, "-c", program], stdout=subprocess.PIPE,
                                stderr=subprocess.PIPE, text=True, cwd=ROOT)
        try:
            assert proc.stdout.readline() == "decoding\n"
            time.sleep(0.2)
            proc.send_signal(signal.SIGINT)
            _, err = proc.communicate(timeout=30)
        finally:
            if proc.poll() is None:
                proc.kill()
                proc.wait()
        assert proc.returncode == 130, err
        assert "Traceback" not in err, err
