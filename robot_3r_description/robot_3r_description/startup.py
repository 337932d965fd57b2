"""Start-up guard of every robot_3r executable: Ctrl+C works from the first moment, without a traceback.

Why: an executable's module imports rclpy, numpy, python-fcl ... before its ``main`` runs, and that
takes 0.5-5 s on a loaded machine. A Ctrl+C in that time used to end in a ``KeyboardInterrupt``
traceback, or was swallowed (trimesh, imported through yourdfpy, wraps imports in ``except
BaseException``) so that the stack started anyway. This module imports nothing heavy; the console
scripts point at it and it

1. installs SIGINT/SIGTERM handlers, *then* imports the real module. A signal during the import
   ends the process at once (nothing is open yet): exit status 0 for a ROS node, 130 for a tool;
2. runs the module's ``main()``. A signal now raises ``KeyboardInterrupt`` in the main thread, the
   program's usual Ctrl+C path; if it escapes ``main`` the guard turns it into the same status,
   also when a library reports it as an error of its own (see :func:`_interrupted_by`).
   Not while a module is being imported, though: libraries such as trimesh wrap their optional
   imports in ``except BaseException``, which swallowed the Ctrl+C (the stack then started
   anyway). A signal during an import ends the process at once if it has no child processes
   (nothing outside it to stop; that is always the case during start-up), and is otherwise
   held back until the import is done. A ROS node without an rclpy context yet has nothing to
   clean up either and ends at once. A ROS program takes over with :func:`stop_on_signals`
   *before* ``rclpy.init`` (see there);
3. after ``main`` returns, a signal ends the process at once with ``main``'s status (nothing is
   left to do but interpreter finalization); from the atexit stage on signals are ignored.

rclpy: ``rclpy.init()`` with its default ``SignalHandlerOptions.ALL`` installs C handlers that shut
every context down (from a helper thread) and then chain to the handler that was there before, the
guard's; so a node that keeps rclpy's handlers still gets its ``KeyboardInterrupt``, with
``ExternalShutdownException``/``RCLError`` possible from a spin that saw the context go first
(the Python-level handler stays the guard's throughout; ``rclpy.shutdown()`` only removes rclpy's
C handlers again).

SIGTERM means the same as Ctrl+C everywhere. A repeated signal within a second of the first is
ignored (``ros2 launch`` and a terminal both deliver Ctrl+C to a node, and a second
``KeyboardInterrupt`` inside clean-up code would skip the rest of it); a later one interrupts the
clean-up, as in plain Python. A ``KeyboardInterrupt`` lost inside a finalizer ("Exception
ignored", e.g. in multiprocessing's pool) is raised again. Programs that took over with
:func:`stop_on_signals` decide themselves (ours ignore repeats: their stop is bounded). A signal during
the interpreter's own start-up (before this module runs, the first few tens of ms) is handled by
Python itself.

One math thread per process: the guard sets ``OPENBLAS_NUM_THREADS``, ``OMP_NUM_THREADS`` and
``MKL_NUM_THREADS`` to 1 where the environment does not name a number already (a user's setting
stays), see :func:`one_math_thread`. NumPy's OpenBLAS otherwise starts a thread per core when it is
imported; the nodes' arrays (3 × 3 to N × 3) are far too small to gain from them, several nodes run
side by side and the benchmark pool has a process per core. Measured on 2 cores: ``import numpy``
0.24 → 0.13 CPU-s, a node's start and stop about 0.1 CPU-s less, one thread instead of two (with
more cores, more threads saved). Child processes (bringup's nodes, the pool's workers) inherit it.

No cyclic garbage collection while the program's module is imported (:func:`_import_phase`): the
collector is switched off for the import phase and then ``gc.freeze()`` moves everything the imports
made (modules, classes, functions: long-lived, never garbage) into the permanent generation before
it is switched on again. Otherwise each of the 80-100 automatic collections of a start-up scanned
all of those objects again. Measured per process with ``gc.callbacks`` (time inside the collector,
start to Ctrl+C): robot_3r_sim 35 → 4 ms and its joint_state_broadcaster child 35 → 4 ms,
simple_obstacle_publisher 21 → 4 ms, via_point_trajectory 19 → 3 ms, sampling_based_planner
18 → 1 ms; the later collections of a running node skip the frozen objects too. A program that
switched the collector off itself (``gc.disable()`` before the guard ran) keeps it off.

Output into a closed pipe (``robot_3r_param list /node | head -1``) ends quietly with status 141,
128 + SIGPIPE, what a shell reports for a C program killed by SIGPIPE (``yes | head -1``).

The console scripts name the guard and the module, e.g. in pyproject.toml::

    robot_3r_bringup = "robot_3r_description.startup:node.robot_3r_sim.bringup.stack"
    robot_3r_param = "robot_3r_description.startup:tool.robot_3r_planners.tools.param"

``node.<module>`` / ``tool.<module>`` is a callable that runs ``<module>.main()`` as above; the two
differ only in the status of an interrupted run (``node``: 0, the README's "0 on success or
Ctrl+C"; ``tool``: 130 = 128 + SIGINT, the shell convention). This module is in the bottom layer
and imports no robot_3r package by name: the module to run comes from the entry point's text.
"""
from __future__ import annotations

