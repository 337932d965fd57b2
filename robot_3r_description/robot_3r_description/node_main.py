"""The ``main()`` of every robot_3r ROS node: our flags, ``--ros-args``, signals, spin, exit status.

The pattern of the ros2/examples nodes (``rclpy.init``, build the node, spin, destroy, shut down),
with what a user of the command line needs around it:

* ``--help`` is generated from the node's parameter table (:mod:`robot_3r_description.parameters`),
  so it lists what the node really declares; a stray argument is one line and exit status 2;
* everything between ``--ros-args`` and ``--`` goes to ``rclpy.init``; a malformed rule is one line
  (``invalid --ros-args: ...``) and exit status 2, as argparse does for our own flags;
* SIGINT/SIGTERM only set an Event, taken over from the start-up guard before ``rclpy.init``
  (:func:`robot_3r_description.startup.stop_on_signals`; rclpy's own handlers would shut the
  context down under the running spin); the spin checks it every 0.1 s, so a signal at any moment,
  even while the node is still being built, ends in the same clean shutdown;
* the node's own "bad input" exceptions and rejected parameter overrides are one line
  ``prog: error: ...`` and exit status 2; the node is always destroyed and rclpy shut down.

rclpy is imported inside the functions: the bottom layer stays importable without ROS.
"""
from __future__ import annotations

import argparse
import sys
import textwrap
import time
from typing import Any, Callable, Optional, Sequence

from robot_3r_description.cli_types import OneLineArgumentParser
from robot_3r_description.parameters import ParamSpec, parameter_help

EXIT_OK, EXIT_FAILURE, EXIT_USAGE = 0, 1, 2
#: s between two looks at the stop Event. A main thread never waits longer at a time: Python runs
#: signal handlers in the main thread only, and a Ctrl+C that the kernel hands to another thread
#: would go unseen while the main thread waits without a timeout.
SPIN_PERIOD = 0.1


def split_ros_args(argv: Sequence[str]) -> tuple[list[str], list[str]]:
    """(our arguments, ROS arguments) from a full argv without the program name.

    ROS arguments are everything between ``--ros-args`` and ``--`` (or the end); several
    ``--ros-args`` blocks are allowed.
    """
    ours: list[str] = []
    ros: list[str] = []
    inside = False
    for arg in argv:
        if arg == "--ros-args":
            inside = True
            ros.append(arg)
        elif inside and arg == "--":
            inside = False
            ros.append(arg)
        elif inside:
            ros.append(arg)
        else:
            ours.append(arg)
    return ours, ros


def ros_args_error(exc: Exception) -> str:
    """One line from rcl's complaint about ``--ros-args`` (without its C source locations)."""
    text = " ".join(str(exc).split())
    if type(exc).__name__ == "UnknownROSArgsError":
        return f"unknown ROS arguments {text}"
    for prefix in ("failed to initialize rcl: ", "Failed to parse ROS arguments: "):
        text = text.replace(prefix, "")
    text = text.split(", at ")[0]
    if "same type" in text:
        text += " (write every number of a list the same way, e.g. [1.5, 2.0, 1.0])"
    return text


def error_line(exc: BaseException) -> str:
    """The first line of an exception's message, with a hint where rclpy's is cryptic."""
    message = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
    if "expecting type 'DOUBLE'" in message:
        message += " (write a decimal point, e.g. 2.0)"
    return message


def _wrap(paragraph: str, width: int = 100) -> str:
    """A one-line paragraph wrapped to ``width`` at spaces; a paragraph already laid out in lines
    as it is."""
    return paragraph if "\n" in paragraph.strip() else textwrap.fill(paragraph.strip(), width=width,
                                                                      break_on_hyphens=False)


class NodeArgumentParser(OneLineArgumentParser):
    """argparse for a node: the usage names ``--ros-args``, ``--help`` ends with the parameter
    table and the examples, a usage error is one line with exit status 2. ``ros_args_example``
    is quoted when a parameter was given without ``--ros-args``."""

    def __init__(self, prog: str, description: str, params: Sequence[ParamSpec] = (),
                 examples: Sequence[str] = (), notes: str = "",
                 ros_args_example: str = "--ros-args -p NAME:=VALUE", **kwargs: Any):
        self.ros_args_example = ros_args_example
        paragraphs = [_wrap(p) for p in description.split("\n\n")]
        epilog = [parameter_help(params)] if params else []
        if examples:
            epilog.append("example" + ("s" if len(examples) > 1 else "") + ":\n"
                          + "\n".join(f"  {e}" for e in examples))
        if notes:
            epilog += [_wrap(p) for p in notes.split("\n\n")]
        kwargs.setdefault("usage", f"{prog} [-h] [--ros-args -p NAME:=VALUE ...]")
        super().__init__(prog=prog, description="\n\n".join(paragraphs), epilog="\n\n".join(epilog),
                         formatter_class=argparse.RawDescriptionHelpFormatter, **kwargs)



