"""The simulator's joint_state_broadcaster: ``/joint_states`` from a process of its own (issue 13).

Why a process: rclpy takes a goal request off the wire in one C call that holds the GIL, about
150 ms for the 8.8 MB of a 100 000-point FollowJointTrajectory goal. No thread of that process can
run meanwhile, however the interpreter is tuned, so an update timer in the process that takes
goals leaves stamp gaps of that length. The robot_3r_sim process therefore keeps the action
server, the goal checks and the monitoring, and this child process, a node named like
ros2_control's ``joint_state_broadcaster`` (the lab's node in the same role), owns the
``/joint_states`` publisher and its update timer.

Both processes evaluate the same :class:`Timeline`, a deterministic function of the clock time:
``plan.sample_at(t)`` of the plan in effect while a trajectory runs, the held state otherwise.
The simulator decides each change (an :class:`execution.SplineTrajectory` at take-up, a held
state at cancel or abort) to take effect a little ahead (:data:`TAKEUP_LEAD_NS`, longer for long
plans) and sends it at once to the child, on its stdin, with a sequence number, pickled with
protocol 5 and the numpy arrays out of band (a 100 000-point plan is about 22 MB and crosses in
25-36 ms, with no copy and no Python objects per point). They can disagree only if a message
arrives after its effective time (a machine stalled for longer than the lead): the child's samples
stamped in between still come from the previous plan. That is harmless: a new plan starts from
the previous one's state at take-up (same position and velocity), so the two differ only to
second order in the delay, and a hold comes after samples at most that delay's travel beyond it.
The child logs at debug level how long before (negative) or after its effective time each plan
arrived, and no result is handed over before the child has applied the change (see below).

The child reports back on its stdout when asked: the simulator hands a goal's result over only
once the child has published the state it reports on (a client that gets the result and then
reads ``/joint_states`` sees it), so with the decision it sends a :class:`ReportRequest` (that
stamp, that plan number), and the child writes one line, the stamp and the number of the last
plan applied, at its first publish that meets it. It also writes "ready" at its first publish,
and the simulator logs "robot_3r_sim ready" then. A line per publish instead woke both processes
100 times a second for nothing: about 0.02 CPU-s per second of the simulator's life (2 cores).

How it starts: forked by ``robot_3r_sim`` and ``robot_3r_bringup`` before ``rclpy.init``
(:func:`fork_ahead`), so that it shares their imports; started as ``python -m
robot_3r_sim.joint_state_clock`` where a fork is not safe (a simulator built in a process whose
rclpy already runs, e.g. a test's) or ``ROBOT_3R_BROADCASTER_START=exec`` asks for it.

Threads of the child: the executor's (the timer, which publishes) and a receiver that reads and
unpickles the simulator's messages and swaps the plan under a lock, so the publishing thread
never waits on the pipe. The child ends when the simulator goes away: end of its stdin, and on
Linux the parent-death signal (``PR_SET_PDEATHSIG``: SIGTERM when the thread of the simulator
that started it ends, which is the main thread in ``robot_3r_sim`` and ``robot_3r_bringup``).
SIGINT and SIGTERM end it with status 0 and no output, at any moment of its start-up (it runs
behind robot_3r_description.startup's guard like every executable).
"""
from __future__ import annotations

if __name__ == "__main__":  # how the simulator starts it: python -m robot_3r_sim.joint_state_clock
    # Before anything heavy is imported: the parent-death signal, then the start-up guard, which
    # imports this module again by its name (the code below) and runs main() under it.
    import ctypes
    import signal
    import sys

    try:
        ctypes.CDLL(None, use_errno=True).prctl(1, signal.SIGTERM, 0, 0, 0)  # 1 = PR_SET_PDEATHSIG
    except (OSError, AttributeError):  # not Linux: the end of stdin alone ends it
        pass
    from robot_3r_description.startup import node as _guarded

    sys.exit(_guarded.robot_3r_sim.joint_state_clock())