import atexit
import gc
import importlib
import os
import select
import signal
import sys
import threading
import time

#: the thread-count variables of the BLAS/OpenMP libraries a NumPy wheel may be built with
MATH_THREAD_VARIABLES = ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS")


def one_math_thread() -> None:
    """One BLAS/OpenMP thread for this process and its children unless the environment already
    names a number (an explicit setting, even an empty one, is the user's). Read once, when the
    library is loaded: call it before NumPy is imported (the guard does, at its own import)."""
    for name in MATH_THREAD_VARIABLES:
        os.environ.setdefault(name, "1")


one_math_thread()

#: typing's flag without importing typing: the guard imports only what it needs before the program
TYPE_CHECKING = False

EXIT_INTERRUPTED_NODE = 0
EXIT_INTERRUPTED_TOOL = 128 + signal.SIGINT  # 130
EXIT_BROKEN_PIPE = 128 + signal.SIGPIPE  # 141
SIGNALS = (signal.SIGINT, signal.SIGTERM)

# Where the guarded program is; read by the signal handler (which runs in the main thread,
# between two bytecodes of whatever the main thread is doing).
_IMPORTING, _RUNNING, _HELD, _STOPPING, _DONE = "importing", "running", "held", "stopping", "done"


if TYPE_CHECKING:  # for mypy only
    from typing import TypedDict

    class _GuardState(TypedDict):
        phase: str  # one of the five above
        status: int  # the exit status of an interrupted program
        node: bool  # a ROS node (True) or a tool
        signum: int  # the signal being acted on
        since: float  # time.monotonic() of the last Ctrl+C acted on


_state: _GuardState = {"phase": _DONE, "status": 0, "node": False, "signum": signal.SIGINT, "since": 0.0}
REDELIVERY_PERIOD = 0.05  # s between re-sends of a held signal
REPEAT_GRACE = 1.0  # s after a Ctrl+C during which another one is the same Ctrl+C


def exit_now(status: int) -> None:
    """Flush stdout/stderr (ignoring a closed pipe) and end the process with ``status`` at once,
    skipping interpreter finalization (which can block for seconds on leftover DDS objects)."""
    for stream in (sys.stdout, sys.stderr):
        try:
            if stream is not None:  # None: started with that descriptor closed (2>&-)
                stream.flush()
        except (OSError, ValueError):  # closed pipe, closed file
            pass
    os._exit(status)


def _importing(frame) -> bool:
    """True while the interrupted main thread is inside an ``import`` that loads a module."""
    while frame is not None:
        code = frame.f_code
        if code.co_name == "_find_and_load" and code.co_filename.startswith("<frozen importlib"):
            return True
        frame = frame.f_back
    return False


def _has_ros_context() -> bool:
    """Whether rclpy's default context was created, read without taking rclpy's locks (the
    interrupted main thread may hold them)."""
    utilities = sys.modules.get("rclpy.utilities")
    context = getattr(utilities, "g_default_context", None)
    return context is not None and getattr(context, "handle", None) is not None


def _has_children() -> bool:
    """Whether this process has child processes (Linux /proc; True when it cannot tell)."""
    try:
        for task in os.listdir("/proc/self/task"):
            with open(f"/proc/self/task/{task}/children") as f:
                if f.read().strip():
                    return True
    except OSError:
        return True
    return False


def _redeliver(signum: int) -> None:
    """Re-send a held signal to the main thread until it is acted on (see ``_on_signal``)."""
    main = threading.main_thread().ident
    assert main is not None  # the main thread has started: it is running the guarded program
    while _state["phase"] == _HELD:
        time.sleep(REDELIVERY_PERIOD)
        if _state["phase"] == _HELD:
            signal.pthread_kill(main, signum)