def init_ros(program: str, ros_args: Sequence[str], take_signals: bool = True):
    """``rclpy.init`` with our own SIGINT/SIGTERM handling; returns the stop Event they set.

    The handlers are installed *before* ``rclpy.init``, which takes over from the start-up guard
    without a gap (robot_3r_description.startup.stop_on_signals explains why none is lost).
    ``take_signals=False`` (a tool that waits in plain calls): no Event (None is returned), Ctrl+C
    stays the start-up guard's KeyboardInterrupt. rclpy's own handlers are never installed.
    A malformed ``--ros-args`` ends the program with one line and exit status 2.
    """
    import rclpy
    from rclpy.signals import SignalHandlerOptions

    from robot_3r_description.startup import stop_on_signals

    stop = stop_on_signals() if take_signals else None
    try:
        rclpy.init(args=[program] + list(ros_args), signal_handler_options=SignalHandlerOptions.NO)
    except Exception as exc:  # RCLError (a bad rule), UnknownROSArgsError
        print(f"{program}: error: invalid --ros-args: {ros_args_error(exc)}", file=sys.stderr)
        raise SystemExit(EXIT_USAGE) from None
    return stop


#: ``ROBOT_3R_EXECUTOR=single_threaded`` makes :func:`single_threaded_executor` give rclpy's
#: classic SingleThreadedExecutor even where the events executor exists.
EXECUTOR_ENV = "ROBOT_3R_EXECUTOR"


def single_threaded_executor():
    """The executor of a node whose callbacks run one at a time (every robot_3r node but the
    simulator, which needs parallel callbacks).

    rclpy's events executor (``rclpy.experimental.EventsExecutor``, in Jazzy since rclpy 7.1.4)
    where this rclpy has it, else ``rclpy.executors.SingleThreadedExecutor``; ``ROBOT_3R_EXECUTOR=
    single_threaded`` chooses the latter. Both run callbacks in the spinning thread, in order.
    Why: the classic executor rebuilds its wait set in Python on every wake-up, and the nodes
    wake 100 times a second for ``/joint_states``. Measured on 2 cores (rclpy 7.1.6, Fast DDS),
    CPU-s per 10 s: an empty 100 Hz timer 0.45 → 0.19; a 100 Hz subscriber 0.8 → 0.4;
    ``via_point_trajectory`` while the arm moves 2.1 → 1.1 per 17 s, ``robot_3r_record`` 1.5 → 0.7.
    """
    import os

    from rclpy.executors import SingleThreadedExecutor

    if os.environ.get(EXECUTOR_ENV, "").strip().lower() != "single_threaded":
        try:
            from rclpy.experimental import EventsExecutor
        except ImportError:  # rclpy < 7.1.4
            pass
        else:
            try:
                return EventsExecutor()
            except RuntimeError:  # it enables faulthandler, which needs a stderr: none when closed (2>&-)
                pass
    return SingleThreadedExecutor()


def spin_until(executor, stop, period: float = SPIN_PERIOD,
               done: Callable[[], bool] = lambda: False) -> None:
    """Spin ``executor`` until ``stop`` is set or ``done()`` (checked at least every ``period`` s).

    Once ``stop`` is set the process is tearing down; an error that ``spin_once`` raises then
    (a callback that touched a guard condition the shutdown had just destroyed) belongs to the
    teardown, not to the node, so it ends the loop quietly instead of printing a traceback.
    """
    while not stop.is_set() and not done():
        try:
            executor.spin_once(timeout_sec=period)
        except Exception:
            if stop.is_set():
                return
            raise


#: s after which a request that is safe to repeat and has no answer yet is sent again
RESEND_PERIOD = 2.0


def answer_of(send: Callable[[], Any], spin_once: Callable[[float], None], timeout: float,
              period: float = RESEND_PERIOD, clock: Callable[[], float] = time.monotonic):
    """The first future from ``send()`` to complete within ``timeout`` s (None if none did),
    calling ``send()`` again every ``period`` s while none has; ``spin_once(t)`` spins for ≤ t s.

    Why again: Fast DDS can drop the reply to a request that comes right after the client
    discovered the service. The server waits for its reply writer to match the client's reply
    reader only as long as the writer may block (100 ms), then logs "failed to send response ...
    client will not receive response" and the client waits forever (ros2/rmw_fastrtps#842; seen
    once in this project's test runs, from a planner node that had just started). Only for
    requests that may be repeated: robot_3r_param's list, get and describe; set is sent once.
    """
    deadline = clock() + timeout
    futures: list = []
    while True:
        futures.append(send())
        again = min(deadline, clock() + period)
        while True:
            done = next((f for f in futures if f.done()), None)
            now = clock()
            if done is not None or now >= again:
                break
            spin_once(min(0.1, again - now))
        if done is not None or now >= deadline:
            return done


