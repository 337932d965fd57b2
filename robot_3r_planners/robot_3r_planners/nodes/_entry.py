"""The ``main()`` shared by the single-node executables of this package.

Jazzy's pattern (``rclpy.init()`` returns None): parse ``--help`` first, spin one node, treat
Ctrl+C, SIGTERM and an external shutdown as a normal end, turn configuration errors into one line
on stderr with exit status 2, and always destroy the node and shut rclpy down.

SIGINT/SIGTERM only set an Event, taken over from the start-up guard before ``rclpy.init``
(robot_3r_description.startup.stop_on_signals), and the spin checks it every 0.1 s: a signal at
any moment, even while the node is still being built, ends in the same clean shutdown; rclpy's own
handlers (which shut the context down under the running spin) stay out.
"""
from __future__ import annotations

import argparse
import sys
from typing import Callable, Optional, Sequence

import rclpy
from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor
from rclpy.node import Node
from rclpy.signals import SignalHandlerOptions
from rclpy.utilities import remove_ros_args
from robot_3r_description.startup import stop_on_signals


def plain_arguments(prog: str, argv: Sequence[str]) -> Optional[list]:
    """``argv`` without the program name and the ROS arguments; None (after one error line on
    stderr) when the ``--ros-args`` part is malformed."""
    try:
        return remove_ros_args(list(argv))[1:]
    except RuntimeError as exc:  # rclpy's RCLError: malformed --ros-args
        text = str(exc).splitlines()[0].split(", at ")[0].replace("Failed to parse ROS arguments: ", "")
        print(f"{prog}: error: invalid --ros-args: {text}", file=sys.stderr)
        return None


def run_single_node(prog: str, make_node: Callable[[], Node], parser: argparse.ArgumentParser,
                    user_errors: tuple = (), args: Optional[Sequence[str]] = None) -> int:
    """Run ``make_node()`` until Ctrl+C or SIGTERM; return the process exit status.

    ``user_errors`` are the exception types that mean "bad input" (a malformed scene file, an
    unreadable URDF): they and rejected ROS parameter overrides are reported in one line.
    """
    argv = list(sys.argv if args is None else [prog] + list(args))
    plain = plain_arguments(prog, argv)
    if plain is None:
        return 2
    parser.parse_args(plain)  # --help, and unknown plain arguments → exit 2
    stop = stop_on_signals()
    rclpy.init(args=argv, signal_handler_options=SignalHandlerOptions.NO)
    node = None
    executor = SingleThreadedExecutor()
    code = 0
    try:
        node = make_node()
        executor.add_node(node)
        while not stop.is_set():
            executor.spin_once(timeout_sec=0.1)
    except ExternalShutdownException:
        pass
    except user_errors as exc:
        print(f"{prog}: error: {exc}", file=sys.stderr)
        code = 2
    except rclpy.exceptions.ParameterException as exc:
        print(f"{prog}: error: {str(exc).splitlines()[0]}", file=sys.stderr)
        code = 2
    finally:
        executor.shutdown(timeout_sec=0)
        if node is not None:
            node.destroy_node()
        rclpy.try_shutdown()
    return code