import argparse
import fcntl
import os
import pickle
import queue
import signal
import struct
import subprocess
import sys
import threading
import time
from typing import NamedTuple

import rclpy
from rcl_interfaces.msg import ParameterDescriptor
from rclpy.executors import ExternalShutdownException
from rclpy.node import Node
from rclpy.parameter import Parameter
from sensor_msgs.msg import JointState

from robot_3r_description.processes import stop_process

from . import conversions as conv
from . import execution as ex
from ._cli import init_ros, single_threaded_executor, spin_until

NODE_NAME = "joint_state_broadcaster"

#: most missed update ticks re-published after a stall (see JointStateBroadcaster._missed_samples)
MAX_CATCH_UP_SAMPLES = 100

#: pipe buffer asked for towards the child (Linux caps it at /proc/sys/fs/pipe-max-size, 1 MiB)
PIPE_SIZE = 1 << 20

# A frame: pickle length and number of out-of-band buffers, each buffer's length, the pickle,
# the buffers.
_HEADER = struct.Struct("<QI")
_CLOSE = object()


#: a change of plan decided at clock time t takes effect at t + TAKEUP_LEAD_NS + points x
#: LEAD_NS_PER_POINT: long enough for the message to reach the child first (a small plan takes
#: under 5 ms on a loaded machine, a 100 000-point one 25-36 ms), so both processes sample the
#: same state at every stamp
TAKEUP_LEAD_NS = 20_000_000
LEAD_NS_PER_POINT = 1_000


class ReportRequest(NamedTuple):
    """The simulator's request to the child: report the first publish stamped >= ``stamp_ns``
    made once the plan numbered ``seq`` (or a later one) is applied (a goal's result waits
    for it)."""

    stamp_ns: int
    seq: int


def lead_ns(points: int) -> int:
    """How far ahead of its decision a change to a plan of ``points`` points (0: a hold) takes
    effect (see TAKEUP_LEAD_NS)."""
    return TAKEUP_LEAD_NS + points * LEAD_NS_PER_POINT


class Timeline:
    """The arm's state as a function of clock time, the same in both processes.

    A list of changes (effective time, plan or None, held state) in the order they were decided:
    from its effective time on, a change replaces every earlier one (a cancel decided after a
    huge goal's take-up, whose lead is longer, wins); the arm follows its plan, or stands at the
    held state. The simulator adds each change ahead of its effective time and sends it to the
    child, which adds it alike.
    """

    def __init__(self, held: ex.Sample):
        self._changes: list[tuple[int, ex.SplineTrajectory | None, ex.Sample]] = [(0, None, held)]

    def add(self, change: tuple[int, ex.SplineTrajectory | None, ex.Sample]) -> None:
        """A change, decided after every one added before."""
        self._changes.append(change)

    def at(self, t_ns: int) -> tuple[ex.SplineTrajectory | None, ex.Sample]:
        """(plan, held state) in effect at ``t_ns``: of the latest-decided change in effect."""
        for effective, plan, held in reversed(self._changes):
            if effective <= t_ns:
                return plan, held
        return self._changes[0][1], self._changes[0][2]

    def state_at(self, t_ns: int) -> ex.Sample:
        """Where the kinematic arm is at ``t_ns``: on the plan in effect, or held."""
        plan, held = self.at(t_ns)
        return plan.sample_at(t_ns) if plan is not None else held

    @property
    def settled(self) -> bool:
        """No change of plan waits ahead: the one in effect (after :meth:`forget_before`) is the last."""
        return len(self._changes) == 1

    def forget_before(self, t_ns: int) -> None:
        """Drop changes that a later-decided one in effect at ``t_ns`` has replaced for good."""
        while len(self._changes) > 1 and self._changes[1][0] <= t_ns:
            del self._changes[0]


