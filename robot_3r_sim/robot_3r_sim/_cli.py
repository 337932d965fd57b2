"""Shared command-line front for our ROS executables: ``--help`` and flags next to ``--ros-args``.

rclpy only understands ``--ros-args ...``; everything else on the command line is ours. The
parser below reads our part (argparse: ``--help``, plain flags, exit code 2 on misuse) and hands
the ROS part to ``rclpy.init``. A parameter table doubles as the ``--help`` text, so the help
always lists what the node really declares.
"""
from __future__ import annotations

import argparse
import sys
import time
from dataclasses import dataclass
from typing import Any, Sequence


@dataclass(frozen=True)
class ParamDoc:
    """One ROS parameter as documented in --help (and declared by the node)."""

    name: str
    default: Any
    description: str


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


def parameter_epilog(params: Sequence[ParamDoc], example: str) -> str:
    width = max(len(p.name) for p in params) if params else 0
    lines = ["ROS parameters (set with --ros-args -p name:=value):"]
    for p in params:
        lines.append(f"  {p.name.ljust(width)}  {p.description} (default: {p.default!r})")
    lines += ["", "example:", f"  {example}"]
    return "\n".join(lines)


def make_parser(prog: str, description: str, params: Sequence[ParamDoc], example: str
                ) -> argparse.ArgumentParser:
    return argparse.ArgumentParser(
        prog=prog, description=description, epilog=parameter_epilog(params, example),
        formatter_class=argparse.RawDescriptionHelpFormatter)


def init_ros(program: str, ros_args: Sequence[str]):
    """``rclpy.init`` with our own SIGINT/SIGTERM handling; returns the stop Event they set.

    rclpy's handlers shut the context down as the signal arrives, which turns a clean Ctrl+C
    into errors inside ``spin`` and, in a MultiThreadedExecutor, can leave the main thread in
    an endless wait. Here the handlers only set an Event; :func:`spin_until` checks it between
    bounded waits, so ``main`` destroys its nodes and closes its files before shutting down.
    The handlers are installed *before* ``rclpy.init``, which takes over from the start-up guard
    without a gap (robot_3r_description.startup.stop_on_signals explains why none is lost).
    """
    import rclpy
    from rclpy.signals import SignalHandlerOptions
    from robot_3r_description.startup import stop_on_signals

    stop = stop_on_signals()
    try:
        rclpy.init(args=[program] + list(ros_args), signal_handler_options=SignalHandlerOptions.NO)
    except RuntimeError as exc:  # rclpy's RCLError: malformed --ros-args; exit 2 like argparse
        text = str(exc).splitlines()[0].split(", at ")[0].replace("failed to initialize rcl: ", "")
        print(f"{program}: error: invalid --ros-args: {text}", file=sys.stderr)
        raise SystemExit(2) from None
    return stop


def spin_until(executor, stop, period: float = 0.1) -> None:
    """Spin ``executor`` until ``stop`` is set (checked at least every ``period`` s).

    Once ``stop`` is set the process is tearing down; an error that ``spin_once`` raises then
    (a callback that touched a guard condition the shutdown had just destroyed) belongs to the
    teardown, not to the node, so it ends the loop quietly instead of printing a traceback.
    """
    while not stop.is_set():
        try:
            executor.spin_once(timeout_sec=period)
        except Exception:
            if stop.is_set():
                return
            raise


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
