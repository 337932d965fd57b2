"""A fork server for the tests' node processes: each starts with numpy, rclpy and the messages
already imported, instead of importing them again (about 0.2 CPU-s of each of ~350 starts).

Why: the suite starts several hundred processes of our console scripts (``robot_3r_sim``,
``via_point_trajectory``, ``robot_3r_record`` ...), and a short-lived one spent most of its CPU on
importing the same third-party libraries (``robot_3r_param --help``: 0.2 CPU-s exec'd, 0.03 forked).
Interleaved whole-suite runs on 2 cores: 549 against 613-622 CPU-s, 4 min 44 s against 5 min 17-22 s.

How: each pytest worker starts one server process (lazily, on its first request). The server
imports :data:`PRELOAD`, then waits on a Unix socket. A request carries the command line, the
environment, the working directory and the three standard descriptors (``SCM_RIGHTS``). The server
forks; the child becomes what ``subprocess.Popen(..., start_new_session=True)`` would have started:

* its own session and process group, the three descriptors on 0, 1, 2 and no other of the server's;
* the requested environment (``os.environ``, so the C environment too) and working directory;
* default signal dispositions (SIGINT raises ``KeyboardInterrupt``), nothing blocked;
* ``sys.argv``, ``sys.path[0]``, ``sys.stdin/stdout/stderr`` (unbuffered under
  ``PYTHONUNBUFFERED``) and faulthandler (under ``PYTHONFAULTHANDLER``) as the interpreter sets them;
* then the console script's file runs as ``__main__``, and the process ends as an interpreter does:
  ``sys.exit``'s status, a traceback and 1, or death by SIGINT for an uncaught ``KeyboardInterrupt``;
  non-daemon threads are joined and ``atexit`` handlers run first.

Our own packages are *not* preloaded: each child imports them, and runs their import-time code,
as a fresh process does. The server reports the child's pid and, when it has reaped it, its wait
status; :class:`ForkedProcess` offers the part of ``subprocess.Popen`` the tests use (``pid``,
``poll``, ``wait``, ``send_signal``, ``terminate``, ``kill``, ``returncode``, ``stdout``).

What a forked process does not show, and where the tests exec instead (:func:`eligible`):

* a start-up's own import phase (``test_startup_signals`` sends signals into it): ``fresh=True``;
* a command that is not one of this interpreter's console scripts (``python -c``, colcon's
  ``lib/<pkg>/`` scripts), another working directory that does not exist, or an environment whose
  import-time variables (``PYTHON*``, ``LD_*``, the BLAS thread counts, ``RMW_IMPLEMENTATION``,
  locale, ``MPL*``) differ from the server's;
* its own string-hash seed: every forked process shares the server's. A test that compares two
  processes' results for sameness execs them (``fresh=True``), so an order that depends on
  ``hash()`` cannot agree by accident;
* its command line and first environment in ``/proc/<pid>/cmdline`` and ``environ`` are the
  server's (``os.environ`` and C's ``getenv`` see the requested environment; the name, ``ps``'s
  COMM, is the script's, as after exec).

``ROBOT_3R_TEST_FORK=0`` execs every process (the suite as before).
``ROBOT_3R_TEST_FORK_LOG=FILE`` makes each server append a JSON line per child it reaped: the
program, its CPU-s (with its own reaped children) and its lifetime.
"""
from __future__ import annotations

import array
import atexit
import errno
import io
import json
import os
import select
import signal
import socket
import subprocess
import sys
import threading
import time
import traceback

#: third-party modules every node imports: loaded once in the server (about 0.2 CPU-s a start)
PRELOAD = (
    "numpy", "yaml", "fcl", "mcap.writer", "mcap.reader",
    "rclpy", "rclpy.node", "rclpy.action", "rclpy.executors", "rclpy.qos", "rclpy.parameter",
    "builtin_interfaces.msg", "std_msgs.msg", "geometry_msgs.msg", "sensor_msgs.msg",
    "trajectory_msgs.msg", "visualization_msgs.msg", "rcl_interfaces.msg", "rcl_interfaces.srv",
    "action_msgs.msg", "control_msgs.action",
)
#: environment variables read when the interpreter or a preloaded library starts
IMPORT_TIME_PREFIXES = ("PYTHON", "LD_", "OPENBLAS_", "OMP_", "MKL_", "LC_", "MPL")
IMPORT_TIME_NAMES = ("LANG", "LANGUAGE", "RMW_IMPLEMENTATION", "VIRTUAL_ENV")
#: the start-up guard's defaults (robot_3r_description.startup.one_math_thread): a child without
#: them would get them from the guard, before numpy, just as the server did
MATH_DEFAULTS = {"OPENBLAS_NUM_THREADS": "1", "OMP_NUM_THREADS": "1", "MKL_NUM_THREADS": "1"}
MAX_MESSAGE = 1 << 20