# ------------------------------------------------------------------------------ the pipe
def write_frame(fd: int, obj) -> None:
    """Pickle ``obj`` (protocol 5, numpy arrays as out-of-band buffers, not copied) onto ``fd``."""
    buffers: list[pickle.PickleBuffer] = []
    data = pickle.dumps(obj, protocol=5, buffer_callback=buffers.append)
    raws = [b.raw() for b in buffers]
    parts = [_HEADER.pack(len(data), len(raws)),
             struct.pack(f"<{len(raws)}Q", *(r.nbytes for r in raws)), data, *raws]
    for part in parts:
        view = memoryview(part).cast("B")
        while view.nbytes:
            view = view[os.write(fd, view):]  # blocking pipe: waits for room, GIL released


def _read_exact(stream, n: int) -> bytearray:
    buf = bytearray(n)
    view, got = memoryview(buf), 0
    while got < n:
        k = stream.readinto(view[got:])
        if not k:
            raise EOFError
        got += k
    return buf


def read_frame(stream):
    """The next object :func:`write_frame` sent; EOFError at the end of the stream."""
    length, count = _HEADER.unpack(_read_exact(stream, _HEADER.size))
    sizes = struct.unpack(f"<{count}Q", _read_exact(stream, 8 * count)) if count else ()
    data = _read_exact(stream, length)
    buffers = [_read_exact(stream, n) for n in sizes]  # arrays are built on these, no copy
    return pickle.loads(data, buffers=buffers)


# ------------------------------------------------------------------------------ the child
class JointStateBroadcaster(Node):
    """The child's node: publishes the plan's state at ``publish_rate`` on ``/joint_states``."""

    def __init__(self, config: dict, report_fd: int):
        super().__init__(config["node"], namespace=config["namespace"], parameter_overrides=[
            Parameter("use_sim_time", value=config["use_sim_time"])])
        rate, depth = config["publish_rate"], config["joint_states_depth"]
        for name, value, text in (
                ("publish_rate", rate, "Hz of /joint_states (the simulator's publish_rate)"),
                ("joint_states_depth", depth, "history depth of the reliable /joint_states "
                                              "publisher (the simulator's joint_states_depth)")):
            self.declare_parameter(name, value, ParameterDescriptor(
                name=name, description=text, read_only=True))
        self._joints = tuple(config["joints"])
        self._report_fd = report_fd
        self._lock = threading.Lock()  # the timeline: extended by the receiver, read by the update
        self._seq, self._timeline = 0, Timeline(config["state"])
        self._requests: list[ReportRequest] = []  # reports the simulator waits for
        self._reported_ready = False
        self.get_logger().set_level(config["log_level"])
        # Reliable QoS keeps `depth` samples for a subscriber that falls behind (a recorder on a
        # busy machine, the burst after a stall: see _missed_samples).
        self._pub = self.create_publisher(JointState, "/joint_states", depth)
        self._period_ns = int(round(1e9 / rate))
        self._last_stamp_ns = None  # stamp of the last published /joint_states
        self._timer = self.create_timer(1.0 / rate, self._update)
        if config["use_sim_time"]:  # nothing to publish before the first /clock
            self._ready()

    def apply(self, message) -> None:
        """A message from the simulator: a :class:`ReportRequest`, or a change of plan
        (sequence number, (effective time, plan or None, held state))."""
        if isinstance(message, ReportRequest):
            with self._lock:
                self._requests.append(message)
            return
        seq, change = message
        with self._lock:
            self._seq = seq
            self._timeline.add(change)
            late = self.get_clock().now().nanoseconds - change[0]
        if change[1] is not None:  # > 0: stamps after its take-up came from the previous plan
            self.get_logger().debug(f"plan {seq} applied {late * 1e-6:.1f} ms after its "
                                    f"take-up ({len(change[1].trajectory.times)} points)")

    def _report(self, text: str) -> bool:
        """Write one line to the simulator; False if it could not be written now."""
        try:
            os.write(self._report_fd, text.encode() + b"\n")
        except BlockingIOError:  # the simulator has not read for many seconds: try again later
            return False
        except OSError:  # the simulator is gone; the end of stdin ends this process
            pass
        return True

    def _ready(self) -> None:
        self._reported_ready = True
        self._report("ready")

    def _update(self) -> None:
        now = self.get_clock().now().nanoseconds
        with self._lock:
            seq = self._seq
            # Samples of ticks a stall made this timer miss go out first, in stamp order.
            missed = self._missed_samples(now)
            state = self._timeline.state_at(now)
            self._timeline.forget_before(now)
            met = [r for r in self._requests if now >= r.stamp_ns and seq >= r.seq]
        for sample in missed:
            self._pub.publish(sample)
        if missed:  # the stall itself, which these samples hide in the stamps
            self.get_logger().debug(
                f"update {(now - self._last_stamp_ns) * 1e-6:.1f} ms after the previous one: "
                f"{len(missed)} missed samples published")
        self._pub.publish(conv.joint_state_msg(self._joints, state, now))
        self._last_stamp_ns = now
        if not self._reported_ready:
            self._ready()
        if met and self._report(f"{now} {seq}"):  # one line answers every request it meets
            with self._lock:
                self._requests = [r for r in self._requests if r not in met]

    def _missed_samples(self, now: int) -> list:
        """JointStates for the update ticks a busy machine made this timer miss (lock held).

        The arm moved along the spline during the gap all the same, so the samples of the missed
        ticks are published late but with their own stamps: a recording still has one sample per
        period while the arm moves (capped at one second of samples).
        """
        if self._last_stamp_ns is None or self._timeline.at(now)[0] is None:
            return []
        samples = []
        t = self._last_stamp_ns + self._period_ns
        while t < now - self._period_ns // 2 and len(samples) < MAX_CATCH_UP_SAMPLES:
            samples.append(conv.joint_state_msg(self._joints, self._timeline.state_at(t), t))
            t += self._period_ns
        return samples