def _on_signal(signum, frame):
    phase = _state["phase"]
    if phase in (_RUNNING, _HELD):
        if frame is not None and frame.f_globals is globals():
            # The main thread is between statements of this module (just before or after main,
            # or in stop_on_signals before rclpy.init): nothing of the program runs, end now.
            exit_now(_state["status"])
        if _state["node"] and not _has_ros_context():
            exit_now(_state["status"])  # a ROS node before rclpy.init: nothing to clean up
        if _importing(frame):
            if not _has_children():
                exit_now(_state["status"])  # nothing outside this process to stop or wait for
            if phase == _RUNNING:
                _hold(signum)
            return
        _state.update({"phase": _STOPPING, "signum": signum, "since": time.monotonic()})
        raise KeyboardInterrupt
    if phase == _STOPPING:
        if time.monotonic() - _state["since"] < REPEAT_GRACE:
            return  # the same Ctrl+C delivered twice (terminal and parent), or too soon
        _state["since"] = time.monotonic()  # a deliberate second Ctrl+C: as Python would
        raise KeyboardInterrupt
    exit_now(_state["status"])  # importing the program's module (nothing to clean up) or done


def _hold(signum: int) -> None:
    _state["phase"] = _HELD
    threading.Thread(target=_redeliver, args=(signum,), daemon=True,
                     name="robot_3r held signal").start()


def _on_unraisable(unraisable) -> None:
    """A KeyboardInterrupt raised inside a finalizer (``__del__``, a weakref callback during garbage
    collection: multiprocessing's pool has some) is printed as "Exception ignored" and lost; the
    program would run on. Hold it and raise it again once the main thread is out of there."""
    if isinstance(unraisable.exc_value, KeyboardInterrupt) and _state["phase"] == _STOPPING:
        _hold(_state["signum"])
        return
    _previous_unraisablehook(unraisable)


_previous_unraisablehook = sys.unraisablehook


def _install(handler) -> None:
    for sig in SIGNALS:
        signal.signal(sig, handler)


def _forget_in_child() -> None:
    """A forked child (a multiprocessing pool worker) is not the guarded program: Python's own
    handling again (SIGINT raises KeyboardInterrupt, SIGTERM ends it), as without the guard."""
    _state["phase"] = _DONE
    for sig, default in ((signal.SIGINT, signal.default_int_handler), (signal.SIGTERM, signal.SIG_DFL)):
        if signal.getsignal(sig) is _on_signal:
            signal.signal(sig, default)


os.register_at_fork(after_in_child=_forget_in_child)


def stop_on_signals() -> threading.Event:
    """Hand SIGINT/SIGTERM over to the caller: from now on they only set the returned Event.

    For ROS programs that spin in bounded waits and check the Event (robot_3r_sim's ``spin_until``).
    Call it *before* ``rclpy.init(..., signal_handler_options=SignalHandlerOptions.NO)``: then no
    moment is left where a signal raises ``KeyboardInterrupt`` inside rclpy or after the context
    exists, and a signal that arrives while nodes are still being built is seen by the first wait.
    (rclpy's own handlers, installed by ``rclpy.init`` by default, would shut the context down from
    the signal and then chain to Python's handler; the spin then fails instead of returning.)

    No signal is lost in the hand-over: ``signal.signal`` runs pending Python handlers first, so a
    signal that came just before is handled by the guard (which then ends the process or raises
    ``KeyboardInterrupt`` before this returns). Further signals after the first are ignored; the
    caller's stop path must be bounded in time. Works without the guard too (main thread only).
    """
    stop = threading.Event()
    _install(lambda *_: stop.set())
    if _state["phase"] in (_HELD, _STOPPING):  # a signal came before, during an import or
        stop.set()                             # into a library that swallowed KeyboardInterrupt
        _state["phase"] = _RUNNING            # (also ends the re-sending of a held signal)
    return stop


def _silence_broken_pipes() -> None:
    """Point stdout (and stderr when it is the same closed pipe) at /dev/null so that the flush at
    exit does not print ``Exception ignored ... BrokenPipeError`` (Python docs, "Note on SIGPIPE")."""
    devnull = os.open(os.devnull, os.O_WRONLY)
    for stream in (sys.stdout, sys.stderr):
        try:
            fd = stream.fileno()
            poller = select.poll()
            poller.register(fd, 0)  # a pipe's write end reports POLLERR once the reader is gone
            if any(events & select.POLLERR for _fd, events in poller.poll(0)):
                os.dup2(devnull, fd)
        except (OSError, ValueError, AttributeError):
            pass
    os.close(devnull)


def _status(code) -> int:
    """sys.exit's rule: None is 0, an int itself, anything else is printed and means 1."""
    if code is None:
        return 0
    if isinstance(code, int):
        return code
    print(code, file=sys.stderr)
    return 1