def _import_time(env: dict) -> dict:
    picked = {k: v for k, v in env.items()
              if k.startswith(IMPORT_TIME_PREFIXES) or k in IMPORT_TIME_NAMES}
    for name, value in MATH_DEFAULTS.items():
        picked.setdefault(name, value)
    return picked


# --------------------------------------------------------------------------------------- server

def _recv(sock: socket.socket):
    fds = array.array("i")
    msg, ancdata, _flags, _addr = sock.recvmsg(MAX_MESSAGE, socket.CMSG_SPACE(16 * fds.itemsize))
    for level, kind, data in ancdata:
        if level == socket.SOL_SOCKET and kind == socket.SCM_RIGHTS:
            fds.frombytes(data[:len(data) - (len(data) % fds.itemsize)])
    return msg, list(fds)


def _child(request: dict, fds: list, keep_closed: list) -> None:
    """In the forked child: become the requested program, run it, never return."""
    code = 1
    try:
        os.setsid()
        for target, fd in enumerate(fds[:3]):
            os.dup2(fd, target)
        for fd in fds[3:] + [fd for fd in fds[:3] if fd > 2] + keep_closed:
            try:
                os.close(fd)
            except OSError:
                pass
        signal.set_wakeup_fd(-1)
        signal.signal(signal.SIGCHLD, signal.SIG_DFL)
        signal.signal(signal.SIGTERM, signal.SIG_DFL)
        signal.signal(signal.SIGINT, signal.default_int_handler)
        signal.pthread_sigmask(signal.SIG_SETMASK, [])
        os.environ.clear()
        os.environ.update(request["env"])
        os.chdir(request["cwd"])
        argv = request["argv"]
        _name_process(os.path.basename(argv[0]))
        sys.argv = list(argv)
        sys.path[0] = os.path.dirname(argv[0])
        unbuffered = bool(os.environ.get("PYTHONUNBUFFERED"))
        streams = []
        for fd, mode, like in ((0, "r", sys.stdin), (1, "w", sys.stdout), (2, "w", sys.stderr)):
            # the server's own streams were made under the same locale variables (_import_time)
            binary = io.open(fd, mode + "b", buffering=0 if unbuffered and mode == "w" else -1,
                             closefd=False)
            streams.append(io.TextIOWrapper(
                binary, encoding=like.encoding, errors=like.errors,
                line_buffering=fd == 2 or os.isatty(fd), write_through=unbuffered))
        sys.stdin, sys.stdout, sys.stderr = streams
        sys.__stdin__, sys.__stdout__, sys.__stderr__ = streams
        if os.environ.get("PYTHONFAULTHANDLER"):
            import faulthandler
            faulthandler.enable(file=sys.stderr)
        code = _run_script(argv[0])
    except BaseException:  # our own set-up failed: say so where the test reads
        try:
            os.write(2, traceback.format_exc().encode())
        except OSError:
            pass
    os._exit(code)


def _name_process(name: str) -> None:
    """The kernel's name of the process (``ps``'s COMM, 15 bytes) as exec would have set it."""
    try:
        import ctypes
        libc = ctypes.CDLL(None, use_errno=True)
        libc.prctl(15, name.encode()[:15], 0, 0, 0)  # PR_SET_NAME
    except (OSError, AttributeError):
        pass


def _run_script(path: str) -> int:
    """Run the console script as ``__main__``; the exit status an interpreter would give."""
    import runpy
    try:
        try:
            runpy.run_path(path, run_name="__main__")
            code = 0
        except SystemExit as exc:
            code = _exit_status(exc.code)
        except KeyboardInterrupt:
            traceback.print_exc()
            _finish()
            signal.signal(signal.SIGINT, signal.SIG_DFL)  # as CPython: die of the signal
            os.kill(os.getpid(), signal.SIGINT)
            code = 128 + signal.SIGINT
        except BaseException:
            traceback.print_exc()
            code = 1
        _finish()
    except BaseException:  # a handler or an exit function raised: as the interpreter, go on
        traceback.print_exc()
    return code


