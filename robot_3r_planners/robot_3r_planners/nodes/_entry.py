"""The ``main()`` shared by the single-node executables of this package.

Jazzy's pattern (``rclpy.init()`` returns None): parse ``--help`` first, spin one node, treat
Ctrl+C and an external shutdown as a normal end, turn configuration errors into one line on
stderr with exit status 2, and always destroy the node and shut rclpy down.
"""
from __future__ import annotations

import argparse
import sys
from typing import Callable, Optional, Sequence

import rclpy
from rclpy.executors import ExternalShutdownException
from rclpy.node import Node
from rclpy.utilities import remove_ros_args


def run_single_node(prog: str, make_node: Callable[[], Node], parser: argparse.ArgumentParser,
                    user_errors: tuple = (), args: Optional[Sequence[str]] = None) -> int:
    """Run ``make_node()`` until Ctrl+C; return the process exit status.

    ``user_errors`` are the exception types that mean "bad input" (a malformed scene file, an
    unreadable URDF): they and rejected ROS parameter overrides are reported in one line.
    """
    argv = list(sys.argv if args is None else [prog] + list(args))
    parser.parse_args(remove_ros_args(argv)[1:])  # --help, and unknown plain arguments → exit 2
    rclpy.init(args=argv)
    node = None
    code = 0
    try:
        node = make_node()
        rclpy.spin(node)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    except user_errors as exc:
        print(f"{prog}: error: {exc}", file=sys.stderr)
        code = 2
    except rclpy.exceptions.ParameterException as exc:
        print(f"{prog}: error: {str(exc).splitlines()[0]}", file=sys.stderr)
        code = 2
    finally:
        if node is not None:
            node.destroy_node()
        rclpy.try_shutdown()
    return code