def _interrupted_by(exc: BaseException) -> bool:
    """Whether ``exc`` was raised from, or while handling, a KeyboardInterrupt.

    Why: a Ctrl+C that lands while rclpy's C++ bindings build a Python object (the message that
    ``deserialize_message`` returns runs the message class's Python setters) raises the
    KeyboardInterrupt in there, and pybind11 reports it as ``TypeError: Unable to convert
    function return value to a Python type!`` with the interrupt as its context. robot_3r_render
    printed that traceback and exited 1 when interrupted while it decoded a recording.
    """
    seen: set[int] = set()
    current: BaseException | None = exc
    while current is not None and id(current) not in seen:
        if isinstance(current, KeyboardInterrupt):
            return True
        seen.add(id(current))
        current = current.__cause__ or current.__context__
    return False


def _import_phase(load_main):
    """``load_main()`` with the cyclic collector off, then its objects frozen (module docstring)."""
    if not gc.isenabled():  # the program's own choice
        return load_main()
    gc.disable()
    try:
        return load_main()
    finally:
        gc.freeze()  # what the imports made is never garbage: later collections skip it
        gc.enable()


def run(module: str, interrupted: int, node: bool = False) -> int:
    """Run ``module.main()`` under the guard (see the module docstring); the exit status.
    ``node``: a ROS node, which a signal before its rclpy context exists ends at once."""
    return run_main(lambda: importlib.import_module(module).main, interrupted, node)


def run_main(load_main, interrupted: int = EXIT_INTERRUPTED_TOOL, node: bool = False) -> int:
    """Call ``load_main()`` (the import phase) and then the ``main`` it returns, under the guard.

    A script run as ``python script.py`` (the concept scripts) gets the same Ctrl+C and closed-pipe
    handling for its ``main`` with ``sys.exit(startup.run_main(lambda: main))``.
    """
    _state.update({"phase": _IMPORTING, "status": interrupted, "node": node})
    _install(_on_signal)
    sys.unraisablehook = _on_unraisable
    status = interrupted
    try:
        main = _import_phase(load_main)
        _state["phase"] = _RUNNING
        status = _status(main())
    except KeyboardInterrupt:  # a signal (or the program's own KeyboardInterrupt) escaped main
        status = interrupted
    except SystemExit as exc:  # argparse's --help and usage errors, sys.exit() inside main
        status = _status(exc.code)
    except BrokenPipeError:
        status = EXIT_BROKEN_PIPE
    except Exception as exc:
        if not _interrupted_by(exc):
            raise
        status = interrupted  # a library turned the KeyboardInterrupt into an error of its own
    finally:
        _state.update({"phase": _DONE, "status": status})
        _install(_on_signal)  # the program may have installed its own handlers
        # Late in interpreter finalization Python resets its handlers to SIG_DFL, and a signal
        # then killed the process (status -2 instead of ``status``): ignore signals from the
        # atexit stage on (this callback runs first of all, atexit runs them last-in first-out).
        atexit.register(_install, signal.SIG_IGN)
    try:
        sys.stdout.flush()
    except BrokenPipeError:
        status = EXIT_BROKEN_PIPE
    if status == EXIT_BROKEN_PIPE:
        _state["status"] = status
        _silence_broken_pipes()
    return status


class _Launcher:
    """``node.robot_3r_sim.bringup.stack`` in an entry point: each attribute adds one module name."""

    def __init__(self, interrupted: int, module: str = ""):
        self._interrupted = interrupted
        self._module = module

    def __getattr__(self, name: str) -> "_Launcher":
        if name.startswith("_"):
            raise AttributeError(name)
        return _Launcher(self._interrupted, f"{self._module}.{name}" if self._module else name)

    def __call__(self) -> int:
        if not self._module:
            raise TypeError("name the module to run, e.g. startup.node.robot_3r_sim.bringup.stack")
        is_node = self._interrupted == EXIT_INTERRUPTED_NODE
        status = run(self._module, self._interrupted, node=is_node)
        if is_node:
            # A node's main() has destroyed its nodes and shut rclpy down; what is left is
            # interpreter finalization, which took 0.6-5 s on a loaded machine (module teardown of
            # rclpy, fcl, numpy ...). The atexit callbacks still run; then the process ends.
            atexit._run_exitfuncs()
            exit_now(status)
        return status

    def __repr__(self) -> str:
        return f"<robot_3r start-up guard for {self._module or '?'}.main>"


node = _Launcher(EXIT_INTERRUPTED_NODE)
tool = _Launcher(EXIT_INTERRUPTED_TOOL)