def _exit_status(value) -> int:
    if value is None:
        return 0
    if isinstance(value, int):
        return value & 0xFF
    print(value, file=sys.stderr)
    return 1


def _finish() -> None:
    """What the interpreter does at exit before it ends: join threads, run atexit, flush."""
    threading._shutdown()  # type: ignore[attr-defined]  # CPython's own step
    atexit._run_exitfuncs()
    for stream in (sys.stdout, sys.stderr):
        try:
            stream.flush()
        except (OSError, ValueError):
            pass


def serve(control: socket.socket) -> None:
    """The server loop: fork a child per request, report its pid and later its wait status."""
    for name in PRELOAD:
        __import__(name)
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # the worker stops us by closing the socket
    wake_r, wake_w = os.pipe()
    os.set_blocking(wake_w, False)
    signal.set_wakeup_fd(wake_w)
    signal.signal(signal.SIGCHLD, lambda *_: None)
    channels: dict[int, socket.socket] = {}  # pid -> the requester's status channel
    # ROBOT_3R_TEST_FORK_LOG=FILE: a line per child (program, CPU-s with its reaped children, s)
    log_path = os.environ.get("ROBOT_3R_TEST_FORK_LOG")
    log = open(log_path, "a") if log_path else None  # kept open for the server's lifetime
    names: dict[int, tuple[str, float]] = {}
    control.sendall(b"ready")
    while True:
        try:
            ready, _, _ = select.select([control, wake_r], [], [])
        except InterruptedError:
            continue
        if wake_r in ready:
            os.read(wake_r, 512)
        while channels:
            try:
                pid, status, usage = os.wait4(-1, os.WNOHANG)
            except ChildProcessError:
                break
            if pid == 0:
                break
            channel = channels.pop(pid, None)
            if log is not None:
                name, started = names.pop(pid, ("?", 0.0))
                log.write(json.dumps({"program": name, "cpu": round(usage.ru_utime + usage.ru_stime, 3),
                                      "wall": round(time.monotonic() - started, 3)}) + "\n")
                log.flush()
            if channel is not None:
                try:
                    channel.sendall(b"exit %d" % status)
                except OSError:
                    pass
                channel.close()
        if control in ready:
            try:
                msg, fds = _recv(control)
            except OSError:
                msg, fds = b"", []
            if not msg:
                return  # the worker is gone
            request = json.loads(msg)
            channel = socket.socket(fileno=fds[3])
            mask = signal.pthread_sigmask(signal.SIG_BLOCK, [signal.SIGCHLD, signal.SIGTERM])
            pid = os.fork()
            if pid == 0:
                others = [c.fileno() for c in channels.values()]
                _child(request, fds[:3], [control.fileno(), wake_r, wake_w, channel.fileno(), *others])
            signal.pthread_sigmask(signal.SIG_SETMASK, mask)
            for fd in fds[:3]:
                os.close(fd)
            channels[pid] = channel
            names[pid] = (os.path.basename(request["argv"][0]), time.monotonic())
            try:
                channel.sendall(b"pid %d" % pid)
            except OSError:  # the requester is gone; the child is reaped all the same
                pass


def _server_main() -> None:
    fd = int(sys.argv[1])
    serve(socket.socket(fileno=fd))


# --------------------------------------------------------------------------------------- client

class ForkedProcess:
    """The part of ``subprocess.Popen`` the tests use, for a child of the fork server."""

    def __init__(self, args, pid: int, channel: socket.socket, stdout=None, stderr=None):
        self.args = args
        self.pid = pid
        self.returncode: int | None = None
        self.stdout = stdout
        self.stderr = stderr
        self._channel = channel
        self._lock = threading.Lock()

    def _collect(self, timeout: float | None) -> bool:
        """Whether the exit status is in (read from the server within ``timeout`` s)."""
        if self.returncode is not None:
            return True
        ready, _, _ = select.select([self._channel], [], [], timeout)
        if not ready:
            return False
        msg = self._channel.recv(64)
        self._channel.close()
        if msg.startswith(b"exit "):
            self.returncode = os.waitstatus_to_exitcode(int(msg[5:]))
        else:  # the server is gone; the child's fate is unknown
            self.returncode = -signal.SIGKILL
        return True

    def poll(self) -> int | None:
        # as Popen.poll: never waits behind a wait() in another thread
        if self._lock.acquire(blocking=False):
            try:
                self._collect(0)
            finally:
                self._lock.release()
        return self.returncode

    def wait(self, timeout: float | None = None) -> int:
        with self._lock:
            done = self._collect(timeout)
        if not done:
            raise subprocess.TimeoutExpired(self.args, timeout)
        assert self.returncode is not None
        return self.returncode

    def send_signal(self, sig: int) -> None:
        if self.poll() is None:
            try:
                os.kill(self.pid, sig)
            except ProcessLookupError:
                pass

    def terminate(self) -> None:
        self.send_signal(signal.SIGTERM)

    def kill(self) -> None:
        self.send_signal(signal.SIGKILL)