def _receive(stream, node: JointStateBroadcaster, stop: threading.Event) -> None:
    """Receiver thread: apply the simulator's messages until its end of the pipe closes."""
    try:
        while not stop.is_set():
            node.apply(read_frame(stream))
    except EOFError:
        pass
    except Exception as exc:  # a broken frame: without the plan there is nothing to publish
        node.get_logger().error(f"stopping: unreadable message from robot_3r_sim: {exc}")
    stop.set()


def build_parser() -> argparse.ArgumentParser:
    return argparse.ArgumentParser(
        prog="python -m robot_3r_sim.joint_state_clock",
        description="The /joint_states publisher of robot_3r_sim, started by it as a child "
                    "process (node joint_state_broadcaster); it reads its configuration and plans "
                    "from stdin and is of no use on its own.")


def main(args=None) -> int:
    build_parser().parse_args(sys.argv[1:] if args is None else args)
    stream = os.fdopen(0, "rb", buffering=0, closefd=False)
    report_fd = os.dup(1)  # reports go to the simulator; anything printed goes to stderr
    os.dup2(2, 1)
    os.set_blocking(report_fd, False)
    try:
        config = read_frame(stream)
    except EOFError:  # the simulator went away while this process started
        return 0
    stop = init_ros(config["node"], config["ros_args"])
    node = executor = None
    try:
        node = JointStateBroadcaster(config, report_fd)
        threading.Thread(target=_receive, args=(stream, node, stop), daemon=True,
                         name="robot_3r_sim plan receiver").start()
        executor = single_threaded_executor()
        executor.add_node(node)
        spin_until(executor, stop)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        if executor is not None:
            executor.shutdown(timeout_sec=0)
        if node is not None:
            node.destroy_node()
        rclpy.try_shutdown()
    return 0


# ------------------------------------------------------------------------------ the parent's side
def _child_ros_args(node: Node) -> list[str]:
    """The ROS arguments of the simulator that matter to the child: its /joint_states and /clock
    names (remappings resolved by the simulator's node). Namespace, use_sim_time and the log
    level go in the configuration; the domain and the DDS set-up come with the environment."""
    args = ["--ros-args"]
    for topic in ("/joint_states", "/clock"):
        resolved = node.resolve_topic_name(topic)
        if resolved != topic:
            args += ["-r", f"{topic}:={resolved}"]
    return args