def stop_executor(executor, nodes, timeout: float = 1.0) -> None:
    """Detach ``nodes`` from ``executor`` and let callbacks in flight finish (≤ ``timeout`` s)
    before the caller destroys the nodes; otherwise a worker thread may touch a destroyed node.
    Call it only after the thread that spins ``executor`` has returned from :func:`spin_until`.

    rclpy 7.1's ``Executor.shutdown(timeout_sec)`` does not actually wait for running callbacks,
    hence the wait on its work tracker when it exists.
    """
    deadline = time.monotonic() + timeout
    for node in nodes:
        executor.remove_node(node)
    # A MultiThreadedExecutor's handlers that are queued in its pool but not yet inside the
    # work tracker still trigger the executor's guard condition; shutting down under them
    # destroys it and they fail with InvalidHandle. Let them finish first.
    for task in list(getattr(executor, "_futures", ())):
        while not task.done() and time.monotonic() < deadline:
            time.sleep(0.005)
    tracker = getattr(executor, "_work_tracker", None)
    if tracker is not None:
        tracker.wait(max(0.0, deadline - time.monotonic()))
    executor.shutdown(timeout_sec=0)


def run_node(prog: str, make_node: Callable[..., Any], parser: argparse.ArgumentParser, *,
             args: Optional[Sequence[str]] = None, user_errors: tuple = (),
             exit_status: Callable[[Any], Optional[int]] = lambda node: None,
             interrupted: Callable[[Any], int] = lambda node: EXIT_OK,
             before_destroy: Callable[[Any], None] = lambda node: None,
             after_spin: Callable[[Any, Any], None] = lambda node, executor: None,
             failures: tuple = (),
             make_executor: Optional[Callable[[], Any]] = None, pass_stop: bool = False,
             before_init: Callable[[], Any] = lambda: None) -> int:
    """Run ``make_node()`` until Ctrl+C, SIGTERM or ``exit_status(node)`` is not None; the exit status.

    ``args``: the command line after the program name (default ``sys.argv[1:]``).
    ``user_errors``: exception types that mean bad input (a malformed scene file, a parameter the
    node refuses): one line, exit status 2, as are rclpy's rejected overrides.
    ``failures``: exception types that mean the node cannot run here (an output file another
    process holds): one line, exit status 1.
    ``interrupted(node)``: the status of a run ended by a signal (``node`` None when it came while
    the node was being built). ``after_spin(node, executor)``: runs once the spin has ended (a
    signal or ``exit_status``), the node still on the executor, e.g. to take in what DDS has already
    delivered. ``before_destroy(node)``: runs before the executor is stopped, also after an error,
    e.g. to cancel a worker thread, end open goals whose callbacks wait for an outcome, close a file.
    ``make_executor``: default :func:`single_threaded_executor`. ``pass_stop``: call ``make_node(stop=Event)``
    (a constructor that waits, e.g. for a child process, ends its wait on Ctrl+C).
    ``before_init()``: runs once the command line is accepted, just before ``rclpy.init`` (the
    simulator forks its broadcaster child there, while the process has one Python thread).
    """
    import rclpy
    from rclpy.exceptions import ParameterException
    from rclpy.executors import ExternalShutdownException

    ours, ros = split_ros_args(list(sys.argv[1:] if args is None else args))
    _, unknown = parser.parse_known_args(ours)  # --help: exit 0
    if unknown:  # one line, whatever kind of parser the node brings
        example = getattr(parser, "ros_args_example", "--ros-args -p NAME:=VALUE")
        print(f"{prog}: error: unrecognized arguments: {' '.join(unknown)} (parameters go after "
              f"--ros-args, e.g. {example})", file=sys.stderr)
        return EXIT_USAGE
    before_init()
    stop = init_ros(prog, ros)
    executor = (make_executor or single_threaded_executor)()
    node = None
    code: Optional[int] = None
    try:
        node = make_node(stop=stop) if pass_stop else make_node()
        executor.add_node(node)
        spin_until(executor, stop, done=lambda: exit_status(node) is not None)
        after_spin(node, executor)
        code = exit_status(node)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    except (*user_errors, ParameterException) as exc:
        print(f"{prog}: error: {error_line(exc)}", file=sys.stderr)
        code = EXIT_USAGE
    except failures as exc:
        print(f"{prog}: error: {error_line(exc)}", file=sys.stderr)
        code = EXIT_FAILURE
    finally:
        if node is not None:
            before_destroy(node)  # first: callbacks that wait for it (a worker, open goals) return
        stop_executor(executor, [node] if node is not None else [], timeout=1.0)
        if node is not None:
            node.destroy_node()
        rclpy.try_shutdown()
    return interrupted(node) if code is None else code