class _Client:
    """This worker's connection to its server (started on first use)."""

    def __init__(self):
        self._lock = threading.Lock()
        self._control: socket.socket | None = None
        self._env: dict | None = None
        self._server: subprocess.Popen | None = None
        self._failed = False

    def _start(self) -> bool:
        if self._failed:
            return False
        if self._control is not None:
            return True
        ours, theirs = socket.socketpair(socket.AF_UNIX, socket.SOCK_SEQPACKET)
        env = dict(os.environ)
        for name, value in MATH_DEFAULTS.items():
            env.setdefault(name, value)
        try:
            self._server = subprocess.Popen(
                [sys.executable, os.path.abspath(__file__), str(theirs.fileno())],
                pass_fds=(theirs.fileno(),), env=env, stdin=subprocess.DEVNULL,
                stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, start_new_session=True)
        finally:
            theirs.close()
        ready, _, _ = select.select([ours], [], [], 60)
        if not ready or ours.recv(16) != b"ready":
            self._failed = True
            ours.close()
            self._server.kill()
            return False
        self._control, self._env = ours, _import_time(env)
        atexit.register(self.close)
        return True

    def close(self) -> None:
        if self._control is not None:
            self._control.close()
            self._control = None
        if self._server is not None:
            try:
                self._server.wait(timeout=5)
            except subprocess.TimeoutExpired:
                self._server.kill()

    def spawn(self, argv: list, env: dict, cwd, stdio: tuple) -> ForkedProcess | None:
        with self._lock:
            if not self._start() or _import_time(env) != self._env:
                return None
            assert self._control is not None
            channel, theirs = socket.socketpair(socket.AF_UNIX, socket.SOCK_SEQPACKET)
            request = json.dumps({"argv": argv, "env": env, "cwd": cwd}).encode()
            try:
                socket.send_fds(self._control, [request], [*stdio, theirs.fileno()])
            except OSError as exc:
                if exc.errno not in (errno.EPIPE, errno.ECONNRESET, errno.EMSGSIZE):
                    raise
                self._failed = True
                return None
            finally:
                theirs.close()
        ready, _, _ = select.select([channel], [], [], 60)
        msg = channel.recv(64) if ready else b""
        if not msg.startswith(b"pid "):
            channel.close()
            raise RuntimeError(f"the fork server did not start {argv[0]}")
        return ForkedProcess(argv, int(msg[4:]), channel)


_client = _Client()


def eligible(argv: list, cwd) -> bool:
    """Whether ``argv`` runs one of this interpreter's console scripts (see the module docstring)."""
    if os.environ.get("ROBOT_3R_TEST_FORK", "1") == "0":
        return False
    script, python = os.path.abspath(argv[0]), os.path.abspath(sys.executable)
    if os.path.dirname(script) != os.path.dirname(python) or (cwd and not os.path.isdir(cwd)):
        return False
    try:
        with open(script, "rb") as f:
            first = f.readline().strip()
    except OSError:
        return False
    return first in (b"#!" + os.fsencode(python), b"#!" + os.fsencode(sys.executable))


def popen(argv: list, env: dict, cwd, stdin: int, stdout: int, stderr: int) -> ForkedProcess | None:
    """Start ``argv`` from the fork server with these descriptors; None when it must be exec'd."""
    if not eligible(argv, cwd):
        return None
    # Popen's child starts in the caller's folder of the moment (a test may have changed it),
    # and a relative cwd is relative to it: the server's own folder is neither
    folder = os.path.abspath(cwd) if cwd else os.getcwd()
    return _client.spawn(list(argv), dict(env), folder, (stdin, stdout, stderr))


if __name__ == "__main__":
    _server_main()