def _child_environment() -> dict:
    """The simulator's environment, with the folders of our packages first on PYTHONPATH: the
    child imports them as the simulator did, however that one was started."""
    import robot_3r_description

    roots = [os.path.dirname(os.path.dirname(os.path.abspath(module.__file__)))
             for module in (sys.modules[__package__], robot_3r_description)]
    # An installed package's folder is on the child's path anyway (and must not go before the
    # standard library, as PYTHONPATH entries do).
    roots = [r for r in roots if os.path.basename(r) not in ("site-packages", "dist-packages")]
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join(dict.fromkeys(
        roots + [p for p in env.get("PYTHONPATH", "").split(os.pathsep) if p]))
    return env


def child_config(node: Node, *, publish_rate: float, joint_states_depth: int, joints,
                 state: ex.Sample) -> dict:
    """The child's configuration, its first message, as the broadcaster of ``node``: named
    ``joint_state_broadcaster`` (``<name>_joint_state_broadcaster`` when ``node`` was renamed, so
    that two simulators on one domain do not share a name), in ``node``'s namespace and clock."""
    name = node.get_name()
    return dict(node=NODE_NAME if name == "robot_3r_sim" else f"{name}_{NODE_NAME}",
                namespace=node.get_namespace(), ros_args=_child_ros_args(node),
                use_sim_time=bool(node.get_parameter("use_sim_time").value),
                log_level=int(node.get_logger().get_effective_level()),
                publish_rate=float(publish_rate), joint_states_depth=int(joint_states_depth),
                joints=list(joints), state=state)


def _spawn() -> subprocess.Popen:
    """The child as a new interpreter: ``python -m robot_3r_sim.joint_state_clock``."""
    return subprocess.Popen([sys.executable, "-m", __name__], stdin=subprocess.PIPE,
                            stdout=subprocess.PIPE, env=_child_environment())


class _ForkedChild:
    """What :class:`BroadcasterProcess` and ``stop_process`` use of a ``subprocess.Popen``, for
    the child that :func:`fork_ahead` made: pid, stdin, stdout, poll, wait, send_signal."""

    def __init__(self, pid: int, stdin_fd: int, stdout_fd: int):
        self.pid, self.returncode = pid, None
        self.stdin = os.fdopen(stdin_fd, "wb", buffering=0)
        self.stdout = os.fdopen(stdout_fd, "rb")
        self._lock = threading.Lock()  # one waitpid at a time (the watcher and close may both ask)

    def poll(self) -> int | None:
        with self._lock:
            if self.returncode is None:
                try:
                    pid, status = os.waitpid(self.pid, os.WNOHANG)
                except ChildProcessError:  # reaped elsewhere (a SIGCHLD handler): it is gone
                    self.returncode = 0
                else:
                    if pid == self.pid:
                        self.returncode = os.waitstatus_to_exitcode(status)
            return self.returncode

    def wait(self, timeout: float | None = None) -> int:
        deadline = None if timeout is None else time.monotonic() + timeout
        while (code := self.poll()) is None:
            if deadline is not None and time.monotonic() >= deadline:
                raise subprocess.TimeoutExpired(f"{__name__} (pid {self.pid})", timeout or 0.0)
            time.sleep(0.005)
        return code

    def send_signal(self, sig: int) -> None:
        if self.poll() is None:
            try:
                os.kill(self.pid, sig)
            except ProcessLookupError:
                pass


_spare: _ForkedChild | None = None  # the child fork_ahead made, until a simulator takes it

#: ``ROBOT_3R_BROADCASTER_START=exec``: :func:`fork_ahead` does nothing, the simulator starts its
#: child as a new interpreter (``python -m robot_3r_sim.joint_state_clock``)
START_ENV = "ROBOT_3R_BROADCASTER_START"


def fork_ahead() -> bool:
    """Start the next simulator's broadcaster child now, by ``os.fork``; False if it may not.

    ``robot_3r_sim`` and ``robot_3r_bringup`` call it once their modules are imported, before
    ``rclpy.init``. The child then shares what the parent has imported (numpy, rclpy, the
    messages) instead of importing it all again in a new interpreter: measured on 2 cores,
    about 0.35 CPU-s and 0.3 s less per simulator start.

    When it may: no Python thread but the main one and no rclpy context yet (a context starts
    DDS threads that hold locks; a fork copies a lock held by another thread as held forever).
    Native threads that some libraries start on import are no obstacle: OpenBLAS (a user's
    ``OPENBLAS_NUM_THREADS`` > 1) stops and restarts its pool around a fork itself, and the two
    listener threads that LTTng-UST (rclpy's tracing, loaded with ``import rclpy``) starts wait
    for a session daemon without holding a lock; the child has neither, and is not traced.
    Otherwise (and with ``ROBOT_3R_BROADCASTER_START=exec``, or without ``os.fork``) the
    simulator starts the child with ``python -m`` as before.

    The child is the same program either way, :func:`main`: the parent-death signal set, SIGINT
    and SIGTERM ending it with status 0 and no output at any moment, the configuration read
    from its stdin, the end of stdin ending it (also if no simulator ever takes it).
    """
    global _spare
    if (_spare is not None or not hasattr(os, "fork") or threading.active_count() != 1
            or rclpy.ok() or os.environ.get(START_ENV, "").strip().lower() == "exec"):
        return False
    to_child_r, to_child_w = os.pipe()
    from_child_r, from_child_w = os.pipe()
    parent = os.getpid()
    for stream in (sys.stdout, sys.stderr):  # nothing buffered may be written twice
        try:
            stream.flush()
        except (OSError, ValueError, AttributeError):
            pass
    # Signals wait until each side knows which one it is: a KeyboardInterrupt raised in the
    # child before it is inside _forked_child_main would run the parent's code on in the child.
    held = signal.pthread_sigmask(signal.SIG_BLOCK, {signal.SIGINT, signal.SIGTERM})
    try:
        pid = os.fork()
        if pid == 0:  # never returns
            _forked_child_main(parent, held, (to_child_r, from_child_w), (to_child_w, from_child_r))
    finally:
        signal.pthread_sigmask(signal.SIG_SETMASK, held)
    os.close(to_child_r)
    os.close(from_child_w)
    _spare = _ForkedChild(pid, to_child_w, from_child_r)
    return True


def _forked_child_main(parent: int, mask, ours: tuple[int, int], theirs: tuple[int, int]) -> None:
    """The forked child's whole life: its pipes as stdin and stdout, :func:`main`, ``os._exit``
    (the parent's atexit handlers and buffers are not the child's to run or flush)."""
    code = 1
    try:
        try:
            import ctypes

            libc = ctypes.CDLL(None, use_errno=True)
            libc.prctl(1, signal.SIGTERM, 0, 0, 0)  # PR_SET_PDEATHSIG, as in the exec'd child
            libc.prctl(15, b"joint_state_bro", 0, 0, 0)  # PR_SET_NAME: what ps and top show
        except (OSError, AttributeError):
            pass
        for fd in theirs:
            os.close(fd)
        os.dup2(ours[0], 0)
        os.dup2(ours[1], 1)
        for fd in ours:
            os.close(fd)
        if os.getppid() != parent:  # the parent ended before the death signal was set
            code = 0
        else:
            signal.pthread_sigmask(signal.SIG_SETMASK, mask)  # a signal that came meanwhile: now
            code = main([])
    except KeyboardInterrupt:  # Ctrl+C or SIGTERM before main took them over: a quiet 0
        code = 0
    except SystemExit as exc:
        code = exc.code if isinstance(exc.code, int) else 1
    except BaseException:  # a crash is printed as the interpreter would, then status 1
        import traceback

        traceback.print_exc()
    finally:
        try:
            sys.stderr.flush()
        finally:
            os._exit(code)


class BroadcasterProcess:
    """The simulator's handle on its joint_state_broadcaster child (see the module docstring).

    ``send`` only queues (never blocks the update); a sender thread writes the newest message,
    a watcher thread reads the child's reports (``published``) and notices its end.
    """

    def __init__(self):
        global _spare
        # The child fork_ahead made, else a new interpreter, started first of all so that its
        # start-up (Python, rclpy) overlaps the simulator's.
        self.proc = _spare if _spare is not None else _spawn()
        _spare = None
        try:
            fcntl.fcntl(self.proc.stdin.fileno(), fcntl.F_SETPIPE_SZ, PIPE_SIZE)
        except (OSError, AttributeError):  # a smaller pipe only means more write calls
            pass
        self.published = (-1, -1)  # (stamp ns, plan number) of the child's last report
        self._queue: queue.SimpleQueue = queue.SimpleQueue()
        self._expected_end = threading.Event()
        self._ready = threading.Event()  # the child publishes
        self._ended = threading.Event()  # the child's stdout closed: it ended
        self._threads: list[threading.Thread] = []

    def start(self, config: dict, on_ready, on_lost) -> None:
        """Configure the child (:func:`child_config`); ``on_ready()`` once it publishes,
        ``on_lost(status)`` if it ends while the simulator still runs."""
        try:
            write_frame(self.proc.stdin.fileno(), config)  # small: fits into the empty pipe
        except OSError:
            pass  # the child is gone already: the watcher reports it
        for target, label in ((self._send_loop, "sender"), (self._watch, "watcher")):
            thread = threading.Thread(target=target, args=(on_ready, on_lost) if label == "watcher"
                                      else (), daemon=True, name=f"robot_3r_sim broadcaster {label}")
            thread.start()
            self._threads.append(thread)

    def send(self, seq: int, change: tuple) -> None:
        """Queue a change of plan (:class:`Timeline`) for the child (O(1); the update calls it)."""
        self._queue.put((seq, change))

    def request_report(self, stamp_ns: int, seq: int) -> None:
        """Ask the child to report (``published``) once it has published a state stamped
        >= ``stamp_ns`` from plan ``seq`` or a later one (O(1), like :meth:`send`)."""
        self._queue.put(ReportRequest(stamp_ns, seq))

    def _send_loop(self) -> None:
        fd = self.proc.stdin.fileno()
        while True:
            message = self._queue.get()
            if message is _CLOSE:
                return
            try:
                write_frame(fd, message)
            except OSError:  # the child is gone: the watcher reports it
                return

    def _watch(self, on_ready, on_lost) -> None:
        for line in self.proc.stdout:
            if line == b"ready\n":
                on_ready()
                self._ready.set()
                continue
            try:
                stamp, seq = line.split()
                self.published = (int(stamp), int(seq))
            except ValueError:
                pass
        self._ended.set()
        status = self.proc.wait()
        # A Ctrl+C in a terminal reaches both processes; the simulator's own stop comes soon.
        if not self._expected_end.wait(2.0):
            on_lost(status)

    def wait_ready(self, timeout: float, stop: threading.Event | None = None) -> bool:
        """Wait until the child publishes (True), ends, ``stop`` is set or ``timeout`` s pass
        (False)."""
        deadline = time.monotonic() + timeout
        while not self._ready.wait(0.05):
            if self._ended.is_set() or time.monotonic() > deadline or (stop and stop.is_set()):
                return False
        return True

    def expect_end(self) -> None:
        """The simulator is stopping: the child's end is no loss."""
        self._expected_end.set()

    def close(self) -> None:
        """Stop the child and wait for it: SIGTERM (its quiet exit at any moment), SIGKILL after
        3 s (the simulator's own stop must stay bounded)."""
        self._expected_end.set()
        self._queue.put(_CLOSE)
        stop_process(self.proc, ((signal.SIGTERM, 3.0), (signal.SIGKILL, 2.0)))
        for thread in self._threads:
            thread.join(1.0)
        for stream in (self.proc.stdin, self.proc.stdout):
            try:
                stream.close()
            except OSError:
                pass
